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
use crate::dem::timestep::StepLimits;
use crate::dem::walls::{self, Wall};
use crate::io::config::{Config, ContactSpec, RollingSpec};
use crate::timers::StageTimers;
use anyhow::{Context, Result};
use rayon::prelude::*;
use std::sync::Arc;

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
            n_walls: walls.len(),
            wall_roll_on: rolling.has_history(),
            ..Default::default()
        };
        let pool = match cfg.threads {
            Some(n) => Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .context("cannot start the worker threads")?,
            )),
            None => None,
        };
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

    /// Steps left to reach `end_time`.
    pub fn steps_to_end(&self) -> u64 {
        ((self.end_time - self.time) / self.dt).round().max(0.0) as u64
    }

    /// Rebuilds the neighbour list if needed and recomputes all forces at the current state
    /// (after a restart or a change of state from outside).
    pub fn refresh_forces(&mut self) -> Result<()> {
        self.neighbours(true)?;
        match (self.contact, self.rolling) {
            (ContactModel::HertzMindlin(c), RollingModel::None) => self.forces(&c, &NoRolling),
            (ContactModel::HertzMindlin(c), RollingModel::Cdt(r)) => self.forces(&c, &r),
            (ContactModel::HertzMindlin(c), RollingModel::Epsd(r)) => self.forces(&c, &r),
            (ContactModel::Hooke(c), RollingModel::None) => self.forces(&c, &NoRolling),
            (ContactModel::Hooke(c), RollingModel::Cdt(r)) => self.forces(&c, &r),
            (ContactModel::Hooke(c), RollingModel::Epsd(r)) => self.forces(&c, &r),
        }
        Ok(())
    }

    /// Advances `n` steps. The models are matched here, once; the loop below is monomorphic.
    pub fn advance(&mut self, n: u64) -> Result<()> {
        let (c, r) = (self.contact, self.rolling);
        self.in_pool(|s| match (c, r) {
            (ContactModel::HertzMindlin(c), RollingModel::None) => {
                s.advance_with(&c, &NoRolling, n)
            }
            (ContactModel::HertzMindlin(c), RollingModel::Cdt(r)) => s.advance_with(&c, &r, n),
            (ContactModel::HertzMindlin(c), RollingModel::Epsd(r)) => s.advance_with(&c, &r, n),
            (ContactModel::Hooke(c), RollingModel::None) => s.advance_with(&c, &NoRolling, n),
            (ContactModel::Hooke(c), RollingModel::Cdt(r)) => s.advance_with(&c, &r, n),
            (ContactModel::Hooke(c), RollingModel::Epsd(r)) => s.advance_with(&c, &r, n),
        })
    }

    fn advance_with<C: ContactLaw, R: RollingLaw>(
        &mut self,
        law: &C,
        roll: &R,
        n: u64,
    ) -> Result<()> {
        for _ in 0..n {
            let drag = self.implicit_drag;
            self.timers.time("integration", || {
                half_kick_drift(&mut self.particles, self.dt, drag)
            });
            for w in &mut self.walls {
                w.advance(self.dt);
            }
            self.step += 1;
            self.time = self.step as f64 * self.dt;
            let t0 = std::time::Instant::now();
            let inserted = self.insert_due_at(self.time)?;
            self.timers.add("insertion", t0.elapsed());
            self.neighbours(inserted > 0)?;
            self.forces(law, roll);
            self.timers.time("integration", || {
                half_kick(&mut self.particles, self.dt, drag)
            });
        }
        Ok(())
    }

    fn insert_due(&mut self) -> Result<usize> {
        self.insert_due_at(self.time)
    }

    fn insert_due_at(&mut self, t: f64) -> Result<usize> {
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

    /// Contacts, walls, body and external forces at the current state.
    fn forces<C: ContactLaw, R: RollingLaw>(&mut self, law: &C, roll: &R) {
        let t0 = std::time::Instant::now();
        body_forces(&mut self.particles, &self.gravity, self.external_force);
        let t1 = std::time::Instant::now();
        pair_contacts(
            &mut self.nbr,
            &mut self.particles,
            &self.materials,
            &self.domain,
            law,
            roll,
            self.dt,
        );
        let t2 = std::time::Instant::now();
        if !self.walls.is_empty() {
            wall_contacts(
                &mut self.particles,
                &self.wall_near,
                &self.walls,
                &self.materials,
                law,
                roll,
                self.dt,
            );
        }
        let t3 = std::time::Instant::now();
        self.timers.add("body", t1 - t0);
        self.timers.add("contacts", t2 - t1);
        self.timers.add("walls", t3 - t2);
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

/// v += dt/2 F/m, w += dt/2 T/I, then x += dt v. Chunks in parallel, plain loops inside.
fn half_kick_drift(p: &mut Particles, dt: f64, drag_ids: Option<(PropertyId, PropertyId)>) {
    let h = 0.5 * dt;
    let drag: Drag = drag_ids.map(|(b, u)| (p.props.scalar(b), p.props.vector(u)));
    p.x.par_chunks_mut(CHUNK)
        .zip(p.v.par_chunks_mut(CHUNK))
        .zip(p.w.par_chunks_mut(CHUNK))
        .zip(p.f.par_chunks(CHUNK))
        .zip(p.t.par_chunks(CHUNK))
        .zip(p.inv_mass.par_chunks(CHUNK))
        .zip(p.inv_inertia.par_chunks(CHUNK))
        .enumerate()
        .for_each(|(c, ((((((x, v), w), f), t), im), ii))| {
            for k in 0..x.len() {
                kick(&mut v[k], &f[k], im[k], h, drag, c * CHUNK + k);
                w[k] += t[k] * (h * ii[k]);
                x[k] += v[k] * dt;
            }
        });
}

/// v += dt/2 F/m, w += dt/2 T/I.
fn half_kick(p: &mut Particles, dt: f64, drag_ids: Option<(PropertyId, PropertyId)>) {
    let h = 0.5 * dt;
    let drag: Drag = drag_ids.map(|(b, u)| (p.props.scalar(b), p.props.vector(u)));
    p.v.par_chunks_mut(CHUNK)
        .zip(p.w.par_chunks_mut(CHUNK))
        .zip(p.f.par_chunks(CHUNK))
        .zip(p.t.par_chunks(CHUNK))
        .zip(p.inv_mass.par_chunks(CHUNK))
        .zip(p.inv_inertia.par_chunks(CHUNK))
        .enumerate()
        .for_each(|(c, (((((v, w), f), t), im), ii))| {
            for k in 0..v.len() {
                kick(&mut v[k], &f[k], im[k], h, drag, c * CHUNK + k);
                w[k] += t[k] * (h * ii[k]);
            }
        });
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

/// Body forces: f = m g (+ the external force), t = 0, before the contacts add theirs.
fn body_forces(p: &mut Particles, g: &V3, ext: Option<PropertyId>) {
    let ext: Option<&[V3]> = ext.map(|id| p.props.vector(id));
    let mass = &p.mass;
    p.f.par_iter_mut()
        .zip(p.t.par_iter_mut())
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, (f, t))| {
            *f = g * mass[i];
            if let Some(e) = ext {
                *f += e[i];
            }
            *t = V3::zeros();
        });
}

/// Every listed pair, slab by slab: its springs updated, its force added to both members at
/// once (Newton's third law). Slabs of one colour run in parallel: each writes only its own
/// particles and those of the next slab, which no other slab of that colour touches. The order
/// of the additions to any particle is fixed by the slabs, not by the threads, so any number
/// of threads gives the same bits.
fn pair_contacts<C: ContactLaw, R: RollingLaw>(
    nbr: &mut NeighbourList,
    p: &mut Particles,
    mats: &MaterialTable,
    dom: &Domain,
    law: &C,
    roll: &R,
    dt: f64,
) {
    let n = p.len();
    if nbr.slab_start.last().copied() != Some(n as u32) {
        // no list for these particles (none yet): nothing touches
        return;
    }
    let kin = Kinematics {
        x: &p.x,
        v: &p.v,
        w: &p.w,
        radius: &p.radius,
        mass: &p.mass,
        material: &p.material,
    };
    let first = &nbr.first;
    let pairs = &nbr.pairs;
    let slabs = &nbr.slab_start;
    let n_slabs = slabs.len() - 1;
    let colours: Vec<usize> = (0..n_slabs).map(|s| nbr.slab_colour(s)).collect();
    // the per-pair arrays cut into one slice per slab
    let mut jobs = Vec::with_capacity(n_slabs);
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
        jobs.push((s, sh, rl));
    }
    let ft = ForceTorque(p.f.as_mut_ptr(), p.t.as_mut_ptr(), n);
    for colour in 0..3 {
        jobs.par_iter_mut()
            .filter(|job| colours[job.0] == colour)
            .for_each(|(s, sh, rl)| {
                let (a, b) = (slabs[*s] as usize, slabs[*s + 1] as usize);
                let base = first[a] as usize;
                let mut scratch = V3::zeros();
                for i in a..b {
                    let mut fi = V3::zeros();
                    let mut ti = V3::zeros();
                    for k in first[i] as usize..first[i + 1] as usize {
                        let kk = k - base;
                        let j = pairs[k][1] as usize;
                        match pair_geometry(&kin, dom, i, j) {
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
                                let pm =
                                    mats.pair(kin.material[i] as usize, kin.material[j] as usize);
                                // rotate the shear spring into the current tangent plane
                                rotate_into_plane(&mut sh[kk], &c.n);
                                let r = if R::HISTORY {
                                    &mut rl[kk]
                                } else {
                                    &mut scratch
                                };
                                let pf =
                                    pair_force(law, roll, pm, &c, arm_i, arm_j, &mut sh[kk], r, dt);
                                fi += pf.f;
                                ti += pf.t_i;
                                ft.add(j, -pf.f, pf.t_j);
                            }
                        }
                    }
                    ft.add(i, fi, ti);
                }
            });
    }
}

