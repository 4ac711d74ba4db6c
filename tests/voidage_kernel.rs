//! The `kernel` voidage (a tent of fixed physical width integrated over the cells, walls by
//! mirror images) on OpenFOAM box meshes: its weights against a numerical quadrature of the
//! folded tent (1e-10), they sum to 1 (1e-14), a uniform lattice gives a uniform alpha up to the
//! walls (1e-12), the particle volume in a slab made of whole cells on two meshes (cells of 4 and
//! 6 mm) is the same on both (1e-12 relative: the averaging length is the kernel's, not the
//! cell's), and a bandwidth wider than the mesh or not positive is refused. The drag's
//! particle-centred voidage (`drag_bandwidth`): exact on lattices (1e-12), and around the cell
//! field it is the field's value at the particle where the particles are uniform (1e-12).

mod common;

use common::*;
use foamdem::coupling::locate::{Locator, OUTSIDE};
use foamdem::coupling::mesh::FluidMesh;
use foamdem::coupling::voidage::{sphere_volume, Voidage, VoidageModel};
use nalgebra::Vector3;

fn model(b: f64) -> VoidageModel {
    VoidageModel::Kernel {
        alpha_min: 1e-6,
        bandwidth: b,
        drag_bandwidth: None,
    }
}

fn locate(loc: &Locator, x: &[Vector3<f64>]) -> Vec<i64> {
    let mut cells = vec![OUTSIDE; x.len()];
    let s = loc.locate_all(x, &mut cells);
    assert_eq!(s.outside, 0, "test particles inside: {s}");
    cells
}

/// The tent density of half-width b at t, folded at the bounds 0 and l (mirror images).
fn folded_tent(s: f64, x: f64, l: f64, b: f64) -> f64 {
    let k = |t: f64| (1.0 - t.abs() / b).max(0.0) / b;
    k(s - x) + k(s + x) + k(s - (2.0 * l - x))
}

/// Its integral over [lo, hi] by composite Simpson on 2000 panels per tent kink-free piece
/// (the kinks at x, x +- b and their images split the interval first).
fn quadrature(x: f64, lo: f64, hi: f64, l: f64, b: f64) -> f64 {
    let mut cuts = vec![lo, hi];
    for c in [x, -x, 2.0 * l - x] {
        for k in [c - b, c, c + b] {
            if k > lo && k < hi {
                cuts.push(k);
            }
        }
    }
    cuts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut sum = 0.0;
    for w in cuts.windows(2) {
        let (a, z) = (w[0], w[1]);
        let n = 2000;
        let h = (z - a) / n as f64;
        let mut s = folded_tent(a, x, l, b) + folded_tent(z, x, l, b);
        for i in 1..n {
            let f = folded_tent(a + i as f64 * h, x, l, b);
            s += if i % 2 == 1 { 4.0 * f } else { 2.0 * f };
        }
        sum += s * h / 3.0;
    }
    sum
}

