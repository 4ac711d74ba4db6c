//! Averaging onto cells: volume-weighted Us, Ksl with its cap, and Newton's third law per
//! coupling step.

use foamdem::coupling::averaging::{
    average, AveragingConfig, AveragingInputs, CellExchange, CellWeights,
};
use foamdem::coupling::forces::sphere_volume;
use nalgebra::Vector3;

/// Deterministic pseudo-random numbers in [0, 1) (64-bit LCG, top 53 bits).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn vec(&mut self, scale: f64) -> Vector3<f64> {
        Vector3::new(self.next() - 0.5, self.next() - 0.5, self.next() - 0.5) * (2.0 * scale)
    }
}

struct Bed {
    offsets: Vec<usize>,
    cells: Vec<u32>,
    weights: Vec<f64>,
    velocity: Vec<Vector3<f64>>,
    radius: Vec<f64>,
    drag: Vec<Vector3<f64>>,
    exchanged: Vec<Vector3<f64>>,
    fluid_u: Vec<Vector3<f64>>,
    volume: Vec<f64>,
}

/// n particles over n_cells cells, each spread over 1 to 4 cells; drag roughly along U - u_p
/// plus a random part; a net upward force so the total is not a cancellation.
fn bed(n: usize, n_cells: usize, seed: u64) -> Bed {
    let mut r = Lcg(seed);
    let fluid_u: Vec<_> = (0..n_cells)
        .map(|_| Vector3::new(0.0, 0.0, 0.5) + r.vec(0.2))
        .collect();
    let volume: Vec<_> = (0..n_cells).map(|_| 1e-9 * (0.5 + r.next())).collect();
    let (mut offsets, mut cells, mut weights) = (vec![0], Vec::new(), Vec::new());
    let (mut velocity, mut radius, mut drag, mut exchanged) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for _ in 0..n {
        let k = 1 + (r.next() * 4.0) as usize;
        let first = (r.next() * n_cells as f64) as usize;
        let raw: Vec<f64> = (0..k).map(|_| 0.1 + r.next()).collect();
        let sum: f64 = raw.iter().sum();
        for (j, w) in raw.iter().enumerate() {
            cells.push(((first + j) % n_cells) as u32);
            weights.push(w / sum);
        }
        offsets.push(cells.len());
        let u = r.vec(0.3);
        velocity.push(u);
        radius.push(50e-6 * (0.8 + 0.4 * r.next()));
        drag.push((fluid_u[first] - u) * 1e-5 + r.vec(2e-6) + Vector3::new(0.0, 0.0, 3e-6));
        exchanged.push(r.vec(1e-7));
    }
    Bed {
        offsets,
        cells,
        weights,
        velocity,
        radius,
        drag,
        exchanged,
        fluid_u,
        volume,
    }
}

fn run(
    b: &Bed,
    ksl_max: f64,
    out: &mut CellExchange,
) -> foamdem::coupling::averaging::AveragingReport {
    let map = CellWeights {
        offsets: &b.offsets,
        cells: &b.cells,
        weights: &b.weights,
    };
    let inputs = AveragingInputs {
        velocity: &b.velocity,
        radius: &b.radius,
        drag: &b.drag,
        exchanged: &b.exchanged,
    };
    average(
        &AveragingConfig { ksl_max },
        &map,
        &inputs,
        &b.fluid_u,
        &b.volume,
        out,
    )
    .expect("averaging")
}

/// Total force on the particles, summed here independently of `average`.
fn particle_total(b: &Bed) -> Vector3<f64> {
    b.drag.iter().zip(&b.exchanged).map(|(d, e)| d + e).sum()
}

/// Force on the fluid from the per-cell fields as the fluid solver applies them.
fn fluid_total(b: &Bed, out: &CellExchange) -> Vector3<f64> {
    (0..b.volume.len())
        .map(|c| -((b.fluid_u[c] - out.us[c]) * out.ksl[c] + out.f_explicit[c]) * b.volume[c])
        .sum()
}

