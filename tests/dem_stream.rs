//! Stream insertion through a face (issue 12): the mass rate over the window and through a
//! plane below the face in the steady state of a free-falling stream (within 1%), the number
//! rate exact over the window, no overlaps between inserted particles or with a wall beside
//! the face, the particles that found no room counted and reported (a lid packed in front of
//! the face), and the checks of `validate`.

mod dem_support;
use dem_support::*;
use foamdem::dem::insertion::{uninserted, uninserted_lines};
use foamdem::dem::sim::Simulation;
use foamdem::io::config::Config;
use std::collections::HashSet;

const RHO: f64 = 2500.0;

/// A case in an open box [-0.05, 0.05]^2 x [0, 0.3] with a template "t" of radius 1 mm (or
/// the given template JSON), `extra` after the domain.
fn case(template: &str, extra: &str) -> String {
    two_material_case((1e8, 0.3, 0.5, 0.3, RHO), (1e8, 0.3, 0.5, 0.3), extra)
        .replace(
            r#""domain": { "min": [-1, -1, -1], "max": [1, 1, 1] }"#,
            r#""domain": { "min": [-0.05, -0.05, 0], "max": [0.05, 0.05, 0.3] }"#,
        )
        .replace(r#"{ "material": "p", "radius": 0.001 }"#, template)
}

fn figure(name: &str, value: f64, reference: f64, source: &str, tol: f64, unit: &str) -> bool {
    let ok = rel(value, reference) <= tol;
    eprintln!(
        "figure: stream/{name} = {value:.6e} {unit}; reference {reference:.6e} ({source}); tolerance {:.1}%; {}",
        tol * 100.0,
        if ok { "pass" } else { "MISS" }
    );
    ok
}

#[test]
fn the_mass_rate_holds_over_the_window_and_through_a_plane_below_the_face() {
    // a disc of radius 20 mm at z = 0.25 m, downward at 1 m/s, 0.05 kg/s over [0, 0.2] s, radii
    // uniform in [0.8, 1.2] mm (a dilute stream: solid fraction 0.05 / (2500 pi 0.02^2 1) = 1.6%)
    let rate = 0.05;
    let json = case(
        r#"{ "material": "p", "distribution": { "type": "uniform", "min": 0.0008, "max": 0.0012 } }"#,
        r#""dt": 1e-5, "end_time": 0.2, "contact": { "model": "hertzMindlin" },
           "insertion": [ { "type": "stream", "template": "t", "kg_per_second": 0.05, "start": 0.0, "end": 0.2,
               "velocity": [0, 0, -1], "speed_spread": 0.1, "cone_angle": 3,
               "face": { "type": "disc", "centre": [0, 0, 0.25], "normal": [0, 0, 1], "radius": 0.02 } } ]"#,
    );
    let mut sim = sim_from(&json);
    // the mass whose centres cross z = 0.15 (0.1 m below the face; the stream's head reaches
    // it at about 0.06 s) during the steady window [0.08, 0.2] s, sampled every 5 steps
    let (plane, t_a, t_b) = (0.15, 0.08, 0.2);
    let mut crossed = HashSet::new();
    let mut mass_through = 0.0;
    while sim.time < 0.2 - 1e-9 {
        sim.advance(5).unwrap();
        let p = &sim.particles;
        for i in 0..p.len() {
            if p.x[i][2] < plane && crossed.insert(p.id[i]) && sim.time > t_a + 1e-9 {
                mass_through += p.mass[i];
            }
        }
    }
    let ins = &sim.inserters[0];
    assert_eq!(
        ins.missed, 0,
        "a dilute stream finds room for every particle"
    );
    let a = figure(
        "massOverWindow",
        ins.inserted_mass,
        rate * 0.2,
        "kg_per_second x window",
        0.01,
        "kg",
    );
    let b = figure(
        "massRateThroughPlane",
        mass_through / (t_b - t_a),
        rate,
        "kg_per_second",
        0.01,
        "kg/s",
    );
    assert!(a && b);
}

#[test]
fn the_number_rate_is_exact_over_the_window() {
    // 3333 particles/s over [0.01, 0.05] s = 133.32: 133, whatever the interval (0.003 s does
    // not divide the window: the last interval is short) and the step
    for interval in ["", r#", "interval": 0.003"#] {
        let json = case(
            r#"{ "material": "p", "radius": 0.001 }"#,
            &format!(
                r#""dt": 1e-5, "end_time": 0.06, "contact": {{ "model": "hertzMindlin" }},
               "insertion": [ {{ "type": "stream", "template": "t", "particles_per_second": 3333, "start": 0.01, "end": 0.05,
                   "velocity": [0.5, 0, -2]{interval},
                   "face": {{ "type": "rectangle", "centre": [0, 0, 0.25], "normal": [0, 0, 1], "sizes": [0.03, 0.02] }} }} ]"#
            ),
        );
        let mut sim = sim_from(&json);
        sim.advance(6000).unwrap();
        let ins = &sim.inserters[0];
        eprintln!(
            "figure: stream/numberOverWindow{} = {} particles; reference 133 (floor(3333 x 0.04)); tolerance 0; {}",
            if interval.is_empty() { "" } else { "_interval3ms" },
            ins.inserted,
            if ins.inserted == 133 { "pass" } else { "MISS" }
        );
        assert_eq!(ins.missed, 0);
        assert_eq!(ins.inserted, 133);
        assert!(ins.done);
    }
}

/// The deepest overlap of any pair (brute force) [m], and the deepest reach of a particle
/// through the plane x = wall_x (its centre nearer than its radius).
fn deepest(sim: &Simulation, wall_x: f64) -> (f64, f64) {
    let p = &sim.particles;
    let mut pair = f64::NEG_INFINITY;
    let mut wall = f64::NEG_INFINITY;
    for i in 0..p.len() {
        wall = wall.max(p.radius[i] - (p.x[i][0] - wall_x));
        for j in i + 1..p.len() {
            pair = pair.max(p.radius[i] + p.radius[j] - (p.x[i] - p.x[j]).norm());
        }
    }
    (pair, wall)
}

#[test]
fn inserted_particles_never_overlap_each_other_or_a_wall_beside_the_face() {
    // a rectangular face whose edge x = -0.01 lies on a plane wall, at a rate far beyond what
    // the slab behind it holds (10^6 particles/s: 2,400 due per interval of 2.4 ms), with
    // speed and direction spread; the intervals are inserted again and again with the
    // particles held where they were placed (no step between), so the slab fills up: every
    // pair and the wall checked by brute force
    let json = case(
        r#"{ "material": "p", "distribution": { "type": "uniform", "min": 0.0008, "max": 0.0012 } }"#,
        r#""dt": 1e-5, "end_time": 0.02, "contact": { "model": "hertzMindlin" },
           "walls": [ { "type": "plane", "point": [-0.01, 0, 0], "normal": [1, 0, 0], "material": "w" } ],
           "insertion": [ { "type": "stream", "template": "t", "particles_per_second": 1e6, "start": 0.0, "end": 0.02,
               "velocity": [0, 0, -1], "speed_spread": 0.2, "cone_angle": 10,
               "face": { "type": "rectangle", "centre": [0, 0, 0.25], "edges": [[0.02, 0, 0], [0, 0.02, 0]] } } ]"#,
    );
    let mut sim = sim_from(&json);
    let period = 2.4e-3;
    for k in 1..4 {
        let t = k as f64 * period;
        let dt = sim.dt;
        sim.inserters[0]
            .insert_due(
                0,
                t,
                dt,
                &mut sim.particles,
                &sim.templates,
                &sim.walls,
                &sim.domain,
            )
            .unwrap();
    }
    let ins = &sim.inserters[0];
    let n = sim.particles.len();
    eprintln!(
        "{n} particles placed, {} not inserted of {} due",
        ins.missed,
        4 * 2400
    );
    assert_eq!(ins.inserted as usize, n);
    assert_eq!(
        ins.inserted + ins.missed,
        4 * 2400,
        "every due particle placed or counted"
    );
    assert!(
        n > 100 && ins.missed > 0,
        "{n} placed, {} missed",
        ins.missed
    );
    let (pair, wall) = deepest(&sim, -0.01);
    // touching is not overlapping to round-off (1e-12 of the diameter)
    let ok = pair <= 2.4e-15 && wall <= 0.0;
    eprintln!(
        "figure: stream/deepestInitialOverlap = {pair:.3e} m (pairs), {wall:.3e} m (wall); reference 0 (no overlap); tolerance 2.4e-15 m (round-off); {}",
        if ok { "pass" } else { "MISS" }
    );
    assert!(ok);
    // laterally: every particle crosses the face no nearer its rim than its radius
    let p = &sim.particles;
    for i in 0..p.len() {
        let (x, v, r) = (p.x[i], p.v[i], p.radius[i]);
        let q = x - v * ((x[2] - 0.25) / v[2]);
        assert!(
            q[0].abs() <= 0.01 - r + 1e-12 && q[1].abs() <= 0.01 - r + 1e-12,
            "{q:?} {r}"
        );
    }
}

#[test]
fn a_blocked_face_counts_and_reports_the_particles_not_inserted() {
    // a lid: a simple cubic lattice of touching spheres (spacing = diameter: no hole holds a
    // sphere) over the face and the slab behind it, at rest without gravity; the stream, 5000
    // particles/s over [0, 0.01] s, finds no room: all 50 are counted, none inserted
    let dir = std::env::temp_dir().join(format!("foamdem-test-stream-lid-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("DEM")).unwrap();
    let json = case(
        r#"{ "material": "p", "radius": 0.001 }"#,
        r#""dt": 1e-5, "end_time": 0.012, "gravity": [0, 0, 0], "contact": { "model": "hertzMindlin" },
           "output": { "progress_seconds": 0.001 },
           "insertion": [
             { "type": "lattice", "template": "t", "spacing": 0.002,
               "region": { "type": "box", "min": [-0.014, -0.014, 0.244], "max": [0.014, 0.014, 0.26] } },
             { "type": "stream", "template": "t", "particles_per_second": 5000, "start": 0.0, "end": 0.01,
               "velocity": [0, 0, -1],
               "face": { "type": "rectangle", "centre": [0, 0, 0.25], "normal": [0, 0, 1], "sizes": [0.02, 0.02] } } ]"#,
    );
    // the library's count and lines
    let mut sim = sim_from(&json);
    let lid = sim.particles.len();
    sim.advance(1200).unwrap();
    let (n, m) = uninserted(&sim.inserters);
    let ins = &sim.inserters[1];
    let lines = uninserted_lines(&sim.inserters);
    eprintln!(
        "figure: stream/notInsertedBlocked = {n} particles; reference 50 (5000/s x 0.01 s, all blocked); tolerance 0; {}",
        if n == 50 && ins.inserted == 0 { "pass" } else { "MISS" }
    );
    assert_eq!((n, ins.inserted, sim.particles.len()), (50, 0, lid));
    assert!(rel(m, 50.0 * RHO * 4.0 / 3.0 * std::f64::consts::PI * 1e-9) < 1e-12);
    assert_eq!(lines.len(), 1);
    assert!(
        lines[0].contains("insertion[1]") && lines[0].contains("50 particles"),
        "{}",
        lines[0]
    );
    // the run: a warning naming the insertion, the count on the progress line and at the end
    std::fs::write(dir.join("DEM/dem.json"), &json).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_foamdem"))
        .arg("run")
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    std::fs::remove_dir_all(&dir).ok();
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning: insertion[1] (stream) at t = 0.0000e0 s: no room at the face"),
        "{err}"
    );
    assert!(err.contains("(50 not inserted: no room)"), "{err}");
    assert!(
        err.contains("warning: insertion[1] (stream): 50 particles"),
        "{err}"
    );
}

fn parse_err(extra: &str) -> String {
    let json = case(r#"{ "material": "p", "radius": 0.001 }"#, extra);
    format!("{:#}", Config::parse(&json, "DEM/dem.json").unwrap_err())
}

#[test]
fn validate_refuses_a_face_outside_a_parallel_velocity_a_zero_rate_and_a_window_past_the_end() {
    let stream = |rate: &str, v: &str, centre: &str, end: &str| {
        format!(
            r#""dt": 1e-5, "end_time": 0.1, "contact": {{ "model": "hertzMindlin" }},
               "insertion": [ {{ "type": "stream", "template": "t", {rate}, "start": 0.0, "end": {end},
                   "velocity": {v},
                   "face": {{ "type": "disc", "centre": {centre}, "normal": [0, 0, 1], "radius": 0.01 }} }} ]"#
        )
    };
    let ok = stream(
        r#""kg_per_second": 0.1"#,
        "[0, 0, -1]",
        "[0, 0, 0.2]",
        "0.1",
    );
    Config::parse(&case(r#"{ "material": "p", "radius": 0.001 }"#, &ok), "x").unwrap();
    for (extra, want) in [
        (
            stream(r#""kg_per_second": 0.1"#, "[0, 0, -1]", "[0.045, 0, 0.2]", "0.1"),
            "DEM/dem.json: at `insertion[0].face`: reaches",
        ),
        (
            stream(r#""kg_per_second": 0.1"#, "[1, 0, 0.001]", "[0, 0, 0.2]", "0.1"),
            "DEM/dem.json: at `insertion[0].velocity`: [1.0, 0.0, 0.001] is 0.057 degrees out of the face's plane",
        ),
        (
            stream(r#""kg_per_second": 0"#, "[0, 0, -1]", "[0, 0, 0.2]", "0.1"),
            "DEM/dem.json: at `insertion[0].kg_per_second`: 0: expected a positive number",
        ),
        (
            stream(r#""particles_per_second": 100"#, "[0, 0, -1]", "[0, 0, 0.2]", "0.2"),
            "DEM/dem.json: at `insertion[0].end`: 0.2 s: expected the window inside the run (end <= end_time = 0.1 s)",
        ),
        (
            // 0.5 mm under the top: the slab behind the face (upstream, above it) leaves the domain
            stream(r#""kg_per_second": 0.1"#, "[0, 0, -1]", "[0, 0, 0.2995]", "0.1"),
            "DEM/dem.json: at `insertion[0]`: the slab behind the face",
        ),
    ] {
        let e = parse_err(&extra);
        assert!(e.contains(want), "expected `{want}` in: {e}");
    }
}

#[test]
fn a_stream_resumed_from_a_restart_file_continues_as_the_uninterrupted_run() {
    // mass rate (the carried remainder matters) with a lid over half the face (misses counted):
    // the restart at 0.012 s, mid-interval and mid-window, resumed to 0.03 s equals the run
    // straight through, to the last bit (particles, counts, remainder)
    let json = case(
        r#"{ "material": "p", "distribution": { "type": "uniform", "min": 0.0008, "max": 0.0012 } }"#,
        r#""dt": 1e-5, "end_time": 0.03, "gravity": [0, 0, 0], "contact": { "model": "hertzMindlin" },
           "insertion": [
             { "type": "lattice", "template": "t", "spacing": 0.0024,
               "region": { "type": "box", "min": [-0.015, -0.015, 0.246], "max": [0.0, 0.015, 0.262] } },
             { "type": "stream", "template": "t", "kg_per_second": 0.2, "start": 0.0, "end": 0.025,
               "velocity": [0, 0, -1], "cone_angle": 5,
               "face": { "type": "rectangle", "centre": [0, 0, 0.25], "normal": [0, 0, 1], "sizes": [0.02, 0.02] } } ]"#,
    );
    let cfg = Config::parse(&json, "test").unwrap();
    let mut straight = Simulation::from_config(&cfg).unwrap();
    straight.advance(3000).unwrap();
    let mut first = Simulation::from_config(&cfg).unwrap();
    first.advance(1200).unwrap();
    let path =
        std::env::temp_dir().join(format!("foamdem-stream-restart-{}.bin", std::process::id()));
    foamdem::io::restart::write(&first, &path).unwrap();
    let mut resumed = Simulation::from_config_unstarted(&cfg).unwrap();
    foamdem::io::restart::read(&mut resumed, &path).unwrap();
    std::fs::remove_file(&path).ok();
    resumed.advance(1800).unwrap();
    let (a, b) = (&straight.inserters[1], &resumed.inserters[1]);
    eprintln!(
        "stream: {} inserted, {} not inserted, carry {:e} kg",
        a.inserted, a.missed, a.carry
    );
    assert!(a.missed > 0 && a.inserted > 0);
    assert_eq!(
        (
            a.inserted,
            a.missed,
            a.inserted_mass.to_bits(),
            a.missed_mass.to_bits(),
            a.carry.to_bits(),
            a.done
        ),
        (
            b.inserted,
            b.missed,
            b.inserted_mass.to_bits(),
            b.missed_mass.to_bits(),
            b.carry.to_bits(),
            b.done
        )
    );
    assert_eq!(straight.particles.len(), resumed.particles.len());
    for i in 0..straight.particles.len() {
        assert_eq!(straight.particles.id[i], resumed.particles.id[i]);
        assert_eq!(
            straight.particles.x[i], resumed.particles.x[i],
            "particle {i}"
        );
        assert_eq!(
            straight.particles.v[i], resumed.particles.v[i],
            "particle {i}"
        );
    }
}

/// A stream through a named STL face set: an L-shaped inlet (a 40 x 40 mm square at z = 0.25 m
/// less its 20 x 20 mm quarter at +x +y, six triangles) in the ASCII solid `inlet` of a file
/// that also holds a solid `lid` (another plane, ignored), placed by a translation. The mass
/// rate over the window is within 1 %, every particle enters through the L (its first
/// position, moved back along its velocity to the face, lies on the L at least its radius from
/// the L's rim: none in the missing quarter), no two overlap; a solid that is not in the file,
/// a face that is not planar and an input without a case folder are refused, naming the field.
#[test]
fn a_stream_enters_through_a_named_stl_face_set() {
    use foamdem::dem::walls::V3;
    use foamdem::io::stl::write_ascii;
    let dir = std::env::temp_dir().join(format!("foamdem_stream_stl_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("DEM")).unwrap();
    std::fs::create_dir_all(dir.join("constant/triSurface")).unwrap();
    // the L in z = 0 (translated to z = 0.25 by the input): squares [-20,0]x[-20,0],
    // [0,20]x[-20,0], [-20,0]x[0,20] mm, each two triangles
    let sq = |x0: f64, y0: f64, z: f64| {
        let (a, b, c, d) = (
            V3::new(x0, y0, z),
            V3::new(x0 + 0.02, y0, z),
            V3::new(x0 + 0.02, y0 + 0.02, z),
            V3::new(x0, y0 + 0.02, z),
        );
        vec![[a, b, c], [a, c, d]]
    };
    let mut l = sq(-0.02, -0.02, 0.0);
    l.extend(sq(0.0, -0.02, 0.0));
    l.extend(sq(-0.02, 0.0, 0.0));
    let path = dir.join("constant/triSurface/faces.stl");
    write_ascii(&path, "inlet", &l).unwrap();
    let lid = dir.join("constant/triSurface/lid.stl");
    write_ascii(&lid, "lid", &sq(-0.01, -0.01, 0.1)).unwrap();
    let text = std::fs::read_to_string(&path).unwrap() + &std::fs::read_to_string(&lid).unwrap();
    std::fs::write(&path, text).unwrap();
    // a bent face for the planarity check
    let mut bent = sq(-0.02, -0.02, 0.0);
    bent.extend(sq(0.0, -0.02, 0.004));
    write_ascii(&dir.join("constant/triSurface/bent.stl"), "bent", &bent).unwrap();

    let rate = 0.05;
    let input = |face: &str| {
        case(
            r#"{ "material": "p", "distribution": { "type": "uniform", "min": 0.0008, "max": 0.0012 } }"#,
            &format!(
                r#""dt": 1e-5, "end_time": 0.1, "contact": {{ "model": "hertzMindlin" }},
               "insertion": [ {{ "type": "stream", "template": "t", "kg_per_second": 0.05, "start": 0.0, "end": 0.1,
                   "velocity": [0, 0, -1], "speed_spread": 0.1, "cone_angle": 3, "face": {face} }} ]"#
            ),
        )
    };
    let good = r#"{ "type": "stl", "file": "constant/triSurface/faces.stl", "solid": "inlet", "translate": [0, 0, 0.25] }"#;
    let dem = dir.join("DEM/dem.json");
    std::fs::write(&dem, input(good)).unwrap();
    let cfg = Config::load(&dem).expect("the STL face case loads");
    let mut sim = Simulation::from_config(&cfg).expect("builds");
    let mut first: std::collections::HashMap<u64, (V3, V3, f64)> = Default::default();
    while sim.time < 0.1 - 1e-9 {
        sim.advance(1).unwrap();
        let p = &sim.particles;
        for i in 0..p.len() {
            first
                .entry(p.id[i])
                .or_insert((p.x[i], p.v[i], p.radius[i]));
        }
    }
    let ins = &sim.inserters[0];
    assert_eq!(
        ins.missed, 0,
        "a dilute stream finds room for every particle"
    );
    let a = figure(
        "stlFaceMassOverWindow",
        ins.inserted_mass,
        rate * 0.1,
        "kg_per_second x window",
        0.01,
        "kg",
    );
    // back to the face along the velocity at insertion (one step of gravity: 1e-10 m)
    let mut worst: f64 = f64::INFINITY;
    for (x, v, r) in first.values() {
        let s = (x[2] - 0.25) / v[2];
        let q = x - v * s;
        let (qx, qy) = (q[0], q[1]);
        // inside the L, and its distance from the L's six outer edges
        let inside =
            (-0.02..=0.02).contains(&qx) && (-0.02..=0.02).contains(&qy) && !(qx > 0.0 && qy > 0.0);
        let rim = [
            [(-0.02, -0.02), (0.02, -0.02)],
            [(0.02, -0.02), (0.02, 0.0)],
            [(0.02, 0.0), (0.0, 0.0)],
            [(0.0, 0.0), (0.0, 0.02)],
            [(0.0, 0.02), (-0.02, 0.02)],
            [(-0.02, 0.02), (-0.02, -0.02)],
        ];
        let d = rim
            .iter()
            .map(|[(ax, ay), (bx, by)]| {
                let (ex, ey) = (bx - ax, by - ay);
                let t = (((qx - ax) * ex + (qy - ay) * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
                ((qx - ax - t * ex).powi(2) + (qy - ay - t * ey).powi(2)).sqrt()
            })
            .fold(f64::INFINITY, f64::min);
        assert!(inside, "a particle entered at ({qx:e}, {qy:e}), off the L");
        worst = worst.min(d - r);
    }
    eprintln!(
        "figure: stream/stlFaceRimClearance = {worst:e} m (least distance from the L's rim less the radius, {} particles); reference >= 0 (sampled on the face shrunk by r); tolerance 1e-12 m; {}",
        first.len(),
        if worst >= -1e-12 { "pass" } else { "MISS" }
    );
    let (ov, _) = deepest(&sim, 1.0);
    assert!(ov <= 0.0, "no overlaps at insertion: deepest {ov:e}");
    assert!(a && worst >= -1e-12 && first.len() > 400);

    // refusals
    let err = |face: &str| {
        std::fs::write(&dem, input(face)).unwrap();
        format!("{:#}", Config::load(&dem).unwrap_err())
    };
    let e = err(r#"{ "type": "stl", "file": "constant/triSurface/faces.stl", "solid": "outlet" }"#);
    assert!(
        e.contains("insertion[0].face.solid")
            && e.contains("\"outlet\"")
            && e.contains("\"inlet\""),
        "{e}"
    );
    let e = err(
        r#"{ "type": "stl", "file": "constant/triSurface/bent.stl", "translate": [0, 0, 0.25] }"#,
    );
    assert!(
        e.contains("insertion[0].face") && e.contains("coplanar"),
        "{e}"
    );
    let e = err(r#"{ "type": "stl", "file": "constant/triSurface/none.stl" }"#);
    assert!(
        e.contains("insertion[0].face.file") && e.contains("none.stl"),
        "{e}"
    );
    let e = format!("{:#}", Config::parse(&input(good), "test").unwrap_err());
    assert!(
        e.contains("insertion[0].face.file") && e.contains("case folder"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