/// Weights equal the product of the three folded-tent cell integrals (by quadrature), cell by
/// cell, at random points (near the walls too), and sum to 1; the mapped volume is the
/// particles'.
#[test]
fn weights_are_the_folded_tent_integrals() {
    let n = [6usize, 5, 8];
    let l = [0.024, 0.02, 0.032];
    let b = 0.006;
    let case = block_mesh_case("kernel-weights", &box_dict(l, n), "binary");
    let mesh = FluidMesh::read(&case).expect("mesh");
    let loc = Locator::new(mesh.clone());
    let mut rng = Rng(5);
    let lo = Vector3::new(0.0, 0.0, 0.0);
    let hi = Vector3::new(l[0], l[1], l[2]);
    let x: Vec<Vector3<f64>> = (0..60).map(|_| rng.in_box(&lo, &hi)).collect();
    let r = vec![0.001; x.len()];
    let cells = locate(&loc, &x);
    let mut v = Voidage::new(&model(b), mesh.n_cells()).expect("model");
    v.compute(&loc, &x, &r, &cells).expect("compute");
    let centres = mesh.cell_centres();
    let h = [0, 1, 2].map(|a| l[a] / n[a] as f64);
    let w = v.weights();
    let (mut worst, mut worst_sum) = (0.0f64, 0.0f64);
    for (p, xp) in x.iter().enumerate() {
        let mut got = vec![0.0; mesh.n_cells()];
        let (cs, ws) = w.of(p);
        for (&c, &wt) in cs.iter().zip(ws) {
            got[c as usize] += wt;
        }
        worst_sum = worst_sum.max((ws.iter().sum::<f64>() - 1.0).abs());
        for c in 0..mesh.n_cells() {
            let mut expect = 1.0;
            for a in 0..3 {
                let i = (centres[c][a] / h[a]).floor();
                expect *= quadrature(xp[a], i * h[a], (i + 1.0) * h[a], l[a], b);
            }
            worst = worst.max((got[c] - expect).abs());
        }
    }
    eprintln!("figure: kernel/weights_vs_quadrature = {worst:.2e}; reference 0 (Simpson over the folded tent); tolerance 1e-10; {}",
        if worst <= 1e-10 { "pass" } else { "MISS" });
    eprintln!(
        "figure: kernel/weight_sum_deviation = {worst_sum:.2e}; reference 0; tolerance 1e-14; {}",
        if worst_sum <= 1e-14 { "pass" } else { "MISS" }
    );
    assert!(worst <= 1e-10, "largest weight error {worst:e}");
    assert!(worst_sum <= 1e-14, "weights sum off 1 by {worst_sum:e}");
    let total: f64 = r.iter().map(|&r| sphere_volume(r)).sum();
    let mapped: f64 = v.particle_volume().iter().sum();
    let err = (mapped - total).abs() / total;
    assert!(err <= 1e-12, "mapped {mapped} against {total}: {err:e}");
    cleanup(&case);
}

/// A uniform lattice of particles (4 per cell and axis, its mirror images at the walls continue
/// it) gives every cell the same alpha, the cells at the walls included.
#[test]
fn uniform_lattice_gives_uniform_alpha() {
    let n = [4usize, 4, 6];
    let h = 0.004;
    let l = [0.016, 0.016, 0.024];
    let case = block_mesh_case("kernel-uniform", &box_dict(l, n), "binary");
    let mesh = FluidMesh::read(&case).expect("mesh");
    let loc = Locator::new(mesh.clone());
    let m = 4;
    let mut x = Vec::new();
    for i in 0..n[0] * m {
        for j in 0..n[1] * m {
            for k in 0..n[2] * m {
                let f = |q: usize| (q as f64 + 0.5) * h / m as f64;
                x.push(Vector3::new(f(i), f(j), f(k)));
            }
        }
    }
    let r = vec![0.0004; x.len()];
    let cells = locate(&loc, &x);
    let mut v = Voidage::new(&model(0.006), mesh.n_cells()).expect("model");
    v.compute(&loc, &x, &r, &cells).expect("compute");
    let expect = 1.0 - (m * m * m) as f64 * sphere_volume(0.0004) / (h * h * h);
    let worst = v
        .alpha()
        .iter()
        .map(|a| (a - expect).abs())
        .fold(0.0, f64::max);
    eprintln!("figure: kernel/uniform_alpha_deviation = {worst:.2e}; reference 0 (alpha {expect:.6}); tolerance 1e-12; {}",
        if worst <= 1e-12 { "pass" } else { "MISS" });
    assert!(worst <= 1e-12, "alpha differs from {expect} by {worst:e}");
    cleanup(&case);
}

/// The same particles on cells of 4 mm and of 6 mm (a 24 x 24 x 36 mm box): the particle volume
/// in every 12 mm slab (whole cells on both meshes) is the same, because a cell's weight is the
/// kernel's integral over it and integrals add: the averaging length is b, not the cell.
#[test]
fn slab_volumes_are_the_same_on_two_meshes() {
    let l = [0.024, 0.024, 0.036];
    let mut rng = Rng(23);
    let lo = Vector3::new(0.0, 0.0, 0.0);
    let hi = Vector3::new(l[0], l[1], l[2]);
    let x: Vec<Vector3<f64>> = (0..500).map(|_| rng.in_box(&lo, &hi)).collect();
    let r = vec![0.001; x.len()];
    let mut slabs = Vec::new();
    for (name, n) in [("kernel-4mm", [6usize, 6, 9]), ("kernel-6mm", [4, 4, 6])] {
        let case = block_mesh_case(name, &box_dict(l, n), "binary");
        let mesh = FluidMesh::read(&case).expect("mesh");
        let loc = Locator::new(mesh.clone());
        let cells = locate(&loc, &x);
        let mut v = Voidage::new(&model(0.006), mesh.n_cells()).expect("model");
        v.compute(&loc, &x, &r, &cells).expect("compute");
        let mut s = [0.0f64; 3];
        for (c, &vp) in v.particle_volume().iter().enumerate() {
            s[(mesh.cell_centres()[c].z / 0.012).floor() as usize] += vp;
        }
        slabs.push(s);
        cleanup(&case);
    }
    let total: f64 = slabs[0].iter().sum();
    let worst = (0..3)
        .map(|k| (slabs[0][k] - slabs[1][k]).abs() / total)
        .fold(0.0, f64::max);
    eprintln!("figure: kernel/slab_volume_4mm_vs_6mm = {worst:.2e} (of the total); reference 0; tolerance 1e-12; {}",
        if worst <= 1e-12 { "pass" } else { "MISS" });
    assert!(
        worst <= 1e-12,
        "slabs {:?} against {:?}",
        slabs[0],
        slabs[1]
    );
}

