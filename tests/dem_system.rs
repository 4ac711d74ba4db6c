//! Whole-run properties: energy conservation of an elastic gas, a settling bed at rest,
//! bit-identical restart and thread counts, particles leaving the domain.

mod dem_support;
use dem_support::*;
use foamdem::dem::materials::effective_youngs;
use foamdem::dem::particles::V3;
use foamdem::dem::rng::Rng;
use foamdem::dem::sim::Simulation;
use foamdem::io::config::Config;
use foamdem::io::restart;

fn box_walls(lo: f64, hi: f64, top: bool) -> String {
    let mut w = vec![
        format!(
            r#"{{ "type": "plane", "point": [0, 0, {lo}], "normal": [0, 0, 1], "material": "w" }}"#
        ),
        format!(
            r#"{{ "type": "plane", "point": [{lo}, 0, 0], "normal": [1, 0, 0], "material": "w" }}"#
        ),
        format!(
            r#"{{ "type": "plane", "point": [{hi}, 0, 0], "normal": [-1, 0, 0], "material": "w" }}"#
        ),
        format!(
            r#"{{ "type": "plane", "point": [0, {lo}, 0], "normal": [0, 1, 0], "material": "w" }}"#
        ),
        format!(
            r#"{{ "type": "plane", "point": [0, {hi}, 0], "normal": [0, -1, 0], "material": "w" }}"#
        ),
    ];
    if top {
        w.push(format!(
            r#"{{ "type": "plane", "point": [0, 0, {hi}], "normal": [0, 0, -1], "material": "w" }}"#
        ));
    }
    w.join(",\n")
}

/// Hertz elastic potential energy 8/15 Y* sqrt(R*) dn^(5/2) of every contact.
fn hertz_potential(sim: &Simulation, y_pp: f64, y_pw: f64, lo: f64, hi: f64) -> f64 {
    let p = &sim.particles;
    let mut u = 0.0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = p.radius[i] + p.radius[j] - (p.x[i] - p.x[j]).norm();
            if d > 0.0 {
                let r = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
                u += 8.0 / 15.0 * y_pp * r.sqrt() * d.powf(2.5);
            }
        }
        for k in 0..3 {
            for d in [
                p.radius[i] - (p.x[i][k] - lo),
                p.radius[i] - (hi - p.x[i][k]),
            ] {
                if d > 0.0 {
                    u += 8.0 / 15.0 * y_pw * p.radius[i].sqrt() * d.powf(2.5);
                }
            }
        }
    }
    u
}

#[test]
fn elastic_gas_in_a_closed_box_keeps_its_energy() {
    // e = 1, no friction, no gravity: kinetic + elastic energy constant within 1e-4 over 1e5 steps;
    // dt = 2e-6 s gives about 90 steps per contact at the fastest impacts (4e-6 s drifted 1.1e-4)
    let (e_mod, nu, rho) = (1e7, 0.3, 2500.0);
    let json = two_material_case(
        (e_mod, nu, 1.0, 0.0, rho),
        (e_mod, nu, 1.0, 0.0),
        &format!(
            r#""walls": [{}], "contact": {{ "model": "hertzMindlin" }}, "gravity": [0, 0, 0], "dt": 2e-6, "end_time": 1.0,
               "insertion": [{{ "type": "pack", "template": "t", "count": 80, "region": {{ "type": "box", "min": [0, 0, 0], "max": [0.012, 0.012, 0.012] }} }}]"#,
            box_walls(0.0, 0.012, true)
        ),
    );
    let mut sim = sim_from(
        &json
            .replace("[-1, -1, -1]", "[-0.001, -0.001, -0.001]")
            .replace("[1, 1, 1]", "[0.013, 0.013, 0.013]"),
    );
    let mut rng = Rng::new(3);
    for v in sim.particles.v.iter_mut() {
        *v = V3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
    }
    sim.refresh_forces().unwrap();
    let y_pp = effective_youngs(e_mod, nu, e_mod, nu);
    let e0 = sim.particles.kinetic_energy() + hertz_potential(&sim, y_pp, y_pp, 0.0, 0.012);
    sim.advance(100_000).unwrap();
    let e1 = sim.particles.kinetic_energy() + hertz_potential(&sim, y_pp, y_pp, 0.0, 0.012);
    eprintln!(
        "elastic gas: E0 = {e0:.9e} J, E1 = {e1:.9e} J, relative change {:.3e}",
        (e1 - e0) / e0
    );
    assert_eq!(sim.particles.len(), 80);
    assert!(rel(e1, e0) < 1e-4, "energy drift {}", rel(e1, e0));
}

