//! Gidaspow (1994) drag, "Multiphase Flow and Fluidization", Academic Press: Ergun (1952) below
//! eps = 0.8, Wen & Yu (1966) at and above.
//!
//! ```text
//! phi = 1 - eps,  Re = eps d |u_r| / nu       (u_r interstitial slip)
//! eps <  0.8 (Ergun):  B = 150 phi^2 mu / (eps d^2) + 1.75 phi rho_f |u_r| / d
//! eps >= 0.8 (Wen-Yu): B = 3/4 Cd eps phi rho_f |u_r| / d * eps^-2.65,
//!                      Cd = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, else 0.44
//! f_d = B V_p / phi * u_r                     (B per unit mixture volume, n = phi / V_p)
//! ```
//! B is the two-fluid interphase coefficient with -eps grad p on the fluid: model-A drag.
//! The switch is not continuous: at Re -> 0 Ergun/Wen-Yu = (150 * 0.2 / 0.8) / (18 / 0.8 *
//! 0.8^-1.65) = 1.153 at eps = 0.8 (see tests/forces_drag.rs, which measures it).

use super::{Drag, DragLaw};
use crate::formulas::{particle_reynolds, sphere_volume};
use nalgebra::Vector3;

/// Fluid fraction at which Gidaspow switches from Ergun to Wen-Yu.
pub const SWITCH_EPS: f64 = 0.8;


/// Wen-Yu drag coefficient, 24/Re (1 + 0.15 Re^0.687) below Re 1000, 0.44 above.
pub fn wen_yu_drag_coefficient(re: f64) -> f64 {
    if re < 1000.0 {
        24.0 / re * (1.0 + 0.15 * re.powf(0.687))
    } else {
        0.44
    }
}

/// Ergun's per-particle beta [kg/s]: (150 phi mu / (eps d^2) + 1.75 rho_f |u_r| / d) V_p.
pub fn ergun_beta(d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
    let phi = 1.0 - eps;
    let vp = sphere_volume(0.5 * d);
    (150.0 * phi * rho_f * nu / (eps * d * d) + 1.75 * rho_f * slip / d) * vp
}

/// Wen-Yu's per-particle beta [kg/s]: 3/4 Cd rho_f |u_r| eps^-1.65 V_p / d.
pub fn wen_yu_beta(d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
    let re = particle_reynolds(d, nu, eps, slip);
    let vp = sphere_volume(0.5 * d);
    // Cd |u_r| without the 1/Re so that |u_r| -> 0 stays finite.
    let cd_slip = if re < 1000.0 {
        24.0 * nu / (eps * d) * (1.0 + 0.15 * re.powf(0.687))
    } else {
        0.44 * slip
    };
    0.75 * cd_slip * rho_f * eps.powf(-1.65) * vp / d
}

/// beta [kg/s] with f_d = beta u_r: Ergun below eps 0.8, Wen-Yu at and above.
pub fn beta(d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
    if eps < SWITCH_EPS {
        ergun_beta(d, rho_f, nu, eps, slip)
    } else {
        wen_yu_beta(d, rho_f, nu, eps, slip)
    }
}

/// Gidaspow drag on one particle, with its beta.
pub fn drag(d: f64, rho_f: f64, nu: f64, eps: f64, slip: Vector3<f64>) -> Drag {
    let b = beta(d, rho_f, nu, eps, slip.norm());
    Drag {
        force: slip * b,
        beta: b,
    }
}

/// Gidaspow (Ergun / Wen-Yu) as a selectable drag law.
#[derive(Debug, Clone, Copy, Default)]
pub struct Gidaspow;

impl DragLaw for Gidaspow {
    fn beta(&self, d: f64, rho_f: f64, nu: f64, eps: f64, slip: f64) -> f64 {
        beta(d, rho_f, nu, eps, slip)
    }
}
