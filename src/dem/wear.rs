//! Wall wear: Finnie erosion per impact, Archard abrasion per sliding step, and their
//! per-triangle accumulation with the time-averaged wall stresses (../shared/VALIDATION.md).
//!
//! - Finnie's angle function, gamma the angle between the impact velocity and the surface:
//!   `f(gamma) = sin(2 gamma) - 3 sin^2(gamma)` for `tan(gamma) <= 1/3`, else
//!   `cos^2(gamma) / 3`; continuous at `tan(gamma) = 1/3` (both 0.3), peak where
//!   `tan(2 gamma) = 2/3`, gamma = 16.85 deg, f = 0.3028.
//! - Finnie erosion per impact: `V = k_f (m |v|^2 / 2) f(gamma)`, the impact's kinetic energy
//!   (relative velocity v at the first touch) times f, `k_f` [m^3/J].
//! - Finnie erosion rate per step (the per-step form of VALIDATION.md):
//!   `dV = k_f |v| |F| f(gamma) dt`, with the current relative velocity and contact force.
//! - Archard abrasion per sliding step: `dV = k_a F_n s / H` with the sliding distance of the
//!   step `s = |v_t| dt`, `k_a` dimensionless, hardness H [Pa].
//! - Per triangle t over the averaging time T: worn volume `V_t`, depth `V_t / A_t`, mean
//!   normal pressure `sum(F_n dt) / (A_t T)`, mean shear stress `sum(|F_t| dt) / (A_t T)`.

use crate::dem::walls::V3;

/// Finnie's angle function f(gamma), gamma in radians in [0, pi/2].
#[inline(always)]
pub fn finnie_f(gamma: f64) -> f64 {
    let (s, c) = gamma.sin_cos();
    if 3.0 * s <= c {
        (2.0 * gamma).sin() - 3.0 * s * s
    } else {
        c * c / 3.0
    }
}

/// Impact angle [rad] between a velocity v and a surface of unit normal n, in [0, pi/2]
/// (0 for a zero velocity).
#[inline(always)]
pub fn impact_angle(v: &V3, n: &V3) -> f64 {
    let vn = v.dot(n).abs();
    let vt = (v - n * v.dot(n)).norm();
    vn.atan2(vt)
}

/// Finnie erosion volume of one impact [m^3]: `k_f (m |v|^2 / 2) f(gamma)`.
#[inline(always)]
pub fn finnie_impact_volume(k_f: f64, mass: f64, v: &V3, n: &V3) -> f64 {
    k_f * 0.5 * mass * v.norm_squared() * finnie_f(impact_angle(v, n))
}

/// Finnie erosion volume over one step [m^3]: `k_f |v| |F| f(gamma) dt`.
#[inline(always)]
pub fn finnie_step_volume(k_f: f64, v: &V3, force: &V3, n: &V3, dt: f64) -> f64 {
    k_f * v.norm() * force.norm() * finnie_f(impact_angle(v, n)) * dt
}

/// Archard abrasion volume [m^3] for normal force f_n [N] over sliding distance s [m]:
/// `k_a f_n s / H`.
#[inline(always)]
pub fn archard_volume(k_a: f64, f_n: f64, s: f64, hardness: f64) -> f64 {
    k_a * f_n * s / hardness
}

/// Per-triangle wear and wall stress totals of one mesh.
#[derive(Debug, Clone)]
pub struct TriangleWear {
    /// Triangle areas [m^2].
    pub area: Vec<f64>,
    /// Finnie erosion volume [m^3].
    pub erosion: Vec<f64>,
    /// Archard abrasion volume [m^3].
    pub abrasion: Vec<f64>,
    /// Impacts counted.
    pub impacts: Vec<u64>,
    /// Normal impulse sum(F_n dt) [N s].
    pub normal_impulse: Vec<f64>,
    /// Shear impulse sum(|F_t| dt) [N s].
    pub shear_impulse: Vec<f64>,
    /// Averaging time T [s].
    pub time: f64,
}

