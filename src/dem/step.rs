//! The DEM time step as the algorithm, stage by stage (`Simulation::step_once`):
//!
//! 1. walls move (prescribed translation over dt; mesh walls to their motion's pose at the
//!    new time);
//! 2. insertion (particles due by now);
//! 3. neighbours (rebuilt when a particle moved more than skin/2, a moving mesh wall may have
//!    moved as far, or particles were added; the wall-contact list is relisted with it);
//! 4. forces: body (gravity), walls, pairs and external providers (the fluid);
//! 5. integration: the closing half kick of this step and the opening half kick and drift of
//!    the next (velocity Verlet, `integration.rs`).
//!
//! Stages 4 and 5 run fused in one pass of the thread team (`forces/`, `team.rs`): the
//! particles are visited once per step. The stage timers carry the stage names.

use crate::dem::contact::{ContactLaw, RollingLaw};
use crate::dem::forces::{all_forces, After, ForceEnv};
use crate::dem::guards::{self, Stop};
use crate::dem::integration::kick_drift;
use crate::dem::sim::{with_models, Simulation};
use anyhow::Result;
use std::time::Instant;

/// Stage timer names, in the order of the step.
pub const WALLS_MOVE: &str = "walls move";
pub const INSERTION: &str = "insertion";
pub const NEIGHBOURS: &str = "neighbours";
pub const FORCES_BODY_WALLS: &str = "forces: body+walls+external";
pub const FORCES_PAIRS: &str = "forces: pair contacts";
pub const INTEGRATION: &str = "integration";

impl Simulation {
    /// Advances `n` steps. The models are matched here, once; the loop below is monomorphic.
    pub fn advance(&mut self, n: u64) -> Result<()> {
        let (c, r) = (self.contact, self.rolling);
        self.in_pool(|s| with_models!(c, r, |c, r| s.advance_with(c, r, n)))
    }

    /// Rebuilds the neighbour list and recomputes all forces at the current state (after a
    /// restart or a change of state from outside).
    pub fn refresh_forces(&mut self) -> Result<()> {
        let t0 = Instant::now();
        self.rebuild()?;
        self.timers.add(NEIGHBOURS, t0.elapsed());
        let (c, r) = (self.contact, self.rolling);
        let _moved = with_models!(c, r, |c, r| self.forces(c, r, After::Nothing));
        Ok(())
    }

    fn advance_with<C: ContactLaw, R: RollingLaw>(
        &mut self,
        law: &C,
        roll: &R,
        n: u64,
    ) -> Result<()> {
        if n == 0 {
            return Ok(());
        }
        // The opening half kick and drift of the first step; every later one rides with the
        // force evaluation of the step before (the same operations in the same order as two
        // passes); the last step of a call only closes, so the state between calls is complete.
        let (dt, lim2) = (self.dt, self.rebuild_distance * self.rebuild_distance);
        let drag = self.external.and_then(|e| e.implicit_drag);
        let mut moved = self.timers.time(INTEGRATION, || {
            kick_drift(&mut self.particles, dt, drag, &self.nbr.x0, lim2)
        });
        for s in 0..n {
            moved = self.step_once(law, roll, moved, s + 1 == n)?;
        }
        // the state handed out is finite (a last step's kick is seen by no build)
        match guards::first_non_finite(&self.particles) {
            Some(i) => Err(self.stop(guards::non_finite_message(&self.particles, &self.nbr, i))),
            None => Ok(()),
        }
    }

    /// A guard's stop at the current step.
    pub(crate) fn stop(&self, reason: String) -> anyhow::Error {
        Stop {
            step: self.step,
            time: self.time,
            reason,
        }
        .into()
    }

    /// One time step, stage by stage; `moved`: the last drift took some particle more than
    /// half the skin from its position at the last build. Returns the same for this step's
    /// drift (false on the `last` step of a call, which does not drift).
    fn step_once<C: ContactLaw, R: RollingLaw>(
        &mut self,
        law: &C,
        roll: &R,
        moved: bool,
        last: bool,
    ) -> Result<bool> {
        self.walls_move();
        let inserted = self.insertion()?;
        let meshes_moved = self.meshes_moved();
        // dust that touched a wall in the last drift deposits, dust that crossed an opening
        // leaves: both are taken out of the dust block now, without a build (dust.rs)
        let gone = match self.dust.as_mut() {
            Some(d) => {
                d.deposit(&self.particles, &self.wall_contacts, &self.walls)
                    + d.cross_openings(&self.particles, &mut self.openings)
            }
            None => 0,
        };
        if self.neighbours(inserted > 0 || moved || meshes_moved, gone > 0)? {
            // a build lists new wall elements: dust touching one deposits before any force
            // (a 10 um grain under a contact force of one step flies off at km/s)
            let again = match self.dust.as_mut() {
                Some(d) => d.deposit(&self.particles, &self.wall_contacts, &self.walls),
                None => 0,
            };
            if again > 0 {
                self.neighbours(false, true)?;
            }
        }
        let lim2 = self.rebuild_distance * self.rebuild_distance;
        let then = if last {
            After::HalfKick
        } else {
            After::KickDrift { lim2 }
        };
        // forces (body, walls, pairs, external providers), then integration, in one pass
        let moved = self.forces(law, roll, then);
        self.wall_load_steps += 1;
        // the step's mesh contacts into the per-triangle loads and wear (walls/mesh/loads.rs)
        if let Some(l) = self.mesh_loads.as_mut() {
            l.feed(&self.mesh_hits, self.dt);
        }
        Ok(moved)
    }

