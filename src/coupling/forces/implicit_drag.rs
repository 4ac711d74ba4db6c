//! Drag integrated exactly over a DEM step, for particles whose relaxation time is shorter than
//! the step or the coupling interval (fine dust).
//!
//! ```text
//! m du/dt = beta (u_f - u) + F          (beta, u_f, F frozen over dt; h = beta dt / m)
//! u(dt)  = u + (u_f - u) (1 - e^-h) + (F dt / m) phi1(h)
//! x(dt)  = x + u dt + (u_f - u) dt h phi2(h) + (F dt^2 / m) phi2(h)
//! J_drag = beta dt [(u_f - u) phi1(h) - (F dt / m) phi2(h)]      (drag impulse over dt)
//! phi1(h) = (1 - e^-h) / h,   phi2(h) = (h - 1 + e^-h) / h^2
//! ```
//! The exact step itself (`exponential_step`, phi1, phi2) lives with the DEM's integration
//! (`dem::integration`), which applies it in every half kick; this file keeps the coupling's
//! side: relaxation times, the whole-array step, the explicit comparison.
//! Exact for the frozen-coefficient ODE at any dt (unconditionally stable: |e^-h| < 1), and it
//! reduces to u + F dt / m at beta = 0. The drag impulses summed over a coupling interval, over
//! its length, are the realised mean drag to hand to `averaging` so the fluid gets exactly the
//! momentum the particle lost.

use super::ParticleForces;
pub use crate::dem::integration::{exponential_step, phi1, phi2, DragStep};
use anyhow::{ensure, Result};
use nalgebra::Vector3;
use rayon::prelude::*;

/// Particle relaxation time under drag, tau = m / beta [s] (infinite without drag).
pub fn relaxation_time(mass: f64, beta: f64) -> f64 {
    mass / beta
}

/// Whether drag must be integrated per DEM step: tau shorter than the coupling interval.
pub fn needs_implicit_drag(mass: f64, beta: f64, coupling_dt: f64) -> bool {
    relaxation_time(mass, beta) < coupling_dt
}

/// Explicit Euler step of the same ODE, for comparison only: unstable for dt > 2 tau.
pub fn explicit_euler_step(
    u_p: Vector3<f64>,
    u_f: Vector3<f64>,
    beta: f64,
    mass: f64,
    other: Vector3<f64>,
    dt: f64,
) -> Vector3<f64> {
    u_p + (beta * (u_f - u_p) + other) * (dt / mass)
}

/// Advances every particle over one DEM step `dt` under its frozen drag (`forces.beta`,
/// `forces.fluid_velocity`) and a constant `other` force (contacts, gravity, local fluid
/// forces): writes `velocity` and `displacement`, adds the drag impulse to `drag_impulse`.
pub fn advance_all(
    velocity: &mut [Vector3<f64>],
    displacement: &mut [Vector3<f64>],
    drag_impulse: &mut [Vector3<f64>],
    forces: &ParticleForces,
    mass: &[f64],
    other: &[Vector3<f64>],
    dt: f64,
) -> Result<()> {
    let n = velocity.len();
    for (name, len) in [
        ("displacement", displacement.len()),
        ("drag_impulse", drag_impulse.len()),
        ("forces.beta", forces.beta.len()),
        ("forces.fluid_velocity", forces.fluid_velocity.len()),
        ("mass", mass.len()),
        ("other", other.len()),
    ] {
        ensure!(
            len == n,
            "implicit drag: {name} has {len} entries, velocity has {n}"
        );
    }
    ensure!(
        dt > 0.0 && dt.is_finite(),
        "implicit drag: dt = {dt}, expected > 0"
    );
    velocity
        .par_iter_mut()
        .zip(displacement.par_iter_mut())
        .zip(drag_impulse.par_iter_mut())
        .enumerate()
        .with_min_len(1024)
        .for_each(|(p, ((u, dx), j))| {
            let s = exponential_step(
                *u,
                forces.fluid_velocity[p],
                forces.beta[p],
                mass[p],
                other[p],
                dt,
            );
            *u = s.velocity;
            *dx = s.displacement;
            *j += s.drag_impulse;
        });
    Ok(())
}
