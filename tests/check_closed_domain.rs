//! Closed-domain detection with cylinder and mesh walls (issue 11): a domain closed by a
//! capped cylinder (a drum, a column) or by a closed STL around the particles makes lost
//! particles an error by default (`guards.lost_fraction` 0), as six plane walls do; the same
//! cylinder without a cap, a cylinder reaching out of the box, an STL with a hole and a closed
//! STL the particles are outside of (an obstacle) leave the domain open (leaving is outflow).

mod dem_support;

use dem_support::*;
use foamdem::case::{CasePaths, Config};
use foamdem::dem::particles::V3;
use foamdem::dem::sim::Simulation;
use foamdem::io::stl;
use std::path::{Path, PathBuf};

/// A fresh case folder `<tmp>/foamdem_closed_<pid>/<name>` with `constant/triSurface/`.
fn case_folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir()
        .join(format!("foamdem_closed_{}", std::process::id()))
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("DEM")).unwrap();
    std::fs::create_dir_all(d.join("constant/triSurface")).unwrap();
    d
}

/// Writes `DEM/dem.json` and builds the run as `foamdem run` does.
fn build(dir: &Path, json: &str) -> Simulation {
    std::fs::write(dir.join("DEM/dem.json"), json).unwrap();
    let paths = CasePaths::resolve(dir).unwrap();
    let cfg = Config::load(&paths.json).unwrap();
    Simulation::from_config(&cfg).unwrap()
}

/// 20 spheres r = 0.5 mm packed in [-3, 3] x [-3, 3] x [1, 7] mm, in the domain
/// [-5, 5] x [-5, 5] x [0, 8] mm, no gravity, with the walls given.
fn case(walls: &str) -> String {
    two_material_case(
        (1e7, 0.3, 0.5, 0.5, 2500.0),
        (1e7, 0.3, 0.5, 0.5),
        &format!(
            r#""walls": [{walls}], "contact": {{ "model": "hertzMindlin" }}, "gravity": [0, 0, 0],
               "dt": 1e-6, "end_time": 1.0,
               "insertion": [{{ "type": "pack", "template": "t", "count": 20,
                 "region": {{ "type": "box", "min": [-0.003, -0.003, 0.001], "max": [0.003, 0.003, 0.007] }} }}]"#
        ),
    )
    .replace("[-1, -1, -1]", "[-0.005, -0.005, 0]")
    .replace("[1, 1, 1]", "[0.005, 0.005, 0.008]")
    .replace("\"radius\": 0.001", "\"radius\": 0.0005")
}

const CAPS: &str = r#"{ "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "w" },
    { "type": "plane", "point": [0, 0, 0.008], "normal": [0, 0, -1], "material": "w" }"#;

fn cylinder(radius: f64, min: f64, max: f64) -> String {
    format!(
        r#"{{ "type": "cylinder", "axis": "z", "centre": [0, 0], "radius": {radius}, "min": {min}, "max": {max}, "side": "inside", "material": "w" }}"#
    )
}

/// The closed cube [c - h, c + h]^3 as 12 outward triangles; `holes` leaves out that many of
/// the top face's two.
fn cube(c: V3, h: f64, holes: usize) -> Vec<[V3; 3]> {
    let mut t = Vec::new();
    for k in 0..3 {
        let (u, v) = ((k + 1) % 3, (k + 2) % 3);
        for s in [-1.0, 1.0] {
            let p = |a: f64, b: f64| {
                let mut x = c;
                x[k] += s * h;
                x[u] += a * h;
                x[v] += b * h;
                x
            };
            let (a, b, cc, d) = (p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0));
            let mut face = vec![[a, b, cc], [a, cc, d]];
            if s < 0.0 {
                face = vec![[a, cc, b], [a, d, cc]];
            }
            if k == 2 && s > 0.0 {
                face.truncate(2 - holes);
            }
            t.extend(face);
        }
    }
    t
}

/// A particle put beyond the domain's face is removed at the next neighbour build; in a closed
/// domain that ends the run with the lost-particle error.
fn lose_one(sim: &mut Simulation) -> Result<(), String> {
    sim.particles.x[0] = V3::new(0.0, 0.0, 0.0095);
    sim.advance(5).map_err(|e| format!("{e:#}"))
}

