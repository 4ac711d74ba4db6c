//! `foamdem check`'s advice (src/case/advice.rs, issue 15): on the bundled cases it gives the
//! choices the cases use; on deliberately wrong cases it warns with the reason; its figures
//! (terminal velocity, relaxation time, peak overlap) against their closed forms.

mod common;

use foamdem::case::advice::{self, Advice, Level};
use foamdem::case::{CasePaths, Config};
use foamdem::dem::contact::hertz_mindlin::hertz_peak_overlap;
use foamdem::dem::insertion::Template;
use foamdem::dem::materials::MaterialTable;
use std::path::{Path, PathBuf};

/// A copy of a bundled case in a temp folder, meshed by blockMesh if it has a blockMeshDict
/// (fvSchemes and fvSolution then the test helpers' ones: only the mesh is read).
fn meshed_copy(name: &str) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("cases")
        .join(name);
    let dst = common::temp_case(&format!("advice-{name}"));
    let status = std::process::Command::new("cp")
        .arg("-r")
        .arg(format!("{}/.", src.display()))
        .arg(&dst)
        .status()
        .expect("cp");
    assert!(status.success());
    if dst.join("system/blockMeshDict").exists() {
        // the case's controlDict loads the coupling library (FOAM_USER_LIBBIN): mesh with a
        // plain one, then put the case's back
        let control = dst.join("system/controlDict");
        let kept = std::fs::read(&control).unwrap();
        common::write_system(&dst, "ascii");
        common::run_of(&dst, "blockMesh", &[]);
        std::fs::write(&control, kept).unwrap();
    }
    dst
}

/// All the advice `check` prints for a case folder (the DEM's and the coupled part's).
fn advise(case: &Path, edit: impl FnOnce(&mut serde_json::Value)) -> Vec<Advice> {
    let json_path = case.join("DEM/dem.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    edit(&mut v);
    std::fs::write(&json_path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let paths = CasePaths::resolve(case).unwrap();
    let cfg = Config::load(&paths.json).unwrap();
    let mats = MaterialTable::new(&cfg.materials, &cfg.pair_overrides).unwrap();
    let templates = Template::all(&cfg.templates, &mats);
    let contact = cfg.contact.build();
    let lim = foamdem::case::build::limits(&cfg, &mats, &templates, &contact);
    let mut out = advice::dem(&cfg, &mats, &templates, &contact, &lim);
    if let Some(c) = &cfg.coupling {
        out.extend(advice::coupled(&paths, &cfg, c, &templates, &lim).unwrap());
    }
    out
}

fn topic<'a>(all: &'a [Advice], t: &str) -> &'a Advice {
    all.iter()
        .find(|a| a.topic == t)
        .unwrap_or_else(|| panic!("no advice on {t}: {all:#?}"))
}

#[test]
fn bundled_coupled_cases_keep_their_voidage_model() {
    // fluidisedBed h/d 2.29, packedBed 1.6, mullerBed 2.92 in its bottom rows (divided); liquidBed 2.0 (kernel, its
    // default since the kernel voidage passed more of its figures); settling 40 (centre)
    for (case, model, hd) in [
        ("fluidisedBed", "divided", 2.29),
        ("packedBed", "divided", 1.59),
        ("liquidBed", "kernel", 2.0),
        ("settling", "centre", 40.0),
        ("mullerBed", "divided", 2.92),
    ] {
        let dir = meshed_copy(case);
        let all = advise(&dir, |_| {});
        let v = topic(&all, "voidage");
        assert_eq!(v.level, Level::Holds, "{case}: {v}");
        assert!(v.text.contains(&format!("`{model}` suits")), "{case}: {v}");
        assert!(v.text.contains(&format!("h/d = {hd:.2}")), "{case}: {v}");
        common::cleanup(&dir);
    }
}