    /// Stage 1: the clock advances, the walls move.
    fn walls_move(&mut self) {
        let t0 = Instant::now();
        for w in &mut self.walls {
            w.advance(self.dt);
        }
        self.step += 1;
        self.time = self.step as f64 * self.dt;
        for w in &mut self.walls {
            w.set_time(self.time);
        }
        self.timers.add(WALLS_MOVE, t0.elapsed());
    }

    /// True when a mesh wall whose geometry moves may have moved a vertex more than the
    /// rebuild distance since the last neighbour build (its candidates may be stale).
    fn meshes_moved(&self) -> bool {
        self.walls
            .iter()
            .filter_map(|w| w.mesh())
            .any(|m| m.moved_since_build() > self.rebuild_distance)
    }

    /// Stage 2: the insertions due by now; returns the number of particles inserted.
    fn insertion(&mut self) -> Result<usize> {
        let t0 = Instant::now();
        let n = self.insert_due();
        self.timers.add(INSERTION, t0.elapsed());
        n
    }

    /// Stage 3: the neighbour and wall-contact lists, rebuilt when `due` (or never built);
    /// otherwise, when some dust is `gone`, that dust is taken out of the lists in place.
    /// Returns whether it built.
    fn neighbours(&mut self, due: bool, gone: bool) -> Result<bool> {
        let t0 = Instant::now();
        let mut build = due || self.nbr.builds == 0;
        if !build && gone {
            if let Some(d) = self.dust.as_mut() {
                let removed = crate::dem::dust::remove_unpaired(
                    &mut self.particles,
                    &mut self.nbr,
                    &mut self.wall_contacts,
                    &mut self.openings.prev,
                    &d.gone,
                );
                if removed {
                    d.gone.clear();
                }
                // (a marked particle outside the block, never expected: a build removes it)
                build = !removed;
            }
        }
        if build {
            self.rebuild()?;
        }
        self.timers.add(NEIGHBOURS, t0.elapsed());
        Ok(build)
    }

    pub(crate) fn insert_due(&mut self) -> Result<usize> {
        if self.inserted_all {
            return Ok(0);
        }
        let mut n = 0;
        let first_new = self.particles.next_id;
        for (k, ins) in self.inserters.iter_mut().enumerate() {
            let before = self.particles.len();
            n += ins.insert_due(
                k,
                self.time,
                self.dt,
                &mut self.particles,
                &self.templates,
                &self.walls,
                &self.domain,
            )?;
            if let Some(d) = self.dust.as_mut() {
                d.inserted(&mut self.particles, before, ins.template);
            }
        }
        // a bed built from many insertions should not pay for them every step after
        self.inserted_all = self.inserters.iter().all(|ins| ins.done);
        if n > 0 {
            let from = first_new.min(self.guards.overlaps_from.unwrap_or(u64::MAX));
            self.guards.overlaps_from = Some(from);
        }
        Ok(n)
    }

