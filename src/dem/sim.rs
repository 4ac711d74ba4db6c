//! One DEM run: the time step as the algorithm, in named physical steps.
//!
//! Velocity Verlet for translation and rotation of spheres:
//!   v(t+dt/2) = v(t) + dt/2 F(t)/m,    w(t+dt/2) = w(t) + dt/2 T(t)/I
//!   x(t+dt)   = x(t) + dt v(t+dt/2)
//!   F(t+dt), T(t+dt) from contacts, walls, gravity and external (fluid) forces
//!   v(t+dt)   = v(t+dt/2) + dt/2 F(t+dt)/m,   w likewise
//! Pair forces are added to both members in a slab-coloured loop (slabs of cells; those of one
//! colour share no particle), in an order fixed by the slabs, so results are bit-identical for
//! any number of threads.

use crate::dem::contact::{
    pair_force, rotate_into_plane, Cdt, ContactInput, ContactLaw, Epsd, HertzMindlin, Hooke,
    NoRolling, RollingLaw,
};
use crate::dem::insertion::{Inserter, Template};
use crate::dem::materials::MaterialTable;
use crate::dem::neighbours::{Domain, NeighbourList};
use crate::dem::particles::{Particles, PropertyId, V3};
use crate::dem::team::{share, share_equal, SpinBarrier};
use crate::dem::timestep::StepLimits;
use crate::dem::walls::{self, Wall};
use crate::io::config::{Config, ContactSpec, RollingSpec};
use crate::timers::StageTimers;
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// The contact law of a run, matched once per call of [`Simulation::advance`].
#[derive(Debug, Clone, Copy)]
pub enum ContactModel {
    HertzMindlin(HertzMindlin),
    Hooke(Hooke),
}

/// The rolling law of a run.
#[derive(Debug, Clone, Copy)]
pub enum RollingModel {
    None,
    Cdt(Cdt),
    Epsd(Epsd),
}

impl RollingModel {
    pub fn has_history(&self) -> bool {
        matches!(self, RollingModel::Epsd(_))
    }
}

/// Runs `body` with `c` and `r` bound to the configured contact and rolling laws (by
/// reference): the one place the models are matched, outside the hot loops.
macro_rules! with_models {
    ($contact:expr, $rolling:expr, |$c:ident, $r:ident| $body:expr) => {
        match $contact {
            ContactModel::HertzMindlin(law) => with_models!(@roll law, $rolling, $c, $r, $body),
            ContactModel::Hooke(law) => with_models!(@roll law, $rolling, $c, $r, $body),
        }
    };
    (@roll $law:ident, $rolling:expr, $c:ident, $r:ident, $body:expr) => {
        match $rolling {
            RollingModel::None => {
                let ($c, $r) = (&$law, &NoRolling);
                $body
            }
            RollingModel::Cdt(roll) => {
                let ($c, $r) = (&$law, &roll);
                $body
            }
            RollingModel::Epsd(roll) => {
                let ($c, $r) = (&$law, &roll);
                $body
            }
        }
    };
}

/// Chunk of pairs/particles per rayon task: large enough to amortise scheduling.
const CHUNK: usize = 1024;

/// The state of a DEM run.
pub struct Simulation {
    pub dt: f64,
    pub end_time: f64,
    pub gravity: V3,
    pub domain: Domain,
    pub particles: Particles,
    pub materials: MaterialTable,
    pub walls: Vec<Wall>,
    pub templates: Vec<Template>,
    pub inserters: Vec<Inserter>,
    pub nbr: NeighbourList,
    pub contact: ContactModel,
    pub rolling: RollingModel,
    pub step: u64,
    pub time: f64,
    /// Particles removed for leaving the domain.
    pub removed: u64,
    pub limits: StepLimits,
    pub timers: StageTimers,
    /// Per-particle external force added every step (the fluid force in coupled runs), a
    /// registered property so it follows the particles through reorders.
    pub external_force: Option<PropertyId>,
    /// Drag integrated per DEM step: per-particle beta [kg/s] and fluid velocity properties.
    pub implicit_drag: Option<(PropertyId, PropertyId)>,
    /// Per particle, a bit per wall that it may touch before the next neighbour build.
    wall_near: Vec<u32>,
    /// Force of the particles on each wall summed over the steps since `take_wall_loads`
    /// (what a load cell under the wall reads), and the number of steps.
    wall_load_sum: Vec<V3>,
    wall_load_steps: u64,
    /// Every insertion has finished (derived from the inserters, not saved).
    inserted_all: bool,
    pool: Option<Arc<rayon::ThreadPool>>,
}