#[test]
fn a_lone_sphere_without_walls_has_no_contact_limit_on_dt() {
    // settling: one sphere, no wall, dt = 2.1 T_R: no collision to resolve, so neither the dt
    // nor the stiffness rule binds (the settling study's 10 false alarms); a floor or a second
    // sphere brings both back (a sphere settling onto a floor at terminal speed still touches it)
    let dir = meshed_copy("settling");
    let lone = advise(&dir, |_| {});
    for t in ["dt", "stiffness"] {
        let a = topic(&lone, t);
        assert_eq!(a.level, Level::Holds, "{a}");
        assert!(a.text.contains("no contact can happen"), "{a}");
    }
    let floor = advise(&dir, |v| {
        v["walls"] = serde_json::json!([{ "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1],
                                          "material": "particle", "name": "floor" }]);
    });
    assert_eq!(
        topic(&floor, "dt").level,
        Level::Warn,
        "{}",
        topic(&floor, "dt")
    );
    let two = advise(&dir, |v| {
        v["walls"] = serde_json::json!([]);
        v["insertion"][0]["count"] = serde_json::json!(2);
    });
    assert_eq!(
        topic(&two, "dt").level,
        Level::Warn,
        "{}",
        topic(&two, "dt")
    );
    common::cleanup(&dir);
}

#[test]
fn a_fluid_step_crossing_more_than_a_cell_is_warned() {
    // fluidisedBed: 1.875 m/s over a fluid fraction 0.4, cells 7.5 x 5 x 5 mm (h = V^(1/3)
    // = 5.72 mm): Co = 4.6875 dt_f / h = 0.41 at 5e-4 s (holds), 1.64 at 2e-3 s (the study's
    // blow-up at 0.42 s)
    let h = (7.5e-3f64 * 5e-3 * 5e-3).cbrt();
    let at = |dt: f64| {
        let dir = meshed_copy("fluidisedBed");
        let control = dir.join("system/controlDict");
        let text = std::fs::read_to_string(&control).unwrap();
        assert!(
            text.contains("deltaT          5e-4;"),
            "{}",
            control.display()
        );
        let text = text.replace("deltaT          5e-4;", &format!("deltaT          {dt:e};"));
        std::fs::write(&control, text).unwrap();
        let all = advise(&dir, |_| {});
        common::cleanup(&dir);
        topic(&all, "courant").clone()
    };
    let ok = at(5e-4);
    assert_eq!(ok.level, Level::Holds, "{ok}");
    let co: f64 = 1.875 / 0.4 * 5e-4 / h;
    assert!(
        ok.text.contains(&format!("through a bed {co:.3}")),
        "{ok}: expected Co {co:.3}"
    );
    let bad = at(2e-3);
    assert_eq!(bad.level, Level::Warn, "{bad}");
}

#[test]
fn centre_voidage_on_cells_under_three_diameters_is_warned() {
    let dir = meshed_copy("packedBed");
    let all = advise(&dir, |v| {
        v["coupling"]["voidage"] = serde_json::json!({"model": "centre"});
    });
    let v = topic(&all, "voidage");
    assert_eq!(v.level, Level::Warn, "{v}");
    assert!(v.text.contains("use `divided`"), "{v}");
    common::cleanup(&dir);
}

#[test]
fn particles_larger_than_the_cells_are_warned() {
    // liquidBed's 4 mm cells with 5 mm beads
    let dir = meshed_copy("liquidBed");
    let all = advise(&dir, |v| {
        for (_, t) in v["templates"].as_object_mut().unwrap() {
            t["radius"] = serde_json::json!(0.0025);
        }
    });
    let v = topic(&all, "voidage");
    assert_eq!(v.level, Level::Warn, "{v}");
    assert!(v.text.contains("cells smaller than the particles"), "{v}");
    common::cleanup(&dir);
}