    /// The neighbour build (sorting the particles by cell), then the wall-contact list at the
    /// same positions, its springs carried by (particle, element).
    pub(crate) fn rebuild(&mut self) -> Result<()> {
        // the guards' pass before the build removes what left (and anything non-finite)
        let exempt = self.dust.as_ref().map(|d| d.contact_free(&self.particles));
        let scan = guards::scan(
            &self.particles,
            &self.domain,
            self.dt,
            exempt.as_deref().unwrap_or(&[]),
        );
        if let Some(i) = scan.non_finite {
            return Err(self.stop(guards::non_finite_message(&self.particles, &self.nbr, i)));
        }
        if let Some((i, ratio)) = scan.too_fast {
            return Err(self.stop(guards::too_fast_message(&self.particles, i, ratio, self.dt)));
        }
        // before the build replaces x0 and the candidate triangles: the paths since the last
        if let Some((i, w, t)) = guards::through_mesh(
            &self.particles,
            &self.nbr.x0,
            &self.wall_contacts,
            &self.walls,
        ) {
            let x0 = self.nbr.x0[i];
            let msg = guards::through_mesh_message(&self.particles, &self.walls, &x0, i, w, t);
            return Err(self.stop(msg));
        }
        let (mut gone, no_pairs) = match self.dust.as_mut() {
            Some(d) => {
                d.count_leaving(&self.particles, &self.domain);
                (std::mem::take(&mut d.gone), d.no_pairs(&self.particles))
            }
            None => (Vec::new(), Vec::new()),
        };
        // the others crossing an opening since the last build leave through it (openings.rs)
        self.cross_openings_at_build(&mut gone, &no_pairs);
        let mut leaving = scan.leaving;
        for i in (0..gone.len()).filter(|&i| gone[i]) {
            // counted where they went (a wall, an opening), not as lost through a face
            if let Some(f) = guards::face_left(&self.domain, &self.particles.x[i]) {
                leaving[f] -= 1;
            }
        }
        let n_gone = gone.iter().filter(|g| **g).count();
        let (removed, order) =
            self.nbr
                .build(&mut self.particles, &self.domain, &gone, &no_pairs)?;
        // the deposited are not lost
        let removed = removed - n_gone;
        self.removed += removed as u64;
        if !self.openings.is_empty() && self.dust.is_some() {
            self.openings.prev = self.particles.x.clone();
        }
        for (l, n) in self.guards.lost_by_face.iter_mut().zip(leaving) {
            *l += n;
        }
        if removed > 0 {
            self.check_lost()?;
        }
        // a mesh's grid must reach every triangle a particle may touch: particles placed by
        // hand (or a changed template) may be larger than the templates it was built for
        if self.walls.iter().any(|w| w.mesh().is_some()) {
            let rmax = self.particles.radius.iter().copied().fold(0.0, f64::max);
            let reach = rmax + self.nbr.skin;
            for w in &mut self.walls {
                if let crate::dem::walls::Shape::Mesh(m) = &mut w.shape {
                    m.wall.ensure_reach(reach);
                }
            }
        }
        self.wall_contacts.rebuild(
            Some(&order),
            &self.nbr.x0,
            &self.particles.radius,
            &self.walls,
            self.nbr.skin,
        );
        for w in &mut self.walls {
            if let crate::dem::walls::Shape::Mesh(m) = &mut w.shape {
                m.mark_built();
            }
        }
        if let Some((i, w, o)) =
            guards::through_wall(&self.particles, &self.wall_contacts, &self.walls)
        {
            let msg = guards::through_wall_message(&self.particles, &self.walls, i, w, o);
            return Err(self.stop(msg));
        }
        if let Some(from) = self.guards.overlaps_from.take() {
            let lim = self.guards.accepted_overlap;
            let deep = guards::deep_overlaps(&self.particles, &self.nbr, &self.domain, lim, from);
            if !deep.is_empty() {
                return Err(self.stop(guards::overlap_message(&self.particles, &deep, lim)));
            }
        }
        Ok(())
    }

    /// Marks in `gone` the particles with pairs (not `no_pairs`) whose straight path from
    /// their position at the last build crosses an opening, and counts them on it.
    fn cross_openings_at_build(&mut self, gone: &mut Vec<bool>, no_pairs: &[bool]) {
        if self.openings.is_empty() {
            return;
        }
        let p = &self.particles;
        let n0 = self.nbr.x0.len().min(p.len());
        for i in 0..n0 {
            if no_pairs.get(i).copied().unwrap_or(false) || gone.get(i).copied().unwrap_or(false) {
                continue;
            }
            if let Some(k) = self.openings.first_crossed(&self.nbr.x0[i], &p.x[i]) {
                if gone.len() != p.len() {
                    gone.resize(p.len(), false);
                }
                gone[i] = true;
                self.openings.left[k] += 1;
                self.openings.left_mass[k] += p.mass[i];
            }
        }
    }

    /// The lost-particle guard: more left than the case allows.
    fn check_lost(&self) -> Result<()> {
        let Some(frac) = self.guards.lost_fraction else {
            return Ok(());
        };
        let total = self.particles.len() as u64 + self.removed;
        if (self.removed as f64) <= frac * total as f64 {
            return Ok(());
        }
        let why = if self.guards.closed {
            "the domain is closed (every face a wall): particles passed through the walls; reduce dt or the speeds (see the time-step warnings), or allow a fraction with `guards.lost_fraction`"
        } else {
            "more than `guards.lost_fraction` allows"
        };
        Err(self.stop(format!(
            "{} of {total} particles have left the domain ({}), allowed fraction {frac}: {why}",
            self.removed,
            self.guards.lost_where()
        )))
    }

    /// Stages 4 and 5: body, external, wall and pair forces at the current state, then what
    /// `then` says; returns whether the drift (if any) moved some particle more than half the
    /// skin since the last neighbour build.
    fn forces<C: ContactLaw, R: RollingLaw>(&mut self, law: &C, roll: &R, then: After) -> bool {
        let env = ForceEnv {
            gravity: self.gravity,
            external: self.external.map(|e| e.force),
            external_torque: self.external.and_then(|e| e.torque),
            walls: &self.walls,
            mats: &self.materials,
            dom: &self.domain,
            dt: self.dt,
            drag: self.external.and_then(|e| e.implicit_drag),
        };
        let t = all_forces(
            &mut self.nbr,
            &mut self.wall_contacts,
            &mut self.particles,
            &env,
            law,
            roll,
            then,
        );
        if !matches!(then, After::Nothing) {
            for (s, f) in self.wall_load_sum.iter_mut().zip(&t.wall_load) {
                *s += f;
            }
        }
        self.mesh_hits = t.mesh_hits;
        self.timers.add(FORCES_BODY_WALLS, t.body_walls);
        self.timers.add(FORCES_PAIRS, t.contacts);
        self.timers.add(INTEGRATION, t.integration);
        t.moved
    }
}