impl Simulation {
    /// Builds a run from a validated case: materials, walls, t = 0 insertions, first neighbour
    /// list and forces.
    pub fn from_config(cfg: &Config) -> Result<Simulation> {
        Self::build(cfg, true)
    }

    /// Builds a run; with `fresh` false nothing is inserted and no forces computed (the state
    /// comes from a restart file next).
    pub fn build(cfg: &Config, fresh: bool) -> Result<Simulation> {
        let materials = MaterialTable::from_config(cfg)?;
        let walls = walls::from_config(cfg, &materials);
        let n_walls = walls.len();
        let templates = Template::all(cfg, &materials);
        let inserters = Inserter::all(cfg, &templates);
        let contact = match &cfg.contact {
            ContactSpec::HertzMindlin {} => ContactModel::HertzMindlin(HertzMindlin),
            ContactSpec::Hooke {
                kn,
                kt,
                gamma_n,
                gamma_t,
            } => ContactModel::Hooke(Hooke {
                kn: *kn,
                kt: kt.unwrap_or(2.0 / 7.0 * kn),
                gamma_n: *gamma_n,
                gamma_t: gamma_t.or(gamma_n.map(|g| 0.5 * g)),
            }),
        };
        let rolling = match &cfg.rolling {
            None => RollingModel::None,
            Some(RollingSpec::Cdt {}) => RollingModel::Cdt(Cdt),
            Some(RollingSpec::Epsd { damping_ratio }) => RollingModel::Epsd(Epsd {
                damping_ratio: *damping_ratio,
            }),
        };
        let limits = StepLimits::compute(cfg, &materials, &templates);
        let rmax = templates.iter().map(|t| t.max_radius()).fold(0.0, f64::max);
        let particles = Particles {
            n_walls,
            wall_roll_on: rolling.has_history(),
            ..Default::default()
        };
        // Always an own pool (default size: rayon's, i.e. the CPUs this process may use), so the
        // time loop runs on one of its workers: a loop on a thread outside the pool would sleep
        // and be woken at every parallel step, and so would the workers between them.
        let pool = Some(Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(cfg.threads.unwrap_or(0))
                .build()
                .context("cannot start the worker threads")?,
        ));
        let mut sim = Simulation {
            dt: cfg.dt,
            end_time: cfg.end_time,
            gravity: V3::from(cfg.gravity),
            domain: Domain::new(
                V3::from(cfg.domain.min),
                V3::from(cfg.domain.max),
                cfg.domain.periodic,
            ),
            particles,
            materials,
            walls,
            templates,
            inserters,
            nbr: NeighbourList::new(
                cfg.neighbours.skin * 2.0 * rmax.max(1e-300),
                rolling.has_history(),
            ),
            contact,
            rolling,
            step: 0,
            time: 0.0,
            removed: 0,
            limits,
            timers: StageTimers::new(),
            external_force: None,
            implicit_drag: None,
            wall_near: Vec::new(),
            wall_load_sum: vec![V3::zeros(); n_walls],
            wall_load_steps: 0,
            inserted_all: false,
            pool,
        };
        if fresh {
            sim.start()?;
        }
        Ok(sim)
    }

    /// Starts a fresh run built with `build(cfg, false)`: the t = 0 insertions, the first
    /// neighbour list and forces.
    pub fn start(&mut self) -> Result<()> {
        self.insert_due()?;
        self.in_pool(|s| s.refresh_forces())
    }

    /// Runs `f` inside this run's thread pool (or rayon's global one).
    fn in_pool<T: Send>(&mut self, f: impl FnOnce(&mut Self) -> T + Send) -> T {
        match self.pool.clone() {
            Some(p) => p.install(|| f(self)),
            None => f(self),
        }
    }

    /// Mean force of the particles on each wall (order of `walls`) over the steps advanced
    /// since the last call (zero before the first step), and restarts the sums.
    pub fn take_wall_loads(&mut self) -> Vec<V3> {
        let n = self.wall_load_steps.max(1) as f64;
        let mean = self.wall_load_sum.iter().map(|f| f / n).collect();
        self.wall_load_sum.iter_mut().for_each(|f| *f = V3::zeros());
        self.wall_load_steps = 0;
        mean
    }

    /// Steps left to reach `end_time`.
    pub fn steps_to_end(&self) -> u64 {
        ((self.end_time - self.time) / self.dt).round().max(0.0) as u64
    }

    /// Rebuilds the neighbour list if needed and recomputes all forces at the current state
    /// (after a restart or a change of state from outside).
    pub fn refresh_forces(&mut self) -> Result<()> {
        self.neighbours(true)?;
        with_models!(self.contact, self.rolling, |c, r| {
            _ = self.forces(c, r, After::Nothing)
        });
        Ok(())
    }

    /// Advances `n` steps. The models are matched here, once; the loop below is monomorphic.
    pub fn advance(&mut self, n: u64) -> Result<()> {
        let (c, r) = (self.contact, self.rolling);
        self.in_pool(|s| with_models!(c, r, |c, r| s.advance_with(c, r, n)))
    }

    fn advance_with<C: ContactLaw, R: RollingLaw>(
        &mut self,
        law: &C,
        roll: &R,
        n: u64,
    ) -> Result<()> {
        // Velocity Verlet. The force evaluation ends with the closing half kick of its step and
        // the opening half kick and drift of the next, in one pass over the particles (the
        // same operations in the same order as two passes), the skin check riding along; the
        // last step of a call only closes, so the state between calls is complete.
        let drag = self.implicit_drag;
        let (dt, lim2) = (self.dt, 0.25 * self.nbr.skin * self.nbr.skin);
        if n == 0 {
            return Ok(());
        }
        let mut moved = self.timers.time("integration", || {
            kick_drift(&mut self.particles, dt, drag, &self.nbr.x0, lim2)
        });
        for s in 0..n {
            for w in &mut self.walls {
                w.advance(dt);
            }
            self.step += 1;
            self.time = self.step as f64 * dt;
            let t0 = std::time::Instant::now();
            let inserted = self.insert_due_at(self.time)?;
            self.timers.add("insertion", t0.elapsed());
            let t0 = std::time::Instant::now();
            if inserted > 0 || moved || self.nbr.builds == 0 {
                self.rebuild()?;
            }
            self.timers.add("neighbours", t0.elapsed());
            let after = if s + 1 < n {
                After::KickDrift { lim2 }
            } else {
                After::HalfKick
            };
            moved = self.forces(law, roll, after);
            self.wall_load_steps += 1;
        }
        Ok(())
    }

    fn insert_due(&mut self) -> Result<usize> {
        self.insert_due_at(self.time)
    }

    fn insert_due_at(&mut self, t: f64) -> Result<usize> {
        if self.inserted_all {
            return Ok(0);
        }
        let mut n = 0;
        for (k, ins) in self.inserters.iter_mut().enumerate() {
            n += ins.insert_due(
                k,
                t,
                self.dt,
                &mut self.particles,
                &self.templates,
                &self.walls,
            )?;
        }
        // a bed built from many insertions should not pay for them every step after
        self.inserted_all = self.inserters.iter().all(|ins| ins.done);
        Ok(n)
    }

    /// Rebuilds the neighbour list when the skin criterion (or `force`) asks for it.
    fn neighbours(&mut self, force: bool) -> Result<()> {
        let t0 = std::time::Instant::now();
        if force || self.nbr.needs_rebuild(&self.particles) {
            self.rebuild()?;
        }
        self.timers.add("neighbours", t0.elapsed());
        Ok(())
    }

    fn rebuild(&mut self) -> Result<()> {
        self.removed += self.nbr.build(&mut self.particles, &self.domain)? as u64;
        self.mark_near_walls();
        Ok(())
    }

    /// Marks, per particle, the walls within reach until the next build: those closer than
    /// r + skin (a particle moves less than skin/2 in between), and every moving wall.
    /// Uses the positions of the last build, so a restart recomputes the same marks.
    pub(crate) fn mark_near_walls(&mut self) {
        let walls = &self.walls;
        let skin = self.nbr.skin;
        let p = &mut self.particles;
        let nw = walls.len();
        if nw == 0 {
            return;
        }
        self.wall_near.resize(p.len(), 0);
        (&mut self.wall_near, &self.nbr.x0, &p.radius)
            .into_par_iter()
            .zip(p.wall_shear.par_chunks_mut(nw))
            .with_min_len(CHUNK)
            .for_each(|((mask, x, r), shears)| {
                let mut m = 0u32;
                for (k, w) in walls.iter().enumerate() {
                    let near =
                        k >= 32 || w.velocity != V3::zeros() || w.contact(x, r + skin).is_some();
                    if near {
                        m |= 1 << k.min(31);
                    } else {
                        shears[k] = V3::zeros();
                    }
                }
                *mask = if nw > 32 { u32::MAX } else { m };
            });
        if p.wall_roll_on {
            for (i, m) in self.wall_near.iter().enumerate() {
                for k in 0..nw.min(32) {
                    if m & (1 << k) == 0 {
                        p.wall_roll[i * nw + k] = V3::zeros();
                    }
                }
            }
        }
    }

    /// Body, external, wall and pair forces at the current state.
    /// Then does what `after` says; returns whether the drift (if any) moved some particle
    /// more than half the skin since the last neighbour build.
    fn forces<C: ContactLaw, R: RollingLaw>(&mut self, law: &C, roll: &R, after: After) -> bool {
        let env = ForceEnv {
            gravity: self.gravity,
            external: self.external_force,
            near: &self.wall_near,
            walls: &self.walls,
            mats: &self.materials,
            dom: &self.domain,
            dt: self.dt,
            drag: self.implicit_drag,
        };
        let t = all_forces(&mut self.nbr, &mut self.particles, &env, law, roll, after);
        if !matches!(after, After::Nothing) {
            for (s, f) in self.wall_load_sum.iter_mut().zip(&t.wall_load) {
                *s += f;
            }
        }
        self.timers.add("body+walls", t.body_walls);
        self.timers.add("contacts", t.contacts);
        self.timers.add("integration", t.integration);
        t.moved
    }
}

