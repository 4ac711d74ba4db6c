//! Times one coupling step of forces + averaging at the size of the bubbling-bed case
//! (24,750 particles, 5,400 cells): `cargo run --profile test --no-default-features --example
//! forces_bench`.

use foamdem::coupling::averaging::{
    average, AveragingConfig, AveragingInputs, CellExchange, CellWeights,
};
use foamdem::coupling::forces::{CellValue, FluidCells, ForceSet, ParticleForces, ParticleInputs};
use nalgebra::Vector3;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let (np, nc, reps) = (24_750usize, 5_400usize, 50);
    let mut set = ForceSet::from_json(
        r#"{"model_type": "A", "forces": [{"model": "KochHill"}, {"model": "pressureGradient"},
            {"model": "viscousStress"}]}"#,
    )?;
    let u: Vec<_> = (0..nc)
        .map(|c| Vector3::new(0.0, 0.0, 1.0 + 1e-4 * c as f64))
        .collect();
    let eps: Vec<_> = (0..nc).map(|c| 0.45 + 0.5 * (c % 7) as f64 / 7.0).collect();
    let grad_p = vec![Vector3::new(0.0, 0.0, -2000.0); nc];
    let div_tau = vec![Vector3::zeros(); nc];
    let volume = vec![1.5e-7; nc];
    let cell: Vec<u32> = (0..np).map(|p| ((p * 7919) % nc) as u32).collect();
    let velocity: Vec<_> = (0..np)
        .map(|p| Vector3::new(0.0, 0.0, 0.1 * ((p % 13) as f64 - 6.0)))
        .collect();
    let radius = vec![1.25e-3; np];
    // two cells per particle, 0.7 / 0.3
    let offsets: Vec<usize> = (0..=np).map(|p| 2 * p).collect();
    let cells: Vec<u32> = cell
        .iter()
        .flat_map(|&c| [c, (c + 1) % nc as u32])
        .collect();
    let weights: Vec<f64> = (0..np).flat_map(|_| [0.7, 0.3]).collect();
    let fluid = FluidCells {
        rho: 1.2,
        nu: 1e-5,
        gravity: Vector3::new(0.0, 0.0, -9.81),
        dt: 1e-4,
        u: &u,
        eps: &eps,
        grad_p: Some(&grad_p),
        div_tau: Some(&div_tau),
        vorticity: None,
    };
    let particles = ParticleInputs {
        cell: &cell,
        velocity: &velocity,
        radius: &radius,
    };
    let mut forces = ParticleForces::default();
    let mut cellx = CellExchange::default();
    let map = CellWeights {
        offsets: &offsets,
        cells: &cells,
        weights: &weights,
    };
    let (mut t_forces, mut t_avg) = (0.0, 0.0);
    for _ in 0..reps {
        let t0 = Instant::now();
        set.compute(&fluid, &particles, &CellValue, &mut forces)?;
        let t1 = Instant::now();
        let inputs = AveragingInputs {
            velocity: &velocity,
            radius: &radius,
            drag: &forces.drag,
            exchanged: &forces.exchanged,
        };
        average(
            &AveragingConfig::default(),
            &map,
            &inputs,
            &u,
            &volume,
            &mut cellx,
        )?;
        t_forces += (t1 - t0).as_secs_f64();
        t_avg += t1.elapsed().as_secs_f64();
    }
    println!(
        "{np} particles, {nc} cells, {} threads: forces {:.3} ms, averaging {:.3} ms per coupling step",
        rayon::current_num_threads(),
        1e3 * t_forces / reps as f64,
        1e3 * t_avg / reps as f64
    );
    Ok(())
}
