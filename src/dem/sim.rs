//! One DEM run: its state (particles, walls, neighbour and wall-contact lists, models) and how
//! it is built from DEM-side parts (`Setup`). The time step itself, stage by stage, is in
//! `step.rs`; the force evaluation in `forces/`; the Verlet kicks in `integration.rs`.
//!
//! May import: the rest of `dem`; never `coupling` or the case schema (`case`).

use crate::dem::guards::{GuardSpec, Guards, STEP_FRACTION};
use crate::dem::insertion::{Inserter, Template};
use crate::dem::integration::ImplicitDrag;
use crate::dem::materials::MaterialTable;
use crate::dem::neighbours::{Domain, NeighbourList};
use crate::dem::particles::{Particles, Prop, V3};
use crate::dem::timestep::StepLimits;
use crate::dem::walls::mesh::loads::{MeshLoadSpec, MeshLoads};
use crate::dem::walls::{Wall, WallContacts};
use crate::timers::StageTimers;
use anyhow::{Context, Result};
use std::sync::Arc;

pub use crate::dem::forces::{pair_geometry, wall_geometry, Kinematics};

pub use crate::dem::contact::{ContactModel, RollingModel};

/// Runs `body` with `c` and `r` bound to the configured contact and rolling laws (by
/// reference): the one place the models are matched, outside the hot loops (generated from
/// the registration lists: `contact_laws!`, `rolling_laws!`).
macro_rules! with_models {
    ($contact:expr, $rolling:expr, |$c:ident, $r:ident| $body:expr) => {
        $crate::dem::contact::with_contact_law!($contact, |$c| {
            $crate::dem::contact::with_rolling_law!($rolling, |$r| $body)
        })
    };
}
pub(crate) use with_models;

/// Forces from an external provider (the fluid in coupled runs), as registered per-particle
/// columns the provider writes between calls of `advance` and the DEM reads every step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalForces {
    /// Added to every particle's force each step [N].
    pub force: Prop<V3>,
    /// Added to every particle's torque each step [N m], if the provider has one (resolved
    /// coupling: the fluid's torque on each sphere).
    pub torque: Option<Prop<V3>>,
    /// Drag beta (u_f - v) integrated exactly in every half kick, if the provider has one.
    pub implicit_drag: Option<ImplicitDrag>,
}

/// Everything a run is built from, in DEM terms (the case schema builds it from the input).
pub struct Setup {
    pub dt: f64,
    pub end_time: f64,
    pub gravity: V3,
    pub domain: Domain,
    pub materials: MaterialTable,
    pub walls: Vec<Wall>,
    pub templates: Vec<Template>,
    pub inserters: Vec<Inserter>,
    pub contact: ContactModel,
    pub rolling: RollingModel,
    /// Verlet skin as a fraction of the largest particle diameter.
    pub skin: f64,
    pub limits: StepLimits,
    /// Worker threads (None: as many as the process may use).
    pub threads: Option<usize>,
    /// The run-time guards' limits.
    pub guards: GuardSpec,
    /// Named openings particles leave through (`openings.rs`).
    pub openings: Vec<crate::dem::openings::Opening>,
}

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
    /// The candidate particle-wall element contacts with their springs.
    pub wall_contacts: WallContacts,
    pub contact: ContactModel,
    pub rolling: RollingModel,
    pub step: u64,
    pub time: f64,
    /// Particles removed for leaving the domain.
    pub removed: u64,
    pub limits: StepLimits,
    pub timers: StageTimers,
    /// The external force provider's columns, once one is registered (`set_external_forces`).
    pub external: Option<ExternalForces>,
    /// Time of the last `take_drag_impulse` (or of `set_external_forces`).
    drag_since: f64,
    /// Force of the particles on each wall summed over the steps since `take_wall_loads`
    /// (what a load cell under the wall reads), and the number of steps.
    pub(crate) wall_load_sum: Vec<V3>,
    pub(crate) wall_load_steps: u64,
    /// The contacts with mesh walls of the last step, one per particle-mesh contact (empty
    /// without mesh walls): what the per-triangle loads and wear consume.
    pub mesh_hits: Vec<crate::dem::walls::mesh::hits::MeshHit>,
    /// Every insertion has finished (derived from the inserters, not saved).
    pub(crate) inserted_all: bool,
    /// Per-triangle loads and wear of the mesh walls (`walls/mesh/loads.rs`): only with a mesh
    /// wall and a wear coefficient.
    pub mesh_loads: Option<MeshLoads>,
    /// The run-time guards (`guards.rs`) and what they counted.
    pub guards: Guards,
    /// Templates that turn off pair contacts, deposit or couple one way, and the dust
    /// accounting (`dust.rs`); None when every template is the default.
    pub dust: Option<crate::dem::dust::Dust>,
    /// Named openings, what left through them and the dust's last checked positions.
    pub openings: crate::dem::openings::Openings,
    /// Drift since the last build that triggers the next one [m]: half the skin, or less
    /// when the step-length guard's limit (`STEP_FRACTION` of the smallest radius) is shorter.
    pub(crate) rebuild_distance: f64,
    pool: Option<Arc<rayon::ThreadPool>>,
    /// A smaller pool for steps during which a partner process holds some of the cores
    /// (`advance_on_few`), made when first asked for: (its threads, the pool).
    pool_few: Option<(usize, Arc<rayon::ThreadPool>)>,
}