#[test]
fn softening_glass_to_1e4_pa_is_warned_with_the_overlap() {
    // 2 mm glass beads of liquidBed at 1e4 Pa: peak overlap at 0.3 m/s far above 5%
    let dir = meshed_copy("liquidBed");
    let all = advise(&dir, |v| {
        for (_, m) in v["materials"].as_object_mut().unwrap() {
            m["youngs_modulus"] = serde_json::json!(1e4);
        }
    });
    let s = topic(&all, "stiffness");
    assert_eq!(s.level, Level::Warn, "{s}");
    // the figure: Hertz's peak overlap against the wall (m* = m, R* = r, both materials at
    // 1e4 Pa with liquidBed's Poisson ratio) over r, at the case's impact speed, to the 3
    // digits shown
    let cfg = Config::load(&dir.join("DEM/dem.json")).unwrap();
    let nu = cfg.materials.values().next().unwrap().poisson_ratio;
    assert!(cfg.materials.values().all(|m| m.poisson_ratio == nu));
    let t = cfg.templates.values().next().unwrap();
    let r = t.radius.unwrap();
    let rho = cfg.materials[&t.material].density.unwrap();
    let v = cfg
        .max_impact_speed
        .expect("liquidBed states its impact speed");
    let m = rho * foamdem::formulas::sphere_volume(r);
    let y_star = 1e4 / (2.0 * (1.0 - nu * nu));
    let q = hertz_peak_overlap(m, r, y_star, v) / r;
    assert!(
        q > 0.05,
        "the case must overlap more than the guard accepts: {q}"
    );
    let shown: f64 = s
        .text
        .split(" m/s is ")
        .nth(1)
        .unwrap()
        .split('%')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((shown / 100.0 - q).abs() / q < 5e-3, "{s}: expected {q}");
    common::cleanup(&dir);
}

#[test]
fn a_stiff_dem_case_is_told_how_far_it_could_soften() {
    // restitution: 0.43% peak overlap at 3.9 m/s: softening by (1% / q)^(5/2) reaches 1%
    let dir = meshed_copy("restitution");
    let all = advise(&dir, |_| {});
    let s = topic(&all, "stiffness");
    assert_ne!(s.level, Level::Warn, "{s}");
    assert!(s.text.contains("could be softened"), "{s}");
    common::cleanup(&dir);
}

#[test]
fn terminal_velocity_and_relaxation_time_follow_their_balance() {
    // liquidBed's beads: 2 mm glass (2500) in water (1000, 1e-6): Schiller-Naumann's balance
    // (rho_p - rho_f) g V = Cd rho_f u^2 A / 2 at the returned u to 1e-9
    let (d, rp, rf, nu, g) = (2e-3, 2500.0, 1000.0, 1e-6, 9.81);
    let u = advice::terminal_velocity(d, rp, rf, nu, g);
    let re = d * u / nu;
    let cd = 24.0 / re * (1.0 + 0.15 * re.powf(0.687));
    let weight = (rp - rf) * g * std::f64::consts::PI * d.powi(3) / 6.0;
    let drag = 0.5 * cd * rf * u * u * std::f64::consts::PI * d * d / 4.0;
    assert!(
        (drag - weight).abs() / weight < 1e-9,
        "drag {drag} weight {weight}"
    );
    // issue 16's table: u_t of these beads about 0.27 m/s at Re_t 535 (within 1%)
    assert!((re - 535.0).abs() / 535.0 < 0.01, "Re_t {re}");
    let dir = meshed_copy("liquidBed");
    let all = advise(&dir, |_| {});
    let drag = topic(&all, "drag");
    assert!(drag.text.contains(&format!("{:.3e} m/s", u)), "{drag}");
    common::cleanup(&dir);
}

#[test]
fn virtual_mass_is_suggested_in_water_and_not_in_air() {
    // 0.5 rho_f / rho_p: 20% for glass in water (liquidBed), 0.024% in air (fluidisedBed)
    let water = meshed_copy("liquidBed");
    let w = advise(&water, |_| {});
    let vm = topic(&w, "virtualMass");
    assert_eq!(vm.level, Level::Suggest, "{vm}");
    assert!(vm.text.contains("20.0%"), "{vm}");
    let air = meshed_copy("fluidisedBed");
    let a = advise(&air, |_| {});
    let vm = topic(&a, "virtualMass");
    assert_eq!(vm.level, Level::Holds, "{vm}");
    common::cleanup(&water);
    common::cleanup(&air);
}

