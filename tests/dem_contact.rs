//! Contact mechanics against closed forms (../shared/VALIDATION.md): restitution, Chung & Ooi
//! tests 1-3, incline rolling and sliding, CDT rolling resistance.

mod dem_support;
use dem_support::*;
use foamdem::dem::contact::hertz_mindlin::{
    hertz_contact_time, hertz_peak_force, hertz_peak_overlap,
};
use foamdem::dem::materials::{effective_youngs, PairMaterial};
use foamdem::dem::particles::V3;
use std::f64::consts::PI;

const RIGID: f64 = 1e40;

fn no_gravity_case(
    p: (f64, f64, f64, f64, f64),
    w: (f64, f64, f64, f64),
    dt: f64,
    walls: &str,
    rolling: &str,
) -> String {
    two_material_case(
        p,
        w,
        &format!(
            r#""walls": [{walls}], "contact": {{ "model": "hertzMindlin" }}, {rolling} "gravity": [0, 0, 0], "dt": {dt:e}, "end_time": 1.0, "accept_large_dt": true"#
        ),
    )
}

/// Head-on sphere-sphere impact at relative speed v: (realised restitution, peak overlap,
/// peak force, contact time).
fn head_on(e_mod: f64, nu: f64, rho: f64, r: f64, rest: f64, v: f64) -> (f64, f64, f64, f64) {
    let m = rho * 4.0 / 3.0 * PI * r.powi(3);
    let y = effective_youngs(e_mod, nu, e_mod, nu);
    let tc = hertz_contact_time(0.5 * m, 0.5 * r, y, v);
    let dt = tc / 2000.0;
    let mut sim = sim_from(&no_gravity_case(
        (e_mod, nu, rest, 0.0, rho),
        (e_mod, nu, rest, 0.0),
        dt,
        "",
        "",
    ));
    let pm = mat(&sim, "p");
    let gap = 0.02 * r;
    add(
        &mut sim,
        V3::new(-r - gap, 0.0, 0.0),
        V3::new(0.5 * v, 0.0, 0.0),
        r,
        rho,
        pm,
    );
    add(
        &mut sim,
        V3::new(r + gap, 0.0, 0.0),
        V3::new(-0.5 * v, 0.0, 0.0),
        r,
        rho,
        pm,
    );
    sim.refresh_forces().unwrap();
    let (mut dmax, mut fmax, mut steps_in, mut started) = (0.0f64, 0.0f64, 0u64, false);
    for _ in 0..(40.0 * tc / dt) as u64 {
        sim.advance(1).unwrap();
        let (a, b) = (by_id(&sim, 0), by_id(&sim, 1));
        let d = 2.0 * r - (sim.particles.x[a] - sim.particles.x[b]).norm();
        if d > 0.0 {
            started = true;
            steps_in += 1;
            dmax = dmax.max(d);
            fmax = fmax.max(sim.particles.f[a].norm());
        } else if started {
            break;
        }
    }
    let (a, b) = (by_id(&sim, 0), by_id(&sim, 1));
    let v_after = (sim.particles.v[b] - sim.particles.v[a])[0];
    (v_after / v, dmax, fmax, steps_in as f64 * dt)
}

/// Sphere onto a plane at speed v: (restitution, peak overlap, peak force, contact time).
fn onto_wall(p: (f64, f64, f64), r: f64, rest: f64, v: f64, e_wall: f64) -> (f64, f64, f64, f64) {
    let (e_mod, nu, rho) = p;
    let m = rho * 4.0 / 3.0 * PI * r.powi(3);
    let y = effective_youngs(e_mod, nu, e_wall, 0.3);
    let tc = hertz_contact_time(m, r, y, v);
    let dt = tc / 2000.0;
    let wall = r#"{ "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "w" }"#;
    let mut sim = sim_from(&no_gravity_case(
        (e_mod, nu, rest, 0.0, rho),
        (e_wall, 0.3, rest, 0.0),
        dt,
        wall,
        "",
    ));
    let pm = mat(&sim, "p");
    add(
        &mut sim,
        V3::new(0.0, 0.0, r * 1.01),
        V3::new(0.0, 0.0, -v),
        r,
        rho,
        pm,
    );
    sim.refresh_forces().unwrap();
    let (mut dmax, mut fmax, mut steps_in, mut started) = (0.0f64, 0.0f64, 0u64, false);
    for _ in 0..(40.0 * tc / dt) as u64 {
        sim.advance(1).unwrap();
        let d = r - sim.particles.x[0][2];
        if d > 0.0 {
            started = true;
            steps_in += 1;
            dmax = dmax.max(d);
            fmax = fmax.max(sim.particles.f[0].norm());
        } else if started {
            break;
        }
    }
    (sim.particles.v[0][2] / v, dmax, fmax, steps_in as f64 * dt)
}

