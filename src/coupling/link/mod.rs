//! The MPI link to the OpenFOAM side (demPimpleFoam + the foamdemCoupling function object).
//!
//! Wire format: `of-coupling/PROTOCOL.md`; its constants are [`super::protocol`], which a test
//! checks against `of-coupling/src/demCoupling/foamdemProtocol.H` and PROTOCOL.md.
//!
//! Launch: `mpirun -np N demPimpleFoam -parallel : -np 1 foamdem run`. Both applications share
//! MPI_COMM_WORLD; [`Link::connect`] runs the world handshake (split by MPI_APPNUM, gather of
//! the app numbers, MPI_Intercomm_create) that the MPMD shim runs inside OpenFOAM's MPI_Init,
//! then the foamdem handshake over the intercommunicator. DEM rank 0 talks to every OpenFOAM
//! rank; fields are global cell arrays in the numbering of [`crate::coupling::mesh`].
//!
//! Per coupling step: [`Link::receive`] (OpenFOAM sends the fluid fields at the start of its
//! interval), the DEM computes the coupling fields from the current particles,
//! [`Link::send`]; then OpenFOAM solves its steps while the DEM advances its steps.
//! [`Link::receive`] returns [`Step::Stop`] when OpenFOAM has finished; dropping the
//! [`Link`] then disconnects (collective with OpenFOAM, which disconnects after its stop).
//!
//! ```ignore
//! let universe = mpi::initialize().context("MPI already initialised")?;
//! let world = universe.world();
//! let dem = DemSide::new(case, coupling_time, dt);
//! let mut link = Link::connect(&world, &dem).unwrap_or_else(|e| abort_job(&world, &e));
//! let n = link.handshake.n_cells();          // link.mesh: the FluidMesh, same numbering
//! let (mut fluid, mut coupling) = (FluidFields::new(n), CouplingFields::new(n));
//! loop {
//!     match link.receive(&mut fluid) {
//!         Ok(Step::Exchange { fluid_wall, .. }) => {
//!             timers.add("fluid", fluid_wall);
//!             // voidage, drag from `fluid` -> coupling.{alpha, ksl, us, f_explicit}
//!             link.send(&coupling).unwrap_or_else(|e| abort_job(&world, &e));
//!             // advance link.handshake.dem_steps_per_coupling DEM steps
//!         }
//!         Ok(Step::Stop { fluid_wall }) => { timers.add("fluid", fluid_wall); break; }
//!         Err(e) => abort_job(&world, &e),
//!     }
//! }
//! drop(link); // disconnect, then `universe` finalises MPI
//! ```

use crate::coupling::mesh::FluidMesh;
use anyhow::{anyhow, bail, Context, Result};
use mpi::ffi;
use mpi::raw::{AsRaw, FromRaw};
use mpi::topology::{Color, InterCommunicator, SimpleCommunicator};
use mpi::traits::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

pub use super::protocol::*;

mod grace;
mod handshake;
mod wait;
pub use grace::StopNotice;
use wait::*;
pub use wait::{mpi_init_watch, LinkTimeouts, Watchdog};

/// How the fluid momentum equation carries the pressure gradient (constant/couplingProperties
/// `model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PressureModel {
    /// The fluid carries -alpha grad p; the DEM applies pressure-gradient and viscous forces.
    A,
    /// The fluid carries -grad p; the DEM leaves those forces out.
    B,
}

