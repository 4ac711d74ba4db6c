//! Schiller & Naumann (1933) single-sphere drag, "Über die grundlegenden Berechnungen bei der
//! Schwerkraftaufbereitung", Z. Ver. Dtsch. Ing. 77, 318-320 (with the Newton plateau 0.44).
//!
//! ```text
//! Re  = d |u_r| / nu                          (u_r = u_f - u_p, no voidage correction)
//! Cd  = max(0.44, 24/Re (1 + 0.15 Re^0.687))
//! f_d = (1/8) Cd rho_f pi d^2 |u_r| u_r
//! ```
//! A dilute law: eps is accepted and ignored. Model-A drag (see `forces`).

use super::{Drag, DragLaw};
use crate::formulas::sphere_reynolds;
use nalgebra::Vector3;
use std::f64::consts::PI;

/// Drag coefficient, Cd = max(0.44, 24/Re (1 + 0.15 Re^0.687)).
pub fn drag_coefficient(re: f64) -> f64 {
    (24.0 / re * (1.0 + 0.15 * re.powf(0.687))).max(0.44)
}

/// beta [kg/s] with f_d = beta u_r: 3 pi mu d (Cd Re / 24), finite as Re -> 0.
pub fn beta(d: f64, rho_f: f64, nu: f64, _eps: f64, slip: f64) -> f64 {
    let re = sphere_reynolds(d, nu, slip);
    // (1/8) Cd rho pi d^2 |u_r| = 3 pi mu d * Cd Re/24; Cd Re/24 has no 1/Re.
    let cd_re_24 = (1.0 + 0.15 * re.powf(0.687)).max(0.44 * re / 24.0);
    3.0 * PI * rho_f * nu * d * cd_re_24
}

/// Schiller-Naumann drag on one particle, with its beta.
pub fn drag(d: f64, rho_f: f64, nu: f64, eps: f64, slip: Vector3<f64>) -> Drag {
    let b = beta(d, rho_f, nu, eps, slip.norm());
    Drag {
        force: slip * b,
        beta: b,
    }
}

/// Schiller-Naumann as a selectable drag law.
#[derive(Debug, Clone, Copy, Default)]
pub struct SchillerNaumann;

impl DragLaw for SchillerNaumann {
    fn beta(&self, d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
        beta(d, rho_f, nu, eps, slip)
    }
}
