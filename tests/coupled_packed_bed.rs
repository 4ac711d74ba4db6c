//! cases/packedBed, reduced: a packed bed of spheres d = 1 mm (rho 2000) in a cylinder r = 12 mm,
//! fluid rho 10, nu 1.5e-4 (../shared/VALIDATION.md), the inlet velocity ramped through minimum
//! fluidisation, coupled to OpenFOAM serial and on 2 ranks.
//!
//! Reduction from the case: a tube of r = 8 mm instead of 12 mm with 4,444 particles instead of
//! 10,000 (the same bed height, about 20 mm: the floor and top layers, which the fluid carries
//! less well, weigh the same share; a bed of half the height misses the plateau by 4%), the
//! O-grid core 4 x 4 instead of 6 x 6 cells (the same 2 mm cells), settled for 0.2 s instead of
//! 0.3 s, the ramp 0 -> 0.018 m/s over 0.36 s instead of 0 -> 0.03 m/s over 1.2 s. Materials,
//! time steps, 1 mm cell layers and models as in the case, with the Gidaspow drag law (Ergun
//! below alpha 0.8).
//!
//! Figures, all from the run's own eps and L (L = 2 (mean z - floor), eps = 1 - N V_p/(A L),
//! A the inlet area OpenFOAM reports):
//! - dp = rho (p_inlet - p_outlet) against Ergun within 10% at U = 0.3, 0.5, 0.7 U_mf;
//! - the plateau (mean dp above 1.3 U_mf) within 3% of (W - buoyancy)/A;
//! - U_mf measured (the packed-bed line dp = k U meeting the plateau) within 10% of the
//!   Ergun-balance value of the packed bed;
//! - serial and 2 ranks: k and the plateau within 2% of each other;
//! - the inlet (superficialVelocityInlet, the bed resting on it) lets in exactly the ramp's
//!   superficial velocity: -sum(alphaPhi)/A against the table within 1e-9 relative;
//! - momentum of the particles above 1.3 U_mf, time-averaged: the fluid force plus the support
//!   of the floor and tube (post/dem_monitor.csv, the wall loads) equals their weight within 1%,
//!   and the floor carries less than 3% of it (the bed is fluidised, not resting).

mod ofside;
use ofside::*;
use std::path::Path;

const N: usize = 4444;
const D: f64 = 1e-3;
const RHO_P: f64 = 2000.0;
const RHO_F: f64 = 10.0;
const NU: f64 = 1.5e-4;
const G: f64 = 9.81;
const Z_FLOOR: f64 = 0.004;
const RAMP_END: f64 = 0.36;
const U_END: f64 = 0.018;
/// Samples (fluid steps = exchanges) averaged per velocity window.
const PACKED_BIN: usize = 20;

fn vp() -> f64 {
    std::f64::consts::PI / 6.0 * D.powi(3)
}

/// Ergun's pressure drop over a bed of height `l` and voidage `eps` at superficial velocity `u`.
fn ergun(u: f64, eps: f64, l: f64) -> f64 {
    let mu = RHO_F * NU;
    l * (150.0 * mu * u * (1.0 - eps).powi(2) / (D * D * eps.powi(3))
        + 1.75 * RHO_F * u * u * (1.0 - eps) / (D * eps.powi(3)))
}

/// One sample per fluid step: superficial velocity, pressure drop, voidage, bed height, and
/// the vertical forces on the particles over their weight: by the fluid, by the floor.
struct Sample {
    u: f64,
    fluid: f64,
    floor: f64,
    tube: f64,
    dp: f64,
    eps: f64,
    l: f64,
}

struct Run {
    samples: Vec<Sample>,
    area: f64,
}

fn numbers(line: &str) -> Vec<f64> {
    line.split(|c: char| c.is_whitespace() || c == '(' || c == ')')
        .filter(|t| !t.is_empty())
        .map(|t| t.parse().unwrap())
        .collect()
}