/// Per particle drag coefficient beta [kg/s] and fluid velocity, for drag integrated exactly
/// in each half kick (fine particles whose relaxation time m/beta is short).
type Drag<'a> = Option<(&'a [f64], &'a [V3])>;

/// Translational half kick: v += h F/m, or with drag beta (u_f - v) on top of F, the exact
/// solution of m dv/dt = F + beta (u_f - v) over h (stable for any h).
#[inline(always)]
fn kick(v: &mut V3, f: &V3, im: f64, h: f64, drag: Drag, i: usize) {
    match drag {
        Some((beta, uf)) if beta[i] > 0.0 => {
            *v = crate::coupling::forces::implicit_drag::exponential_step(
                *v,
                uf[i],
                beta[i],
                1.0 / im,
                *f,
                h,
            )
            .velocity;
        }
        _ => *v += f * (h * im),
    }
}

/// Verlet for particle i: `kicks` half kicks v += h F/m, w += h T/I (2: the end of the last
/// step, then the start of this one, with the same forces; 1: one of them), then, if `drift`,
/// x += dt v. Returns |x - x0|^2 after.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn verlet_one(
    x: &mut V3,
    v: &mut V3,
    w: &mut V3,
    f: &V3,
    t: &V3,
    im: f64,
    ii: f64,
    h: f64,
    drag: Drag,
    i: usize,
    kicks: u32,
    drift: bool,
    x0: &V3,
) -> f64 {
    for _ in 0..kicks {
        kick(v, f, im, h, drag, i);
        *w += t * (h * ii);
    }
    if drift {
        *x += *v * (2.0 * h);
        (*x - x0).norm_squared()
    } else {
        0.0
    }
}

