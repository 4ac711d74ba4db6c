//! The coupled run: the DEM side of `mpirun -np N demPimpleFoam -parallel : -np 1 foamdem run`.
//!
//! Every coupling step, in named physical steps:
//!   receive the fluid fields (U, grad p, div tau, nu, curl U) for the interval that starts now;
//!   locate the particles in the fluid cells (walk from the last cell);
//!   voidage: particle volume onto cells, alpha = 1 - Vp/Vcell (floored);
//!   fluid forces on every particle (drag law, pressure gradient, ... as configured);
//!   averaging: Us, Ksl and the explicit remainder per cell (Newton's third law);
//!   send alpha, Ksl, Us, explicit force density to OpenFOAM, which solves the interval
//!   while the DEM advances its N steps;
//!   output: VTK when due and the monitor line.
//! Each is a function of its own with its own timer; `drive` calls them in this order. Every
//! call into the DEM goes through `dem_api`.
//! In the resolved mode (OpenFOAM's `mode resolved`, demIBFoam; see [`Resolved`]) the stages
//! are: receive (U, the forcing's reaction, the stress density), resolved force, coverage,
//! resolved fields, resolved exchange (lambda and Up to OpenFOAM), output, advance.
//! Over the interval the non-drag fluid forces are held fixed; drag is beta (u_f - v) with
//! beta and u_f from the exchange and v the particle's velocity at each DEM step, integrated
//! exactly in every half kick, so fine particles whose relaxation time m/beta is shorter than
//! the coupling interval (or even the DEM step) stay stable and accurate.

use crate::case::{CasePaths, Config, CouplingSpec};
use crate::coupling::averaging::{self, AveragingInputs, CellExchange};
use crate::coupling::coarse_grain::{scale_forces, Parcels};
use crate::coupling::dem_api;
use crate::coupling::face_alpha_sampler::FaceAlphaSampler;
use crate::coupling::forces::{
    CellValue, FluidCells, FluidVelocity, ForceSet, ModelType, ParticleForces, ParticleInputs,
    OUTSIDE,
};
use crate::coupling::link::{
    self, CouplingFields, DemSide, FluidFields, Link, PressureModel, Step,
};
use crate::coupling::locate::Locator;
use crate::coupling::mesh::FluidMesh;
use crate::coupling::resolved::{Coverage, Sphere};
use crate::coupling::smoothing::Smoother;
use crate::coupling::trilinear::TrilinearSampler;
use crate::coupling::voidage::Voidage;
use crate::dem::particles::V3;
use crate::dem::sim::Simulation;
use crate::dem::state::Prop;
use crate::dem::walls;
use crate::io::progress::Progress;
use crate::io::vtk::VtkWriter;
use anyhow::{Context, Result};
use mpi::traits::Communicator;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Instant;

mod output;
mod resolved;
use output::Output;
use resolved::Resolved;

/// The resolved exchange's stage timers (their sum is its overhead).
const RESOLVED_STAGES: [&str; 4] = [
    "coverage",
    "resolved fields",
    "resolved force",
    "resolved exchange",
];

/// Runs a coupled case; any error aborts the whole MPI job with its message. A SIGINT or
/// SIGTERM (mpirun sends SIGTERM to both applications when it gets SIGINT or SIGTERM itself)
/// stops the run at the next exchange: the DEM writes its restart there and tells OpenFOAM,
/// which writes its fields at the same time; the process then exits 128 + the signal.
pub fn run_coupled(paths: &CasePaths, cfg: &Config, spec: &CouplingSpec) -> Result<()> {
    crate::signals::install()?;
    let timeouts = link::LinkTimeouts::from_case(&paths.case_dir)?;
    // MPI_Init blocks (and spins) until every process of the job has started MPI
    let watch = link::mpi_init_watch(&timeouts);
    let universe = mpi::initialize().context("MPI was already initialised")?;
    drop(watch);
    let world = universe.world();
    eprintln!(
        "coupled: the DEM side is MPI world rank {} of {}, pid {}",
        world.rank(),
        world.size(),
        std::process::id()
    );
    // the world handshake first: OpenFOAM's shim waits for it inside MPI_Init
    // (a launch without OpenFOAM names the input that asked for it)
    let joined = link::Link::join(&world, &timeouts)
        .with_context(|| {
            format!(
                "{}: a coupled case (it has a `coupling` section)",
                paths.json.display()
            )
        })
        .unwrap_or_else(|e| link::abort_job(&world, &e));
    match drive(&world, joined, timeouts, paths, cfg, spec) {
        Err(e) => link::abort_job(&world, &e),
        Ok(End::Finished) => Ok(()),
        Ok(End::Interrupted(code)) => {
            drop(universe); // MPI_Finalize, after the link's disconnect
            std::process::exit(code)
        }
    }
}