#[test]
fn newtons_third_law_without_and_with_the_cap() {
    let b = bed(5000, 400, 7);
    let total = particle_total(&b);
    let mut out = CellExchange::default();
    // cap far above any cell's Ksl: inactive
    let rep = run(&b, 1e30, &mut out);
    assert_eq!(rep.capped_cells, 0);
    let err = (total + fluid_total(&b, &out)).norm() / total.norm();
    println!(
        "Newton 3rd law, cap inactive: rel {err:.2e} (|F| {:.3e} N)",
        total.norm()
    );
    assert!(err < 1e-10, "cap inactive: {err}");
    assert!((rep.force_on_particles + rep.force_on_fluid).norm() / total.norm() < 1e-10);
    let mut sorted = out.ksl.clone();
    sorted.sort_by(f64::total_cmp);
    let ksl_median = sorted[sorted.len() / 2];
    assert!(
        out.f_explicit.iter().any(|f| f.norm() > 0.0),
        "drag not along U - Us leaves an explicit part"
    );
    // cap at the median Ksl: active in about half the cells, their excess goes explicit
    let rep = run(&b, ksl_median, &mut out);
    assert!(
        rep.capped_cells > 100 && rep.capped_cells < 300,
        "cap in {} cells",
        rep.capped_cells
    );
    assert!(out.ksl.iter().all(|&k| k <= ksl_median));
    let err = (total + fluid_total(&b, &out)).norm() / total.norm();
    println!(
        "Newton 3rd law, cap active in {} of 400 cells: rel {err:.2e}",
        rep.capped_cells
    );
    assert!(err < 1e-10, "cap active: {err}");
}

#[test]
fn us_is_volume_weighted_and_ksl_carries_aligned_drag() {
    // two particles in one cell, drag along U - Us: all of it implicit, no explicit part
    let (r1, r2) = (50e-6, 100e-6);
    let (u1, u2) = (Vector3::new(0.1, 0.0, 0.0), Vector3::new(0.0, 0.0, 0.4));
    let (v1, v2) = (sphere_volume(r1), sphere_volume(r2));
    let us = (u1 * v1 + u2 * v2) / (v1 + v2);
    let fluid_u = [Vector3::new(0.0, 0.0, 1.0)];
    let rel_u = fluid_u[0] - us;
    let drag = [rel_u * 2e-6, rel_u * 5e-6];
    let exchanged = [Vector3::zeros(); 2];
    let volume = [1e-8];
    let map = CellWeights {
        offsets: &[0, 1, 2],
        cells: &[0, 0],
        weights: &[1.0, 1.0],
    };
    let inputs = AveragingInputs {
        velocity: &[u1, u2],
        radius: &[r1, r2],
        drag: &drag,
        exchanged: &exchanged,
    };
    let mut out = CellExchange::default();
    average(
        &AveragingConfig::default(),
        &map,
        &inputs,
        &fluid_u,
        &volume,
        &mut out,
    )
    .expect("averaging");
    assert!(
        (out.us[0] - us).norm() < 1e-15 * us.norm(),
        "Us {:?} vs {us:?}",
        out.us[0]
    );
    let ksl = 7e-6 / volume[0];
    assert!(
        ((out.ksl[0] - ksl) / ksl).abs() < 1e-13,
        "Ksl {} vs {ksl}",
        out.ksl[0]
    );
    assert!(
        out.f_explicit[0].norm() < 1e-12 * ksl * rel_u.norm(),
        "explicit {:?}",
        out.f_explicit[0]
    );
    assert!(((out.solid_volume[0] - (v1 + v2)) / (v1 + v2)).abs() < 1e-15);
}

#[test]
fn empty_cells_and_zero_relative_velocity() {
    // cell 0 empty; cell 1 with U = Us exactly: Ksl capped, the drag all explicit
    let u = Vector3::new(0.0, 0.0, 0.2);
    let fluid_u = [Vector3::new(1.0, 0.0, 0.0), u];
    let drag = [Vector3::new(0.0, 0.0, 1e-6)];
    let map = CellWeights {
        offsets: &[0, 1],
        cells: &[1],
        weights: &[1.0],
    };
    let inputs = AveragingInputs {
        velocity: &[u],
        radius: &[1e-4],
        drag: &drag,
        exchanged: &[Vector3::zeros()],
    };
    let mut out = CellExchange::default();
    let rep = average(
        &AveragingConfig { ksl_max: 1e5 },
        &map,
        &inputs,
        &fluid_u,
        &[1e-8, 1e-8],
        &mut out,
    )
    .expect("averaging");
    assert_eq!(
        (out.us[0], out.ksl[0], out.f_explicit[0]),
        (Vector3::zeros(), 0.0, Vector3::zeros())
    );
    assert_eq!(rep.capped_cells, 1);
    assert!((out.f_explicit[1] - drag[0] / 1e-8).norm() < 1e-15 * 1e2);
    assert!((rep.force_on_fluid + drag[0]).norm() < 1e-12 * drag[0].norm());
}