/// The opening half kick and drift of a step (the first of a call to `advance`); returns
/// whether some particle is now more than half the skin (`lim2` = (skin/2)^2) from where it
/// was at the last build `x0`.
fn kick_drift(
    p: &mut Particles,
    dt: f64,
    drag_ids: Option<(PropertyId, PropertyId)>,
    x0: &[V3],
    lim2: f64,
) -> bool {
    let h = 0.5 * dt;
    let drag: Drag = drag_ids.map(|(b, u)| (p.props.scalar(b), p.props.vector(u)));
    let have_x0 = x0.len() == p.x.len();
    let zero = V3::zeros();
    p.x.par_chunks_mut(CHUNK)
        .zip(p.v.par_chunks_mut(CHUNK))
        .zip(p.w.par_chunks_mut(CHUNK))
        .zip(p.f.par_chunks(CHUNK))
        .zip(p.t.par_chunks(CHUNK))
        .zip(p.inv_mass.par_chunks(CHUNK))
        .zip(p.inv_inertia.par_chunks(CHUNK))
        .enumerate()
        .map(|(c, ((((((x, v), w), f), t), im), ii))| {
            let base = c * CHUNK;
            let mut far = !have_x0;
            for k in 0..x.len() {
                let i = base + k;
                let r0 = if have_x0 { &x0[i] } else { &zero };
                let d2 = verlet_one(
                    &mut x[k], &mut v[k], &mut w[k], &f[k], &t[k], im[k], ii[k], h, drag, i, 1,
                    true, r0,
                );
                far |= have_x0 && d2 > lim2;
            }
            far
        })
        .reduce(|| false, |a, b| a || b)
}

/// The particle state a contact needs, borrowed apart from the force arrays.
pub struct Kinematics<'a> {
    pub x: &'a [V3],
    pub v: &'a [V3],
    pub w: &'a [V3],
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    pub material: &'a [u16],
}