/// What the DEM side expects of the coupled run; checked against OpenFOAM's hello.
#[derive(Debug, Clone)]
pub struct DemSide {
    /// The case folder the DEM was started for (compared with OpenFOAM's, canonicalised).
    pub case: PathBuf,
    /// Simulated time between exchanges, s (must equal OpenFOAM's couplingTime).
    pub coupling_time: f64,
    /// DEM time step, s (must divide coupling_time).
    pub dem_dt: f64,
    /// The version this side speaks; [`PROTOCOL_VERSION`] except in tests of the check.
    pub protocol_version: i64,
    /// The DEM's model type (`coupling.forces.model_type`), refused unless it equals OpenFOAM's
    /// `model` in constant/couplingProperties; None: not compared (`foamdem prescribe`).
    pub model: Option<PressureModel>,
    /// The DEM's input file, named in the messages.
    pub input: PathBuf,
    /// The DEM's simulated time now and its `end_time` [s]: the span left must equal
    /// OpenFOAM's (startTime to endTime); None: not compared (`foamdem prescribe`).
    pub span: Option<(f64, f64)>,
    /// How long each wait for OpenFOAM may take.
    pub timeouts: LinkTimeouts,
    /// The DEM's `coupling.mode` is resolved; refused unless OpenFOAM's couplingProperties
    /// `mode` agrees. None: not compared (`foamdem prescribe`).
    pub resolved: Option<bool>,
    /// The DEM has dust templates: the reply says so ([`REPLY_FLAG_DUST`]) and every exchange
    /// appends the dust concentration per cell ([`CouplingFields::dust`]).
    pub dust: bool,
}

impl DemSide {
    /// A DEM side speaking [`PROTOCOL_VERSION`].
    pub fn new(case: &Path, coupling_time: f64, dem_dt: f64) -> Self {
        DemSide {
            case: case.to_path_buf(),
            coupling_time,
            dem_dt,
            protocol_version: PROTOCOL_VERSION,
            model: None,
            input: case.join("DEM").join("dem.json"),
            span: None,
            timeouts: LinkTimeouts::default(),
            resolved: None,
            dust: false,
        }
    }
}

/// What OpenFOAM announced in the handshake, after both sides checked it.
#[derive(Debug, Clone)]
pub struct Handshake {
    /// OpenFOAM's case folder.
    pub case: PathBuf,
    /// Number of OpenFOAM ranks.
    pub n_of_ranks: usize,
    /// Global cell range of rank r: `rank_offsets[r]..rank_offsets[r + 1]`.
    pub rank_offsets: Vec<usize>,
    /// Fluid time step, s.
    pub fluid_dt: f64,
    /// Simulated time between exchanges, s.
    pub coupling_time: f64,
    /// Fluid steps per coupling step.
    pub fluid_steps_per_coupling: usize,
    /// DEM steps per coupling step (coupling_time / dem_dt).
    pub dem_steps_per_coupling: usize,
    /// Fluid density, kg/m^3 (OpenFOAM's p and grad p are divided by it).
    pub rho: f64,
    /// OpenFOAM's start time, s.
    pub start_time: f64,
    /// OpenFOAM's end time, s (the coupled run ends there).
    pub end_time: f64,
    /// Gravity in the fluid equations, m/s^2 (zero: no constant/g, and p then excludes the
    /// hydrostatic part).
    pub gravity: [f64; 3],
    /// Pressure-gradient model of the fluid equations.
    pub model: PressureModel,
    /// Whether d(alpha)/dt is in OpenFOAM's continuity equation.
    pub ddt_alpha: bool,
    /// Whether OpenFOAM adds the explicit force density to its momentum equation.
    pub explicit_source: bool,
    /// couplingProperties `mode resolved`: the exchange carries the resolved fields
    /// (tags 14 and 15) instead of the volume-averaged ones.
    pub resolved: bool,
    /// Cell centres as OpenFOAM computes them, global numbering.
    pub centres: Vec<[f64; 3]>,
    /// Cell volumes as OpenFOAM computes them, m^3.
    pub volumes: Vec<f64>,
}

impl Handshake {
    /// Total number of cells over all OpenFOAM ranks.
    pub fn n_cells(&self) -> usize {
        *self.rank_offsets.last().unwrap_or(&0)
    }
}