fn read_run(case: &Path) -> Run {
    let inlet =
        std::fs::read_to_string(case.join("postProcessing/inletValues/0/surfaceFieldValue.dat"))
            .expect("inlet values");
    let outlet =
        std::fs::read_to_string(case.join("postProcessing/outletValues/0/surfaceFieldValue.dat"))
            .expect("outlet values");
    let flux =
        std::fs::read_to_string(case.join("postProcessing/inletFlux/0/surfaceFieldValue.dat"))
            .expect("inlet flux");
    let monitor =
        std::fs::read_to_string(case.join("post/dem_monitor.csv")).expect("post/dem_monitor.csv");
    let area: f64 = inlet
        .lines()
        .find(|l| l.starts_with("# Area"))
        .and_then(|l| l.split(':').nth(1))
        .map(|v| v.trim().parse().unwrap())
        .expect("# Area in the inlet values");
    let pin: Vec<Vec<f64>> = inlet
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(numbers)
        .collect();
    let pout: Vec<Vec<f64>> = outlet
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(numbers)
        .collect();
    let q: Vec<Vec<f64>> = flux
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(numbers)
        .collect();
    // row k of the monitor: the particles at fluid time k * couplingTime (row 0 at t = 0);
    // the wall loads are the force of the particles on the wall, minus that on the particles
    let head: Vec<&str> = monitor.lines().next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).expect(name);
    let (cz, cf, cfl, ctu) = (
        col("mean_z"),
        col("fluid_force_z"),
        col("floor_Fz"),
        col("tube_Fz"),
    );
    let rows: Vec<Vec<f64>> = monitor
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let weight = N as f64 * vp() * RHO_P * G;
    let n = pin
        .len()
        .min(pout.len())
        .min(q.len())
        .min(rows.len().saturating_sub(1));
    let samples = (0..n)
        .map(|i| {
            // inlet line i is at time (i + 1) couplingTime: [t, p]; flux line [t, sum(alphaPhi)]
            let l = 2.0 * (rows[i + 1][cz] - Z_FLOOR);
            let u = -q[i][1] / area;
            let t = q[i][0];
            let table = U_END * t.min(RAMP_END) / RAMP_END;
            assert!(
                (u - table).abs() <= 1e-9 * table + 1e-15,
                "t = {t}: superficial velocity {u} m/s through the inlet, the table says {table}"
            );
            Sample {
                u,
                // the fluid force of the interval after the line, the walls' of the one before:
                // both of the interval from line i + 1 to i + 2
                fluid: rows[i + 1][cf] / weight,
                floor: -rows[(i + 2).min(rows.len() - 1)][cfl] / weight,
                dp: RHO_F * (pin[i][1] - pout[i][1]),
                eps: 1.0 - N as f64 * vp() / (area * l),
                l,
                tube: -rows[(i + 2).min(rows.len() - 1)][ctu] / weight,
            }
        })
        .collect();
    Run { samples, area }
}

/// The bed weight less buoyancy over the fluid's cross-section.
fn plateau_ref(area: f64) -> f64 {
    N as f64 * vp() * (RHO_P - RHO_F) * G / area
}

