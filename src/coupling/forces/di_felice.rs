//! Di Felice (1994) drag, "The voidage function for fluid-particle interaction systems",
//! Int. J. Multiphase Flow 20(1), 153-159.
//!
//! ```text
//! Re  = eps d |u_r| / nu                      (u_r = u_f - u_p interstitial, so eps u_r is superficial)
//! Cd  = (0.63 + 4.8 / sqrt(Re))^2             (Dallavalle)
//! chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2)
//! f_d = (1/8) Cd rho_f pi d^2 eps^(2-chi) |u_r| u_r
//! ```
//! Di Felice writes f = f0 eps^-chi with f0 built on the superficial slip; eps^2 |u_r| u_r is
//! that superficial |U| U, hence eps^(2-chi) here. This is the model-A drag (see `forces`).

use super::{Drag, DragLaw};
use crate::formulas::particle_reynolds;
use nalgebra::Vector3;
use std::f64::consts::PI;


/// Dallavalle's single-sphere drag coefficient, Cd = (0.63 + 4.8/sqrt(Re))^2.
pub fn drag_coefficient(re: f64) -> f64 {
    (0.63 + 4.8 / re.sqrt()).powi(2)
}

/// Di Felice's voidage exponent, chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2).
pub fn chi(re: f64) -> f64 {
    3.7 - 0.65 * (-(1.5 - re.log10()).powi(2) / 2.0).exp()
}

/// beta [kg/s] with f_d = beta u_r: (pi/8) rho_f d^2 eps^(2-chi) Cd |u_r|.
pub fn beta(d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
    let re = particle_reynolds(d, nu, eps, slip);
    // Cd |u_r| written as a square so it stays finite as |u_r| -> 0 (Cd ~ 23/Re there).
    let cd_slip = (0.63 * slip.sqrt() + 4.8 * (nu / (eps * d)).sqrt()).powi(2);
    PI / 8.0 * rho_f * d * d * eps.powf(2.0 - chi(re)) * cd_slip
}

/// Di Felice drag on one particle, with its beta.
pub fn drag(d: f64, rho_f: f64, nu: f64, eps: f64, slip: Vector3<f64>) -> Drag {
    let b = beta(d, rho_f, nu, eps, slip.norm());
    Drag {
        force: slip * b,
        beta: b,
    }
}

/// Di Felice (1994) as a selectable drag law.
#[derive(Debug, Clone, Copy, Default)]
pub struct DiFelice;

impl DragLaw for DiFelice {
    fn beta(&self, d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
        beta(d, rho_f, nu, eps, slip)
    }
}