/// Fluid fields received every coupling step, global cell arrays, kinematic (per unit mass).
#[derive(Debug, Clone, Default)]
pub struct FluidFields {
    /// Fluid velocity U, m/s.
    pub u: Vec<[f64; 3]>,
    /// grad(p/rho), m/s^2.
    pub grad_p: Vec<[f64; 3]>,
    /// Divergence of the viscous (laminar + turbulent) stress per unit mass, m/s^2.
    pub div_tau: Vec<[f64; 3]>,
    /// Laminar kinematic viscosity, m^2/s.
    pub nu: Vec<f64>,
    /// Vorticity curl U, 1/s.
    pub vorticity: Vec<[f64; 3]>,
    /// Resolved mode: the forcing's reaction per unit solid volume, the interval's mean, N/m^3
    /// (sphere p gets sum_c phi_pc V_c f_ib_c).
    pub f_ib: Vec<[f64; 3]>,
    /// Resolved mode: the stress density rho (-grad p - G + div tau), N/m^3.
    pub f_stress: Vec<[f64; 3]>,
}

impl FluidFields {
    /// Zeroed fields for `n` cells.
    pub fn new(n: usize) -> Self {
        FluidFields {
            u: vec![[0.0; 3]; n],
            grad_p: vec![[0.0; 3]; n],
            div_tau: vec![[0.0; 3]; n],
            nu: vec![0.0; n],
            vorticity: vec![[0.0; 3]; n],
            f_ib: Vec::new(),
            f_stress: Vec::new(),
        }
    }
}

/// Coupling fields sent every coupling step, global cell arrays.
#[derive(Debug, Clone, Default)]
pub struct CouplingFields {
    /// Fluid volume fraction (voidage), 0 < alpha <= 1.
    pub alpha: Vec<f64>,
    /// Implicit momentum exchange coefficient, kg/(m^3 s): the fluid feels -Ksl (U - Us).
    pub ksl: Vec<f64>,
    /// Particle velocity the exchange relaxes to, m/s.
    pub us: Vec<[f64; 3]>,
    /// Explicit force density on the fluid, N/m^3.
    pub f_explicit: Vec<[f64; 3]>,
    /// Dust concentration, kg/m^3 (dust mass per cell volume); empty when the DEM has no
    /// dust (nothing extra is sent then).
    pub dust: Vec<f64>,
}

impl CouplingFields {
    /// No particles in `n` cells: alpha 1, no exchange.
    pub fn new(n: usize) -> Self {
        CouplingFields {
            alpha: vec![1.0; n],
            ksl: vec![0.0; n],
            us: vec![[0.0; 3]; n],
            f_explicit: vec![[0.0; 3]; n],
            dust: Vec::new(),
        }
    }
}

/// What OpenFOAM asked for at a coupling point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Fluid fields received: reply with [`Link::send`], then advance one coupling interval.
    Exchange {
        /// Exchange index, 0 at the start of the run.
        index: u64,
        /// OpenFOAM's time at the start of the interval, s.
        time: f64,
        /// Wall time OpenFOAM spent since the previous exchange (max over its ranks).
        fluid_wall: Duration,
        /// Whether OpenFOAM wrote its fields at this time (the DEM writes its restart then).
        written: bool,
    },
    /// OpenFOAM got a signal, wrote its fields at `time` and stops; drop the link.
    Interrupted {
        /// The signal's number (SIGINT 2, SIGTERM 15).
        signal: i32,
        /// The lowest OpenFOAM rank that reported it.
        rank: usize,
        /// Exchange index.
        index: u64,
        /// OpenFOAM's time, s.
        time: f64,
        /// Wall time OpenFOAM spent since the previous exchange (max over its ranks).
        fluid_wall: Duration,
    },
    /// OpenFOAM has finished; drop the link.
    Stop {
        /// Wall time OpenFOAM spent since the previous exchange (max over its ranks).
        fluid_wall: Duration,
    },
}

/// The connected link: intercommunicator, handshake data, the mesh read by the DEM side.
pub struct Link {
    // Disconnected on drop after the stop (see Drop); always Some until then.
    inter: Option<InterCommunicator>,
    local: Option<SimpleCommunicator>,
    stopped: bool,
    /// What OpenFOAM announced.
    pub handshake: Handshake,
    /// The fluid mesh read from the case (numbering checked against OpenFOAM's centres).
    pub mesh: FluidMesh,
    fluid_buf: Vec<f64>,
    coupling_buf: Vec<f64>,
    awaiting_send: bool,
    pace: Pace,
    /// The reply announced the dust concentration: every exchange sends it.
    dust: bool,
}