/// A bandwidth not below the mesh's narrowest width, or not positive, is refused with the value.
#[test]
fn bad_bandwidth_is_refused() {
    let e = Voidage::new(&model(-0.001), 8).unwrap_err().to_string();
    assert!(e.contains("bandwidth") && e.contains("-0.001"), "{e}");
    let case = block_mesh_case(
        "kernel-wide",
        &box_dict([0.01, 0.01, 0.03], [2, 2, 6]),
        "binary",
    );
    let mesh = FluidMesh::read(&case).expect("mesh");
    let loc = Locator::new(mesh.clone());
    let x = vec![mesh.cell_centres()[0]];
    let cells = locate(&loc, &x);
    let mut v = Voidage::new(&model(0.012), mesh.n_cells()).expect("model");
    let e = v
        .compute(&loc, &x, &[0.001], &cells)
        .unwrap_err()
        .to_string();
    assert!(e.contains("bandwidth") && e.contains("0.012"), "{e}");
    cleanup(&case);
}

/// The drag's particle-centred voidage (`drag_bandwidth`, coupling::particle_voidage): a simple
/// cubic lattice of spacing s, its sites at (i + 1/2) s in a box [0, n s] so that the mirror
/// images at the bounds continue the lattice, read with b_d = 2 s and 3 s (s divides b_d: the
/// tent sampled on the lattice sums to its integral) gives every particle, next to a wall or
/// not, eps_p = 1 - V_p / s^3 (1e-12); b_d = 2.5 s (not a divisor) gives the lattice sum of the
/// tent, 1 - V_p (sum_n k(n s))^3 = 1 - 1.125 V_p / s^3, as exactly; a particle outside gets 1
/// and adds nothing; a bandwidth wider than the box is refused.
#[test]
fn particle_voidage_of_a_lattice_is_exact() {
    use foamdem::coupling::particle_voidage::ParticleVoidage;
    let (s, n, r) = (0.003, [8usize, 6, 10], 0.001);
    let mut x = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                x.push(Vector3::new(
                    (i as f64 + 0.5) * s,
                    (j as f64 + 0.5) * s,
                    (k as f64 + 0.5) * s,
                ));
            }
        }
    }
    // one particle outside the mesh: it must neither count nor get a voidage below 1
    x.push(Vector3::new(0.5 * s, 0.5 * s, 0.5 * s));
    let mut inside = vec![true; x.len()];
    *inside.last_mut().unwrap() = false;
    let radii = vec![r; x.len()];
    let lo = Vector3::zeros();
    let hi = Vector3::new(n[0] as f64 * s, n[1] as f64 * s, n[2] as f64 * s);
    for (f, tol) in [(2.0, 1e-12), (3.0, 1e-12), (2.5, 1e-12)] {
        let b = f * s;
        // the tent sampled on the lattice, per axis: 1/s when s divides b
        let axis: f64 = (-10..=10)
            .map(|i: i32| (1.0 - (i as f64 * s).abs() / b).max(0.0) / b)
            .sum();
        let exact = 1.0 - sphere_volume(r) * axis.powi(3);
        let mut pv = ParticleVoidage::new(b);
        pv.compute(&x, &radii, &inside, &lo, &hi, 1e-6)
            .expect("compute");
        let m = x.len() - 1;
        let dev = pv.eps[..m]
            .iter()
            .map(|e| ((e - exact) / exact).abs())
            .fold(0.0, f64::max);
        let ok = dev <= tol;
        println!(
            "figure: voidage_kernel/particle_voidage_lattice_b{f}s = {dev:.3e} (largest relative \
             deviation of eps_p over {m} particles); reference 0 (eps = 1 - V_p (sum_n k(n s))^3 = {exact:.6}, 1 - V_p/s^3 when s divides b_d); \
             tolerance {tol:e}; {}",
            if ok { "pass" } else { "MISS" }
        );
        assert!(ok, "b_d = {f} s: eps_p deviates by {dev:e} from {exact}");
        assert_eq!(pv.eps[m], 1.0, "the particle outside: eps_p {}", pv.eps[m]);
    }
    let mut pv = ParticleVoidage::new(0.05);
    let e = pv
        .compute(&x, &radii, &inside, &lo, &hi, 1e-6)
        .unwrap_err()
        .to_string();
    assert!(e.contains("drag_bandwidth") && e.contains("0.05"), "{e}");
}

