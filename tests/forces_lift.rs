//! Shear lift through the force set on a prescribed linear shear flow u = (gamma y, 0, 0), its
//! vorticity taken from the cell velocities by differences (as OpenFOAM's curl U), against
//! Saffman's (1965, J. Fluid Mech. 22, 385; corrigendum 1968) formula in his own form,
//! F = 6.46 mu a^2 |u_r| sqrt(gamma / nu) (a the radius), towards the faster fluid for a lagging
//! sphere, and Mei's (1992) finite-Re ratio
//! C = (1 - 0.3314 sqrt(beta)) exp(-Re/10) + 0.3314 sqrt(beta) (Re <= 40),
//! C = 0.0524 sqrt(beta Re) (Re > 40), Re = d |u_r| / nu, beta = d gamma / (2 |u_r|).

use foamdem::coupling::forces::{CellValue, FluidCells, ForceSet, ParticleForces, ParticleInputs};
use nalgebra::Vector3;

const GAMMA: f64 = 10.0; // shear rate [1/s]
const H: f64 = 1e-3; // cell height [m]
const N_CELLS: usize = 20;
const RHO: f64 = 1000.0;
const NU: f64 = 1e-6;
const D: f64 = 1e-3;

/// The column of cells: centres y_c = (c + 1/2) h, u_c = (gamma y_c, 0, 0), and curl u by
/// central differences (one-sided at the ends; exact for a linear field).
fn shear_cells() -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let u: Vec<Vector3<f64>> = (0..N_CELLS)
        .map(|c| Vector3::new(GAMMA * (c as f64 + 0.5) * H, 0.0, 0.0))
        .collect();
    let w = (0..N_CELLS)
        .map(|c| {
            let (a, b) = (c.saturating_sub(1), (c + 1).min(N_CELLS - 1));
            let dux_dy = (u[b].x - u[a].x) / ((b - a) as f64 * H);
            // curl u = (duz/dy - duy/dz, dux/dz - duz/dx, duy/dx - dux/dy)
            Vector3::new(0.0, 0.0, -dux_dy)
        })
        .collect();
    (u, w)
}

fn lift_on(correction: &str, cells: &[u32], velocity: &[Vector3<f64>]) -> ParticleForces {
    let (u, w) = shear_cells();
    let eps = vec![1.0; N_CELLS];
    let mut set = ForceSet::from_json(&format!(
        r#"{{"model_type": "B", "forces": [{{"model": "SchillerNaumann"}}, {{"model": "buoyancy"}},
            {{"model": "lift", "correction": "{correction}"}}]}}"#
    ))
    .unwrap();
    let fluid = FluidCells {
        rho: RHO,
        nu: NU,
        gravity: Vector3::zeros(),
        dt: 1e-3,
        u: &u,
        eps: &eps,
        grad_p: None,
        div_tau: None,
        vorticity: Some(&w),
    };
    let radius = vec![D / 2.0; cells.len()];
    let pin = ParticleInputs {
        cell: cells,
        velocity,
        radius: &radius,
    };
    let mut out = ParticleForces::default();
    set.compute(&fluid, &pin, &CellValue, &mut out).unwrap();
    out
}

#[test]
fn saffman_lift_on_a_linear_shear_matches_saffmans_formula() {
    // lagging spheres (slower than the fluid) at three heights, and one leading it
    let cells = [2u32, 9, 17, 12];
    let (u, _) = shear_cells();
    let vel: Vec<Vector3<f64>> = cells
        .iter()
        .enumerate()
        .map(|(k, &c)| match k {
            3 => u[c as usize] * 1.5,
            _ => u[c as usize] * 0.6,
        })
        .collect();
    let out = lift_on("none", &cells, &vel);
    for (k, &c) in cells.iter().enumerate() {
        let ur = u[c as usize] - vel[k];
        let (mu, a) = (RHO * NU, D / 2.0);
        let saffman = 6.46 * mu * a * a * ur.norm() * (GAMMA / NU).sqrt();
        let f = out.exchanged[k];
        // lagging (u_r along +x): towards the faster fluid, +y; leading: towards -y
        let sign = if ur.x > 0.0 { 1.0 } else { -1.0 };
        eprintln!(
            "figure: lift/saffman_y[{k}] = {:.6e} N; reference {:.6e} N (Saffman 1965, 6.46 mu a^2 U sqrt(gamma/nu)); tolerance 1e-12 rel; {}",
            f.y,
            sign * saffman,
            if (f.y - sign * saffman).abs() <= 1e-12 * saffman { "pass" } else { "MISS" }
        );
        assert!(
            (f.y - sign * saffman).abs() <= 1e-12 * saffman,
            "particle {k}: lift {f:?}, Saffman {}",
            sign * saffman
        );
        assert!(
            f.x.abs() <= 1e-15 * saffman && f.z.abs() <= 1e-15 * saffman,
            "{f:?}"
        );
    }
}

#[test]
fn mei_corrected_lift_on_a_linear_shear_matches_meis_ratio() {
    // slips of 0.002, 0.02 and 0.09 m/s: Re = 2, 20 (Re <= 40) and 90 (Re > 40)
    let cells = [10u32, 10, 10];
    let (u, _) = shear_cells();
    let slips = [0.002, 0.02, 0.09];
    let vel: Vec<Vector3<f64>> = slips
        .iter()
        .map(|s| u[10] - Vector3::new(*s, 0.0, 0.0))
        .collect();
    let plain = lift_on("none", &cells, &vel);
    let mei = lift_on("Mei", &cells, &vel);
    for (k, s) in slips.iter().enumerate() {
        let re = D * s / NU;
        let beta = D * GAMMA / (2.0 * s);
        let c = if re <= 40.0 {
            (1.0 - 0.3314 * beta.sqrt()) * (-re / 10.0).exp() + 0.3314 * beta.sqrt()
        } else {
            0.0524 * (beta * re).sqrt()
        };
        let ratio = mei.exchanged[k].y / plain.exchanged[k].y;
        eprintln!(
            "figure: lift/mei_ratio[Re={re}] = {ratio:.9}; reference {c:.9} (Mei 1992); tolerance 1e-12 rel; {}",
            if (ratio - c).abs() <= 1e-12 * c { "pass" } else { "MISS" }
        );
        assert!(
            (ratio - c).abs() <= 1e-12 * c,
            "Re {re}: ratio {ratio} vs {c}"
        );
        assert!(
            mei.exchanged[k].y > 0.0,
            "lagging sphere lifted towards faster fluid"
        );
    }
}