fn settling_case(threads: Option<usize>, count: usize) -> String {
    let (e_mod, nu, rho) = (1e9, 0.3, 2500.0);
    let t = threads
        .map(|t| format!(r#""threads": {t},"#))
        .unwrap_or_default();
    two_material_case(
        (e_mod, nu, 0.3, 0.5, rho),
        (e_mod, nu, 0.3, 0.5),
        &format!(
            r#""walls": [{}], "contact": {{ "model": "hertzMindlin" }}, "dt": 8e-7, "end_time": 1.0, {t}
               "insertion": [{{ "type": "pack", "template": "t", "count": {count}, "region": {{ "type": "box", "min": [0, 0, 0], "max": [0.016, 0.016, 0.03] }} }}]"#,
            box_walls(0.0, 0.016, false)
        ),
    )
    .replace("[-1, -1, -1]", "[-0.001, -0.001, -0.001]")
    .replace("[1, 1, 1]", "[0.017, 0.017, 0.04]")
    .replace("\"radius\": 0.001", "\"radius\": 0.0005")
}

#[test]
fn settling_bed_comes_to_rest_without_loss_or_deep_overlap() {
    // 2000 spheres d = 1 mm dropped into a box come to rest (no particle has the kinetic
    // energy to rise by 1% of its diameter: v^2 / (2 g d) < 0.01) within 0.4 s (checked every
    // 0.025 s from 0.25 s: without rolling resistance the last spheres rolling on top of the
    // bed stop at a time that depends on round-off: 0.25-0.29 s seen), none lost, no overlap
    // above 1% of a radius
    let mut sim = sim_from(&settling_case(None, 2000));
    let n0 = sim.particles.len();
    let vmax_of = |sim: &Simulation| sim.particles.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let at_rest = |v: f64| v * v / (2.0 * 9.81 * 0.001) < 0.01;
    sim.advance((0.25 / sim.dt).round() as u64).unwrap();
    while !at_rest(vmax_of(&sim)) && sim.time < 0.4 - 1e-9 {
        sim.advance((0.025 / sim.dt).round() as u64).unwrap();
    }
    let p = &sim.particles;
    let vmax = vmax_of(&sim);
    let mut worst = 0.0f64;
    for &[i, j] in &sim.nbr.pairs {
        let (i, j) = (i as usize, j as usize);
        let d = p.radius[i] + p.radius[j] - (p.x[i] - p.x[j]).norm();
        worst = worst.max(d / p.radius[i].min(p.radius[j]));
    }
    for i in 0..p.len() {
        worst = worst.max((p.radius[i] - p.x[i][2]) / p.radius[i]);
    }
    eprintln!(
        "settling bed at t = {:.3} s: {} of {n0} particles, max speed {vmax:.3e} m/s, worst overlap {:.3}% of r",
        sim.time,
        p.len(),
        100.0 * worst
    );
    assert_eq!(p.len(), n0, "particles lost");
    assert_eq!(sim.removed, 0);
    let rise = vmax * vmax / (2.0 * 9.81 * 0.001);
    assert!(
        rise < 0.01,
        "not at rest: max speed {vmax} m/s could lift a particle {rise} diameters"
    );
    assert!(worst < 0.01, "overlap {worst} of a radius");

    // at rest the walls carry the weight: the mean force of the particles on all walls over
    // 0.01 s is (0, 0, -M g) within 0.1% of M g (the floor most of it, the side walls by friction)
    sim.take_wall_loads();
    sim.advance((0.01 / sim.dt).round() as u64).unwrap();
    let loads = sim.take_wall_loads();
    let total: V3 = loads.iter().sum();
    let weight = sim.particles.mass.iter().sum::<f64>() * 9.81;
    eprintln!(
        "settling bed wall loads / M g: floor {:.5}, all walls ({:.2e}, {:.2e}, {:.5})",
        loads[0][2] / weight,
        total[0] / weight,
        total[1] / weight,
        total[2] / weight
    );
    assert!(
        (total - V3::new(0.0, 0.0, -weight)).norm() < 1e-3 * weight,
        "wall loads {total:?} N, weight {weight} N"
    );
}

fn state(sim: &Simulation) -> (Vec<u64>, Vec<V3>, Vec<V3>, Vec<V3>) {
    let p = &sim.particles;
    (p.id.clone(), p.x.clone(), p.v.clone(), p.w.clone())
}

#[test]
fn one_and_two_threads_give_identical_states() {
    let mut a = sim_from(&settling_case(Some(1), 1500));
    let mut b = sim_from(&settling_case(Some(2), 1500));
    a.advance(20_000).unwrap();
    b.advance(20_000).unwrap();
    assert!(state(&a) == state(&b), "1 and 2 threads differ");
}

/// The team's work compiled for AVX2 + FMA (`Team::run_avx2`, chosen at run time) gives the
/// bits of the generic path: Hertz-Mindlin with rolling springs (EPSD) and walls, 2 threads.
/// On a CPU without AVX2 + FMA both runs take the generic path (said on stderr).
#[test]
fn avx2_and_generic_kernels_give_identical_states() {
    use foamdem::dem::team::{force_kernel_isa, Isa};
    let json = settling_case(Some(2), 1500)
        .replace(r#""contact": { "model": "hertzMindlin" }"#, r#""contact": { "model": "hertzMindlin" }, "rolling": { "model": "epsd", "damping_ratio": 0.3 }"#)
        .replace("\"rolling_friction\": 0.0", "\"rolling_friction\": 0.1");
    let mut a = sim_from(&json);
    let mut b = sim_from(&json);
    force_kernel_isa(Isa::Generic);
    a.advance(20_000).unwrap();
    let isa = force_kernel_isa(Isa::Avx2Fma);
    if isa != Isa::Avx2Fma {
        eprintln!(
            "avx2_and_generic_kernels_give_identical_states: no AVX2 + FMA here, both generic"
        );
    }
    b.advance(20_000).unwrap();
    assert!(a.particles.len() > 1000, "{} particles", a.particles.len());
    assert!(
        state(&a) == state(&b),
        "the AVX2 + FMA and generic kernels differ"
    );
}

#[test]
fn sharing_steps_on_fewer_threads_gives_the_same_state() {
    // a coupled run does each interval's first steps on one thread while OpenFOAM solves,
    // the rest on two: every interval split so must reproduce advance() bit for bit
    let mut a = sim_from(&settling_case(Some(2), 1500));
    let mut b = sim_from(&settling_case(Some(2), 1500));
    for _ in 0..40 {
        a.advance(500).unwrap();
        b.advance_on_few(170, 1).unwrap();
        b.advance(330).unwrap();
    }
    assert_eq!(b.threads(), 2);
    assert!(
        state(&a) == state(&b),
        "split intervals differ from whole ones"
    );
}

#[test]
fn restart_resumes_bit_identically() {
    // a scene with rolling springs (EPSD), a moving wall and rate insertion: 2N steps straight
    // equal N steps + restart file + N steps, bit for bit
    let json = settling_case(None, 600)
        .replace(r#""contact": { "model": "hertzMindlin" }"#, r#""contact": { "model": "hertzMindlin" }, "rolling": { "model": "epsd", "damping_ratio": 0.3 }"#)
        .replace("\"rolling_friction\": 0.0", "\"rolling_friction\": 0.1")
        .replace(
            r#""insertion": ["#,
            r#""insertion": [{ "type": "rate", "template": "t", "particles_per_second": 20000, "start": 0.0, "end": 0.02, "region": { "type": "box", "min": [0, 0, 0.03], "max": [0.016, 0.016, 0.04] } },"#,
        )
        .replace(
            r#""normal": [1, 0, 0], "material": "w" }"#,
            r#""normal": [1, 0, 0], "material": "w", "velocity": [0.01, 0, 0] }"#,
        );
    let cfg = Config::parse(&json, "test").unwrap();
    let n = 6000;
    let mut straight = Simulation::from_config(&cfg).unwrap();
    straight.advance(2 * n).unwrap();

    let mut first = Simulation::from_config(&cfg).unwrap();
    first.advance(n).unwrap();
    let dir = std::env::temp_dir().join(format!("foamdem-restart-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("r.bin");
    restart::write(&first, &file).unwrap();
    drop(first);
    let mut resumed = Simulation::from_config_unstarted(&cfg).unwrap();
    restart::read(&mut resumed, &file).unwrap();
    resumed.advance(n).unwrap();
    std::fs::remove_dir_all(&dir).ok();

    assert!(
        straight.particles.len() > 600,
        "rate insertion inserted nothing"
    );
    assert_eq!(straight.step, resumed.step);
    assert!(state(&straight) == state(&resumed), "restarted run differs");
    assert!(
        straight.nbr.roll == resumed.nbr.roll && straight.wall_contacts == resumed.wall_contacts
    );
}

#[test]
fn particles_leaving_the_domain_are_removed_and_counted() {
    // no floor: everything falls out through the bottom of the domain
    let json = settling_case(None, 200).replace(
        r#"{ "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "w" },"#,
        "",
    );
    let mut sim = sim_from(&json);
    sim.advance((0.2 / sim.dt) as u64).unwrap();
    assert_eq!(sim.particles.len(), 0);
    assert_eq!(sim.removed, 200);
}

/// A fully periodic box of overlapping spheres with random velocities and spins, cut into an
/// odd number of slabs that wrap (the case where the last slab gets a colour of its own):
/// each particle's force and torque equal the sum over all pairs found by brute force
/// (minimum image, no neighbour list) to 1e-12 of the largest force; the total force is zero
/// (Newton's third law); and 1 and 2 threads keep identical states over 2000 steps.
#[test]
fn periodic_slabs_give_all_pair_forces_and_identical_threads() {
    use foamdem::dem::contact::{pair_force, HertzMindlin, NoRolling};
    use foamdem::dem::sim::{pair_geometry, Kinematics};
    // a 5 x 5 mm cross-section and a packing fraction of 0.27 before the radii grow
    let (side, count) = (0.005, |lx: f64| {
        (lx * 0.005 * 0.005 * 0.27 / (4.0 / 3.0 * std::f64::consts::PI * 0.0004f64.powi(3)))
            as usize
    });
    let case = |lx: f64, threads: usize| {
        let json = two_material_case(
            (1e7, 0.3, 0.5, 0.4, 2500.0),
            (1e7, 0.3, 0.5, 0.4),
            &format!(
                r#""contact": {{ "model": "hertzMindlin" }}, "dt": 2e-6, "end_time": 1.0, "gravity": [0, 0, 0], "threads": {threads},
                   "insertion": [{{ "type": "pack", "template": "t", "count": {}, "seed": 7, "region": {{ "type": "box", "min": [0, 0, 0], "max": [{lx}, {side}, {side}] }} }}]"#, count(lx)
            ),
        )
        .replace(
            r#""domain": { "min": [-1, -1, -1], "max": [1, 1, 1] }"#,
            &format!(r#""domain": {{ "min": [0, 0, 0], "max": [{lx}, {side}, {side}], "periodic": [true, true, true] }}"#),
        )
        .replace("\"radius\": 0.001", "\"radius\": 0.0004");
        let mut sim = sim_from(&json);
        // overlaps: radii grown by 25 %; random velocities and spins
        let mut rng = Rng::new(11);
        let p = &mut sim.particles;
        for i in 0..p.len() {
            p.radius[i] *= 1.25;
            p.v[i] = V3::new(
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
            ) * 0.2;
            p.w[i] = V3::new(
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
            ) * 200.0;
        }
        sim.refresh_forces().unwrap();
        sim
    };
    // a box length along x whose slab count is odd (the slab axis is x, the longest; counts
    // of 8 and more are rounded to a multiple of 4, so 5 or 7)
    let lx = (0..40)
        .map(|k| 0.0055 + 0.0001 * k as f64)
        .find(|&lx| {
            let s = case(lx, 1);
            let n = s.nbr.slab_start.len() - 1;
            s.nbr.slab_wrap && n % 2 == 1 && n >= 5
        })
        .expect("some length gives an odd number of wrapping slabs");
    let mut a = case(lx, 1);
    let n = a.particles.len();
    // brute force over all pairs
    let p = &a.particles;
    let kin = Kinematics {
        x: &p.x,
        v: &p.v,
        w: &p.w,
        radius: &p.radius,
        mass: &p.mass,
        material: &p.material,
    };
    let (mut f, mut t) = (vec![V3::zeros(); n], vec![V3::zeros(); n]);
    let mut contacts = 0;
    for i in 0..n {
        for j in i + 1..n {
            if let Some((c, ai, aj)) = pair_geometry(&kin, &a.domain, i, j) {
                let pm = a
                    .materials
                    .pair(p.material[i] as usize, p.material[j] as usize);
                let (mut sh, mut rl) = (V3::zeros(), V3::zeros());
                let pf = pair_force(
                    &HertzMindlin,
                    &NoRolling,
                    pm,
                    &c,
                    ai,
                    aj,
                    &mut sh,
                    &mut rl,
                    a.dt,
                );
                f[i] += pf.f;
                f[j] -= pf.f;
                t[i] += pf.t_i;
                t[j] += pf.t_j;
                contacts += 1;
            }
        }
    }
    let fmax = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let tmax = t.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let df = (0..n).map(|i| (p.f[i] - f[i]).norm()).fold(0.0, f64::max);
    let dt = (0..n).map(|i| (p.t[i] - t[i]).norm()).fold(0.0, f64::max);
    let total: V3 = p.f.iter().sum();
    eprintln!(
        "periodic slabs: {} slabs, {n} particles, {contacts} contacts; max |F - F_brute| / max|F| = {:.2e}, torque {:.2e}, |sum F| / max|F| = {:.2e}",
        a.nbr.slab_start.len() - 1,
        df / fmax,
        dt / tmax,
        total.norm() / fmax
    );
    assert!(
        contacts > n,
        "too few contacts ({contacts}) for a meaningful test"
    );
    assert!(
        df <= 1e-12 * fmax,
        "force differs from brute force by {df} (max {fmax})"
    );
    assert!(
        dt <= 1e-12 * tmax,
        "torque differs from brute force by {dt} (max {tmax})"
    );
    assert!(
        total.norm() <= 1e-12 * fmax * n as f64,
        "sum of forces {total:?}"
    );
    // threads
    let mut b = case(lx, 2);
    a.advance(2000).unwrap();
    b.advance(2000).unwrap();
    assert!(state(&a) == state(&b), "1 and 2 threads differ");
}