/// How a coupled run ended.
enum End {
    /// OpenFOAM reached its endTime.
    Finished,
    /// A signal stopped it; the process exit code.
    Interrupted(i32),
}

/// One exchange OpenFOAM asked for.
#[derive(Debug, Clone, Copy)]
struct Exchange {
    /// Exchange index, counted from the run's start (OpenFOAM's own restarts at 0 on resume).
    index: u64,
    /// Fluid time at the start of the interval [s].
    time: f64,
    /// OpenFOAM wrote its fields at this time: the DEM writes its restart here too.
    written: bool,
}

/// What OpenFOAM's next message asked for.
enum Next {
    Exchange(Exchange),
    Stop,
    /// OpenFOAM got `signal` on rank `rank` at `time` and has written its fields there.
    Interrupted {
        signal: i32,
        rank: usize,
        time: f64,
    },
}

fn drive(
    world: &mpi::topology::SimpleCommunicator,
    joined: link::Joined,
    timeouts: link::LinkTimeouts,
    paths: &CasePaths,
    cfg: &Config,
    spec: &CouplingSpec,
) -> Result<End> {
    let t_run = Instant::now();
    let file = paths.json.display().to_string();
    let forces = force_set(&file, spec)?;
    let mut sim = crate::run::prepare(paths, cfg)?;
    let mut c = Coupling::connect(world, joined, timeouts, paths, spec, forces, &mut sim)?;
    let mut out = Output::new(paths, cfg, spec, &sim, &c)?;
    // says at a signal where the run stops, and whether mpirun's kill comes first
    let notice = link::StopNotice::start();
    let mut intervals = 0u64;
    // every coupling step: the exchange's stages in order, then the DEM over the interval
    let end = loop {
        let t_interval = Instant::now();
        let ex = match c.receive(&mut sim)? {
            Next::Exchange(ex) => ex,
            Next::Stop => break finished(&mut out, &mut sim)?,
            Next::Interrupted { signal, rank, time } => {
                break interrupted_by_openfoam(&mut out, &mut sim, signal, rank, time)?
            }
        };
        if ex.written {
            out.restart(&mut sim, false)?;
        }
        if let Some(sig) = crate::signals::requested() {
            break interrupted_here(&mut out, &mut sim, &mut c, sig, &ex)?;
        }
        if c.resolved.is_some() {
            c.resolved_force(&mut sim, ex.time)?;
            c.coverage(&mut sim);
            c.resolved_fields(&mut sim);
            c.send_resolved(&mut sim)?;
        } else {
            c.locate(&mut sim, ex.time);
            c.voidage(&mut sim)?;
            c.forces(&mut sim)?;
            c.average(&mut sim)?;
            c.send(&mut sim)?;
        }
        out.output(&mut sim, &c, ex.index)?;
        notice.heading_for(ex.time + spec.coupling_time);
        let steps = c.advance(&mut sim)?;
        out.progress(&sim, steps);
        intervals += 1;
        if intervals > 2 {
            // (the first waits include OpenFOAM's start-up)
            let wall = t_interval.elapsed().as_secs_f64();
            notice.interval(wall);
        }
    };
    drop(c); // disconnects from OpenFOAM, which has sent its stop or had ours
    out.finish(&mut sim, t_run)?;
    Ok(end)
}

/// OpenFOAM has reached its end: the end state as a restart to continue from (OpenFOAM writes
/// at endTime when it is a write time; a resume at another time is refused by the span check).
fn finished(out: &mut Output, sim: &mut Simulation) -> Result<End> {
    if out.restart_due.is_some() {
        out.restart(sim, true)?;
    }
    Ok(End::Finished)
}

/// OpenFOAM was stopped by a signal and has written its fields: the DEM writes its restart.
fn interrupted_by_openfoam(
    out: &mut Output,
    sim: &mut Simulation,
    signal: i32,
    rank: usize,
    time: f64,
) -> Result<End> {
    let f = out.restart(sim, true)?;
    eprintln!(
        "\ncoupled: stopped by {} on OpenFOAM rank {rank} at t = {time:.6e} s: OpenFOAM wrote \
         its fields at that time, the DEM its restart {}",
        crate::signals::name(signal),
        restart_name(&f)
    );
    Ok(End::Interrupted(128 + signal))
}