/// Prints `err` with its causes and aborts the whole MPI job (both applications).
pub fn abort_job(world: &SimpleCommunicator, err: &anyhow::Error) -> ! {
    eprintln!("\nfoamdem: error: {err:#}");
    world.abort(1)
}

/// The world handshake: split by MPI_APPNUM, find the other application, build the
/// intercommunicator. Same collectives, same order as the shim in OpenFOAM's MPI_Init.
fn world_handshake(
    world: &SimpleCommunicator,
    timeouts: &LinkTimeouts,
) -> Result<(SimpleCommunicator, InterCommunicator)> {
    // An OpenFOAM side without the shim never joins these collectives: end the job instead of
    // hanging.
    let _watch = Watchdog::start(
        timeouts.start,
        timeouts.source,
        "no OpenFOAM partner joined the MPMD handshake. The OpenFOAM side must be \
         demPimpleFoam, or another solver with mpirun -x \
         LD_PRELOAD=$FOAM_USER_LIBBIN/libfoamdemMpmd.so in its app context"
            .into(),
    );
    world_handshake_collectives(world)
}

fn world_handshake_collectives(
    world: &SimpleCommunicator,
) -> Result<(SimpleCommunicator, InterCommunicator)> {
    let appnum = appnum(world);
    let local = world
        .split_by_color_with_key(Color::with_value(appnum), world.rank())
        .ok_or_else(|| anyhow!("MPI_Comm_split by MPI_APPNUM gave no communicator"))?;
    if local.size() == world.size() {
        bail!(
            "no OpenFOAM application in this MPI job; launch the coupled run from the case \
             folder as\n    mpirun -np N demPimpleFoam -parallel : -np 1 foamdem run"
        );
    }
    let mut apps = vec![0i32; world.size() as usize];
    world.all_gather_into(&appnum, &mut apps[..]);
    let mut leader: Option<usize> = None;
    for (r, &a) in apps.iter().enumerate() {
        if a != appnum {
            match leader {
                None => leader = Some(r),
                Some(l) if apps[l] != a => bail!(
                    "more than two applications in the MPI job (app numbers {apps:?}); foamdem \
                     couples exactly one OpenFOAM and one DEM application"
                ),
                _ => {}
            }
        }
    }
    let leader = leader.expect("split smaller than world implies another app") as i32;
    let mut raw = unsafe { ffi::RSMPI_COMM_NULL };
    // rsmpi 0.8 has no wrapper for MPI_Intercomm_create.
    let rc = unsafe {
        ffi::MPI_Intercomm_create(
            local.as_raw(),
            0,
            world.as_raw(),
            leader,
            WORLD_TAG,
            &mut raw,
        )
    };
    if rc != 0 {
        bail!("MPI_Intercomm_create failed with code {rc}");
    }
    Ok((local, unsafe { InterCommunicator::from_raw(raw) }))
}

/// MPI_APPNUM of this process (0 when not started by mpirun).
fn appnum(world: &SimpleCommunicator) -> i32 {
    let mut flag = 0;
    let mut val: *mut i32 = std::ptr::null_mut();
    unsafe {
        ffi::MPI_Comm_get_attr(
            world.as_raw(),
            ffi::MPI_APPNUM as i32,
            &mut val as *mut *mut i32 as *mut std::ffi::c_void,
            &mut flag,
        );
    }
    if flag != 0 && !val.is_null() {
        unsafe { *val }
    } else {
        0
    }
}

/// Whole number `a / b` if it is one within 1e-6 relative, else None.
fn whole_ratio(a: f64, b: f64) -> Option<usize> {
    let r = a / b;
    let n = r.round();
    (n >= 1.0 && (r - n).abs() <= 1e-6 * r).then_some(n as usize)
}