#[test]
fn restitution_sphere_sphere_and_wall_two_speeds() {
    // glass-like spheres R = 1 mm; e realised within 1e-3 of the input
    for &e in &[0.1, 0.3, 0.5, 0.7, 0.9] {
        for &v in &[0.5, 5.0] {
            let (ep, ..) = head_on(4.8e10, 0.2, 2800.0, 0.001, e, v);
            eprintln!(
                "restitution e = {e} v = {v}: sphere-sphere {ep:.7}, sphere-wall {:.7}",
                onto_wall((4.8e10, 0.2, 2800.0), 0.001, e, v, 7e10).0
            );
            assert!(
                (ep - e).abs() < 1e-3,
                "sphere-sphere e = {e}, v = {v}: realised {ep}"
            );
            let (ew, ..) = onto_wall((4.8e10, 0.2, 2800.0), 0.001, e, v, 7e10);
            assert!(
                (ew - e).abs() < 1e-3,
                "sphere-wall e = {e}, v = {v}: realised {ew}"
            );
        }
    }
}

#[test]
fn chung_ooi_test1_head_on_elastic() {
    // R = 10 mm, +-10 m/s (relative 20 m/s); glass and limestone
    for &(e_mod, nu, rho, d_ref, f_ref, t_ref) in &[
        (4.8e10, 0.20, 2800.0, 274.1e-6, 10.70e3, 40.3e-6),
        (2.0e10, 0.25, 2500.0, 368.3e-6, 7.11e3, 54.2e-6),
    ] {
        let r = 0.01;
        let m = rho * 4.0 / 3.0 * PI * r * r * r;
        let y = effective_youngs(e_mod, nu, e_mod, nu);
        let (d_th, f_th, t_th) = (
            hertz_peak_overlap(0.5 * m, 0.5 * r, y, 20.0),
            hertz_peak_force(0.5 * m, 0.5 * r, y, 20.0),
            hertz_contact_time(0.5 * m, 0.5 * r, y, 20.0),
        );
        // the formulas reproduce the published values (to their printed digits)
        assert!(
            rel(d_th, d_ref) < 2e-3 && rel(f_th, f_ref) < 2e-3 && rel(t_th, t_ref) < 3e-3,
            "{d_th} {f_th} {t_th}"
        );
        let (e, d, f, t) = head_on(e_mod, nu, rho, r, 1.0, 20.0);
        eprintln!("Chung-Ooi 1 E = {e_mod:e}: dmax {d:.5e} ({d_th:.5e}), Fmax {f:.5e} ({f_th:.5e}), t_c {t:.5e} ({t_th:.5e})");
        assert!(rel(d, d_th) < 0.01, "peak overlap {d} vs {d_th}");
        assert!(rel(f, f_th) < 0.01, "peak force {f} vs {f_th}");
        assert!(rel(t, t_th) < 0.01, "contact time {t} vs {t_th}");
        assert!((e - 1.0).abs() < 1e-3, "elastic rebound {e}");
    }
}