/// Geometry and kinematics of the contact between particles i and j, if they touch; also the
/// lever arms from each centre to the contact point.
#[inline(always)]
pub fn pair_geometry(
    p: &Kinematics,
    dom: &Domain,
    i: usize,
    j: usize,
) -> Option<(ContactInput, f64, f64)> {
    // separation and overlap
    let d = dom.delta(&p.x[i], &p.x[j]);
    let (ri, rj) = (p.radius[i], p.radius[j]);
    let rs = ri + rj;
    let dist2 = d.norm_squared();
    if dist2 >= rs * rs {
        return None;
    }
    let dist = dist2.sqrt();
    let (mi, mj) = (p.mass[i], p.mass[j]);
    let ms = mi + mj;
    // one division for 1/dist, 1/rs and 1/(mi + mj)
    let q = 1.0 / (dist * rs * ms);
    let n = d * (rs * ms * q);
    let overlap = rs - dist;
    // contact point splits the overlap in proportion to the radii: arm = r (1 - overlap/rs)
    let inv_rs = dist * ms * q;
    let arm_i = ri * dist * inv_rs;
    let arm_j = rj * dist * inv_rs;
    // relative translational velocity at the contact point
    let v_rel = p.v[i] - p.v[j] - (p.w[i] * arm_i + p.w[j] * arm_j).cross(&n);
    Some((
        ContactInput {
            n,
            overlap,
            r_eff: ri * rj * inv_rs,
            m_eff: mi * mj * (dist * rs * q),
            v_rel,
            w_rel: p.w[i] - p.w[j],
        },
        arm_i,
        arm_j,
    ))
}

/// What the force evaluation reads besides the particles and the pair list.
struct ForceEnv<'a> {
    gravity: V3,
    external: Option<PropertyId>,
    /// Per particle, a bit per wall it may touch.
    near: &'a [u32],
    walls: &'a [Wall],
    mats: &'a MaterialTable,
    dom: &'a Domain,
    dt: f64,
    /// Implicit drag properties (beta, fluid velocity), for the kicks.
    drag: Option<(PropertyId, PropertyId)>,
}

/// What the team does once the forces are complete.
#[derive(Clone, Copy)]
enum After {
    Nothing,
    /// The closing half kick of the step.
    HalfKick,
    /// The closing half kick, then the next step's opening half kick and drift, with the skin
    /// check against the last build (`lim2` = (skin/2)^2).
    KickDrift {
        lim2: f64,
    },
}

/// Wall-clock times of the steps of `all_forces`, and the skin check's answer.
struct ForceTimes {
    body_walls: std::time::Duration,
    contacts: std::time::Duration,
    integration: std::time::Duration,
    moved: bool,
    /// Force of the particles on each wall.
    wall_load: Vec<V3>,
}

