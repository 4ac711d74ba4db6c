//! Averaging particle data onto fluid cells, once per coupling step: the particle velocity Us,
//! the implicit drag coefficient Ksl and the explicit remainder of the fluid-particle force.
//!
//! ```text
//! V_p,c  = sum_p w_pc V_p                          (particle volume in cell c)
//! Us_c   = sum_p w_pc V_p u_p / V_p,c              (volume weighted; 0 in an empty cell)
//! D_c    = sum_p w_pc F_drag,p                     (exchanged drag in cell c)
//! E_c    = sum_p w_pc F_exch,p                     (virtual mass, lift)
//! Ksl_c  = min(|D_c| / (|U_c - Us_c| V_c), ksl_max)
//! f_c    = (D_c + E_c) / V_c - Ksl_c (U_c - Us_c)  (explicit force density)
//! ```
//! Sign convention: `Ksl (U - Us) + f` is the force per unit cell volume that the fluid exerts
//! on the particles of the cell, so the fluid momentum equation gets its negative,
//! `- Ksl (U - Us) - f` (OpenFOAM: `- fvm::Sp(Ksl/rho, U) + Ksl/rho*Us - f/rho`). By
//! construction sum_c [Ksl (U - Us) + f] V_c = sum_p (F_drag,p + F_exch,p) (Newton's third law),
//! whatever the cap does: the cap only moves drag from the implicit to the explicit part.
//! Local forces (pressure gradient, viscous, buoyancy) are not averaged: their reaction is in
//! the fluid equations themselves (see `forces`).
//!
//! The particle-to-cell scatter is serial, in particle order, so the sums are bit-for-bit
//! reproducible for any thread count; the per-cell pass is parallel.

#![warn(missing_docs)]

use anyhow::{bail, ensure, Result};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Deserialize;

pub use super::weights::CellWeights;
use crate::formulas::sphere_volume;

pub use super::weights::WEIGHT_SUM_TOLERANCE;

fn default_ksl_max() -> f64 {
    1e9
}

/// Averaging settings from the case.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AveragingConfig {
    /// Upper limit of Ksl [kg/(m^3 s)]; drag beyond it goes to the explicit part.
    #[serde(default = "default_ksl_max")]
    pub ksl_max: f64,
}

impl Default for AveragingConfig {
    fn default() -> Self {
        Self {
            ksl_max: default_ksl_max(),
        }
    }
}

impl AveragingConfig {
    /// Checks the settings; errors name the field, value and expectation.
    pub fn validate(&self) -> Result<()> {
        ensure!(
            self.ksl_max.is_finite() && self.ksl_max > 0.0,
            "averaging.ksl_max = {}: expected a finite upper limit > 0 [kg/(m^3 s)]",
            self.ksl_max
        );
        Ok(())
    }
}

/// Per-particle inputs to the averaging, flat slices indexed by particle.
#[derive(Debug, Clone, Copy)]
pub struct AveragingInputs<'a> {
    /// Particle velocity [m/s].
    pub velocity: &'a [Vector3<f64>],
    /// Particle radius [m].
    pub radius: &'a [f64],
    /// Drag on each particle over the step [N] (the interval mean if drag was implicit per DEM
    /// step).
    pub drag: &'a [Vector3<f64>],
    /// Other exchanged forces on each particle [N] (virtual mass, lift).
    pub exchanged: &'a [Vector3<f64>],
}

/// Per-cell results, reused between steps.
#[derive(Debug, Clone, Default)]
pub struct CellExchange {
    /// Averaged particle velocity Us [m/s].
    pub us: Vec<Vector3<f64>>,
    /// Implicit coefficient Ksl [kg/(m^3 s)].
    pub ksl: Vec<f64>,
    /// Explicit force density on the particles [N/m^3] (the fluid gets minus this).
    pub f_explicit: Vec<Vector3<f64>>,
    /// Particle volume in each cell [m^3].
    pub solid_volume: Vec<f64>,
    // scratch sums, kept to avoid allocation per step
    momentum: Vec<Vector3<f64>>,
    drag_sum: Vec<Vector3<f64>>,
    exch_sum: Vec<Vector3<f64>>,
}