/// The DEM was stopped by a signal, at an exchange (both sides hold the state of this time):
/// its restart, and the stop for OpenFOAM, which then writes its fields.
fn interrupted_here(
    out: &mut Output,
    sim: &mut Simulation,
    c: &mut Coupling,
    sig: i32,
    ex: &Exchange,
) -> Result<End> {
    let f = out.restart(sim, true)?;
    c.link.send_stop(sig, ex.index)?;
    eprintln!(
        "\ncoupled: stopped by {} to the DEM (pid {}) at t = {:.6e} s: the DEM wrote its \
         restart {}, OpenFOAM writes its fields at that time",
        crate::signals::name(sig),
        std::process::id(),
        ex.time,
        restart_name(&f)
    );
    Ok(End::Interrupted(128 + sig))
}

/// A restart file's name for messages.
fn restart_name(f: &Option<std::path::PathBuf>) -> String {
    f.as_ref()
        .map_or("(none: no restart.interval)".into(), |f| {
            f.display().to_string()
        })
}

/// The configured fluid forces, checked before anything is built.
fn force_set(file: &str, spec: &CouplingSpec) -> Result<ForceSet> {
    spec.forces
        .validate()
        .with_context(|| format!("{file}: at `coupling.forces`"))?;
    ForceSet::new(&spec.forces).with_context(|| format!("{file}: at `coupling.forces`"))
}

/// The coupling's state between exchanges: the link, the models and their reused arrays.
struct Coupling<'a> {
    spec: &'a CouplingSpec,
    link: Link,
    /// Fluid density [kg/m^3] (OpenFOAM's p is kinematic).
    rho: f64,
    /// Cell volumes as OpenFOAM computes them [m^3].
    volumes: Vec<f64>,
    dem_steps: u64,
    /// The DEM's and OpenFOAM's times at the first exchange [s] (they may differ: a DEM
    /// resumed from a settled bed beside a fluid starting at 0).
    time0: (f64, f64),
    locator: Locator,
    voidage: Voidage,
    forces: ForceSet,
    props: dem_api::CouplingProps,
    fluid: FluidFields,
    /// The fluid fields per cell in SI units: U, grad p and div tau times rho, curl U.
    u: Vec<V3>,
    grad_p: Vec<V3>,
    div_tau: Vec<V3>,
    vorticity: Vec<V3>,
    /// Each particle's cell, -1 outside (the locator's form), and as u32 with OUTSIDE.
    cells: Vec<i64>,
    cells_u32: Vec<u32>,
    pforces: ParticleForces,
    exch: CellExchange,
    sent: CouplingFields,
    outside_reported: usize,
    /// Smoothing of the voidage and the exchange fields over a length (couplingProperties
    /// smoothingLength), if set.
    smoother: Option<Smoother>,
    /// The drag's fluid velocity from the cell's face fluxes (dragVelocityFromFaces), if on.
    face_alpha: Option<FaceAlphaSampler>,
    /// The drag's particle-centred voidage (the `kernel` voidage's drag_bandwidth), if set.
    drag_voidage: Option<crate::coupling::particle_voidage::ParticleVoidage>,
    /// The mean drag of the interval just advanced, taken before the next forces replace beta.
    mean_drag: Option<dem_api::MeanDrag>,
    /// Coarse-grained parcels' k and real radii (None: no template is coarse-grained).
    parcels: Option<Parcels>,
    /// How the DEM shares the cores with OpenFOAM (None: it need not).
    sharing: Option<Sharing>,
    /// The resolved exchange's state (OpenFOAM's `mode resolved`), None in the unresolved mode.
    resolved: Option<Resolved>,
}

/// The DEM's threads when OpenFOAM's ranks and the DEM's workers are more than the machine's
/// CPUs (a 2-core machine: one rank, two workers): while OpenFOAM solves the interval, on the
/// cores it leaves (`few`), then on all. OpenFOAM's last solve time and the DEM's time per
/// step on `few` threads say how many steps of the next interval overlap the solve.
struct Sharing {
    few: usize,
    /// Wall seconds per DEM step on `few` threads (None until measured).
    step_few: Option<f64>,
    /// OpenFOAM's wall seconds for its last interval.
    fluid_last: f64,
}

