//! Shear lift: Saffman (1965, J. Fluid Mech. 22, 385-400; 1968 corrigendum) with the Mei
//! (1992, Int. J. Multiphase Flow 18, 145-147) correction for finite Re.
//!
//! ```text
//! omega = curl u_f,  u_r = u_f - u_p,  Re = d |u_r| / nu,  b = d |omega| / (2 |u_r|)
//! f_Saffman = 1.615 rho_f sqrt(nu) d^2 (u_r x omega) / sqrt(|omega|)
//! Mei:  C = (1 - 0.3314 sqrt(b)) exp(-Re/10) + 0.3314 sqrt(b)    Re <= 40
//!       C = 0.0524 sqrt(b Re)                                     Re >  40
//! f = C f_Saffman                              (C = 1: plain Saffman)
//! ```
//! A particle lagging the fluid moves towards the faster fluid. Exchanged with the fluid.

use crate::formulas::sphere_reynolds;
use nalgebra::Vector3;

/// Mei's ratio of the finite-Re lift to Saffman's, C(Re, b) with b = d |omega| / (2 |u_r|).
pub fn mei_correction(re: f64, b: f64) -> f64 {
    if re <= 40.0 {
        (1.0 - 0.3314 * b.sqrt()) * (-re / 10.0).exp() + 0.3314 * b.sqrt()
    } else {
        0.0524 * (b * re).sqrt()
    }
}

/// Saffman's lift on a sphere of diameter `d` with slip `slip` in fluid vorticity `omega`.
pub fn saffman(
    d: f64,
    rho_f: f64,
    nu: f64,
    slip: Vector3<f64>,
    omega: Vector3<f64>,
) -> Vector3<f64> {
    let w = omega.norm();
    if w == 0.0 {
        // No shear, no lift (and no 1/sqrt(0)).
        return Vector3::zeros();
    }
    1.615 * rho_f * nu.sqrt() * d * d * slip.cross(&omega) / w.sqrt()
}

/// Saffman lift with Mei's correction.
pub fn saffman_mei(
    d: f64,
    rho_f: f64,
    nu: f64,
    slip: Vector3<f64>,
    omega: Vector3<f64>,
) -> Vector3<f64> {
    let s = slip.norm();
    let w = omega.norm();
    if s == 0.0 || w == 0.0 {
        return Vector3::zeros();
    }
    let re = sphere_reynolds(d, nu, s);
    let b = d * w / (2.0 * s);
    mei_correction(re, b) * saffman(d, rho_f, nu, slip, omega)
}