impl TriangleWear {
    /// Zero totals for triangles of the given areas.
    pub fn new(area: &[f64]) -> TriangleWear {
        let n = area.len();
        TriangleWear {
            area: area.to_vec(),
            erosion: vec![0.0; n],
            abrasion: vec![0.0; n],
            impacts: vec![0; n],
            normal_impulse: vec![0.0; n],
            shear_impulse: vec![0.0; n],
            time: 0.0,
        }
    }

    /// Records one impact on triangle t with its erosion volume.
    #[inline(always)]
    pub fn add_impact(&mut self, t: u32, volume: f64) {
        self.erosion[t as usize] += volume;
        self.impacts[t as usize] += 1;
    }

    /// Records one contact over one step on triangle t: normal and tangential force magnitudes
    /// [N], tangential (sliding) speed [m/s], Archard's k_a and H, step dt.
    #[inline(always)]
    pub fn add_contact_step(
        &mut self,
        t: u32,
        f_n: f64,
        f_t: f64,
        slip_speed: f64,
        k_a: f64,
        hardness: f64,
        dt: f64,
    ) {
        let i = t as usize;
        self.normal_impulse[i] += f_n * dt;
        self.shear_impulse[i] += f_t * dt;
        self.abrasion[i] += archard_volume(k_a, f_n, slip_speed * dt, hardness);
    }

    /// Records erosion accumulated per step on triangle t (the per-step Finnie form).
    #[inline(always)]
    pub fn add_erosion(&mut self, t: u32, volume: f64) {
        self.erosion[t as usize] += volume;
    }

    /// Advances the averaging time by one step (once per step, not per contact).
    #[inline(always)]
    pub fn advance(&mut self, dt: f64) {
        self.time += dt;
    }

    /// Worn volume of triangle t [m^3].
    pub fn volume(&self, t: usize) -> f64 {
        self.erosion[t] + self.abrasion[t]
    }

    /// Wear depth of triangle t [m]: volume / area.
    pub fn depth(&self, t: usize) -> f64 {
        self.volume(t) / self.area[t]
    }

    /// Time-averaged normal pressure on triangle t [Pa].
    pub fn mean_pressure(&self, t: usize) -> f64 {
        if self.time > 0.0 {
            self.normal_impulse[t] / (self.area[t] * self.time)
        } else {
            0.0
        }
    }

    /// Time-averaged shear stress on triangle t [Pa].
    pub fn mean_shear(&self, t: usize) -> f64 {
        if self.time > 0.0 {
            self.shear_impulse[t] / (self.area[t] * self.time)
        } else {
            0.0
        }
    }