#[test]
fn bad_weights_and_settings_are_refused() {
    let b = bed(10, 5, 3);
    let mut out = CellExchange::default();
    let inputs = AveragingInputs {
        velocity: &b.velocity,
        radius: &b.radius,
        drag: &b.drag,
        exchanged: &b.exchanged,
    };
    let mut w = b.weights.clone();
    w[0] *= 1.1;
    let map = CellWeights {
        offsets: &b.offsets,
        cells: &b.cells,
        weights: &w,
    };
    let e = average(
        &AveragingConfig::default(),
        &map,
        &inputs,
        &b.fluid_u,
        &b.volume,
        &mut out,
    )
    .unwrap_err();
    assert!(
        format!("{e:#}").contains("particle 0 weights sum to"),
        "{e:#}"
    );
    let mut c = b.cells.clone();
    c[1] = 99;
    let map = CellWeights {
        offsets: &b.offsets,
        cells: &c,
        weights: &b.weights,
    };
    let e = average(
        &AveragingConfig::default(),
        &map,
        &inputs,
        &b.fluid_u,
        &b.volume,
        &mut out,
    )
    .unwrap_err();
    assert!(
        format!("{e:#}").contains("cell 99") && format!("{e:#}").contains("5 cells"),
        "{e:#}"
    );
    let map = CellWeights {
        offsets: &b.offsets,
        cells: &b.cells,
        weights: &b.weights,
    };
    let e = average(
        &AveragingConfig { ksl_max: -1.0 },
        &map,
        &inputs,
        &b.fluid_u,
        &b.volume,
        &mut out,
    )
    .unwrap_err();
    assert!(format!("{e:#}").contains("ksl_max = -1"), "{e:#}");
    let cfg: Result<AveragingConfig, _> = serde_json::from_str(r#"{"ksl_max": 1e6, "cap": 2}"#);
    assert!(cfg.unwrap_err().to_string().contains("cap"));
}

#[test]
fn averaging_is_deterministic_across_thread_counts() {
    let b = bed(20000, 3000, 11);
    let mut one = CellExchange::default();
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool")
        .install(|| run(&b, 1e30, &mut one));
    let mut two = CellExchange::default();
    rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool")
        .install(|| run(&b, 1e30, &mut two));
    assert!(one.us == two.us && one.ksl == two.ksl && one.f_explicit == two.f_explicit);
}

#[test]
fn implicit_drag_impulses_conserve_momentum_over_a_coupling_interval() {
    use foamdem::coupling::forces::implicit_drag::exponential_step;
    // Fine particles (tau << interval) advanced by 20 exponential steps under frozen beta; the
    // drag handed to the averaging is the interval-mean drag, impulse / interval.
    let b = bed(2000, 100, 5);
    let (interval, substeps, rho_p) = (1e-3, 20, 2500.0);
    let dt = interval / substeps as f64;
    let g = Vector3::new(0.0, 0.0, -9.81);
    let mut mean_drag = vec![Vector3::zeros(); b.velocity.len()];
    let mut momentum_change = Vector3::zeros();
    let mut other_impulse = Vector3::zeros();
    for (p, mean) in mean_drag.iter_mut().enumerate() {
        let m = rho_p * sphere_volume(b.radius[p]);
        // 500 x Stokes: tau = m / beta ~ 30 us, shorter than one DEM step of 50 us
        let beta = 3.0 * std::f64::consts::PI * 1e-4 * 2.0 * b.radius[p] * 500.0;
        assert!(foamdem::coupling::forces::implicit_drag::needs_implicit_drag(m, beta, dt));
        let uf = b.fluid_u[b.cells[b.offsets[p]] as usize];
        let (mut u, mut j) = (b.velocity[p], Vector3::zeros());
        for _ in 0..substeps {
            let s = exponential_step(u, uf, beta, m, m * g, dt);
            j += s.drag_impulse;
            u = s.velocity;
        }
        *mean = j / interval;
        momentum_change += m * (u - b.velocity[p]);
        other_impulse += m * g * interval;
    }
    let map = CellWeights {
        offsets: &b.offsets,
        cells: &b.cells,
        weights: &b.weights,
    };
    let zero = vec![Vector3::zeros(); b.velocity.len()];
    let inputs = AveragingInputs {
        velocity: &b.velocity,
        radius: &b.radius,
        drag: &mean_drag,
        exchanged: &zero,
    };
    let mut out = CellExchange::default();
    let rep = average(
        &AveragingConfig::default(),
        &map,
        &inputs,
        &b.fluid_u,
        &b.volume,
        &mut out,
    )
    .expect("averaging");
    // momentum the particles got from drag = minus what the fluid got over the interval
    let drag_momentum = momentum_change - other_impulse;
    let err = (drag_momentum + rep.force_on_fluid * interval).norm() / drag_momentum.norm();
    println!("implicit drag over an interval: particle drag momentum vs fluid, rel {err:.2e}");
    assert!(err < 1e-10, "{err}");
}