/// The cost line's total, read from its text ("about X core s per simulated s").
fn cost_total(a: &Advice) -> f64 {
    a.text
        .strip_prefix("about ")
        .and_then(|t| t.split(' ').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("cost line without its total: {a}"))
}

#[test]
fn dem_cost_follows_the_model_for_a_bed_under_gravity() {
    // settlingBed: 3000 beads of r = 0.5 mm under gravity, skin 0.3 d, dt 2e-6 s, impact speed
    // 1.085 m/s (free fall over the 6 cm domain): n_pair = 0.6 (2 + 0.6)^3 / 2 = 5.2728 pairs
    // per particle, b = 2 v dt / (0.3 d) rebuilds per step; the module doc's closed form
    use foamdem::case::advice::cost::*;
    let dir = meshed_copy("settlingBed");
    let all = advise(&dir, |_| {});
    let a = topic(&all, "cost");
    let cfg = Config::load(&dir.join("DEM/dem.json")).unwrap();
    let mats = MaterialTable::new(&cfg.materials, &cfg.pair_overrides).unwrap();
    let templates = Template::all(&cfg.templates, &mats);
    let contact = cfg.contact.build();
    let lim = foamdem::case::build::limits(&cfg, &mats, &templates, &contact);
    let c = advice::dem_cost(&cfg, &templates, &lim).unwrap();
    let n_pair = 0.5 * 0.6 * 2.6f64.powi(3);
    assert!(
        (c.pairs - n_pair).abs() < 1e-12,
        "pairs {} expected {n_pair}",
        c.pairs
    );
    let b = 2.0 * lim.impact_speed * 2e-6 / (0.3 * 1e-3);
    assert!(
        (c.builds - b).abs() < 1e-12 * b,
        "builds {} expected {b}",
        c.builds
    );
    let expect = (STEP + 3000.0 * (PARTICLE + PAIR * n_pair + BUILD * b)) / 2e-6;
    assert!(
        (c.total() - expect).abs() < 1e-9 * expect,
        "{} expected {expect}",
        c.total()
    );
    // the line shows it to 3 digits
    assert!(
        (cost_total(a) - expect).abs() < 5e-3 * expect,
        "{a}: expected {expect}"
    );
    common::cleanup(&dir);
}

#[test]
fn coupled_cost_adds_the_exchanges_and_the_fluid_solve() {
    // fluidisedBed: its 2 x 30 x 90 = 5400 cells, fluid step = coupling interval = 5e-4 s,
    // DEM dt 2.5e-5 s; the fluid part (c_f0 + C c_cell) / dt_f and the exchanges
    // (N c_x + C c_xc) / t_x on top of the DEM's part
    use foamdem::case::advice::cost::*;
    let dir = meshed_copy("fluidisedBed");
    let all = advise(&dir, |_| {});
    let a = topic(&all, "cost");
    assert!(a.text.contains("(5400 cells)"), "{a}");
    let cfg = Config::load(&dir.join("DEM/dem.json")).unwrap();
    let mats = MaterialTable::new(&cfg.materials, &cfg.pair_overrides).unwrap();
    let templates = Template::all(&cfg.templates, &mats);
    let contact = cfg.contact.build();
    let lim = foamdem::case::build::limits(&cfg, &mats, &templates, &contact);
    let dem = advice::dem_cost(&cfg, &templates, &lim).unwrap();
    let n = dem.particles;
    let expect = dem.dem
        + (n * EXCHANGE_PARTICLE + 5400.0 * EXCHANGE_CELL) / 5e-4
        + (FLUID_STEP + 5400.0 * FLUID_CELL) / 5e-4;
    assert!(
        (cost_total(a) - expect).abs() < 5e-3 * expect,
        "{a}: expected {expect}"
    );
    common::cleanup(&dir);
}