/// All forces and torques, by the threads of the pool as one team (`team.rs`), in named steps
/// separated by barriers:
/// 1. body and walls, one writer per particle: f = m g (+ the external force) + the contacts
///    with the walls it may touch, t = their torques (chunks of particles shared out); each
///    thread sums the opposite of the wall contact forces per wall (the wall loads);
/// 2. every listed pair, slab by slab, its springs updated and its force added to both members
///    at once (Newton's third law). Slabs of one colour are shared out: each writes only its
///    own particles and those of the next slab, which no other slab of that colour touches;
///    a barrier closes each colour. The order of the additions to any particle is fixed by the
///    slabs, not by the threads, so any number of threads gives the same bits;
/// 3. what `after` asks: the Verlet kicks and drift, chunks of particles shared out.
fn all_forces<C: ContactLaw, R: RollingLaw>(
    nbr: &mut NeighbourList,
    p: &mut Particles,
    env: &ForceEnv,
    law: &C,
    roll: &R,
    after: After,
) -> ForceTimes {
    let n = p.len();
    let dt = env.dt;
    let mats = env.mats;
    let dom = env.dom;
    // step 1's work: chunks of particles with their wall springs
    let nw = env.walls.len();
    let n_chunks = n.div_ceil(CHUNK);
    // (first particle, wall springs, wall rolling springs) of each chunk
    type Chunk<'s> = Mutex<(usize, &'s mut [V3], &'s mut [V3])>;
    let mut chunks: Vec<Chunk> = Vec::with_capacity(n_chunks);
    {
        let mut sh_rest = &mut p.wall_shear[..];
        let mut rl_rest = &mut p.wall_roll[..];
        let roll_walls = R::HISTORY && p.wall_roll_on;
        for c in 0..n_chunks {
            let len = (n - c * CHUNK).min(CHUNK) * nw;
            let (sh, r1) = std::mem::take(&mut sh_rest).split_at_mut(len);
            sh_rest = r1;
            let rl: &mut [V3] = if roll_walls {
                let (rl, r2) = std::mem::take(&mut rl_rest).split_at_mut(len);
                rl_rest = r2;
                rl
            } else {
                &mut []
            };
            chunks.push(Mutex::new((c * CHUNK, sh, rl)));
        }
    }
    // step 2's work: the per-pair arrays cut into one slice per slab, the slabs by colour
    let have_list = nbr.slab_start.last().copied() == Some(n as u32);
    let first = &nbr.first;
    let pairs = &nbr.pairs;
    let x0 = &nbr.x0;
    let slabs = &nbr.slab_start;
    let n_slabs = if have_list { slabs.len() - 1 } else { 0 };
    let mut by_colour: [Vec<usize>; 3] = Default::default();
    for s in 0..n_slabs {
        by_colour[nbr.slab_colour(s)].push(s);
    }
    let mut jobs: Vec<Mutex<(&mut [V3], &mut [V3])>> = Vec::with_capacity(n_slabs);
    {
        let mut sh_rest = &mut nbr.shear[..];
        let mut roll_rest = &mut nbr.roll[..];
        for s in 0..n_slabs {
            let np = (first[slabs[s + 1] as usize] - first[slabs[s] as usize]) as usize;
            let (sh, r1) = std::mem::take(&mut sh_rest).split_at_mut(np);
            sh_rest = r1;
            let rl: &mut [V3] = if R::HISTORY {
                let (rl, r4) = std::mem::take(&mut roll_rest).split_at_mut(np);
                roll_rest = r4;
                rl
            } else {
                &mut []
            };
            jobs.push(Mutex::new((sh, rl)));
        }
    }
    let ext: Option<&[V3]> = env.external.map(|id| p.props.vector(id));
    let drag: Drag = env
        .drag
        .map(|(b, u)| (p.props.scalar(b), p.props.vector(u)));
    let ft = ForceTorque(p.f.as_mut_ptr(), p.t.as_mut_ptr(), n);
    // positions and velocities: read by steps 1 and 2, written by step 3
    let (xs, vs, ws) = (
        Shared::new(&mut p.x),
        Shared::new(&mut p.v),
        Shared::new(&mut p.w),
    );
    let (radius, mass, material) = (&p.radius, &p.mass, &p.material);
    let (inv_mass, inv_inertia) = (&p.inv_mass, &p.inv_inertia);

    // 1. body and walls of particle i (wall springs `shears`, `rolls`: its own, one per wall;
    //    `load`: this thread's sum of the forces on each wall, for the wall loads)
    let body_and_walls =
        |kin: &Kinematics, i: usize, shears: &mut [V3], rolls: &mut [V3], load: &mut [V3]| {
            let mut f = env.gravity * kin.mass[i];
            if let Some(e) = ext {
                f += e[i];
            }
            let mut t = V3::zeros();
            let mask = if nw == 0 { 0 } else { env.near[i] };
            if mask != 0 {
                for (k, wall) in env.walls.iter().enumerate() {
                    if k < 32 && mask & (1 << k) == 0 {
                        continue;
                    }
                    match wall_geometry(
                        wall,
                        &kin.x[i],
                        &kin.v[i],
                        &kin.w[i],
                        kin.radius[i],
                        kin.mass[i],
                    ) {
                        None => {
                            shears[k] = V3::zeros();
                            if R::HISTORY && !rolls.is_empty() {
                                rolls[k] = V3::zeros();
                            }
                        }
                        Some((c, arm)) => {
                            let pm = mats.pair(kin.material[i] as usize, wall.material as usize);
                            rotate_into_plane(&mut shears[k], &c.n);
                            let mut scratch = V3::zeros();
                            let rl = if R::HISTORY && !rolls.is_empty() {
                                &mut rolls[k]
                            } else {
                                &mut scratch
                            };
                            let pf =
                                pair_force(law, roll, pm, &c, arm, 0.0, &mut shears[k], rl, dt);
                            f += pf.f;
                            t += pf.t_i;
                            load[k] -= pf.f;
                        }
                    }
                }
            }
            ft.set(i, f, t);
        };
    // 2. the pairs of slab s (their springs `sh`, `rl`)
    let slab = |kin: &Kinematics, s: usize, sh: &mut [V3], rl: &mut [V3]| {
        let (a, b) = (slabs[s] as usize, slabs[s + 1] as usize);
        let base = first[a] as usize;
        let mut scratch = V3::zeros();
        for i in a..b {
            let mut fi = V3::zeros();
            let mut ti = V3::zeros();
            for k in first[i] as usize..first[i + 1] as usize {
                let kk = k - base;
                let j = pairs[k][1] as usize;
                match pair_geometry(kin, dom, i, j) {
                    None => {
                        // apart: the contact and its history end (written only if set)
                        if sh[kk] != V3::zeros() {
                            sh[kk] = V3::zeros();
                        }
                        if R::HISTORY && rl[kk] != V3::zeros() {
                            rl[kk] = V3::zeros();
                        }
                    }
                    Some((c, arm_i, arm_j)) => {
                        let pm = mats.pair(kin.material[i] as usize, kin.material[j] as usize);
                        // rotate the shear spring into the current tangent plane
                        rotate_into_plane(&mut sh[kk], &c.n);
                        let r = if R::HISTORY {
                            &mut rl[kk]
                        } else {
                            &mut scratch
                        };
                        let pf = pair_force(law, roll, pm, &c, arm_i, arm_j, &mut sh[kk], r, dt);
                        fi += pf.f;
                        ti += pf.t_i;
                        ft.add(j, -pf.f, pf.t_j);
                    }
                }
            }
            ft.add(i, fi, ti);
        }
    };

    // 3. the kicks and drift of particles lo..hi (after every force is complete)
    let (kicks, drift, lim2) = match after {
        After::Nothing => (0, false, 0.0),
        After::HalfKick => (1, false, 0.0),
        After::KickDrift { lim2 } => (2, true, lim2),
    };
    let have_x0 = x0.len() == n;
    let zero = V3::zeros();
    let verlet = |lo: usize, hi: usize| -> bool {
        // Safety: steps 1 and 2 (the only readers of x, v, w and writers of f, t) are closed by
        // a barrier, and the chunk lo..hi is claimed by this thread alone.
        let (x, v, w) = unsafe {
            (
                xs.chunk_mut(lo, hi),
                vs.chunk_mut(lo, hi),
                ws.chunk_mut(lo, hi),
            )
        };
        let (f, t) = unsafe { ft.all() };
        let h = 0.5 * dt;
        let mut far = drift && !have_x0;
        for k in 0..hi - lo {
            let i = lo + k;
            let r0 = if have_x0 { &x0[i] } else { &zero };
            let d2 = verlet_one(
                &mut x[k],
                &mut v[k],
                &mut w[k],
                &f[i],
                &t[i],
                inv_mass[i],
                inv_inertia[i],
                h,
                drag,
                i,
                kicks,
                drift,
                r0,
            );
            far |= drift && have_x0 && d2 > lim2;
        }
        far
    };

    // each colour's slabs shared out by their pair counts
    let work_2: [Vec<u64>; 3] = std::array::from_fn(|c| {
        let mut prefix = vec![0u64];
        for &s in &by_colour[c] {
            let pairs_s = first[slabs[s + 1] as usize] - first[slabs[s] as usize];
            prefix.push(prefix.last().unwrap() + pairs_s as u64 + 1);
        }
        prefix
    });
    let barrier = SpinBarrier::new(rayon::current_num_threads());
    let t0 = std::time::Instant::now();
    let per_thread = rayon::broadcast(|ctx| {
        let (me, nt) = (ctx.index(), ctx.num_threads());
        let _poison = barrier.guard();
        // Safety: nothing writes x, v, w until step 3, after the barriers of steps 1 and 2.
        let kin = unsafe {
            Kinematics {
                x: xs.all(),
                v: vs.all(),
                w: ws.all(),
                radius,
                mass,
                material,
            }
        };
        let mut load = vec![V3::zeros(); nw];
        for c in share_equal(me, nt, n_chunks) {
            let mut chunk = chunks[c].lock().unwrap_or_else(|e| e.into_inner());
            let (start, sh, rl) = &mut *chunk;
            for i in *start..(*start + CHUNK).min(n) {
                let k = (i - *start) * nw;
                let rl_i: &mut [V3] = if rl.is_empty() {
                    &mut []
                } else {
                    &mut rl[k..k + nw]
                };
                body_and_walls(&kin, i, &mut sh[k..k + nw], rl_i, &mut load);
            }
        }
        barrier.wait();
        let t1 = t0.elapsed();
        for colour in 0..3 {
            if by_colour[colour].is_empty() {
                continue; // the third colour exists only for an odd number of wrapping slabs
            }
            for k in share(me, nt, &work_2[colour]) {
                let s = by_colour[colour][k];
                let mut job = jobs[s].lock().unwrap_or_else(|e| e.into_inner());
                let (sh, rl) = &mut *job;
                slab(&kin, s, sh, rl);
            }
            barrier.wait();
        }
        let t2 = t0.elapsed();
        let mut moved = false;
        for c in share_equal(me, nt, if kicks > 0 { n_chunks } else { 0 }) {
            moved |= verlet(c * CHUNK, ((c + 1) * CHUNK).min(n));
        }
        (t1, t2, moved, load)
    });
    let t3 = t0.elapsed();
    let (t1, t2) = (per_thread[0].0, per_thread[0].1);
    let mut wall_load = vec![V3::zeros(); nw];
    for r in &per_thread {
        for (s, f) in wall_load.iter_mut().zip(&r.3) {
            *s += f;
        }
    }
    ForceTimes {
        body_walls: t1,
        contacts: t2 - t1,
        integration: t3 - t2,
        moved: per_thread.iter().any(|r| r.2),
        wall_load,
    }
}

