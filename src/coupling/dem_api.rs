//! Every call the coupled run makes into the DEM's internals, in one place: the per-particle
//! properties the coupling registers (they follow the neighbour build's reorders), the
//! external force and the exact per-step drag, and the DEM's advance. When the DEM's API changes
//! only this file changes.
//!
//! May import `dem`; the rest of `coupling` reaches the DEM only through here.

use crate::coupling::forces::ParticleForces;
use crate::dem::particles::{PropertyId, V3};
use crate::dem::sim::Simulation;
use anyhow::Result;

/// Handles of the per-particle properties the coupling keeps on the DEM's particles.
#[derive(Debug, Clone, Copy)]
pub struct CouplingProps {
    /// Total fluid force on the particle [N] (monitor, VTK).
    pub fluid_force: PropertyId,
    /// Fluid cell of the particle, -1 outside (the locator's start for the next walk).
    pub cell: PropertyId,
    /// Drag coefficient beta [kg/s], integrated exactly in each DEM half kick.
    pub beta: PropertyId,
    /// Fluid velocity at the particle [m/s], the drag's target.
    pub fluid_velocity: PropertyId,
    /// The non-drag fluid force [N], added every DEM step.
    pub other_force: PropertyId,
    /// Slip u_f - u_p at the previous exchange (virtual mass only; NaN: no history yet).
    pub slip_history: Option<PropertyId>,
}

/// The particle state the coupling reads, flat arrays in the DEM's current order.
#[derive(Debug, Clone, Copy)]
pub struct ParticleView<'a> {
    /// Centres [m].
    pub x: &'a [V3],
    /// Velocities [m/s].
    pub v: &'a [V3],
    /// Radii [m].
    pub radius: &'a [f64],
}

/// The particles' positions, velocities and radii.
pub fn view(sim: &Simulation) -> ParticleView<'_> {
    let p = &sim.particles;
    ParticleView {
        x: &p.x,
        v: &p.v,
        radius: &p.radius,
    }
}

/// Registers the coupling's per-particle properties and hands the DEM the external force and
/// the implicit drag. `slip_history`: whether a model needs the previous slip (virtual mass).
pub fn register(sim: &mut Simulation, slip_history: bool) -> CouplingProps {
    let n = sim.particles.len();
    let props = &mut sim.particles.props;
    let p = CouplingProps {
        fluid_force: props.register_vector("fluid_force", V3::zeros(), n),
        cell: props.register_scalar("cell", -1.0, n),
        beta: props.register_scalar("drag_beta", 0.0, n),
        fluid_velocity: props.register_vector("fluid_velocity", V3::zeros(), n),
        // the external force holds the non-drag part; drag goes through the implicit kick
        other_force: props.register_vector("_fluid_force_other", V3::zeros(), n),
        slip_history: slip_history.then(|| register_slip_history(sim)),
    };
    sim.external_force = Some(p.other_force);
    sim.implicit_drag = Some((p.beta, p.fluid_velocity));
    p
}

/// Registers the previous-slip property of virtual mass (NaN for particles without history).
pub fn register_slip_history(sim: &mut Simulation) -> PropertyId {
    let n = sim.particles.len();
    sim.particles
        .props
        .register_vector("fluid_slip_previous", V3::repeat(f64::NAN), n)
}

/// The particles' fluid cells from the last exchange (-1: none yet, or outside) into `cells`.
pub fn read_cells(sim: &Simulation, props: &CouplingProps, cells: &mut Vec<i64>) {
    cells.clear();
    cells.extend(
        sim.particles
            .props
            .scalar(props.cell)
            .iter()
            .map(|c| *c as i64),
    );
}

/// Stores the located cells on the particles.
pub fn write_cells(sim: &mut Simulation, props: &CouplingProps, cells: &[i64]) {
    let stored = sim.particles.props.scalar_mut(props.cell);
    for (p, c) in stored.iter_mut().zip(cells) {
        *p = *c as f64;
    }
}

/// Copies the slip history of the particles (in their current order) into `out`, the array the
/// virtual-mass pass reads and updates.
pub fn read_slip_history(sim: &Simulation, id: PropertyId, out: &mut ParticleForces) {
    let h = sim.particles.props.vector(id);
    out.slip_history.clear();
    out.slip_history
        .extend_from_slice(&h[..sim.particles.len()]);
}

/// Stores the updated slip history back on the particles, so it follows the next reorder.
pub fn write_slip_history(sim: &mut Simulation, id: PropertyId, out: &ParticleForces) {
    let n = sim.particles.len();
    sim.particles.props.vector_mut(id)[..n].copy_from_slice(&out.slip_history[..n]);
}

/// Hands the fluid forces to the DEM for the coming interval: the total (for output), the
/// non-drag part as external force, beta and u_f for the exact drag.
pub fn write_forces(sim: &mut Simulation, props: &CouplingProps, f: &ParticleForces) {
    let n = sim.particles.len();
    let pp = &mut sim.particles.props;
    for (p, t) in pp.vector_mut(props.fluid_force)[..n].iter_mut().enumerate() {
        *t = f.total(p);
    }
    for (p, o) in pp.vector_mut(props.other_force)[..n].iter_mut().enumerate() {
        *o = f.exchanged[p] + f.local[p];
    }
    pp.scalar_mut(props.beta)[..n].copy_from_slice(&f.beta[..n]);
    pp.vector_mut(props.fluid_velocity)[..n].copy_from_slice(&f.fluid_velocity[..n]);
}

/// The total fluid force on each particle from the last exchange.
pub fn fluid_forces<'a>(sim: &'a Simulation, props: &CouplingProps) -> &'a [V3] {
    sim.particles.props.vector(props.fluid_force)
}

/// Advances the DEM over one coupling interval, fluid forces held.
pub fn advance(sim: &mut Simulation, steps: u64) -> Result<()> {
    sim.advance(steps)
}
