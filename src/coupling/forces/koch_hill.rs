//! Koch & Hill (2001) dense-suspension drag, "Inertial effects in suspension and porous-media
//! flows", Annu. Rev. Fluid Mech. 33, 619-647 (fits to lattice-Boltzmann data of Hill, Koch &
//! Ladd 2001).
//!
//! ```text
//! phi = 1 - eps,  Re = eps d |u_r| / nu       (superficial slip, diameter)
//! F0  = (1 + 3 sqrt(phi/2) + 135/64 phi ln phi + 16.14 phi)
//!       / (1 + 0.681 phi - 8.48 phi^2 + 8.16 phi^3)        phi < 0.4   (low-Re term)
//!     = 10 phi / (1 - phi)^3                               phi >= 0.4  (Carman-Kozeny-like)
//! F3  = 0.0673 + 0.212 phi + 0.0232 / (1 - phi)^5                      (inertial term)
//! F   = F0 + F3 Re_a,  Re_a = Re / 2          (Koch & Hill's Re is built on the radius)
//! ```
//! F is the whole mean fluid force per sphere over the Stokes drag on the superficial slip,
//! 3 pi mu d eps u_r: it includes the mean pressure-gradient share, i.e. it is the model-B force.
//! The model-A drag returned here is eps times that: f_d = 3 pi mu d eps^2 F u_r.
//! 135/64 is the real ratio 2.109375 (integer arithmetic would give 2, 0.6% higher F0 at
//! phi 0.3). The two F0 fits meet with a 1.04% step at phi = 0.4 (18.33 dilute, 18.52 dense), as
//! published; tests/forces_drag.rs measures it.

use super::{Drag, DragLaw};
use crate::formulas::particle_reynolds;
use nalgebra::Vector3;
use std::f64::consts::PI;


/// Koch-Hill low-Re (Stokes-flow) term F0(phi), phi the solid fraction.
pub fn f0(phi: f64) -> f64 {
    if phi < 0.4 {
        // phi ln phi -> 0 as phi -> 0; spelled out so phi = 0 gives 0, not NaN.
        let phi_ln_phi = if phi > 0.0 { phi * phi.ln() } else { 0.0 };
        (1.0 + 3.0 * (phi / 2.0).sqrt() + 135.0 / 64.0 * phi_ln_phi + 16.14 * phi)
            / (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi * phi * phi)
    } else {
        10.0 * phi / (1.0 - phi).powi(3)
    }
}

/// Koch-Hill inertial term F3(phi) = 0.0673 + 0.212 phi + 0.0232/(1-phi)^5.
pub fn f3(phi: f64) -> f64 {
    0.0673 + 0.212 * phi + 0.0232 / (1.0 - phi).powi(5)
}

/// Normalised total force F = F0 + F3 Re/2 (Re on the diameter, superficial slip).
pub fn normalised_force(phi: f64, re: f64) -> f64 {
    f0(phi) + 0.5 * f3(phi) * re
}

/// beta [kg/s] with the model-A drag f_d = beta u_r: 3 pi mu d eps^2 F.
pub fn beta(d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
    let re = particle_reynolds(d, nu, eps, slip);
    3.0 * PI * rho_f * nu * d * eps * eps * normalised_force(1.0 - eps, re)
}

/// Koch-Hill drag on one particle (model A), with its beta.
pub fn drag(d: f64, rho_f: f64, nu: f64, eps: f64, slip: Vector3<f64>) -> Drag {
    let b = beta(d, rho_f, nu, eps, slip.norm());
    Drag {
        force: slip * b,
        beta: b,
    }
}

/// Koch & Hill (2001) as a selectable drag law.
#[derive(Debug, Clone, Copy, Default)]
pub struct KochHill;

impl DragLaw for KochHill {
    fn beta(&self, d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
        beta(d, rho_f, nu, eps, slip)
    }
}