impl Link {
    /// Connects to OpenFOAM: world handshake, then the foamdem handshake (version, case,
    /// ranks and cells, coupling interval), checks it, reads the mesh and checks OpenFOAM's
    /// cell centres against it. Collective over the world; call it before any other
    /// collective on the world. On error the caller should [`abort_job`].
    pub fn connect(world: &SimpleCommunicator, dem: &DemSide) -> Result<Link> {
        Self::join(world, &dem.timeouts)?.hello(dem)
    }

    /// The world handshake alone (collective over the world, before any other collective):
    /// right after MPI_Init, so OpenFOAM's shim, waiting inside its MPI_Init, is released at
    /// once and the DEM may then build its particles while OpenFOAM reads its mesh.
    pub fn join(world: &SimpleCommunicator, timeouts: &LinkTimeouts) -> Result<Joined> {
        let (local, inter) = world_handshake(world, timeouts)?;
        Ok(Joined {
            local: Some(local),
            inter: Some(inter),
        })
    }
}

/// Joined to OpenFOAM by the world handshake; [`Joined::hello`] completes the link.
pub struct Joined {
    local: Option<SimpleCommunicator>,
    inter: Option<InterCommunicator>,
}

impl Drop for Joined {
    /// Dropped without its handshake (an error between the world handshake and the hello, e.g.
    /// a case the DEM cannot build): MPI_Comm_disconnect would wait for OpenFOAM forever, so
    /// the communicators are left to the job's abort ([`abort_job`]), as [`Link`]'s are.
    fn drop(&mut self) {
        std::mem::forget(self.inter.take());
        std::mem::forget(self.local.take());
    }
}

impl Joined {
    /// The foamdem handshake (see [`Link::connect`]).
    pub fn hello(mut self, dem: &DemSide) -> Result<Link> {
        let (local, inter) = (
            self.local.take().expect("joined"),
            self.inter.take().expect("joined"),
        );
        match Link::hello(&local, &inter, dem) {
            Ok((handshake, mesh)) => Ok(Link {
                inter: Some(inter),
                local: Some(local),
                stopped: false,
                fluid_buf: Vec::new(),
                coupling_buf: Vec::new(),
                handshake,
                mesh,
                awaiting_send: false,
                pace: Pace::new(dem.timeouts),
                dust: dem.dust,
            }),
            Err(e) => {
                // Dropping would MPI_Comm_disconnect, which waits for OpenFOAM: the caller
                // aborts the job instead.
                std::mem::forget(inter);
                std::mem::forget(local);
                Err(e)
            }
        }
    }
}