impl Sharing {
    /// The plan for `of_ranks` OpenFOAM ranks beside `threads` DEM workers on `online` CPUs.
    fn plan(of_ranks: usize, threads: usize, online: Option<usize>) -> Option<Sharing> {
        let online = online?;
        (threads > 1 && of_ranks + threads > online).then(|| Sharing {
            few: online.saturating_sub(of_ranks).clamp(1, threads - 1),
            step_few: None,
            fluid_last: 0.0,
        })
    }

    /// Steps of an interval of `n` to run on `few` threads.
    fn steps_on_few(&self, n: u64) -> u64 {
        match self.step_few {
            None => n / 2,
            Some(t) => ((self.fluid_last / t).ceil() as u64).min(n),
        }
    }
}

impl<'a> Coupling<'a> {
    /// Connects to OpenFOAM, checks what both sides assume, and builds the models on its mesh.
    fn connect(
        _world: &mpi::topology::SimpleCommunicator,
        joined: link::Joined,
        timeouts: link::LinkTimeouts,
        paths: &CasePaths,
        spec: &'a CouplingSpec,
        forces: ForceSet,
        sim: &mut Simulation,
    ) -> Result<Self> {
        let file = paths.json.display().to_string();
        let mut dem = DemSide::new(&paths.case_dir, spec.coupling_time, sim.dt);
        dem.model = Some(pressure_model(spec.forces.model_type));
        dem.input = paths.json.clone();
        dem.span = Some((sim.time, sim.end_time));
        dem.timeouts = timeouts;
        // both sides must agree on the mode (the link refuses a mismatch)
        dem.resolved = Some(spec.mode == crate::coupling::resolved::CouplingMode::Resolved);
        // dust templates: the fluid side gets the dust concentration with every exchange
        dem.dust = dem_api::dust(sim).is_some();
        let t_link = Instant::now();
        let link = joined.hello(&dem)?;
        sim.timers.add("exchange", t_link.elapsed());
        let hs = &link.handshake;
        let n_cells = hs.n_cells();
        eprintln!(
            "coupled: {} OpenFOAM rank(s), {} cells, model {:?}, {} fluid / {} DEM steps per coupling step",
            hs.n_of_ranks, n_cells, hs.model, hs.fluid_steps_per_coupling, hs.dem_steps_per_coupling
        );
        report_binding();
        if spec.mode == crate::coupling::resolved::CouplingMode::Resolved {
            crate::coupling::case_check::check_same_gravity(&file, &hs.gravity, &sim.gravity)?;
        } else {
            crate::coupling::case_check::check_gravity(
                &file,
                &hs.gravity,
                &sim.gravity,
                &spec.forces,
            )?;
        }
        let locator = Locator::new(Arc::new(link.mesh.clone()));
        let mut voidage = Voidage::new(&spec.voidage, n_cells)
            .with_context(|| format!("{file}: at `coupling.voidage`"))?;
        // a particle straddling a periodic face shares its volume across it (issue 11)
        voidage.set_periodic(&sim.domain.min, &sim.domain.max, sim.domain.periodic);
        let mb = link.mesh.bounds();
        // the DEM's periodic axes against the mesh's cyclic patches (as `check`; issue 11)
        for l in crate::coupling::case_check::periodic::check_axes(
            &link.mesh,
            &crate::coupling::case_check::mesh_label(&paths.case_dir),
            &file,
            sim.domain.min.into(),
            sim.domain.max.into(),
            sim.domain.periodic,
            crate::coupling::case_check::periodic::held_axes(
                sim.templates.iter().map(|t| &t.motion),
            ),
        )? {
            eprintln!("{l}");
        }
        for note in voidage.periodic_mismatch(&mb.min, &mb.max) {
            eprintln!("coupled: warning: {file}: {note}");
        }
        let smoother = Smoother::from_case(&paths.case_dir, &link.mesh)?;
        let face_alpha = FaceAlphaSampler::from_case(&paths.case_dir, &link.mesh)?;
        anyhow::ensure!(
            face_alpha.is_none() || !matches!(forces.fluid_velocity(), FluidVelocity::Cell),
            "constant/couplingProperties sets dragVelocityFromFaces on, but {file} has \
             `coupling.forces.fluid_velocity` \"cell\": expected \"interpolated\""
        );
        // trilinear: the fluid at the particle with the voidage's own weights (no face alphas)
        if spec.voidage.gathers_with_weights() {
            anyhow::ensure!(
                face_alpha.is_none(),
                "constant/couplingProperties sets dragVelocityFromFaces on, but {file} has \
                 `coupling.voidage.model` \"{}\", whose weights give the drag its fluid \
                 velocity: expected dragVelocityFromFaces off",
                spec.voidage.name()
            );
            anyhow::ensure!(
                matches!(forces.fluid_velocity(), FluidVelocity::Interpolated),
                "{file}: `coupling.voidage.model` \"{}\" with \
                 `coupling.forces.fluid_velocity` \"cell\": expected \"interpolated\" (the \
                 fluid at the particle by the voidage's weights)",
                spec.voidage.name()
            );
        }
        // kernel's drag_bandwidth: the drag's voidage centred on the particle (no periodic axis)
        let drag_voidage = match &spec.voidage {
            crate::coupling::voidage::VoidageModel::Kernel {
                drag_bandwidth: Some(bd),
                ..
            } => {
                anyhow::ensure!(
                    !sim.domain.periodic.contains(&true),
                    "{file}: `coupling.voidage.drag_bandwidth` {bd} with a periodic domain: \
                     expected no periodic axis (the particle-centred voidage mirrors at every bound)"
                );
                Some(crate::coupling::particle_voidage::ParticleVoidage::new(*bd))
            }
            _ => None,
        };
        let props = dem_api::register(sim, forces.needs_slip_history(), spec.coupling_time)?;
        let resolved = if link.handshake.resolved {
            eprintln!(
                "coupled: resolved mode (constant/couplingProperties `mode resolved`): the \
                 particles' velocity imposed in the cells they cover, their force the \
                 momentum-exchange integral over those cells"
            );
            Some(Resolved::new(sim, &props, &link.mesh, &paths.case_dir)?)
        } else {
            None
        };
        let sharing = Sharing::plan(
            hs.n_of_ranks,
            sim.threads(),
            crate::case::preflight::online_cpus(),
        );
        if let Some(s) = &sharing {
            eprintln!(
                "coupled: the DEM runs on {} threads, on {} while OpenFOAM's {} rank(s) solve (the {} CPUs are shared)",
                sim.threads(),
                s.few,
                hs.n_of_ranks,
                crate::case::preflight::online_cpus().unwrap_or(0)
            );
        }
        Ok(Coupling {
            spec,
            rho: hs.rho,
            volumes: hs.volumes.clone(),
            dem_steps: hs.dem_steps_per_coupling as u64,
            time0: (sim.time, hs.start_time),
            sent: CouplingFields {
                dust: if dem.dust {
                    vec![0.0; n_cells]
                } else {
                    Vec::new()
                },
                ..CouplingFields::new(n_cells)
            },
            link,
            locator,
            voidage,
            forces,
            props,
            fluid: FluidFields::default(),
            u: Vec::new(),
            grad_p: Vec::new(),
            div_tau: Vec::new(),
            vorticity: Vec::new(),
            cells: Vec::new(),
            cells_u32: Vec::new(),
            pforces: ParticleForces::default(),
            exch: CellExchange::default(),
            outside_reported: 0,
            smoother,
            face_alpha,
            drag_voidage,
            mean_drag: None,
            parcels: dem_api::coarse_grain(sim)?.map(Parcels::new),
            sharing,
            resolved,
        })
    }