/// An array the team's steps share: read by every thread in one step, written chunk by chunk
/// in a later one (a barrier between). Holds the exclusive borrow for the whole evaluation.
struct Shared<'a, T>(*mut T, usize, std::marker::PhantomData<&'a mut [T]>);
// Safety: see `all` and `chunk_mut`.
unsafe impl<T: Send> Send for Shared<'_, T> {}
unsafe impl<T: Send + Sync> Sync for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    fn new(v: &'a mut [T]) -> Self {
        Shared(v.as_mut_ptr(), v.len(), std::marker::PhantomData)
    }

    /// The whole array. Safety: no thread writes it while the slice is in use.
    unsafe fn all(&self) -> &[T] {
        unsafe { std::slice::from_raw_parts(self.0, self.1) }
    }

    /// Elements lo..hi. Safety: no other thread reads or writes them while the slice is in use.
    #[allow(clippy::mut_from_ref)]
    unsafe fn chunk_mut(&self, lo: usize, hi: usize) -> &mut [T] {
        assert!(lo <= hi && hi <= self.1);
        unsafe { std::slice::from_raw_parts_mut(self.0.add(lo), hi - lo) }
    }
}

/// The force and torque arrays shared by the slabs of one colour in the contact loop.
#[derive(Clone, Copy)]
struct ForceTorque(*mut V3, *mut V3, usize);
// Safety: see `add`.
unsafe impl Send for ForceTorque {}
unsafe impl Sync for ForceTorque {}