impl Link {
    /// Receives the next message from OpenFOAM: fluid fields (written into `fluid`, resized
    /// to the global cell count), the stop, or an interrupt. Each wait is limited (see
    /// [`LinkTimeouts`]); past its limit the job is aborted with what was awaited.
    pub fn receive(&mut self, fluid: &mut FluidFields) -> Result<Step> {
        if self.awaiting_send {
            bail!("Link::receive called twice without Link::send in between");
        }
        let n_ranks = self.handshake.n_of_ranks;
        let n = self.handshake.n_cells();
        let mut wall: f64 = 0.0;
        let mut command = None;
        let mut index = 0u64;
        let mut time = 0.0;
        let mut interrupt: Option<(i32, usize)> = None;
        let mut written = false;
        let limit = self.pace.limit();
        let source = self.pace.timeouts.source;
        let k = self.pace.exchanges;
        let t0 = Instant::now();
        for r in 0..n_ranks {
            let mut h = [0f64; STEP_HEADER_LEN];
            // the wait for the fluid solve: polled with naps, so the core is left to OpenFOAM
            let what = |w: Duration| {
                waiting_for(
                    &format!(
                        "the step header (tag {TAG_STEP_HEADER}) of exchange {k} from OpenFOAM \
                         rank {r}, which it sends when it has solved the interval"
                    ),
                    w,
                    limit,
                    source,
                )
            };
            recv_f64(self.comm(), r, TAG_STEP_HEADER, &mut h[..], limit, &what);
            let c = if h[0] == CMD_EXCHANGE_WRITTEN {
                CMD_EXCHANGE
            } else {
                h[0]
            };
            if h[0] == CMD_INTERRUPT && interrupt.is_none() {
                interrupt = Some((h[4] as i32, r));
            }
            if command.is_some_and(|c0| c0 != c) {
                bail!(
                    "OpenFOAM ranks disagree on whether to stop (rank {r} sent command {})",
                    h[0]
                );
            }
            command = Some(c);
            index = h[1] as u64;
            time = h[2];
            wall = wall.max(h[3]);
            written |= h[0] == CMD_EXCHANGE_WRITTEN;
        }
        self.pace.waited(t0.elapsed());
        let fluid_wall = Duration::from_secs_f64(wall.max(0.0));
        match command {
            Some(c) if c == CMD_STOP => {
                self.stopped = true;
                return Ok(Step::Stop { fluid_wall });
            }
            Some(c) if c == CMD_INTERRUPT => {
                self.stopped = true;
                let (signal, rank) = interrupt.unwrap_or((0, 0));
                return Ok(Step::Interrupted {
                    signal,
                    rank,
                    index,
                    time,
                    fluid_wall,
                });
            }
            Some(c) if c == CMD_EXCHANGE => {}
            c => bail!("unknown command {c:?} from OpenFOAM"),
        }
        let (stride, tag) = if self.handshake.resolved {
            (RESOLVED_FLUID_STRIDE, TAG_RESOLVED_FLUID)
        } else {
            (FLUID_STRIDE, TAG_FLUID_FIELDS)
        };
        self.fluid_buf.resize(stride * n, 0.0);
        let offs = &self.handshake.rank_offsets;
        let inter = self.inter.as_ref().expect("connected");
        for r in 0..n_ranks {
            let slice = &mut self.fluid_buf[stride * offs[r]..stride * offs[r + 1]];
            let what = |w: Duration| {
                waiting_for(
                    &format!(
                        "the fluid fields (tag {tag}) of exchange {k} from \
                         OpenFOAM rank {r}, sent right after its step header"
                    ),
                    w,
                    limit,
                    source,
                )
            };
            let len = slice.len();
            let got = recv_f64(inter, r, tag, slice, limit, &what);
            if got != len {
                bail!(
                    "OpenFOAM rank {r} sent {got} fluid values, expected {len} ({stride} per cell)"
                );
            }
        }
        if self.handshake.resolved {
            fluid.u.resize(n, [0.0; 3]);
            fluid.f_ib.resize(n, [0.0; 3]);
            fluid.f_stress.resize(n, [0.0; 3]);
            for (g, c) in self.fluid_buf.chunks_exact(stride).enumerate() {
                fluid.u[g] = [c[0], c[1], c[2]];
                fluid.f_ib[g] = [c[3], c[4], c[5]];
                fluid.f_stress[g] = [c[6], c[7], c[8]];
            }
            self.awaiting_send = true;
            return Ok(Step::Exchange {
                index,
                time,
                fluid_wall,
                written,
            });
        }
        // Resized in place: no allocation per step once sized.
        fluid.u.resize(n, [0.0; 3]);
        fluid.grad_p.resize(n, [0.0; 3]);
        fluid.div_tau.resize(n, [0.0; 3]);
        fluid.nu.resize(n, 0.0);
        fluid.vorticity.resize(n, [0.0; 3]);
        for (g, c) in self.fluid_buf.chunks_exact(stride).enumerate() {
            fluid.u[g] = [c[0], c[1], c[2]];
            fluid.grad_p[g] = [c[3], c[4], c[5]];
            fluid.div_tau[g] = [c[6], c[7], c[8]];
            fluid.nu[g] = c[9];
            fluid.vorticity[g] = [c[10], c[11], c[12]];
        }
        self.awaiting_send = true;
        Ok(Step::Exchange {
            index,
            time,
            fluid_wall,
            written,
        })
    }