#[test]
fn chung_ooi_test2_sphere_on_rigid_plane() {
    // R = 0.1 m at 0.2 m/s onto a rigid plane; Al and Mg alloys
    for &(e_mod, nu, rho, d_ref, f_ref, t_ref) in &[
        (7.0e10, 0.30, 2699.0, 49.7e-6, 11.37e3, 732e-6),
        (4.0e10, 0.35, 1800.0, 52.1e-6, 7.23e3, 767e-6),
    ] {
        let r = 0.1;
        let m = rho * 4.0 / 3.0 * PI * r * r * r;
        let y = effective_youngs(e_mod, nu, RIGID, 0.3);
        let (d_th, f_th, t_th) = (
            hertz_peak_overlap(m, r, y, 0.2),
            hertz_peak_force(m, r, y, 0.2),
            hertz_contact_time(m, r, y, 0.2),
        );
        assert!(
            rel(d_th, d_ref) < 2e-3 && rel(f_th, f_ref) < 2e-3 && rel(t_th, t_ref) < 2e-3,
            "{d_th} {f_th} {t_th}"
        );
        let (e, d, f, t) = onto_wall((e_mod, nu, rho), r, 1.0, 0.2, RIGID);
        eprintln!("Chung-Ooi 2 E = {e_mod:e}: dmax {d:.5e} ({d_th:.5e}), Fmax {f:.5e} ({f_th:.5e}), t_c {t:.5e} ({t_th:.5e})");
        assert!(rel(d, d_th) < 0.01, "peak overlap {d} vs {d_th}");
        assert!(rel(f, f_th) < 0.01, "peak force {f} vs {f_th}");
        assert!(rel(t, t_th) < 0.01, "contact time {t} vs {t_th}");
        assert!((e - 1.0).abs() < 1e-3, "elastic rebound {e}");
    }
}

#[test]
fn chung_ooi_test3_rebound_ratio_equals_e() {
    // R = 2.5 mm at 3.9 m/s onto a plane of the same material; Al2O3 and cast iron
    for &(e_mod, nu, rho) in &[(3.8e11, 0.23, 4000.0), (1.0e11, 0.25, 7000.0)] {
        for &e in &[0.2, 0.4, 0.6, 0.8, 1.0] {
            let (ew, ..) = onto_wall((e_mod, nu, rho), 0.0025, e, 3.9, e_mod);
            eprintln!("Chung-Ooi 3 E = {e_mod:e} e = {e}: rebound ratio {ew:.7}");
            assert!(
                (ew - e).abs() < 1e-3,
                "E = {e_mod}: e = {e}, rebound ratio {ew}"
            );
        }
    }
}