/// `drag_bandwidth` parses, and a bandwidth not positive is refused with its value.
#[test]
fn drag_bandwidth_is_read_and_checked() {
    let ok: VoidageModel =
        serde_json::from_str(r#"{"model": "kernel", "bandwidth": 0.006, "drag_bandwidth": 0.004}"#)
            .expect("parses");
    assert!(matches!(ok, VoidageModel::Kernel { drag_bandwidth: Some(b), .. } if b == 0.004));
    let bad = VoidageModel::Kernel {
        alpha_min: 1e-6,
        bandwidth: 0.006,
        drag_bandwidth: Some(0.0),
    };
    let e = Voidage::new(&bad, 8).unwrap_err().to_string();
    assert!(e.contains("drag_bandwidth") && e.contains('0'), "{e}");
}

/// The drag's voidage around the cell field (`around_cell_field`): on a uniform lattice, where
/// every particle's eps_p is its neighbours' mean, the drag's voidage is the cell field's value
/// at the particle, sum_c w_pc alpha_c, to 1e-12 (the deviation vanishes; what remains is the
/// cell field, which conserves the particle volume).
#[test]
fn drag_voidage_around_the_cell_field() {
    use foamdem::coupling::particle_voidage::ParticleVoidage;
    let n = [4usize, 4, 6];
    let h = 0.004;
    let l = [0.016, 0.016, 0.024];
    let case = block_mesh_case("kernel-dragvoidage", &box_dict(l, n), "binary");
    let mesh = FluidMesh::read(&case).expect("mesh");
    let loc = Locator::new(mesh.clone());
    let m = 2;
    let s = h / m as f64;
    let mut x = Vec::new();
    for i in 0..n[0] * m {
        for j in 0..n[1] * m {
            for k in 0..n[2] * m {
                let f = |q: usize| (q as f64 + 0.5) * s;
                x.push(Vector3::new(f(i), f(j), f(k)));
            }
        }
    }
    let r = vec![0.0006; x.len()];
    let inside = vec![true; x.len()];
    let cells = locate(&loc, &x);
    let mut v = Voidage::new(&model(0.006), mesh.n_cells()).expect("model");
    v.compute(&loc, &x, &r, &cells).expect("compute");
    let (lo, hi) = (Vector3::zeros(), Vector3::new(l[0], l[1], l[2]));
    let mut pv = ParticleVoidage::new(2.0 * s);
    pv.compute(&x, &r, &inside, &lo, &hi, 1e-6)
        .expect("compute");
    pv.around_cell_field(&v.weights(), v.alpha(), &r, &inside, 1e-6);
    let w = v.weights();
    let worst = (0..x.len())
        .map(|p| {
            let (cs, ws) = w.of(p);
            let a: f64 = cs
                .iter()
                .zip(ws)
                .map(|(&c, &wt)| wt * v.alpha()[c as usize])
                .sum();
            (pv.eps[p] - a).abs()
        })
        .fold(0.0, f64::max);
    let ok = worst <= 1e-12;
    println!(
        "figure: voidage_kernel/drag_voidage_lattice = {worst:.2e} (largest |eps_d,p - alpha_p| over {} \
         particles); reference 0; tolerance 1e-12; {}",
        x.len(),
        if ok { "pass" } else { "MISS" }
    );
    assert!(ok, "eps_d differs from the gathered alpha by {worst:e}");
    cleanup(&case);
}
