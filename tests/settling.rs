//! Single-sphere settling (VALIDATION.md: d 100 um, rho_p 3000, fluid rho 10, nu 1e-5, g 9.81):
//! terminal velocity by a root finder on the force balance, and by integrating the settling ODE
//! through the force set and the exponential drag step; explicit Euler's failure at dt >> tau.

use foamdem::coupling::forces::implicit_drag::{explicit_euler_step, exponential_step};
use foamdem::coupling::forces::{
    di_felice, schiller_naumann, sphere_volume, CellValue, FluidCells, ForceSet, ParticleForces,
    ParticleInputs,
};
use nalgebra::Vector3;
use std::f64::consts::PI;

const D: f64 = 100e-6;
const RHO_P: f64 = 3000.0;
const RHO_F: f64 = 10.0;
const NU: f64 = 1e-5;
const G: f64 = 9.81;

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Net weight less buoyancy, (rho_p - rho_f) V g.
fn net_weight() -> f64 {
    (RHO_P - RHO_F) * PI / 6.0 * D.powi(3) * G
}

/// Bisection for v with beta(v) v = net weight (beta v increases with v for these laws).
fn terminal_velocity(beta: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 10.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if beta(mid) * mid > net_weight() {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

// VALIDATION.md prints 5 decimals: half a unit of the last one.
const HALF_UNIT: f64 = 0.5e-5;

#[test]
fn stokes_terminal_velocity() {
    let mu = RHO_F * NU;
    let v = (RHO_P - RHO_F) * G * D * D / (18.0 * mu);
    assert!((v - 0.16296).abs() <= HALF_UNIT, "Stokes {v}");
    // the root finder on Stokes drag 3 pi mu d reproduces it
    let v_root = terminal_velocity(|_| 3.0 * PI * mu * D);
    assert!(rel(v_root, v) < 1e-12, "root {v_root} vs {v}");
    println!("Stokes v_t = {v:.6} m/s (VALIDATION.md 0.16296)");
}

#[test]
fn schiller_naumann_terminal_velocity() {
    let v = terminal_velocity(|u| schiller_naumann::beta(D, RHO_F, NU, 1.0, u));
    println!("Schiller-Naumann v_t = {v:.6} m/s (VALIDATION.md 0.13734)");
    assert!((v - 0.13734).abs() <= HALF_UNIT, "Schiller-Naumann {v}");
}

#[test]
fn di_felice_terminal_velocity() {
    let v = terminal_velocity(|u| di_felice::beta(D, RHO_F, NU, 1.0, u));
    println!("Di Felice (eps 1) v_t = {v:.6} m/s (VALIDATION.md 0.12861)");
    assert!((v - 0.12861).abs() <= HALF_UNIT, "Di Felice {v}");
}

/// Integrates settling from rest through ForceSet (model B: drag + buoyancy, one cell of
/// still fluid, eps 1), the drag coefficient refreshed each coupling step and the particle
/// advanced by `substeps` exponential steps per coupling step. Returns the final velocity.
fn settle(drag_model: &str, coupling_dt: f64, substeps: usize, t_end: f64) -> f64 {
    let cfg = format!(
        r#"{{"model_type": "B", "forces": [{{"model": "{drag_model}"}}, {{"model": "buoyancy"}}]}}"#
    );
    let mut set = ForceSet::from_json(&cfg).expect("valid configuration");
    let gravity = Vector3::new(0.0, 0.0, -G);
    let (u_cell, eps_cell) = ([Vector3::zeros()], [1.0]);
    let fluid = FluidCells {
        rho: RHO_F,
        nu: NU,
        gravity,
        dt: coupling_dt,
        u: &u_cell,
        eps: &eps_cell,
        grad_p: None,
        div_tau: None,
        vorticity: None,
    };
    let mass = RHO_P * sphere_volume(D / 2.0);
    let mut vel = [Vector3::zeros()];
    let mut out = ParticleForces::default();
    let steps = (t_end / coupling_dt).round() as usize;
    let dt = coupling_dt / substeps as f64;
    for _ in 0..steps {
        let particles = ParticleInputs {
            cell: &[0],
            velocity: &vel,
            radius: &[D / 2.0],
        };
        set.compute(&fluid, &particles, &CellValue, &mut out)
            .expect("forces");
        // gravity and the local forces (buoyancy) are constant over the interval
        let other = mass * gravity + out.local[0];
        for _ in 0..substeps {
            let s = exponential_step(vel[0], out.fluid_velocity[0], out.beta[0], mass, other, dt);
            vel[0] = s.velocity;
        }
    }
    -vel[0].z
}

#[test]
fn settling_ode_reaches_terminal_velocity() {
    // tau_p = rho_p d^2 / (18 mu) = 16.7 ms; 0.5 s is 30 tau.
    for (model, beta) in [
        (
            "SchillerNaumann",
            schiller_naumann::beta as fn(f64, f64, f64, f64, f64) -> f64,
        ),
        ("DiFelice", di_felice::beta),
    ] {
        let v_root = terminal_velocity(|u| beta(D, RHO_F, NU, 1.0, u));
        for (coupling_dt, substeps) in [(1e-3, 10), (0.05, 1)] {
            let v = settle(model, coupling_dt, substeps, 0.5);
            let err = rel(v, v_root);
            println!(
                "{model}: ODE v_t {v:.6} vs root {v_root:.6} (coupling dt {coupling_dt}, {substeps} steps): rel {err:.2e}"
            );
            assert!(err < 5e-3, "{model}: ODE {v} vs root {v_root}");
        }
    }
}

#[test]
fn exponential_step_is_exact_and_euler_fails_at_large_dt() {
    // Linear (Stokes) drag: closed form u(t) = v_t (1 - e^{-t/tau}),
    // x(t) = v_t (t - tau (1 - e^{-t/tau})).
    let mu = RHO_F * NU;
    let mass = RHO_P * sphere_volume(D / 2.0);
    let beta = 3.0 * PI * mu * D;
    let tau = mass / beta;
    let other = Vector3::new(0.0, 0.0, -net_weight());
    let v_t = net_weight() / beta;
    let dt = 5.0 * tau;
    let (mut u_exp, mut x, mut u_eul) = (Vector3::zeros(), 0.0, Vector3::<f64>::zeros());
    for n in 1..=20 {
        let s = exponential_step(u_exp, Vector3::zeros(), beta, mass, other, dt);
        // drag impulse is the momentum change less the other force's impulse
        let j = mass * (s.velocity - u_exp) - other * dt;
        assert!(
            (s.drag_impulse - j).norm() <= 1e-12 * (mass * v_t),
            "step {n}: impulse"
        );
        u_exp = s.velocity;
        x += s.displacement.z;
        u_eul = explicit_euler_step(u_eul, Vector3::zeros(), beta, mass, other, dt);
        let t = n as f64 * dt;
        let u_ref = -v_t * (1.0 - (-t / tau).exp());
        let x_ref = -v_t * (t - tau * (1.0 - (-t / tau).exp()));
        assert!(
            rel(u_exp.z, u_ref) < 1e-12,
            "step {n}: u {} vs {u_ref}",
            u_exp.z
        );
        assert!(rel(x, x_ref) < 1e-12, "step {n}: x {x} vs {x_ref}");
    }
    // Euler's amplification is |1 - dt/tau| = 4 per step: after 20 steps it has blown up.
    println!(
        "dt = 5 tau, 20 steps: exponential {:.6e}, Euler {:.3e} (v_t {v_t:.6e})",
        u_exp.z, u_eul.z
    );
    assert!(
        u_eul.norm() > 1e6 * v_t,
        "Euler should diverge at dt = 5 tau: {}",
        u_eul.norm()
    );
    // and with dt = tau/100 Euler is fine (first order): within 1% after 5 tau
    let mut u = Vector3::zeros();
    for _ in 0..500 {
        u = explicit_euler_step(u, Vector3::zeros(), beta, mass, other, tau / 100.0);
    }
    let u_ref = -v_t * (1.0 - (-5.0f64).exp());
    assert!(
        rel(u.z, u_ref) < 1e-2,
        "Euler at small dt {} vs {u_ref}",
        u.z
    );
}

#[test]
fn exponential_step_without_drag_is_free_flight() {
    // beta = 0: u + F dt/m and u dt + F dt^2/(2m), exactly
    let (m, dt) = (2.0, 0.1);
    let u0 = Vector3::new(1.0, 0.0, 0.0);
    let f = Vector3::new(0.0, 0.0, -4.0);
    let s = exponential_step(u0, Vector3::new(5.0, 5.0, 5.0), 0.0, m, f, dt);
    assert!((s.velocity - (u0 + f * dt / m)).norm() < 1e-15);
    assert!((s.displacement - (u0 * dt + f * dt * dt / (2.0 * m))).norm() < 1e-15);
    assert_eq!(s.drag_impulse, Vector3::zeros());
    // and tiny h joins the series branch smoothly
    let a = exponential_step(u0, Vector3::zeros(), 1e-3 * m / dt * 0.999, m, f, dt);
    let b = exponential_step(u0, Vector3::zeros(), 1e-3 * m / dt * 1.001, m, f, dt);
    assert!((a.displacement - b.displacement).norm() < 1e-5 * b.displacement.norm());
}

#[test]
fn advance_all_matches_the_single_particle_step() {
    use foamdem::coupling::forces::implicit_drag::advance_all;
    let n = 3000;
    let forces = ParticleForces {
        beta: (0..n).map(|p| 1e-6 * (1 + p % 5) as f64).collect(),
        fluid_velocity: (0..n)
            .map(|p| Vector3::new(0.0, 0.0, 0.01 * (p % 7) as f64))
            .collect(),
        ..Default::default()
    };
    let mass: Vec<f64> = (0..n).map(|p| 1e-9 * (1 + p % 3) as f64).collect();
    let other: Vec<_> = mass
        .iter()
        .map(|m| Vector3::new(0.0, 0.0, -9.81 * m))
        .collect();
    let mut vel: Vec<_> = (0..n)
        .map(|p| Vector3::new(0.001 * p as f64, 0.0, 0.0))
        .collect();
    let start = vel.clone();
    let (mut dx, mut j) = (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n]);
    let dt = 1e-4;
    advance_all(&mut vel, &mut dx, &mut j, &forces, &mass, &other, dt).expect("advance");
    advance_all(&mut vel, &mut dx, &mut j, &forces, &mass, &other, dt).expect("advance");
    for p in 0..n {
        let s1 = exponential_step(
            start[p],
            forces.fluid_velocity[p],
            forces.beta[p],
            mass[p],
            other[p],
            dt,
        );
        let s2 = exponential_step(
            s1.velocity,
            forces.fluid_velocity[p],
            forces.beta[p],
            mass[p],
            other[p],
            dt,
        );
        assert_eq!(vel[p], s2.velocity);
        assert_eq!(dx[p], s2.displacement);
        assert_eq!(j[p], s1.drag_impulse + s2.drag_impulse);
    }
    let e = advance_all(&mut vel, &mut dx, &mut j, &forces, &mass[..10], &other, dt).unwrap_err();
    assert!(format!("{e:#}").contains("mass has 10 entries"), "{e:#}");
}
