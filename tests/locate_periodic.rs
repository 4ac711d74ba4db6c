//! Coupled periodic runs (issue 11): between neighbour builds a particle may drift beyond a
//! periodic face of the DEM domain, outside the fluid mesh (no fluid force, "particles outside
//! the fluid mesh" at every exchange). The coupling's advance wraps the positions into the
//! domain, so every exchange locates every particle, without changing when builds come.

mod common;
mod dem_support;

use common::*;
use dem_support::*;
use foamdem::coupling::dem_api;
use foamdem::coupling::locate::Locator;
use foamdem::coupling::mesh::FluidMesh;
use foamdem::dem::sim::Simulation;

const L: f64 = 0.01;

/// 300 spheres r = 0.5 mm moving at 0.1 m/s along x through a box periodic in x, no gravity,
/// skin 1 d: builds come when a particle moved 0.25 mm (half a radius), every 2.5 exchanges of
/// 50 steps (0.05 mm each), so particles within 0.25 mm of x = L cross it between builds.
fn drifting() -> Simulation {
    let json = two_material_case(
        (1e8, 0.3, 0.9, 0.0, 2500.0),
        (1e8, 0.3, 0.9, 0.0),
        &format!(
            r#""contact": {{ "model": "hertzMindlin" }}, "dt": 1e-5, "end_time": 1.0, "gravity": [0, 0, 0],
               "accept_large_dt": true, "neighbours": {{ "skin": 1.0 }},
               "insertion": [{{ "type": "pack", "template": "t", "count": 300, "velocity": [0.1, 0, 0], "seed": 3,
                               "region": {{ "type": "box", "min": [0, 0, 0], "max": [{L}, {L}, {L}] }} }}]"#
        ),
    )
    .replace(
        r#""domain": { "min": [-1, -1, -1], "max": [1, 1, 1] }"#,
        &format!(
            r#""domain": {{ "min": [0, 0, 0], "max": [{L}, {L}, {L}], "periodic": [true, false, false] }}"#
        ),
    )
    .replace("\"radius\": 0.001", "\"radius\": 0.0005");
    sim_from(&json)
}

#[test]
fn every_exchange_locates_every_particle_of_a_periodic_run() {
    let case = block_mesh_case(
        "locate-periodic",
        &box_dict([L, L, L], [10, 10, 10]),
        "ascii",
    );
    let mesh = FluidMesh::read(&case).expect("read mesh");
    let loc = Locator::new(mesh);
    let exchanges = 40;
    // (outside counts per exchange, neighbour builds) through the coupling's advance, and
    // through the DEM's own advance (what the coupling called before)
    let run = |coupled: bool| {
        let mut sim = drifting();
        let mut outside = Vec::new();
        let mut cells = vec![-1i64; sim.particles.len()];
        for _ in 0..exchanges {
            if coupled {
                dem_api::advance(&mut sim, 50).unwrap();
            } else {
                sim.advance(50).unwrap();
            }
            cells.resize(sim.particles.len(), -1);
            outside.push(loc.locate_all(dem_api::view(&sim).x, &mut cells).outside);
        }
        (outside, sim.nbr.builds, sim.particles.len())
    };
    let (out_dem, builds_dem, n_dem) = run(false);
    let (out_coupled, builds_coupled, n_coupled) = run(true);
    let seen: usize = out_dem.iter().sum();
    eprintln!("outside the mesh per exchange without wrapping: {out_dem:?}");
    eprintln!(
        "with the coupling's advance: {out_coupled:?}; builds {builds_dem} and {builds_coupled}"
    );
    assert!(
        seen > 0,
        "the scene must drift particles past x = L between builds"
    );
    assert!(
        out_coupled.iter().all(|&o| o == 0),
        "particles outside the fluid mesh: {out_coupled:?}"
    );
    assert_eq!(
        builds_coupled, builds_dem,
        "the wrap changed when builds come"
    );
    assert_eq!((n_dem, n_coupled), (300, 300));
    cleanup(&case);
}