#[test]
fn a_capped_cylinder_closes_the_domain_and_a_lost_particle_is_an_error() {
    let dir = case_folder("drum");
    // the drum: a cylinder r = 4.5 mm along z over the domain's height, capped by two planes
    let mut sim = build(
        &dir,
        &case(&format!("{}, {CAPS}", cylinder(0.0045, 0.0, 0.008))),
    );
    let (closed, lost) = (sim.guards.closed, sim.guards.lost_fraction);
    let e = lose_one(&mut sim).expect_err("a particle lost in a closed drum");
    println!(
        "figure: check_closed_domain/drum_closed = {closed}, lost_fraction {lost:?}; reference true, Some(0.0) (issue 11); tolerance exact; {}",
        if closed && lost == Some(0.0) { "pass" } else { "MISS" }
    );
    assert!(closed && lost == Some(0.0), "{closed} {lost:?}");
    assert!(e.contains("left the domain") && e.contains("closed"), "{e}");
    // the caps inside the cylinder's length close it too (a column shorter than the domain)
    let sim = build(
        &dir,
        &case(&format!(
            "{}, {}",
            cylinder(0.0045, 0.0005, 0.0075),
            CAPS.replace("[0, 0, 0]", "[0, 0, 0.0005]")
                .replace("[0, 0, 0.008]", "[0, 0, 0.0075]")
        )),
    );
    assert!(sim.guards.closed);
    // no top cap: open (particles leave upwards), and a loss is outflow
    let one_cap = CAPS.split("},").next().unwrap().to_string() + "}";
    let mut sim = build(
        &dir,
        &case(&format!("{}, {one_cap}", cylinder(0.0045, 0.0, 0.008))),
    );
    assert!(!sim.guards.closed && sim.guards.lost_fraction.is_none());
    lose_one(&mut sim).expect("an open column loses particles as outflow");
    // a cylinder wider than the box: particles reach the box's sides before the cylinder
    let sim = build(
        &dir,
        &case(&format!("{}, {CAPS}", cylinder(0.006, 0.0, 0.008))),
    );
    assert!(!sim.guards.closed);
    // six planes still close it (unchanged)
    let planes = format!(
        r#"{CAPS}, {{ "type": "plane", "point": [-0.005, 0, 0], "normal": [1, 0, 0], "material": "w" }},
        {{ "type": "plane", "point": [0.005, 0, 0], "normal": [-1, 0, 0], "material": "w" }},
        {{ "type": "plane", "point": [0, -0.005, 0], "normal": [0, 1, 0], "material": "w" }},
        {{ "type": "plane", "point": [0, 0.005, 0], "normal": [0, -1, 0], "material": "w" }}"#
    );
    assert!(build(&dir, &case(&planes)).guards.closed);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_stl_around_the_particles_closes_the_domain_and_a_lost_particle_is_an_error() {
    let dir = case_folder("stl");
    let centre = V3::new(0.0, 0.0, 0.004);
    let wall = |f: &str| {
        format!(r#"{{ "type": "mesh", "file": "constant/triSurface/{f}", "material": "w" }}"#)
    };
    // a closed box of 9 mm around the insertion region
    stl::write_binary(
        &dir.join("constant/triSurface/box.stl"),
        "box",
        &cube(centre, 0.0039, 0),
    )
    .unwrap();
    let mut sim = build(&dir, &case(&wall("box.stl")));
    let (closed, lost) = (sim.guards.closed, sim.guards.lost_fraction);
    let e = lose_one(&mut sim).expect_err("a particle lost inside a closed STL");
    println!(
        "figure: check_closed_domain/stl_closed = {closed}, lost_fraction {lost:?}; reference true, Some(0.0) (issue 11); tolerance exact; {}",
        if closed && lost == Some(0.0) { "pass" } else { "MISS" }
    );
    assert!(closed && lost == Some(0.0), "{closed} {lost:?}");
    assert!(e.contains("left the domain") && e.contains("closed"), "{e}");
    // one triangle missing from the lid: open
    stl::write_binary(
        &dir.join("constant/triSurface/open.stl"),
        "open",
        &cube(centre, 0.0039, 1),
    )
    .unwrap();
    assert!(!build(&dir, &case(&wall("open.stl"))).guards.closed);
    // a closed obstacle the particles are outside of (a small cube in a corner): open
    stl::write_binary(
        &dir.join("constant/triSurface/obstacle.stl"),
        "obstacle",
        &cube(V3::new(0.004, 0.004, 0.0075), 0.0004, 0),
    )
    .unwrap();
    let mut sim = build(&dir, &case(&wall("obstacle.stl")));
    assert!(!sim.guards.closed && sim.guards.lost_fraction.is_none());
    lose_one(&mut sim).expect("an open domain loses particles as outflow");
    let _ = std::fs::remove_dir_all(&dir);
}
