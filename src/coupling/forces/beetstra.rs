//! Beetstra, van der Hoef & Kuipers (2007) drag, "Drag force of intermediate Reynolds number
//! flow past mono- and bidisperse arrays of spheres", AIChE J. 53(2), 489-501.
//!
//! ```text
//! phi = 1 - eps,  Re = eps d |u_r| / nu       (superficial slip, diameter)
//! F = 10 phi / (1-phi)^2 + (1-phi)^2 (1 + 1.5 sqrt(phi))
//!   + 0.413 Re / (24 (1-phi)^2) * [1/(1-phi) + 3 phi (1-phi) + 8.4 Re^-0.343]
//!                               / [1 + 10^(3 phi) Re^(-(1+4 phi)/2)]
//! f_d = 3 pi mu d (eps u_r) F
//! ```
//! F is normalised on the Stokes drag of the superficial slip and excludes the mean
//! pressure-gradient share (10 phi/eps^2 is eps times Carman-Kozeny): model-A drag.

use super::{Drag, DragLaw};
use crate::formulas::particle_reynolds;
use nalgebra::Vector3;
use std::f64::consts::PI;


/// Beetstra's normalised drag F(phi, Re).
pub fn normalised_force(phi: f64, re: f64) -> f64 {
    let e = 1.0 - phi;
    let stokes = 10.0 * phi / (e * e) + e * e * (1.0 + 1.5 * phi.sqrt());
    // Re multiplied into the bracket so Re = 0 gives 0/inf = 0, not 0*inf.
    let num = re / e + 3.0 * phi * e * re + 8.4 * re.powf(1.0 - 0.343);
    let den = 1.0 + 10f64.powf(3.0 * phi) * re.powf(-(1.0 + 4.0 * phi) / 2.0);
    stokes + 0.413 / (24.0 * e * e) * num / den
}

/// beta [kg/s] with f_d = beta u_r: 3 pi mu d eps F.
pub fn beta(d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
    let re = particle_reynolds(d, nu, eps, slip);
    3.0 * PI * rho_f * nu * d * eps * normalised_force(1.0 - eps, re)
}

/// Beetstra drag on one particle, with its beta.
pub fn drag(d: f64, rho_f: f64, nu: f64, eps: f64, slip: Vector3<f64>) -> Drag {
    let b = beta(d, rho_f, nu, eps, slip.norm());
    Drag {
        force: slip * b,
        beta: b,
    }
}

/// Beetstra et al. (2007) as a selectable drag law.
#[derive(Debug, Clone, Copy, Default)]
pub struct Beetstra;

impl DragLaw for Beetstra {
    fn beta(&self, d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
        beta(d, rho_f, nu, eps, slip)
    }
}