    /// Sends the coupling fields (global cell arrays) to every OpenFOAM rank.
    pub fn send(&mut self, coupling: &CouplingFields) -> Result<()> {
        if !self.awaiting_send {
            bail!("Link::send called without a preceding Step::Exchange");
        }
        let n = self.handshake.n_cells();
        // the handshake fixed the layout: the dust column is there in every exchange or never
        let dust_len = if self.dust { n } else { 0 };
        for (name, len, want) in [
            ("alpha", coupling.alpha.len(), n),
            ("ksl", coupling.ksl.len(), n),
            ("us", coupling.us.len(), n),
            ("f_explicit", coupling.f_explicit.len(), n),
            ("dust", coupling.dust.len(), dust_len),
        ] {
            if len != want {
                bail!("coupling field {name} has {len} cells, expected {want} (the mesh has {n})");
            }
        }
        let stride = if self.dust {
            COUPLING_DUST_STRIDE
        } else {
            COUPLING_STRIDE
        };
        self.coupling_buf.resize(stride * n, 0.0);
        for (g, c) in self.coupling_buf.chunks_exact_mut(stride).enumerate() {
            c[0] = coupling.alpha[g];
            c[1] = coupling.ksl[g];
            c[2..5].copy_from_slice(&coupling.us[g]);
            c[5..8].copy_from_slice(&coupling.f_explicit[g]);
            if self.dust {
                c[8] = coupling.dust[g];
            }
        }
        self.send_buffer(stride, TAG_COUPLING_FIELDS, "coupling fields");
        Ok(())
    }

    /// Resolved mode: sends the solid fraction and the particles' velocity per cell (global
    /// cell arrays) to every OpenFOAM rank.
    pub fn send_resolved(&mut self, lambda: &[f64], up: &[[f64; 3]]) -> Result<()> {
        if !self.awaiting_send {
            bail!("Link::send_resolved called without a preceding Step::Exchange");
        }
        let n = self.handshake.n_cells();
        if lambda.len() != n || up.len() != n {
            bail!(
                "resolved coupling fields have {} and {} cells, the mesh has {n}",
                lambda.len(),
                up.len()
            );
        }
        self.coupling_buf.resize(RESOLVED_COUPLING_STRIDE * n, 0.0);
        for (g, c) in self
            .coupling_buf
            .chunks_exact_mut(RESOLVED_COUPLING_STRIDE)
            .enumerate()
        {
            c[0] = lambda[g];
            c[1..4].copy_from_slice(&up[g]);
        }
        self.send_buffer(
            RESOLVED_COUPLING_STRIDE,
            TAG_RESOLVED_COUPLING,
            "resolved coupling fields",
        );
        Ok(())
    }

    /// Sends each OpenFOAM rank its cells' part of `coupling_buf` (`stride` values per
    /// cell) under `tag`, each send limited as every wait is; the exchange is then answered.
    fn send_buffer(&mut self, stride: usize, tag: i32, name: &str) {
        let (limit, source, k) = (
            self.pace.limit(),
            self.pace.timeouts.source,
            self.pace.exchanges,
        );
        let offs = &self.handshake.rank_offsets;
        let inter = self.inter.as_ref().expect("connected");
        for r in 0..self.handshake.n_of_ranks {
            let slice = &self.coupling_buf[stride * offs[r]..stride * offs[r + 1]];
            let what = |w: Duration| {
                waiting_for(
                    &format!("OpenFOAM rank {r} to take the {name} (tag {tag}) of exchange {k}"),
                    w,
                    limit,
                    source,
                )
            };
            send_raw(
                inter,
                r,
                tag,
                slice,
                unsafe { ffi::RSMPI_DOUBLE },
                limit,
                &what,
            );
        }
        self.awaiting_send = false;
        self.pace.exchanges += 1;
    }