/// Root of Ergun(U) = W'/A for the packed bed (eps, L).
fn u_mf_ergun(eps: f64, l: f64, w: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if ergun(m, eps, l) < w {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

struct Figures {
    /// (U, dp measured, Ergun) at the test velocities
    points: Vec<(f64, f64, f64)>,
    /// packed-bed slope dp/U [Pa s/m]
    k: f64,
    plateau: f64,
    plateau_ref: f64,
    u_mf: f64,
    u_mf_ergun: f64,
    eps0: f64,
    l0: f64,
    /// above 1.3 U_mf, time-averaged, over the weight: fluid + floor + tube forces on the
    /// particles, and the floor's part
    support: f64,
    floor: f64,
}

fn figures(run: &Run) -> Figures {
    let s = &run.samples;
    let w = plateau_ref(run.area);
    let first = &s[..PACKED_BIN];
    let eps0 = first.iter().map(|x| x.eps).sum::<f64>() / PACKED_BIN as f64;
    let l0 = first.iter().map(|x| x.l).sum::<f64>() / PACKED_BIN as f64;
    let u_mf_e = u_mf_ergun(eps0, l0, w);
    let mut points = Vec::new();
    for f in [0.3, 0.5, 0.7] {
        let ut = f * u_mf_e;
        let win: Vec<&Sample> = s
            .iter()
            .filter(|x| (x.u - ut).abs() <= 0.05 * u_mf_e)
            .collect();
        assert!(win.len() >= 10, "{} samples near U = {ut}", win.len());
        let m = win.len() as f64;
        let u = win.iter().map(|x| x.u).sum::<f64>() / m;
        let dp = win.iter().map(|x| x.dp).sum::<f64>() / m;
        let erg = win.iter().map(|x| ergun(x.u, x.eps, x.l)).sum::<f64>() / m;
        points.push((u, dp, erg));
    }
    // the packed-bed line through the origin, least squares over U <= 0.7 U_mf
    let packed: Vec<&Sample> = s.iter().filter(|x| x.u <= 0.7 * u_mf_e).collect();
    let k = packed.iter().map(|x| x.dp * x.u).sum::<f64>()
        / packed.iter().map(|x| x.u * x.u).sum::<f64>();
    let fluid: Vec<&Sample> = s.iter().filter(|x| x.u >= 1.3 * u_mf_e).collect();
    assert!(fluid.len() >= 20, "{} samples above 1.3 U_mf", fluid.len());
    let m = fluid.len() as f64;
    let plateau = fluid.iter().map(|x| x.dp).sum::<f64>() / m;
    let support = fluid
        .iter()
        .map(|x| x.fluid + x.floor + x.tube)
        .sum::<f64>()
        / m;
    let floor = fluid.iter().map(|x| x.floor).sum::<f64>() / m;
    Figures {
        points,
        k,
        plateau,
        plateau_ref: w,
        u_mf: plateau / k,
        u_mf_ergun: u_mf_e,
        eps0,
        l0,
        support,
        floor,
    }
}

fn edit(file: &Path, pairs: &[(&str, &str)]) {
    let mut text = std::fs::read_to_string(file).unwrap();
    for (from, to) in pairs {
        assert!(text.contains(from), "{}: no `{from}`", file.display());
        text = text.replace(from, to);
    }
    std::fs::write(file, text).unwrap();
}

/// The reduced case in a temp dir, DEM and fluid settings edited (not yet meshed or settled).
fn reduced(tag: &str) -> Case {
    let case = copy_case("packedBed", tag);
    let count = format!("\"count\": {N},");
    for f in ["DEM/settle.json", "DEM/dem.json"] {
        edit(
            &case.join(f),
            &[
                ("\"count\": 10000,", count.as_str()),
                ("0.0125", "0.0085"),
                ("\"radius\": 0.012,", "\"radius\": 0.008,"),
            ],
        );
    }
    edit(
        &case.join("DEM/settle.json"),
        &[
            ("\"end_time\": 0.3,", "\"end_time\": 0.2,"),
            ("\"interval\": 0.3,", "\"interval\": 0.2,"),
        ],
    );
    edit(
        &case.join("DEM/dem.json"),
        // settled at 0.2 s, then RAMP_END of fluid time: the coupled run's span must be
        // OpenFOAM's (the handshake refuses a difference)
        &[("\"end_time\": 1.5,", "\"end_time\": 0.56,")],
    );
    set_entry(&case.join("system/blockMeshDict"), "R", "8");
    set_entry(&case.join("system/blockMeshDict"), "nSq", "4");
    set_entry(
        &case.join("system/controlDict"),
        "endTime",
        &RAMP_END.to_string(),
    );
    edit(
        &case.join("0/U"),
        &[(
            "(1.2    (0 0 0.03))",
            &format!("({RAMP_END} (0 0 {U_END}))"),
        )],
    );
    case
}

fn coupled_run(case: &Path, n: usize) -> Run {
    sh_ok(case, "blockMesh > log.blockMesh 2>&1");
    if n > 1 {
        sh_ok(case, "decomposePar -force > log.decomposePar 2>&1");
    }
    let par = if n > 1 { "-parallel" } else { "" };
    let r = sh_ok(
        case,
        &format!(
            "timeout -k 5 200 mpirun --oversubscribe -np {n} demPimpleFoam {par} : -np 1 \"$FOAMDEM\" run . > log.coupled 2>&1; rc=$?; tail -40 log.coupled; exit $rc"
        ),
    );
    assert!(
        r.log.contains("coupling overhead"),
        "no timing table:\n{}",
        r.log
    );
    eprintln!(
        "packed bed, {n} OpenFOAM rank(s): coupled run {:.1} s",
        r.elapsed.as_secs_f64()
    );
    let run = read_run(case);
    // every fluid step but the last has the particles of the same instant
    let expect = (RAMP_END / 1e-3).round() as usize - 1;
    assert_eq!(run.samples.len(), expect, "fluid steps recorded");
    run
}

fn report(tag: &str, f: &Figures) {
    eprintln!(
        "{tag}: packed eps {:.4}, L {:.2} mm; U_mf Ergun balance {:.5} m/s, measured {:.5} m/s ({:+.1}%)",
        f.eps0,
        1e3 * f.l0,
        f.u_mf_ergun,
        f.u_mf,
        100.0 * (f.u_mf / f.u_mf_ergun - 1.0)
    );
    for (u, dp, erg) in &f.points {
        eprintln!(
            "{tag}:   U {u:.5} m/s: dp {dp:.2} Pa, Ergun {erg:.2} Pa ({:+.1}%)",
            100.0 * (dp / erg - 1.0)
        );
    }
    eprintln!(
        "{tag}: plateau {:.2} Pa, W'/A {:.2} Pa ({:+.2}%); packed slope {:.1} Pa s/m",
        f.plateau,
        f.plateau_ref,
        100.0 * (f.plateau / f.plateau_ref - 1.0),
        f.k
    );
    eprintln!(
        "{tag}: above 1.3 U_mf, (fluid + floor + tube force) / weight {:.4}, floor {:.4}",
        f.support, f.floor
    );
}

fn check(tag: &str, f: &Figures) {
    for (u, dp, erg) in &f.points {
        assert!(
            (dp / erg - 1.0).abs() < 0.10,
            "{tag}: dp {dp} Pa vs Ergun {erg} Pa at U = {u} m/s"
        );
    }
    assert!(
        (f.plateau / f.plateau_ref - 1.0).abs() < 0.03,
        "{tag}: plateau {} Pa vs W'/A {} Pa",
        f.plateau,
        f.plateau_ref
    );
    assert!(
        (f.u_mf / f.u_mf_ergun - 1.0).abs() < 0.10,
        "{tag}: U_mf {} vs Ergun balance {}",
        f.u_mf,
        f.u_mf_ergun
    );
    assert!(
        (f.support - 1.0).abs() < 0.01,
        "{tag}: fluid and walls carry {} of the particles' weight on average",
        f.support
    );
    assert!(
        f.floor < 0.03,
        "{tag}: the floor carries {} of the weight above 1.3 U_mf",
        f.floor
    );
}

#[test]
fn reduced_packed_bed_ergun_plateau_u_mf() {
    let _g = setup();
    let serial = reduced("serial");
    let par = reduced("2ranks");
    // DEM alone: settle once, both coupled runs resume from the same particles
    let r = sh_ok(
        &serial,
        "timeout -k 5 120 \"$FOAMDEM\" run DEM/settle.json > log.settle 2>&1 || { tail log.settle; exit 1; }; \
         cp restart/restart_*.bin restart/settled.bin",
    );
    eprintln!("packed bed: DEM settling {:.1} s", r.elapsed.as_secs_f64());
    std::fs::create_dir_all(par.join("restart")).unwrap();
    std::fs::copy(
        serial.join("restart/settled.bin"),
        par.join("restart/settled.bin"),
    )
    .unwrap();

    let f1 = figures(&coupled_run(&serial, 1));
    report("serial", &f1);
    let f2 = figures(&coupled_run(&par, 2));
    report("2 ranks", &f2);
    check("serial", &f1);
    check("2 ranks", &f2);
    assert!(
        (f1.k / f2.k - 1.0).abs() < 0.02,
        "packed slope serial {} vs 2 ranks {}",
        f1.k,
        f2.k
    );
    assert!(
        (f1.plateau / f2.plateau - 1.0).abs() < 0.02,
        "plateau serial {} vs 2 ranks {}",
        f1.plateau,
        f2.plateau
    );
}