/// A sphere of radius r resting on a plane tilted by theta (gravity -z), released at rest.
/// Returns the down-slope acceleration measured between t1 and t2.
fn incline_acceleration(theta: f64, mu: f64, rolling: &str, mu_r: f64) -> (f64, f64) {
    let (e_mod, nu, rho, r) = (1e7, 0.3, 2500.0, 0.005);
    let n = V3::new(theta.sin(), 0.0, theta.cos());
    let wall = format!(
        r#"{{ "type": "plane", "point": [0, 0, 0], "normal": [{}, 0, {}], "material": "w" }}"#,
        n[0], n[2]
    );
    let json = two_material_case(
        (e_mod, nu, 0.5, mu, rho),
        (e_mod, nu, 0.5, mu),
        &format!(r#""walls": [{wall}], "contact": {{ "model": "hertzMindlin" }}, {rolling} "dt": 2e-5, "end_time": 1.0"#),
    )
    .replace("\"rolling_friction\": 0.0", &format!("\"rolling_friction\": {mu_r}"));
    let mut sim = sim_from(&json.replace(
        "\"w\": {",
        &format!("\"w\": {{ \"rolling_friction\": {mu_r},"),
    ));
    let pm = mat(&sim, "p");
    let m = rho * 4.0 / 3.0 * PI * r * r * r;
    let y = effective_youngs(e_mod, nu, e_mod, nu);
    // equilibrium overlap under the normal weight component
    let d_eq = (m * 9.81 * theta.cos() / (4.0 / 3.0 * y * r.sqrt())).powf(2.0 / 3.0);
    add(&mut sim, n * (r - d_eq), V3::zeros(), r, rho, pm);
    sim.refresh_forces().unwrap();
    let down = V3::new(theta.cos(), 0.0, -theta.sin());
    let dt = sim.dt;
    sim.advance((0.05 / dt) as u64).unwrap();
    let v1 = sim.particles.v[0].dot(&down);
    sim.advance((0.25 / dt) as u64).unwrap();
    let v2 = sim.particles.v[0].dot(&down);
    (
        (v2 - v1) / 0.25,
        sim.particles.w[0].norm() * r / sim.particles.v[0].norm(),
    )
}

#[test]
fn incline_rolls_at_five_sevenths_and_slides_beyond_the_limit() {
    let g = 9.81;
    // tan(20 deg) = 0.364 < 3.5 mu = 1.75: rolls without slip
    let th = 20f64.to_radians();
    let (a, slip_ratio) = incline_acceleration(th, 0.5, "", 0.0);
    let a_th = 5.0 / 7.0 * g * th.sin();
    eprintln!("incline 20 deg: a = {a:.6} (theory {a_th:.6}), w r / v = {slip_ratio:.6}");
    assert!(rel(a, a_th) < 0.01, "rolling a = {a}, theory {a_th}");
    assert!((slip_ratio - 1.0).abs() < 0.01, "w r / v = {slip_ratio}");
    // tan(30 deg) = 0.577 > 3.5 mu = 0.35: slides with a = g (sin - mu cos)
    let th = 30f64.to_radians();
    let (a, _) = incline_acceleration(th, 0.1, "", 0.0);
    let a_th = g * (th.sin() - 0.1 * th.cos());
    eprintln!("incline 30 deg mu 0.1: a = {a:.6} (theory {a_th:.6})");
    assert!(rel(a, a_th) < 0.01, "sliding a = {a}, theory {a_th}");
}

#[test]
fn sphere_launched_sliding_ends_rolling_at_five_sevenths() {
    let (e_mod, nu, rho, r, v0) = (1e7, 0.3, 2500.0, 0.005, 1.0);
    let wall = r#"{ "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "w" }"#;
    let json = two_material_case(
        (e_mod, nu, 0.5, 0.3, rho),
        (e_mod, nu, 0.5, 0.3),
        &format!(
            r#""walls": [{wall}], "contact": {{ "model": "hertzMindlin" }}, "dt": 2e-5, "end_time": 1.0"#
        ),
    );
    let mut sim = sim_from(&json);
    let pm = mat(&sim, "p");
    let m = rho * 4.0 / 3.0 * PI * r * r * r;
    let y = effective_youngs(e_mod, nu, e_mod, nu);
    let d_eq = (m * 9.81 / (4.0 / 3.0 * y * r.sqrt())).powf(2.0 / 3.0);
    add(
        &mut sim,
        V3::new(0.0, 0.0, r - d_eq),
        V3::new(v0, 0.0, 0.0),
        r,
        rho,
        pm,
    );
    sim.refresh_forces().unwrap();
    sim.advance((0.3 / sim.dt) as u64).unwrap();
    let v = sim.particles.v[0][0];
    eprintln!(
        "launched sliding: final {v:.6} (theory {:.6})",
        5.0 / 7.0 * v0
    );
    assert!(
        rel(v, 5.0 / 7.0 * v0) < 0.01,
        "final speed {v}, theory {}",
        5.0 / 7.0 * v0
    );
}

#[test]
fn cdt_rolling_resistance_decelerates_at_five_sevenths_mu_r_g() {
    // a sphere rolling on a horizontal plane: a = -(5/7) mu_r g (energy balance with M = mu_r r m g)
    let (e_mod, nu, rho, r, v0, mu_r) = (1e7, 0.3, 2500.0, 0.005, 0.5, 0.05);
    let wall = r#"{ "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "w" }"#;
    let json = two_material_case(
        (e_mod, nu, 0.5, 0.5, rho),
        (e_mod, nu, 0.5, 0.5),
        &format!(r#""walls": [{wall}], "contact": {{ "model": "hertzMindlin" }}, "rolling": {{ "model": "cdt" }}, "dt": 2e-5, "end_time": 1.0"#),
    )
    .replace("\"rolling_friction\": 0.0", &format!("\"rolling_friction\": {mu_r}"))
    .replace("\"w\": {", &format!("\"w\": {{ \"rolling_friction\": {mu_r},"));
    let mut sim = sim_from(&json);
    let pm = mat(&sim, "p");
    let m = rho * 4.0 / 3.0 * PI * r * r * r;
    let y = effective_youngs(e_mod, nu, e_mod, nu);
    let d_eq = (m * 9.81 / (4.0 / 3.0 * y * r.sqrt())).powf(2.0 / 3.0);
    add(
        &mut sim,
        V3::new(0.0, 0.0, r - d_eq),
        V3::new(v0, 0.0, 0.0),
        r,
        rho,
        pm,
    );
    // rolling without slip: w = v/r about +y for motion along +x
    sim.particles.w[0] = V3::new(0.0, v0 / (r - d_eq), 0.0);
    sim.refresh_forces().unwrap();
    let dt = sim.dt;
    sim.advance((0.05 / dt) as u64).unwrap();
    let v1 = sim.particles.v[0][0];
    sim.advance((0.5 / dt) as u64).unwrap();
    let v2 = sim.particles.v[0][0];
    let a = (v2 - v1) / 0.5;
    let a_th = -5.0 / 7.0 * mu_r * 9.81;
    eprintln!("CDT spin-down: a = {a:.6} (theory {a_th:.6})");
    assert!(rel(a, a_th) < 0.01, "spin-down a = {a}, theory {a_th}");
}

#[test]
fn pair_constants_follow_the_mixing_rules() {
    // 1/Y* and 1/G* as in VALIDATION.md; beta from e
    let y = effective_youngs(4.8e10, 0.2, 4.8e10, 0.2);
    assert!(rel(y, 4.8e10 / (2.0 * 0.96)) < 1e-14);
    let b = foamdem::dem::materials::restitution_beta(0.5);
    let l = 0.5f64.ln();
    assert!(rel(b, l / (l * l + PI * PI).sqrt()) < 1e-14);
    let _ = PairMaterial {
        y_eff: y,
        g_eff: 0.0,
        restitution: 0.5,
        beta: b,
        mu: 0.0,
        mu_r: 0.0,
        st_sn_sqrt: 0.0,
    };
}

/// A sphere thrown radially outwards against the inside of a cylinder wall (radius 50 r, axis
/// z, no gravity) rebounds with the restitution of the pair, within 1e-3 as on a plane (the
/// contact uses R* = r: the wall's curvature is left out), and turns back along the radius.
#[test]
fn cylinder_wall_inside_rebounds_with_the_restitution() {
    let (e_mod, nu, rho, r, v, e): (f64, f64, f64, f64, f64, f64) =
        (4.8e10, 0.2, 2800.0, 0.001, 0.5, 0.5);
    let m = rho * 4.0 / 3.0 * PI * r.powi(3);
    let y = effective_youngs(e_mod, nu, 7e10, 0.3);
    let dt = hertz_contact_time(m, r, y, v) / 2000.0;
    let big = 50.0 * r;
    let wall = format!(
        r#"{{ "type": "cylinder", "axis": "z", "centre": [0, 0], "radius": {big:e}, "min": -0.5, "max": 0.5, "side": "inside", "material": "w" }}"#
    );
    let mut sim = sim_from(&no_gravity_case(
        (e_mod, nu, e, 0.0, rho),
        (7e10, 0.3, e, 0.0),
        dt,
        &wall,
        "",
    ));
    let pm = mat(&sim, "p");
    let dir = V3::new(0.6, 0.8, 0.0);
    add(&mut sim, dir * (big - 1.01 * r), dir * v, r, rho, pm);
    sim.refresh_forces().unwrap();
    let mut touched = false;
    for _ in 0..200_000 {
        sim.advance(1).unwrap();
        let rho_c = sim.particles.x[0].norm();
        if rho_c + r > big {
            touched = true;
        } else if touched {
            break;
        }
    }
    let vf = sim.particles.v[0];
    let ratio = -vf.dot(&dir) / v;
    let sideways = (vf - dir * vf.dot(&dir)).norm() / v;
    eprintln!("cylinder wall, inside: rebound ratio {ratio:.7} (e = {e}), sideways {sideways:.1e}");
    assert!(touched, "the sphere never reached the wall");
    assert!((ratio - e).abs() < 1e-3, "realised {ratio}");
    assert!(sideways < 1e-9, "sideways {sideways}");
}