impl ForceTorque {
    /// Sets particle i's force and torque (step 1 of `all_forces`).
    #[inline(always)]
    fn set(&self, i: usize, f: V3, t: V3) {
        assert!(i < self.2);
        // Safety: i is in bounds (checked); each particle belongs to one chunk, each chunk is
        // claimed by one thread, and the barrier after step 1 orders it before step 2's adds.
        unsafe {
            *self.0.add(i) = f;
            *self.1.add(i) = t;
        }
    }

    /// Both arrays whole. Safety: no thread writes them while the slices are in use.
    unsafe fn all(&self) -> (&[V3], &[V3]) {
        unsafe {
            (
                std::slice::from_raw_parts(self.0, self.2),
                std::slice::from_raw_parts(self.1, self.2),
            )
        }
    }

    #[inline(always)]
    fn add(&self, i: usize, f: V3, t: V3) {
        assert!(i < self.2);
        // Safety: i is in bounds (checked). Slab s writes only particles of slabs s and s + 1
        // (or 0 after the last, when wrapping): `NeighbourList::check_slabs` verified this at
        // the build, and slabs of one colour never share such a particle, so no element is
        // written by two threads, and nothing else reads the arrays during the loop.
        unsafe {
            *self.0.add(i) += f;
            *self.1.add(i) += t;
        }
    }
}

/// Contact of one particle with one wall (the wall is body j: infinite radius and mass).
#[inline(always)]
pub fn wall_geometry(
    wall: &Wall,
    x: &V3,
    v: &V3,
    w: &V3,
    r: f64,
    m: f64,
) -> Option<(ContactInput, f64)> {
    let wc = wall.contact(x, r)?;
    let arm = r - wc.overlap;
    let cp = x - wc.n * arm;
    let v_rel = v - w.cross(&wc.n) * arm - wall.surface_velocity(&cp);
    Some((
        ContactInput {
            n: wc.n,
            overlap: wc.overlap,
            r_eff: r,
            m_eff: m,
            v_rel,
            w_rel: w - wall.omega,
        },
        arm,
    ))
}