    /// Per-triangle columns for output: (name, values).
    pub fn cell_data(&self) -> Vec<(&'static str, Vec<f64>)> {
        let n = self.area.len();
        vec![
            ("wear_volume", (0..n).map(|t| self.volume(t)).collect()),
            ("wear_depth", (0..n).map(|t| self.depth(t)).collect()),
            ("erosion_volume", self.erosion.clone()),
            ("abrasion_volume", self.abrasion.clone()),
            ("impacts", self.impacts.iter().map(|&i| i as f64).collect()),
            (
                "mean_pressure",
                (0..n).map(|t| self.mean_pressure(t)).collect(),
            ),
            ("mean_shear", (0..n).map(|t| self.mean_shear(t)).collect()),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f from its definition in degrees, written independently of `finnie_f`.
    fn reference_f(deg: f64) -> f64 {
        let g = deg * std::f64::consts::PI / 180.0;
        if g.tan() <= 1.0 / 3.0 {
            (2.0 * g).sin() - 3.0 * g.sin().powi(2)
        } else {
            g.cos().powi(2) / 3.0
        }
    }

    #[test]
    fn finnie_f_at_the_issue_angles() {
        // closed values: f(30) = cos^2(30)/3 = 0.25, f(45) = 1/6, f(60) = 1/12, f(90) = 0
        let exact: [(f64, f64); 4] = [
            (30.0, 0.25),
            (45.0, 1.0 / 6.0),
            (60.0, 1.0 / 12.0),
            (90.0, 0.0),
        ];
        for (deg, f) in exact {
            assert!((finnie_f(deg.to_radians()) - f).abs() < 1e-15, "{deg}");
        }
        for deg in [10.0f64, 17.0, 30.0, 45.0, 60.0, 90.0] {
            let a = finnie_f(deg.to_radians());
            let b = reference_f(deg);
            assert!((a - b).abs() < 1e-14, "f({deg}) = {a}, reference {b}");
            eprintln!("finnie f({deg} deg) = {a:.6}; reference {b:.6}");
        }
        // f(10) = sin 20 - 3 sin^2 10 = 0.342020 - 0.090461 = 0.251559
        assert!((finnie_f(10f64.to_radians()) - 0.251_559).abs() < 1e-6);
    }

    #[test]
    fn finnie_peak_near_16_9_degrees_and_continuous() {
        let mut best = (0.0, 0.0);
        for i in 0..=900_000 {
            let deg = i as f64 * 1e-4;
            let f = finnie_f(deg.to_radians());
            if f > best.1 {
                best = (deg, f);
            }
        }
        let peak = 0.5 * (2.0f64 / 3.0).atan().to_degrees(); // tan 2g = 2/3
        eprintln!(
            "finnie peak at {:.4} deg (f = {:.6}); closed form {peak:.4} deg",
            best.0, best.1
        );
        assert!((best.0 - peak).abs() < 2e-4);
        assert!((best.0 - 16.9).abs() < 0.1);
        let g = (1.0f64 / 3.0).atan();
        assert!((finnie_f(g - 1e-12) - finnie_f(g + 1e-12)).abs() < 1e-10);
        assert!((finnie_f(g) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn impact_volume_follows_f_of_the_angle() {
        let n = V3::z();
        for deg in [10.0f64, 17.0, 30.0, 45.0, 60.0, 90.0] {
            let g = deg.to_radians();
            let v = V3::new(g.cos(), 0.0, -g.sin()) * 4.0;
            assert!((impact_angle(&v, &n) - g).abs() < 1e-14);
            let vol = finnie_impact_volume(2e-9, 0.01, &v, &n);
            let want = 2e-9 * 0.5 * 0.01 * 16.0 * reference_f(deg);
            assert!((vol - want).abs() <= 1e-12 * want.abs() + 1e-30, "{deg}");
        }
    }

    /// A sphere pressed with a constant F0 while sliding at v(t) = v0 (2 + cos 3t) for 2 s,
    /// 1e6 steps: the accumulated Archard volume equals k F0 s / H with the exact sliding
    /// distance s = v0 (2 t + sin(3 t) / 3).
    #[test]
    fn archard_accumulated_equals_k_fn_s_over_h() {
        let (k, h, f0, v0) = (1e-4, 2e9, 30.0, 1.5);
        let mut w = TriangleWear::new(&[0.01]);
        let n = 1_000_000;
        let tend = 2.0;
        let dt = tend / n as f64;
        for i in 0..n {
            let t = (i as f64 + 0.5) * dt;
            let v = v0 * (2.0 + (3.0 * t).cos());
            w.add_contact_step(0, f0, 0.4 * f0, v, k, h, dt);
            w.advance(dt);
        }
        let s = v0 * (2.0 * tend + (3.0 * tend).sin() / 3.0);
        let want = k * f0 * s / h;
        let rel = (w.abrasion[0] - want).abs() / want;
        eprintln!(
            "archard: V = {:.9e} m^3; reference k F s / H = {want:.9e}; rel {rel:.2e}",
            w.abrasion[0]
        );
        assert!(rel < 1e-6);
        assert!((w.mean_pressure(0) - f0 / 0.01).abs() < 1e-6 * f0 / 0.01);
        assert!((w.mean_shear(0) - 0.4 * f0 / 0.01).abs() < 1e-6 * f0 / 0.01);
        assert!((w.depth(0) - want / 0.01).abs() < 1e-6 * want / 0.01);
    }
}
