//! Virtual mass through real DEM motion: spheres accelerating under gravity in fluid at rest,
//! the force against its closed form, across a forced neighbour build that reorders them.
//!
//! Closed form: with u_f = 0 the slip is -u_p, and for a sphere of constant acceleration a
//! f_vm = C_vm rho_f V_p (D u_f/Dt - du_p/dt) = -C_vm rho_f V_p a; the model's difference
//! quotient over the coupling interval is exact for constant a (velocity Verlet under gravity
//! alone gives u_p = u_0 + g t to round-off).

mod dem_support;

use dem_support::*;
use foamdem::coupling::dem_api;
use foamdem::coupling::forces::{
    sphere_volume, CellValue, FluidCells, ForceSet, ParticleForces, ParticleInputs,
};
use foamdem::dem::particles::V3;

const RHO_F: f64 = 1000.0;
const CVM: f64 = 0.5;

#[test]
fn virtual_mass_follows_the_particles_through_a_reordering_neighbour_build() {
    let json = two_material_case(
        (1e7, 0.3, 0.5, 0.5, 2500.0),
        (1e7, 0.3, 0.5, 0.5),
        r#""contact": { "model": "hertzMindlin" }, "gravity": [0, 0, -9.81], "dt": 1e-5, "end_time": 1.0"#,
    );
    let mut sim = sim_from(&json);
    let m = mat(&sim, "p");
    // six spheres far apart on a diagonal, each with its own radius and initial velocity (so a
    // history swapped between particles would show), no contacts, no walls
    let n = 6;
    for k in 0..n {
        let s = 0.6 - 0.24 * k as f64;
        add(
            &mut sim,
            V3::new(s, s, s),
            V3::new(0.3 * k as f64, -0.2 + 0.1 * k as f64, 0.5 - 0.2 * k as f64),
            1e-3 * (1.0 + 0.5 * k as f64),
            2500.0,
            m,
        );
    }
    sim.start().unwrap();
    let history = dem_api::register_slip_history(&mut sim).unwrap();
    let mut set = ForceSet::from_json(&format!(
        r#"{{"model_type": "B", "forces": [{{"model": "SchillerNaumann"}}, {{"model": "buoyancy"}},
            {{"model": "virtualMass", "cvm": {CVM}}}]}}"#
    ))
    .unwrap();
    assert!(set.needs_slip_history());

    // one fluid cell at rest holding every particle
    let dt_c = 1e-3;
    let steps = (dt_c / sim.dt).round() as u64;
    let (u, eps) = ([V3::zeros()], [1.0]);
    let fluid = FluidCells {
        rho: RHO_F,
        nu: 1e-6,
        gravity: sim.gravity,
        dt: dt_c,
        u: &u,
        eps: &eps,
        grad_p: None,
        div_tau: None,
        vorticity: None,
    };
    let cells = vec![0u32; n];
    let mut out = ParticleForces::default();
    let mut reordered = 0;
    for exchange in 0..4 {
        // the driver's forces stage: history in, forces, history out
        dem_api::read_slip_history(&sim, history, &mut out);
        let p = dem_api::view(&sim);
        let pin = ParticleInputs {
            cell: &cells,
            velocity: p.v,
            radius: p.radius,
        };
        set.compute(&fluid, &pin, &CellValue, &mut out).unwrap();
        dem_api::write_slip_history(&mut sim, history, &out);
        for i in 0..n {
            let f = out.exchanged[i];
            if exchange == 0 {
                assert_eq!(f, V3::zeros(), "no history yet: no force");
                continue;
            }
            let closed = -CVM * RHO_F * sphere_volume(sim.particles.radius[i]) * sim.gravity;
            let err = (f - closed).norm() / closed.norm();
            eprintln!(
                "exchange {exchange}, particle id {}: f_vm_z = {:.9e} N; closed form {:.9e} N",
                sim.particles.id[i], f.z, closed.z
            );
            assert!(
                err < 1e-9,
                "exchange {exchange}, particle id {}: f_vm {f:?} vs closed form {closed:?} \
                 (rel. error {err:e})",
                sim.particles.id[i]
            );
        }
        // the DEM over the interval (gravity alone), then a forced neighbour build after
        // mirroring the layout through the origin, so the build's cell sort reverses the order
        dem_api::advance(&mut sim, steps).unwrap();
        let before = sim.particles.id.clone();
        for x in sim.particles.x.iter_mut() {
            *x = -*x;
        }
        sim.refresh_forces().unwrap(); // a forced neighbour build: it sorts the particles
        if sim.particles.id != before {
            reordered += 1;
        }
    }
    // every interval ended with a build that really permuted the particles
    assert_eq!(
        reordered, 4,
        "the forced neighbour builds did not reorder the particles"
    );
}