    /// receive: the fluid fields for the interval that starts now, the stop when OpenFOAM
    /// has finished, or its interrupt.
    fn receive(&mut self, sim: &mut Simulation) -> Result<Next> {
        let t = Instant::now();
        let step = self.link.receive(&mut self.fluid)?;
        sim.timers.add("exchange", t.elapsed());
        Ok(match step {
            Step::Stop { fluid_wall } => {
                sim.timers.add("fluid (OpenFOAM)", fluid_wall);
                Next::Stop
            }
            Step::Interrupted {
                signal,
                rank,
                time,
                fluid_wall,
                ..
            } => {
                sim.timers.add("fluid (OpenFOAM)", fluid_wall);
                Next::Interrupted { signal, rank, time }
            }
            Step::Exchange {
                time,
                fluid_wall,
                written,
                ..
            } => {
                sim.timers.add("fluid (OpenFOAM)", fluid_wall);
                if let Some(s) = self.sharing.as_mut() {
                    s.fluid_last = fluid_wall.as_secs_f64();
                }
                // OpenFOAM counts its exchanges from its own start; a resumed run's continue
                let index = ((sim.time - self.time0.0 + self.time0.1) / self.spec.coupling_time)
                    .round()
                    .max(0.0) as u64;
                Next::Exchange(Exchange {
                    index,
                    time,
                    written,
                })
            }
        })
    }