/// What one averaging step did, for the log and the conservation check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AveragingReport {
    /// Cells where Ksl hit ksl_max.
    pub capped_cells: usize,
    /// Sum over particles of the exchanged forces [N].
    pub force_on_particles: Vector3<f64>,
    /// Sum over cells of -[Ksl (U - Us) + f] V_c: the force on the fluid [N].
    pub force_on_fluid: Vector3<f64>,
}

/// Averages particle data onto cells: Us, Ksl (capped) and the explicit remainder.
pub fn average(
    config: &AveragingConfig,
    map: &CellWeights,
    particles: &AveragingInputs,
    fluid_u: &[Vector3<f64>],
    cell_volume: &[f64],
    out: &mut CellExchange,
) -> Result<AveragingReport> {
    config.validate()?;
    let (np, nc) = (particles.velocity.len(), fluid_u.len());
    ensure!(
        particles.radius.len() == np
            && particles.drag.len() == np
            && particles.exchanged.len() == np,
        "averaging: particle arrays differ in length: velocity {np}, radius {}, drag {}, \
         exchanged {}",
        particles.radius.len(),
        particles.drag.len(),
        particles.exchanged.len()
    );
    ensure!(
        cell_volume.len() == nc,
        "averaging: {} cell volumes for {nc} cells of U, expected one per cell",
        cell_volume.len()
    );
    if let Some(c) = cell_volume
        .iter()
        .position(|&v| !(v > 0.0 && v.is_finite()))
    {
        bail!(
            "averaging: cell volume V[{c}] = {}: expected > 0",
            cell_volume[c]
        );
    }
    map.check(np, nc)?;

    // reset the per-cell sums (no allocation unless the cell count grew)
    for v in [
        &mut out.us,
        &mut out.f_explicit,
        &mut out.momentum,
        &mut out.drag_sum,
        &mut out.exch_sum,
    ] {
        v.clear();
        v.resize(nc, Vector3::zeros());
    }
    for v in [&mut out.ksl, &mut out.solid_volume] {
        v.clear();
        v.resize(nc, 0.0);
    }

    // scatter particle sums to cells (serial: fixed summation order)
    let mut force_on_particles = Vector3::zeros();
    for p in 0..np {
        let vp = sphere_volume(particles.radius[p]);
        let (u, fd, fe) = (
            particles.velocity[p],
            particles.drag[p],
            particles.exchanged[p],
        );
        let range = map.offsets[p]..map.offsets[p + 1];
        if range.is_empty() {
            // outside the mesh: the fluid cannot take its reaction, so it must carry none
            ensure!(
                fd == Vector3::zeros() && fe == Vector3::zeros(),
                "averaging: particle {p} has no cell but a fluid force ({fd:?} drag, {fe:?} \
                 other): a particle outside the mesh must get none"
            );
            continue;
        }
        force_on_particles += fd + fe;
        for k in range {
            let (c, w) = (map.cells[k] as usize, map.weights[k]);
            out.solid_volume[c] += w * vp;
            out.momentum[c] += u * (w * vp);
            out.drag_sum[c] += fd * w;
            out.exch_sum[c] += fe * w;
        }
    }

    // cell coefficients: Us, Ksl with its cap, explicit remainder
    let ksl_max = config.ksl_max;
    let (solid, momentum, drag_sum, exch_sum) = (
        &out.solid_volume,
        &out.momentum,
        &out.drag_sum,
        &out.exch_sum,
    );
    let capped: usize = out
        .us
        .par_iter_mut()
        .zip(out.ksl.par_iter_mut())
        .zip(out.f_explicit.par_iter_mut())
        .enumerate()
        .with_min_len(1024)
        .map(|(c, ((us, ksl), f))| {
            let vs = solid[c];
            if vs == 0.0 {
                return 0;
            }
            *us = momentum[c] / vs;
            let rel = fluid_u[c] - *us;
            let drag = drag_sum[c];
            let (num, den) = (drag.norm(), rel.norm() * cell_volume[c]);
            // Ksl = num/den unless that exceeds the cap (or den = 0)
            let mut hit = 0;
            *ksl = if num == 0.0 {
                0.0
            } else if num >= ksl_max * den {
                hit = 1;
                ksl_max
            } else {
                num / den
            };
            *f = (drag + exch_sum[c]) / cell_volume[c] - rel * *ksl;
            hit
        })
        .sum();

    // force on the fluid, summed in cell order
    let mut force_on_fluid = Vector3::zeros();
    for c in 0..nc {
        force_on_fluid -=
            ((fluid_u[c] - out.us[c]) * out.ksl[c] + out.f_explicit[c]) * cell_volume[c];
    }
    Ok(AveragingReport {
        capped_cells: capped,
        force_on_particles,
        force_on_fluid,
    })
}