    /// Answers the fluid fields of the current exchange with the DEM's stop (a signal, or an
    /// error the DEM reports itself) instead of coupling fields: OpenFOAM then writes its
    /// fields at this time and ends, and dropping the link disconnects.
    pub fn send_stop(&mut self, signal: i32, index: u64) -> Result<()> {
        if !self.awaiting_send {
            bail!("Link::send_stop called without a preceding Step::Exchange");
        }
        let msg: [i64; DEM_STOP_LEN] = [signal as i64, index as i64];
        let (limit, source) = (self.pace.limit(), self.pace.timeouts.source);
        let inter = self.inter.as_ref().expect("connected");
        for r in 0..self.handshake.n_of_ranks {
            let what = |w: Duration| {
                waiting_for(
                    &format!("OpenFOAM rank {r} to take the DEM's stop (tag {TAG_DEM_STOP})"),
                    w,
                    limit,
                    source,
                )
            };
            send_raw(
                inter,
                r,
                TAG_DEM_STOP,
                &msg[..],
                unsafe { ffi::RSMPI_INT64_T },
                limit,
                &what,
            );
        }
        self.awaiting_send = false;
        self.stopped = true;
        Ok(())
    }
}

impl Link {
    fn comm(&self) -> &InterCommunicator {
        self.inter.as_ref().expect("connected")
    }

    /// Whether OpenFOAM has sent its stop (the link then disconnects when dropped).
    pub fn stopped(&self) -> bool {
        self.stopped
    }
}

impl Drop for Link {
    /// After the stop: MPI_Comm_disconnect, collective with OpenFOAM, which disconnects after
    /// sending it. Before (an error on the way out): no disconnect, which would wait for
    /// OpenFOAM forever; the caller aborts the job ([`abort_job`]).
    fn drop(&mut self) {
        if self.stopped {
            drop(self.inter.take());
            drop(self.local.take());
        } else {
            std::mem::forget(self.inter.take());
            std::mem::forget(self.local.take());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timeouts_come_from_the_variable_then_the_dictionary_then_the_defaults() {
        let p = Path::new("case/constant/couplingProperties");
        let d = LinkTimeouts::parse(None, None, p).unwrap();
        assert_eq!(
            (d.start, d.exchange),
            (Duration::from_secs(300), Duration::from_secs(60))
        );
        let t = LinkTimeouts::parse(None, Some("rho 10;\nlinkTimeout 7.5; // s\n"), p).unwrap();
        assert_eq!(
            (t.start, t.exchange),
            (Duration::from_secs(300), Duration::from_secs_f64(7.5))
        );
        let e = LinkTimeouts::parse(Some("2"), Some("linkTimeout 7.5;"), p).unwrap();
        assert_eq!(
            (e.start, e.exchange, e.source),
            (
                Duration::from_secs(2),
                Duration::from_secs(2),
                "FOAMDEM_LINK_TIMEOUT"
            )
        );
        let bad = LinkTimeouts::parse(None, Some("linkStartTimeout -1;"), p).unwrap_err();
        assert!(
            format!("{bad}")
                .contains("couplingProperties: linkStartTimeout -1: expected a positive number"),
            "{bad}"
        );
        assert!(LinkTimeouts::parse(Some("soon"), None, p).is_err());
    }

    #[test]
    fn the_limit_is_the_start_one_then_ten_times_the_longest_wait_above_the_floor() {
        let mut p = Pace::new(LinkTimeouts::parse(Some("3"), None, Path::new("x")).unwrap());
        p.timeouts.start = Duration::from_secs(100);
        assert_eq!(p.limit(), Duration::from_secs(100));
        p.waited(Duration::from_secs(50)); // a start-up wait: not counted
        p.exchanges = 2;
        assert_eq!(p.limit(), Duration::from_secs(3));
        p.waited(Duration::from_secs_f64(0.5));
        assert_eq!(p.limit(), Duration::from_secs(5));
        p.waited(Duration::from_secs_f64(0.1));
        assert_eq!(p.limit(), Duration::from_secs(5));
    }

    #[test]
    fn whole_ratio_accepts_only_whole_multiples() {
        assert_eq!(whole_ratio(1e-3, 1e-4), Some(10));
        assert_eq!(whole_ratio(0.02, 0.01), Some(2));
        assert_eq!(whole_ratio(1e-3, 3e-4), None);
        assert_eq!(whole_ratio(1e-4, 1e-3), None);
    }
}