    /// locate: each particle's cell, walking from its cell of the last exchange.
    fn locate(&mut self, sim: &mut Simulation, time: f64) {
        let t = Instant::now();
        dem_api::read_cells(sim, &self.props, &mut self.cells);
        let stats = self
            .locator
            .locate_all(dem_api::view(sim).x, &mut self.cells);
        if stats.outside > self.outside_reported {
            eprintln!(
                "coupled: t = {time:.6e} s: {} particles outside the fluid mesh (no fluid force)",
                stats.outside
            );
            self.outside_reported = stats.outside;
        }
        dem_api::write_cells(sim, &self.props, &self.cells);
        self.cells_u32.clear();
        self.cells_u32.extend(
            self.cells
                .iter()
                .map(|c| if *c < 0 { OUTSIDE } else { *c as u32 }),
        );
        sim.timers.add("locate", t.elapsed());
    }

    /// voidage: particle volume onto cells, alpha = 1 - Vp/Vcell (floored), and the weights.
    fn voidage(&mut self, sim: &mut Simulation) -> Result<()> {
        let t = Instant::now();
        // one-way dust takes no room from the fluid (dem/dust.rs)
        let one_way = dem_api::one_way(sim);
        let p = dem_api::view(sim);
        self.voidage.compute_with(
            &self.locator,
            p.x,
            p.radius,
            &self.cells,
            one_way.as_deref().unwrap_or(&[]),
        )?;
        sim.timers.add("voidage", t.elapsed());
        Ok(())
    }

    /// forces: the configured fluid forces on every particle, handed to the DEM for the
    /// interval (grad p and div tau arrive kinematic: times rho).
    fn forces(&mut self, sim: &mut Simulation) -> Result<()> {
        let t = Instant::now();
        let f = &self.fluid;
        v3s(&f.u, 1.0, &mut self.u);
        v3s(&f.grad_p, self.rho, &mut self.grad_p);
        v3s(&f.div_tau, self.rho, &mut self.div_tau);
        v3s(&f.vorticity, 1.0, &mut self.vorticity);
        let fc = FluidCells {
            rho: self.rho,
            nu: f.nu.first().copied().unwrap_or(0.0),
            gravity: sim.gravity,
            dt: self.spec.coupling_time,
            u: &self.u,
            eps: match self.smoother.as_mut() {
                Some(s) => s.voidage(self.voidage.alpha()),
                None => self.voidage.alpha(),
            },
            grad_p: Some(&self.grad_p),
            div_tau: Some(&self.div_tau),
            vorticity: Some(&self.vorticity),
        };
        if let Some(h) = self.props.slip_history {
            dem_api::read_slip_history(sim, h, &mut self.pforces);
        }
        let p = dem_api::view(sim);
        // coarse-grained parcels: the forces of one real particle, times k below
        if let Some(c) = self.parcels.as_mut() {
            c.update(p.material, p.radius);
        }
        let pin = ParticleInputs {
            cell: &self.cells_u32,
            velocity: p.v,
            radius: self.parcels.as_ref().map_or(p.radius, |c| &c.real_radius),
        };
        match self.forces.fluid_velocity() {
            FluidVelocity::Cell => self
                .forces
                .compute(&fc, &pin, &CellValue, &mut self.pforces)?,
            // "interpolated" with dragVelocityFromFaces: the faces' flux over the cell's alpha
            FluidVelocity::Interpolated if self.face_alpha.is_some() => {
                let s = self.face_alpha.as_mut().expect("checked");
                s.compute(fc.eps, fc.u);
                self.forces.compute(&fc, &pin, &*s, &mut self.pforces)?
            }
            // kernel with drag_bandwidth: the drag's voidage from the particles themselves
            FluidVelocity::Interpolated if self.drag_voidage.is_some() => {
                let dv = self.drag_voidage.as_mut().expect("checked");
                let g = self
                    .voidage
                    .grid()
                    .expect("kernel voidage: a Cartesian grid");
                let lo = V3::from_fn(|a, _| g.edges[a][0]);
                let hi = V3::from_fn(|a, _| g.edges[a][g.edges[a].len() - 1]);
                let inside: Vec<bool> = self.cells_u32.iter().map(|&c| c != OUTSIDE).collect();
                let alpha_min = self.voidage.model().alpha_min();
                dv.compute(p.x, p.radius, &inside, &lo, &hi, alpha_min)?;
                dv.around_cell_field(
                    &self.voidage.weights(),
                    fc.eps,
                    p.radius,
                    &inside,
                    alpha_min,
                );
                let s = crate::coupling::particle_voidage::ParticleVoidageSampler::new(
                    self.voidage.weights(),
                    fc.eps,
                    fc.u,
                    &dv.eps,
                );
                self.forces.compute(&fc, &pin, &s, &mut self.pforces)?
            }
            // trilinear, kernel: every field at the particle by the voidage's own weights
            FluidVelocity::Interpolated if self.voidage.model().gathers_with_weights() => {
                let s = TrilinearSampler::new(self.voidage.weights(), fc.eps, fc.u);
                self.forces.compute(&fc, &pin, &s, &mut self.pforces)?
            }
            // "interpolated": averaged over the particle with the voidage model's weights
            FluidVelocity::Interpolated => {
                self.forces
                    .compute(&fc, &pin, &self.voidage.weights(), &mut self.pforces)?
            }
        }
        if let Some(c) = &self.parcels {
            scale_forces(&c.k, &mut self.pforces);
        }
        if let Some(h) = self.props.slip_history {
            dem_api::write_slip_history(sim, h, &self.pforces);
        }
        dem_api::write_forces(sim, &self.props, &self.pforces);
        sim.timers.add("forces", t.elapsed());
        Ok(())
    }