impl Simulation {
    /// Builds a run; with `fresh` the t = 0 insertions, first neighbour list and forces are
    /// done, without it nothing is inserted and no forces computed (the state comes from a
    /// restart file next, or `start` follows).
    pub fn build(setup: Setup, fresh: bool) -> Result<Simulation> {
        let Setup {
            dt,
            end_time,
            gravity,
            domain,
            materials,
            mut walls,
            templates,
            inserters,
            contact,
            rolling,
            skin,
            limits,
            threads,
            guards,
            openings,
        } = setup;
        let n_walls = walls.len();
        let rmax = templates.iter().map(|t| t.max_radius()).fold(0.0, f64::max);
        // contact-free particles (dust that deposits) need no step shorter than their radius
        let rmin = templates
            .iter()
            .filter(|t| !t.behaviour.contact_free())
            .map(|t| t.min_radius())
            .fold(f64::INFINITY, f64::min);
        // where particles start (the regions' centres): a closed mesh wall around them closes
        // the domain
        let inside = crate::dem::insertion::region_centres(&inserters);
        let guards = Guards::new(&guards, &domain, &walls, &inside);
        let skin_abs = skin * 2.0 * rmax.max(1e-300);
        let rebuild_distance = (0.5 * skin_abs).min(STEP_FRACTION * rmin);
        // mesh walls' grids must hold every triangle within reach of the largest particle
        for w in &mut walls {
            if let crate::dem::walls::Shape::Mesh(m) = &mut w.shape {
                m.wall.ensure_reach(rmax + skin_abs);
            }
        }
        // Always an own pool (default size: rayon's, i.e. the CPUs this process may use), so the
        // time loop runs on one of its workers: a loop on a thread outside the pool would sleep
        // and be woken at every parallel step, and so would the workers between them.
        let pool = Some(Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .build()
                .context("cannot start the worker threads")?,
        ));
        // per-triangle loads and wear: only with a mesh wall and a wear coefficient
        let mesh_loads = {
            let specs: Vec<MeshLoadSpec> = (walls.iter().enumerate())
                .filter_map(|(k, w)| {
                    w.mesh().map(|m| MeshLoadSpec {
                        wall: k as u32,
                        name: &w.name,
                        material: w.material as usize,
                        areas: &m.wall.mesh.areas,
                    })
                })
                .collect();
            let mut pm: Vec<usize> = templates.iter().map(|t| t.material as usize).collect();
            pm.sort_unstable();
            pm.dedup();
            MeshLoads::new(n_walls, &specs, &materials, &pm)?
        };
        let mut sim = Simulation {
            dt,
            end_time,
            gravity,
            domain,
            particles: Particles::default(),
            materials,
            walls,
            templates,
            inserters,
            nbr: NeighbourList::new(skin_abs, rolling.has_history()),
            wall_contacts: WallContacts::new(rolling.has_history()),
            contact,
            rolling,
            step: 0,
            time: 0.0,
            removed: 0,
            limits,
            timers: StageTimers::new(),
            external: None,
            drag_since: 0.0,
            wall_load_sum: vec![V3::zeros(); n_walls],
            wall_load_steps: 0,
            mesh_hits: Vec::new(),
            inserted_all: false,
            guards,
            dust: None,
            openings: crate::dem::openings::Openings::default(),
            mesh_loads,
            rebuild_distance,
            pool,
            pool_few: None,
        };
        let behaviours = sim.templates.iter().map(|t| t.behaviour).collect();
        let names = openings.iter().map(|o| o.name.clone()).collect();
        sim.dust = crate::dem::dust::Dust::new(&mut sim.particles, behaviours, n_walls, names);
        sim.openings = crate::dem::openings::Openings::new(openings);
        if fresh {
            sim.start()?;
        }
        Ok(sim)
    }

    /// Starts a fresh run built with `build(setup, false)`: the t = 0 insertions, the first
    /// neighbour list and forces.
    pub fn start(&mut self) -> Result<()> {
        self.insert_due()?;
        // the first build checks the start's overlaps, whatever placed the particles
        self.guards.overlaps_from = Some(0);
        self.in_pool(|s| s.refresh_forces())
    }

    /// Worker threads of this run's pool.
    pub fn threads(&self) -> usize {
        self.pool
            .as_ref()
            .map_or_else(rayon::current_num_threads, |p| p.current_num_threads())
    }

    /// Advances `n` steps on `few` of the worker threads (all if `few` is 0 or not fewer): for
    /// the steps during which a partner process (OpenFOAM solving its interval) holds the other
    /// cores, where more workers would take turns with it and every barrier of the step would
    /// wait for the one descheduled. The result is the same as `advance(n)`: the force and
    /// integration loops do not depend on the number of threads.
    pub fn advance_on_few(&mut self, n: u64, few: usize) -> Result<()> {
        if n == 0 || few == 0 || few >= self.threads() {
            return self.advance(n);
        }
        if self.pool_few.as_ref().map(|p| p.0) != Some(few) {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(few)
                .build()
                .context("cannot start the worker threads")?;
            self.pool_few = Some((few, Arc::new(pool)));
        }
        let all = self.pool.clone();
        self.pool = self.pool_few.as_ref().map(|p| p.1.clone());
        let r = self.advance(n);
        self.pool = all;
        r
    }

    /// Runs `f` inside this run's thread pool (or rayon's global one).
    pub(crate) fn in_pool<T: Send>(&mut self, f: impl FnOnce(&mut Self) -> T + Send) -> T {
        match self.pool.clone() {
            Some(p) => p.install(|| f(self)),
            None => f(self),
        }
    }

    /// Registers an external force provider's columns: from the next step on, `force` is
    /// added to every particle's force and the drag (if any) integrated in the kicks.
    pub fn set_external_forces(&mut self, ext: ExternalForces) {
        self.external = Some(ext);
        self.drag_since = self.time;
        // the impulse sums start now (a restart file may hold an interval's partial sums)
        if let Some(d) = ext.implicit_drag {
            self.particles
                .props
                .get_mut(d.impulse)
                .iter_mut()
                .for_each(|j| *j = V3::zeros());
        }
    }

    /// The drag impulse of every particle [N s] summed since the last call (or since
    /// `set_external_forces`), and the time span it covers [s]; restarts the sums. None
    /// without implicit drag.
    pub fn take_drag_impulse(&mut self) -> Option<(Vec<V3>, f64)> {
        let d = self.external?.implicit_drag?;
        let col = self.particles.props.get_mut(d.impulse);
        let taken = col.to_vec();
        col.iter_mut().for_each(|j| *j = V3::zeros());
        let span = self.time - self.drag_since;
        self.drag_since = self.time;
        Some((taken, span))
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

    /// Wraps every position into the box along the periodic axes, as a neighbour build does,
    /// between builds: for a caller that needs positions inside the domain (the coupling
    /// locates particles in the fluid mesh every exchange; between builds a particle may sit
    /// beyond a periodic face). The position at the last build moves with it, so the skin
    /// check (and so when the next build comes) is unchanged; pairs use the minimum image.
    pub fn wrap_into_domain(&mut self) {
        if !self.domain.periodic.iter().any(|p| *p) {
            return;
        }
        let dom = self.domain;
        let have_x0 = self.nbr.x0.len() == self.particles.len();
        for i in 0..self.particles.len() {
            let x = &mut self.particles.x[i];
            let outside =
                (0..3).any(|k| dom.periodic[k] && !(x[k] >= dom.min[k] && x[k] < dom.max[k]));
            if outside {
                let before = *x;
                dom.wrap(x);
                if have_x0 {
                    let shift = *x - before;
                    self.nbr.x0[i] += shift;
                }
            }
        }
    }

    /// Steps left to reach `end_time`.
    pub fn steps_to_end(&self) -> u64 {
        ((self.end_time - self.time) / self.dt).round().max(0.0) as u64
    }

    /// Reorders the particles by a permutation (new particle k is particle `order[k]`) with
    /// everything attached to them (registered columns, pair and wall-contact histories), then
    /// rebuilds the neighbour list (which sorts them by cell again). What a migration or a
    /// load balancer does; the histories follow their contacts by key.
    pub fn reorder(&mut self, order: &[u32]) -> Result<()> {
        self.nbr.renumber(order);
        self.particles.permute(order);
        self.wall_contacts.permute(order);
        self.in_pool(|s| s.rebuild())
    }

    /// The names of the per-particle and per-contact arrays this run has allocated: the core
    /// columns, the registered ones, and the contact histories its models need.
    pub fn allocated_arrays(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .particles
            .core_columns()
            .iter()
            .map(|c| c.name.to_string())
            .collect();
        names.extend(
            self.particles
                .props
                .columns()
                .iter()
                .map(|c| c.name.clone()),
        );
        names.push("pair_shear".into());
        if self.nbr.roll_on || self.nbr.roll.capacity() > 0 {
            names.push("pair_roll".into());
        }
        if !self.walls.is_empty() || self.wall_contacts.shear.capacity() > 0 {
            names.push("wall_contact_shear".into());
        }
        if self.wall_contacts.roll_on || self.wall_contacts.roll.capacity() > 0 {
            names.push("wall_contact_roll".into());
        }
        names
    }
}
