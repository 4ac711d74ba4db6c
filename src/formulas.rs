//! Small physical formulas used by more than one model, each written once with its reference.
//!
//! ```text
//! V   = 4/3 pi r^3                      sphere volume
//! Re  = eps d |u_f - u_p| / nu          particle Reynolds number on the superficial slip
//! Re1 = d |u_f - u_p| / nu              the same at eps = 1 (single sphere, dilute laws, lift)
//! ```
//! May import nothing from the rest of the crate: every module may use it.

use std::f64::consts::PI;

/// Sphere volume from its radius, V = 4/3 pi r^3 (Archimedes, "On the Sphere and Cylinder").
#[inline]
pub fn sphere_volume(radius: f64) -> f64 {
    4.0 / 3.0 * PI * radius * radius * radius
}

/// Particle Reynolds number on the superficial slip, Re = eps d |u_f - u_p| / nu.
///
/// `slip` is the magnitude of the interstitial slip |u_f - u_p| [m/s], `eps` the fluid volume
/// fraction, `d` the diameter [m], `nu` the kinematic viscosity [m^2/s]; eps |u_f - u_p| is the
/// superficial slip. The definition of Di Felice (1994, Int. J. Multiphase Flow 20, 153-159),
/// Beetstra et al. (2007, AIChE J. 53, 489-501, their Re on the diameter), Koch & Hill (2001,
/// on the diameter before their Re/2) and the Wen-Yu branch of Gidaspow (1994).
#[inline]
pub fn particle_reynolds(d: f64, nu: f64, eps: f64, slip: f64) -> f64 {
    eps * d * slip / nu
}

/// Single-sphere Reynolds number, Re = d |u_f - u_p| / nu: [`particle_reynolds`] at eps = 1
/// (Schiller & Naumann 1933; Saffman 1965 and Mei 1992 for the lift).
#[inline]
pub fn sphere_reynolds(d: f64, nu: f64, slip: f64) -> f64 {
    particle_reynolds(d, nu, 1.0, slip)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_sphere_volume_is_four_thirds_pi() {
        // 4/3 pi = 4.18879020478639 (computed); r = 2 gives 8 times that
        assert!((sphere_volume(1.0) - 4.188_790_204_786_391).abs() < 1e-15);
        assert!((sphere_volume(2.0) - 8.0 * 4.188_790_204_786_391).abs() < 1e-14);
        assert_eq!(sphere_volume(0.0), 0.0);
    }

    #[test]
    fn reynolds_is_superficial_and_reduces_to_the_single_sphere_form() {
        // d 100 um, nu 1e-5, |u_r| 0.13734 m/s (the Schiller-Naumann terminal velocity of
        // ../shared/VALIDATION.md): Re = 1e-4 * 0.13734 / 1e-5 = 1.3734
        let (d, nu, u) = (1e-4, 1e-5, 0.13734);
        assert!((sphere_reynolds(d, nu, u) - 1.3734).abs() < 1e-12);
        // eps 0.6: the superficial slip is 0.6 |u_r|
        assert!((particle_reynolds(d, nu, 0.6, u) - 0.6 * 1.3734).abs() < 1e-12);
        assert_eq!(particle_reynolds(d, nu, 1.0, u), sphere_reynolds(d, nu, u));
    }
}
