//! cases/settling: one sphere d = 100 um, rho 3000, settling through fluid rho 10, nu 1e-5
//! (../shared/VALIDATION.md), coupled to OpenFOAM (serial and 2 ranks). The terminal slip
//! velocity must equal the root of the same drag law's force balance within 0.5%.

mod ofside;
use foamdem::coupling::forces::{di_felice, schiller_naumann};
use nalgebra::Vector3;
use ofside::*;
use std::path::Path;

const D: f64 = 100e-6;
const RHO_P: f64 = 3000.0;
const RHO_F: f64 = 10.0;
const NU: f64 = 1e-5;
const G: f64 = 9.81;

/// Terminal velocity: drag(v) = (rho_p - rho_f) V g, by bisection on the law's own function.
fn terminal(drag_up: impl Fn(f64) -> f64) -> f64 {
    let w = (RHO_P - RHO_F) * std::f64::consts::PI / 6.0 * D.powi(3) * G;
    let (mut lo, mut hi) = (1e-9, 10.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if drag_up(mid) < w {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Last line of post/dem_monitor.csv: (time, slip_z, eps).
fn monitor(case: &Path) -> (f64, f64, f64) {
    let text =
        std::fs::read_to_string(case.join("post/dem_monitor.csv")).expect("post/dem_monitor.csv");
    let last = text.lines().last().unwrap();
    let f: Vec<f64> = last.split(',').map(|x| x.parse().unwrap()).collect();
    (f[0], f[11], f[12])
}

fn settle(law: &str, n: usize) -> (f64, f64) {
    settle_with(law, n, None, "")
}

/// `coupling`: a coupling interval [s] other than the case's 1e-4 s; `extra`: force models
/// appended to the case's list (`, {"model": ...}`).
fn settle_with(law: &str, n: usize, coupling: Option<f64>, extra: &str) -> (f64, f64) {
    let _g = setup();
    let case = copy_case(
        "settling",
        &format!("{law}-{n}-{}-{}", coupling.unwrap_or(0.0), extra.len()),
    );
    let json = case.join("DEM/dem.json");
    let mut text = std::fs::read_to_string(&json)
        .unwrap()
        .replace("\"DiFelice\"", &format!("\"{law}\""))
        .replace(
            "{ \"model\": \"buoyancy\" } ]",
            &format!("{{ \"model\": \"buoyancy\" }}{extra} ]"),
        );
    if let Some(ct) = coupling {
        text = text.replace(
            "\"coupling_time\": 1e-4",
            &format!("\"coupling_time\": {ct:e}"),
        );
        set_entry(
            &case.join("constant/couplingProperties"),
            "couplingTime",
            &format!("{ct:e}"),
        );
        set_entry(
            &case.join("system/controlDict"),
            "deltaT",
            &format!("{ct:e}"),
        );
        set_entry(&case.join("system/controlDict"), "writeInterval", "1000");
    }
    std::fs::write(&json, text).unwrap();
    sh_ok(&case, "blockMesh > log.blockMesh 2>&1");
    if n > 1 {
        sh_ok(&case, "decomposePar -force > log.decomposePar 2>&1");
    }
    let par = if n > 1 { "-parallel" } else { "" };
    let r = sh_ok(
        &case,
        &format!(
            "timeout -k 5 240 mpirun --oversubscribe -np {n} demPimpleFoam {par} : -np 1 \"$FOAMDEM\" run . > log.coupled 2>&1; rc=$?; tail -20 log.coupled; grep -A20 \"coupling overhead\" log.coupled; exit $rc"
        ),
    );
    assert!(
        r.log.contains("coupling overhead"),
        "no timing table:\n{}",
        r.log
    );
    let (t, slip, eps) = monitor(&case);
    let last_exchange = 0.15 - coupling.unwrap_or(1e-4);
    assert!((t - last_exchange).abs() < 1e-6, "run ended at t = {t}");
    // falling: the particle moves down relative to the fluid
    (-slip, eps)
}

fn check(law: &str, drag_up: impl Fn(f64, f64) -> f64) {
    let (v1, eps1) = settle(law, 1);
    let (v2, eps2) = settle(law, 2);
    let v_ref = terminal(|v| drag_up(v, eps1));
    eprintln!("{law}: terminal slip serial {v1:.6} m/s, 2 ranks {v2:.6} m/s, root of the law {v_ref:.6} m/s (eps {eps1:.7})");
    assert!(
        (v1 - v_ref).abs() / v_ref < 0.005,
        "{law} serial: {v1} vs {v_ref}"
    );
    assert!(
        (v2 - v_ref).abs() / v_ref < 0.005,
        "{law} 2 ranks: {v2} vs {v_ref}"
    );
    // the same answer serial and decomposed (the fluid stays at rest to the solver tolerance)
    assert!(
        (v1 - v2).abs() / v_ref < 1e-4 && (eps1 - eps2).abs() < 1e-12,
        "serial {v1} vs 2 ranks {v2}"
    );
}

#[test]
fn di_felice_terminal_velocity() {
    check("DiFelice", |v, eps| {
        di_felice::drag(D, RHO_F, NU, eps, Vector3::new(0.0, 0.0, v)).force[2]
    });
    // at eps = 1 the root is the reference value 0.12861 m/s of VALIDATION.md
    let v = terminal(|v| di_felice::drag(D, RHO_F, NU, 1.0, Vector3::new(0.0, 0.0, v)).force[2]);
    assert!((v - 0.12861).abs() < 5e-6, "{v}");
}

#[test]
fn schiller_naumann_terminal_velocity() {
    check("SchillerNaumann", |v, eps| {
        schiller_naumann::drag(D, RHO_F, NU, eps, Vector3::new(0.0, 0.0, v)).force[2]
    });
    let v =
        terminal(|v| schiller_naumann::drag(D, RHO_F, NU, 1.0, Vector3::new(0.0, 0.0, v)).force[2]);
    assert!((v - 0.13734).abs() < 5e-6, "{v}");
}

#[test]
fn coupling_interval_longer_than_the_relaxation_time_stays_accurate() {
    // tau = m / beta is about 0.013 s at terminal speed; exchanging every 0.025 s (2 tau), a
    // drag force held constant over the interval would lag the particle by a whole interval.
    // Drag integrated per DEM step with the exchanged beta and fluid velocity reaches the same
    // terminal velocity.
    let (v, eps) = settle_with("DiFelice", 1, Some(0.025), "");
    let v_ref =
        terminal(|v| di_felice::drag(D, RHO_F, NU, eps, Vector3::new(0.0, 0.0, v)).force[2]);
    eprintln!("DiFelice, exchanges every 0.025 s: terminal slip {v:.6} m/s, root {v_ref:.6} m/s");
    assert!((v - v_ref).abs() / v_ref < 0.005, "{v} vs {v_ref}");
}

#[test]
fn lift_runs_coupled_and_vanishes_in_fluid_at_rest() {
    // The vorticity now arrives from OpenFOAM (protocol 2): a case with Saffman-Mei lift runs,
    // and in fluid at rest (curl U = 0 to solver tolerance) the terminal velocity is the drag
    // law's root as without lift.
    let (v, eps) = settle_with(
        "DiFelice",
        1,
        Some(0.005),
        r#", { "model": "lift", "correction": "Mei" }"#,
    );
    let v_ref =
        terminal(|v| di_felice::drag(D, RHO_F, NU, eps, Vector3::new(0.0, 0.0, v)).force[2]);
    eprintln!("DiFelice + lift: terminal slip {v:.6} m/s, root {v_ref:.6} m/s");
    assert!((v - v_ref).abs() / v_ref < 0.005, "{v} vs {v_ref}");
}

#[test]
fn model_type_mismatch_is_refused_by_check_and_by_both_sides() {
    let _g = setup();
    let case = copy_case("settling", "model-mismatch");
    // the DEM's dem.json has model_type "A"
    set_entry(&case.join("constant/couplingProperties"), "model", "B");
    sh_ok(&case, "blockMesh > log.blockMesh 2>&1");
    let c = sh(&case, "\"$FOAMDEM\" check . 2>&1");
    for needle in [
        "model type mismatch",
        "constant/couplingProperties has `model B;`",
        "DEM/dem.json has `coupling.forces.model_type` \"A\"",
    ] {
        assert!(
            !c.ok && c.log.contains(needle),
            "check: no `{needle}`:\n{}",
            c.log
        );
    }
    let r = sh(
        &case,
        "timeout -k 5 60 mpirun --oversubscribe -np 1 demPimpleFoam : -np 1 \"$FOAMDEM\" run . \
         > log.coupled 2>&1; rc=$?; cat log.coupled; exit $rc",
    );
    assert!(!r.ok, "the run should fail:\n{}", r.log);
    assert_ne!(r.code, Some(124), "the run hung until timeout:\n{}", r.log);
    assert!(
        r.elapsed < std::time::Duration::from_secs(20),
        "took {:?}:\n{}",
        r.elapsed,
        r.log
    );
    for needle in [
        // the DEM side
        "foamdem: error: model type mismatch: OpenFOAM's",
        "constant/couplingProperties has `model B;` but the DEM's",
        "DEM/dem.json has `coupling.forces.model_type` \"A\"",
        // the OpenFOAM side
        "FOAM FATAL ERROR",
        "couplingProperties has model B but the DEM's coupling.forces.model_type (DEM/dem.json) is A",
    ] {
        assert!(r.log.contains(needle), "no `{needle}` in the output:\n{}", r.log);
    }
}