/// The force and torque arrays shared by the slabs of one colour in the contact loop.
#[derive(Clone, Copy)]
struct ForceTorque(*mut V3, *mut V3, usize);
// Safety: see `add`.
unsafe impl Send for ForceTorque {}
unsafe impl Sync for ForceTorque {}

impl ForceTorque {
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

/// Every particle against the walls it may touch (`near`: a bit per wall), forces added
/// directly (one writer per particle).
fn wall_contacts<C: ContactLaw, R: RollingLaw>(
    p: &mut Particles,
    near: &[u32],
    walls: &[Wall],
    mats: &MaterialTable,
    law: &C,
    roll: &R,
    dt: f64,
) {
    let nw = walls.len();
    let x = &p.x;
    let v = &p.v;
    let w = &p.w;
    let rad = &p.radius;
    let mass = &p.mass;
    let mat = &p.material;
    let one = |i: usize, f: &mut V3, t: &mut V3, shears: &mut [V3], rolls: &mut [V3]| {
        let mask = near[i];
        if mask == 0 {
            return;
        }
        for (k, wall) in walls.iter().enumerate() {
            if k < 32 && mask & (1 << k) == 0 {
                continue;
            }
            match wall_geometry(wall, &x[i], &v[i], &w[i], rad[i], mass[i]) {
                None => {
                    shears[k] = V3::zeros();
                    if R::HISTORY {
                        rolls[k] = V3::zeros();
                    }
                }
                Some((c, arm)) => {
                    let pm = mats.pair(mat[i] as usize, wall.material as usize);
                    rotate_into_plane(&mut shears[k], &c.n);
                    let mut scratch = V3::zeros();
                    let rl = if R::HISTORY {
                        &mut rolls[k]
                    } else {
                        &mut scratch
                    };
                    let pf = pair_force(law, roll, pm, &c, arm, 0.0, &mut shears[k], rl, dt);
                    *f += pf.f;
                    *t += pf.t_i;
                }
            }
        }
    };
    if R::HISTORY && p.wall_roll_on {
        (&mut p.f, &mut p.t)
            .into_par_iter()
            .zip(p.wall_shear.par_chunks_mut(nw))
            .zip(p.wall_roll.par_chunks_mut(nw))
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, (((f, t), shears), rolls))| one(i, f, t, shears, rolls));
    } else {
        (&mut p.f, &mut p.t)
            .into_par_iter()
            .zip(p.wall_shear.par_chunks_mut(nw))
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, ((f, t), shears))| one(i, f, t, shears, &mut []));
    }
}