    /// average: Us, Ksl and the explicit remainder per cell (Newton's third law), into the
    /// fields to send.
    fn average(&mut self, sim: &mut Simulation) -> Result<()> {
        let t = Instant::now();
        // particles that couple one way hand the fluid nothing (dust: src/dem/dust.rs)
        let one_way = dem_api::one_way(sim);
        let masked = |f: &[V3]| -> Vec<V3> {
            let m = one_way.as_deref().unwrap_or(&[]);
            (f.iter().enumerate())
                .map(|(i, v)| {
                    if m.get(i) == Some(&true) {
                        V3::zeros()
                    } else {
                        *v
                    }
                })
                .collect()
        };
        let (drag, exchanged) = match one_way {
            Some(_) => (
                std::borrow::Cow::Owned(masked(&self.pforces.drag)),
                std::borrow::Cow::Owned(masked(&self.pforces.exchanged)),
            ),
            None => (
                std::borrow::Cow::Borrowed(&self.pforces.drag[..]),
                std::borrow::Cow::Borrowed(&self.pforces.exchanged[..]),
            ),
        };
        if let (Some(m), Some(md)) = (one_way.as_ref(), self.mean_drag.as_mut()) {
            for (i, w) in m.iter().enumerate() {
                if *w && i < md.fast.len() {
                    md.fast[i] = false;
                    md.force[i] = V3::zeros();
                }
            }
        }
        let p = dem_api::view(sim);
        let ain = AveragingInputs {
            velocity: p.v,
            radius: p.radius,
            drag: &drag,
            exchanged: &exchanged,
        };
        averaging::average(
            &self.spec.averaging,
            &self.voidage.weights(),
            &ain,
            &self.u,
            &self.volumes,
            &mut self.exch,
        )?;
        // the drag the particles really took over the interval just advanced, as its mean, for
        // the particles whose slip relaxes within the interval; with none, every cell keeps
        // what `average` set
        if let Some(md) = self.mean_drag.take().filter(|m| m.fast.contains(&true)) {
            averaging::use_mean_drag(
                &self.voidage.weights(),
                &md.force,
                &drag,
                &md.fast,
                &exchanged,
                &self.u,
                &self.volumes,
                &mut self.exch,
            )?;
        }
        let (alpha, e, s) = (self.voidage.alpha(), &self.exch, &mut self.sent);
        for c in 0..s.alpha.len() {
            s.alpha[c] = alpha[c];
            s.ksl[c] = e.ksl[c];
            s.us[c] = [e.us[c][0], e.us[c][1], e.us[c][2]];
            // averaging gives the force density on the particles; the fluid gets its opposite
            s.f_explicit[c] = [
                -e.f_explicit[c][0],
                -e.f_explicit[c][1],
                -e.f_explicit[c][2],
            ];
        }
        if let Some(sm) = self.smoother.as_mut() {
            sm.exchange(&mut self.sent, &self.u);
        }
        // dust mass per cell volume, for the fluid side's dustConcentration field
        if let (false, Some(is_dust)) = (self.sent.dust.is_empty(), dem_api::dust(sim)) {
            crate::coupling::dust_concentration::concentration(
                &self.voidage.weights(),
                dem_api::view(sim).mass,
                &is_dust,
                &self.volumes,
                &mut self.sent.dust,
            )?;
        }
        sim.timers.add("averaging", t.elapsed());
        Ok(())
    }