/// Hands the fluid the particles' mean drag over the interval just advanced instead of the
/// drag at the exchange instant (fine particles' slip changes a lot within an interval). With
/// J_p the drag impulse of particle p over the interval of length T (`mean_drag` = J_p / T),
/// and Ksl_c as `average` set it:
/// ```text
/// Dm_c  = sum_p w_pc J_p / T                   (mean drag in cell c)
/// Us_c  = U_c - Dm_c / (Ksl_c V_c)             (Ksl_c > 0: Ksl (U - Us) V = Dm exactly at the
///                                               exchanged U, as a vector)
/// f_c   = E_c / V_c                            (the explicit part keeps virtual mass, lift)
/// ```
/// In a cell with Ksl_c = 0, Us stays and f_c = (Dm_c + E_c) / V_c. With the fluid velocity
/// held at U, the fluid's momentum source over the interval is then -sum_p J_p. Particles
/// outside the mesh (no cell) carry nothing. Returns the force on the fluid [N].
///
/// Only particles marked `fast` (relaxation time m/beta shorter than the interval: their slip
/// changes within it) hand over their mean; the others count with their drag at the exchange
/// (`instant_drag`), and cells that hold no fast particle keep what `average` set. The mean is
/// known only after the interval, so it reaches the fluid one interval late: for the slow,
/// heavy particles of a dense bed that lag turns the drag, which the fluid otherwise takes
/// implicitly, into an explicit one and the bed's gas blows up (cases/fluidisedBed at 0.024 s).
/// Call it after `average` with the same `map`: that checked the map in full, this only its shape.
#[allow(clippy::too_many_arguments)]
pub fn use_mean_drag(
    map: &CellWeights,
    mean_drag: &[Vector3<f64>],
    instant_drag: &[Vector3<f64>],
    fast: &[bool],
    exchanged: &[Vector3<f64>],
    fluid_u: &[Vector3<f64>],
    cell_volume: &[f64],
    out: &mut CellExchange,
) -> Result<Vector3<f64>> {
    let (np, nc) = (mean_drag.len(), fluid_u.len());
    ensure!(
        exchanged.len() == np
            && instant_drag.len() == np
            && fast.len() == np
            && out.ksl.len() == nc
            && cell_volume.len() == nc,
        "averaging (mean drag): {np} mean drags, {} exchanged forces, {} Ksl, {} volumes for \
         {nc} cells: expected one per particle and per cell (after `average`)",
        exchanged.len(),
        out.ksl.len(),
        cell_volume.len()
    );
    // `average` checked this map in full (every cell index and weight sum) at this exchange;
    // its shape against the counts is enough here (the full check was the second of two
    // passes over every weight per exchange)
    map.check_shape(np)?;
    for v in [&mut out.drag_sum, &mut out.exch_sum] {
        v.clear();
        v.resize(nc, Vector3::zeros());
    }
    // scatter in particle order (reproducible sums); a cell with a fast particle is redone
    let mut touched = vec![false; nc];
    for p in 0..np {
        let d = if fast[p] {
            mean_drag[p]
        } else {
            instant_drag[p]
        };
        for k in map.offsets[p]..map.offsets[p + 1] {
            let (c, w) = (map.cells[k] as usize, map.weights[k]);
            out.drag_sum[c] += d * w;
            out.exch_sum[c] += exchanged[p] * w;
            touched[c] |= fast[p];
        }
    }
    let mut force_on_fluid = Vector3::zeros();
    for c in 0..nc {
        let (d, e, v) = (out.drag_sum[c], out.exch_sum[c], cell_volume[c]);
        if !touched[c] {
            // as `average` left it
        } else if out.ksl[c] > 0.0 {
            out.us[c] = fluid_u[c] - d / (out.ksl[c] * v);
            out.f_explicit[c] = e / v;
        } else {
            out.f_explicit[c] = (d + e) / v;
        }
        force_on_fluid -= ((fluid_u[c] - out.us[c]) * out.ksl[c] + out.f_explicit[c]) * v;
    }
    Ok(force_on_fluid)
}