    /// send: alpha, Ksl, Us and the explicit force density to OpenFOAM, which then solves the
    /// interval while the DEM advances.
    fn send(&mut self, sim: &mut Simulation) -> Result<()> {
        let t = Instant::now();
        self.link.send(&self.sent)?;
        sim.timers.add("exchange", t.elapsed());
        Ok(())
    }

    /// The DEM over the coupling interval, fluid forces held (drag exact per half kick);
    /// returns the steps taken.
    fn advance(&mut self, sim: &mut Simulation) -> Result<u64> {
        match self.sharing.as_mut() {
            None => dem_api::advance(sim, self.dem_steps)?,
            Some(s) => {
                // while OpenFOAM solves on the other cores, then on all of them
                let k = s.steps_on_few(self.dem_steps);
                let t = Instant::now();
                dem_api::advance_on_few(sim, k, s.few)?;
                if k > 0 {
                    s.step_few = Some(t.elapsed().as_secs_f64() / k as f64);
                }
                dem_api::advance(sim, self.dem_steps - k)?;
            }
        }
        self.mean_drag = dem_api::take_mean_drag(sim);
        Ok(self.dem_steps)
    }
}

/// Converts received `[f64; 3]` cell values to vectors, times `scale`.
fn v3s(a: &[[f64; 3]], scale: f64, out: &mut Vec<V3>) {
    out.clear();
    out.extend(a.iter().map(|v| V3::new(v[0], v[1], v[2]) * scale));
}

/// The link's form of the case's model type.
fn pressure_model(m: ModelType) -> PressureModel {
    match m {
        ModelType::A => PressureModel::A,
        ModelType::B => PressureModel::B,
    }
}

/// Says how many CPUs the DEM may use: OpenMPI binds each process of a job of 2 processes or
/// fewer to one core by default, and the DEM's pool then has one thread.
fn report_binding() {
    let allowed = std::thread::available_parallelism().map_or(1, |n| n.get());
    if let Some(online) = crate::case::preflight::online_cpus() {
        if allowed < online {
            eprintln!(
                "coupled: this process may use {allowed} of the machine's {online} CPUs (bound by mpirun): the DEM's threads share them"
            );
        }
    }
}

#[cfg(test)]
mod sharing_tests {
    use super::Sharing;

    #[test]
    fn the_dem_shares_only_an_oversubscribed_machine() {
        // 2 CPUs, 1 OpenFOAM rank, 2 DEM workers: one worker while OpenFOAM solves
        assert_eq!(Sharing::plan(1, 2, Some(2)).map(|s| s.few), Some(1));
        // 8 CPUs, 4 ranks, 4 workers: nothing shared
        assert!(Sharing::plan(4, 4, Some(8)).is_none());
        // 4 CPUs, 4 ranks, 4 workers: one (never zero) while they solve
        assert_eq!(Sharing::plan(4, 4, Some(4)).map(|s| s.few), Some(1));
        // one DEM worker, or CPUs unknown: nothing to share
        assert!(Sharing::plan(1, 1, Some(2)).is_none());
        assert!(Sharing::plan(1, 2, None).is_none());
        // the overlap follows OpenFOAM's last solve: 12 ms at 2 ms per step is 6 steps of 20
        let s = Sharing {
            few: 1,
            step_few: Some(0.002),
            fluid_last: 0.012,
        };
        assert_eq!(s.steps_on_few(20), 6);
        assert_eq!(s.steps_on_few(4), 4);
    }
}

#[cfg(test)]
mod cpu_list_tests {
    #[test]
    fn kernel_cpu_lists_count() {
        assert_eq!(crate::case::preflight::count_cpu_list("0-1"), Some(2));
        assert_eq!(crate::case::preflight::count_cpu_list("0-3,6,8-9"), Some(7));
        assert_eq!(crate::case::preflight::count_cpu_list("0"), Some(1));
        assert_eq!(crate::case::preflight::count_cpu_list("x"), None);
    }
}
