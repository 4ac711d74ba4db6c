//! Voidage models on OpenFOAM meshes: conservation of particle volume (1e-10 relative), the
//! weights, the alpha_min floor and its clipped volume, exact lattice shares, decomposed = serial.

mod common;

use common::*;
use foamdem::coupling::locate::{Locator, OUTSIDE};
use foamdem::coupling::mesh::FluidMesh;
use foamdem::coupling::voidage::{lattice_points, sphere_volume, Voidage, VoidageModel};
use nalgebra::Vector3;

/// Conservation tolerance asked by the issue: mapped volume = particle volume to 1e-10 relative.
const CONSERVE: f64 = 1e-10;

/// Mean cell size (cube root of the mean cell volume).
fn cell_size(mesh: &FluidMesh) -> f64 {
    (mesh.cell_volumes().iter().sum::<f64>() / mesh.n_cells() as f64).cbrt()
}

/// Particle centres at random points inside random cells (drawn in their tets), radii in [r0, r1].
fn particles(
    mesh: &FluidMesh,
    n: usize,
    r0: f64,
    r1: f64,
    seed: u64,
) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let mut rng = Rng(seed);
    let mut x = Vec::with_capacity(n);
    let mut r = Vec::with_capacity(n);
    for _ in 0..n {
        let c = rng.index(mesh.n_cells());
        // a random convex combination of the cell centre and one of its face centres
        let faces = mesh.cell_faces(c);
        let f = faces[rng.index(faces.len())] as usize;
        let t = 0.9 * rng.uniform();
        x.push(mesh.cell_centres()[c] * (1.0 - t) + mesh.face_centres()[f] * t);
        r.push(r0 + (r1 - r0) * rng.uniform());
    }
    (x, r)
}

/// Checks conservation, no clipping, and weights summing to 1; returns the stats' text.
fn check_model(
    mesh: &FluidMesh,
    loc: &Locator,
    model: &VoidageModel,
    x: &[Vector3<f64>],
    r: &[f64],
) -> String {
    let mut cells = vec![OUTSIDE; x.len()];
    let ls = loc.locate_all(x, &mut cells);
    assert_eq!(ls.outside, 0, "test particles must be inside: {ls}");
    let mut v = Voidage::new(model, mesh.n_cells()).expect("model");
    let s = v.compute(loc, x, r, &cells).expect("compute");
    let total: f64 = r.iter().map(|&r| sphere_volume(r)).sum();
    assert_eq!(
        s.clipped_cells,
        0,
        "{}: conservation test must not clip: {s}",
        model.name()
    );
    assert_eq!(s.outside_particles, 0);
    let mapped: f64 = v.particle_volume().iter().sum();
    let err = (mapped - total).abs() / total;
    assert!(
        err <= CONSERVE,
        "{}: mapped {mapped} vs particles {total}: {err:e}",
        model.name()
    );
    assert!((s.mapped_volume - total).abs() / total <= CONSERVE);
    // alpha = 1 - Vp/Vc where not clipped
    for (c, (&a, &vp)) in v.alpha().iter().zip(v.particle_volume()).enumerate() {
        assert!((a - (1.0 - vp / mesh.cell_volumes()[c])).abs() <= 1e-15);
    }
    let w = v.weights();
    for i in 0..x.len() {
        let (cs, ws) = w.of(i);
        let sum: f64 = ws.iter().sum();
        assert!(
            (sum - 1.0).abs() <= 1e-14,
            "{}: particle {i} weights sum {sum}",
            model.name()
        );
        assert!(cs.iter().all(|&c| (c as usize) < mesh.n_cells()));
        if let VoidageModel::Centre { .. } = model {
            assert_eq!(cs, &[cells[i] as u32]);
        }
    }
    format!(
        "{}: relative conservation error {err:.2e}; {s}",
        model.name()
    )
}

/// Each model conserves particle volume on general polyhedra (polyDualMesh of a skewed mesh).
#[test]
fn every_model_conserves_volume() {
    let case = block_mesh_case("void-cons", &skewed_block_dict(6, 5, 4), "binary");
    poly_dual(&case);
    let mesh = FluidMesh::read(&case).expect("mesh");
    let loc = Locator::new(mesh.clone());
    let h = cell_size(&mesh);
    let (x, r) = particles(&mesh, 150, 0.1 * h, 0.3 * h, 1);
    for model in [
        VoidageModel::Centre { alpha_min: 0.1 },
        VoidageModel::Divided { alpha_min: 0.1 },
    ] {
        eprintln!("{}", check_model(&mesh, &loc, &model, &x, &r));
    }
    // two big particles, 1.5 and 2 cells across, apart and clear of the walls, sampled at
    // spacing <= h/4; cells inside a particle have alpha near 0, so the floor is set below that
    let x = vec![Vector3::new(0.3, 0.5, 0.5), Vector3::new(0.72, 0.5, 0.5)];
    let r = vec![0.75 * h, 1.0 * h];
    assert!(x[1].x - x[0].x > r[0] + r[1]);
    let model = VoidageModel::BigParticle {
        alpha_min: 1e-9,
        points_per_diameter: 10,
    };
    eprintln!("{}", check_model(&mesh, &loc, &model, &x, &r));
    cleanup(&case);
}

/// alpha_min: particles overfilling one cell give alpha = alpha_min there and a clipped volume
/// Vp - (1 - alpha_min) Vc.
#[test]
fn alpha_floor_and_clipped_volume() {
    let case = block_mesh_case("void-clip", &box_dict([1.0, 1.0, 1.0], [4, 4, 4]), "ascii");
    let mesh = FluidMesh::read(&case).expect("mesh");
    let loc = Locator::new(mesh.clone());
    // 15 spheres of radius 0.06 centred in the cell at (0.375, 0.375, 0.375)
    let x = vec![Vector3::new(0.375, 0.375, 0.375); 15];
    let r = vec![0.06; 15];
    let mut cells = vec![OUTSIDE; 15];
    loc.locate_all(&x, &mut cells);
    let c = cells[0] as usize;
    let mut v =
        Voidage::new(&VoidageModel::Centre { alpha_min: 0.3 }, mesh.n_cells()).expect("model");
    let s = v.compute(&loc, &x, &r, &cells).expect("compute");
    let vp = 15.0 * sphere_volume(0.06);
    let vc = 0.25f64.powi(3);
    assert!(vp / vc > 0.7, "setup must overfill the cell");
    assert_eq!(s.clipped_cells, 1);
    assert_eq!(v.alpha()[c], 0.3);
    let expect = vp - 0.7 * vc;
    assert!(
        (s.clipped_volume - expect).abs() <= 1e-12 * expect,
        "{} vs {expect}",
        s.clipped_volume
    );
    assert!((mesh.cell_volumes()[c] - vc).abs() <= 1e-15);
    cleanup(&case);
}

/// bigParticle on a uniform box, sphere centred on a mesh point with R = 3h and lattice spacing
/// h/2: each cell inside the sphere holds exactly 8 lattice points, so its particle volume is
/// V 8/N; the solid fraction there, V/(N (h/2)^3), is within the lattice bound (1 +- sqrt3/n)^3.
#[test]
fn big_particle_lattice_shares_exact() {
    let case = block_mesh_case(
        "void-big",
        &box_dict([1.0, 1.0, 1.0], [10, 10, 10]),
        "ascii",
    );
    let mesh = FluidMesh::read(&case).expect("mesh");
    let loc = Locator::new(mesh.clone());
    let (h, rad, n) = (0.1, 0.3, 12);
    let x = vec![Vector3::new(0.5, 0.5, 0.5)];
    let mut cells = vec![OUTSIDE; 1];
    loc.locate_all(&x, &mut cells);
    let model = VoidageModel::BigParticle {
        alpha_min: 0.01,
        points_per_diameter: n,
    };
    let mut v = Voidage::new(&model, mesh.n_cells()).expect("model");
    let s = v.compute(&loc, &x, &[rad], &cells).expect("compute");
    let n_in = lattice_points(n).len() as f64;
    let vp = sphere_volume(rad);
    assert!((s.mapped_volume - vp).abs() <= CONSERVE * vp);
    let mut n_full = 0;
    for c in 0..mesh.n_cells() {
        let b = mesh.cell_bounds(c);
        let far = Vector3::new(
            (b.min.x - 0.5).abs().max((b.max.x - 0.5).abs()),
            (b.min.y - 0.5).abs().max((b.max.y - 0.5).abs()),
            (b.min.z - 0.5).abs().max((b.max.z - 0.5).abs()),
        );
        // the cell's farthest corner is inside the sphere by more than a lattice half-diagonal
        if far.norm() + 3f64.sqrt() * h / 4.0 < rad {
            n_full += 1;
            let expect = vp * 8.0 / n_in;
            let got = v.particle_volume()[c];
            assert!(
                (got - expect).abs() <= 1e-12 * expect,
                "cell {c}: {got} vs {expect}"
            );
        }
    }
    assert!(
        n_full >= 8,
        "expected at least the 8 cells around the centre: {n_full}"
    );
    let solid = vp / (n_in * (h / 2.0f64).powi(3));
    let d = 3f64.sqrt() / n as f64;
    assert!(
        (1.0 - d).powi(3) <= 1.0 / solid && 1.0 / solid <= (1.0 + d).powi(3),
        "solid fraction {solid}"
    );
    eprintln!("bigParticle: {n_full} cells fully covered, solid fraction there {solid:.4}");
    cleanup(&case);
}

/// `divided` and `bigParticle` weights equal the shares of sample points found by brute force
/// (every cell tested) on a box of hexahedra (convex cells: the plane-set shortcut), a skewed
/// hex mesh (warped faces: the tet test) and its polyDualMesh (general polyhedra): the
/// shortcuts change the cost, never the answer.
#[test]
fn sample_weights_match_brute_force() {
    let boxed = block_mesh_case(
        "void-brute-box",
        &box_dict([1.0, 0.8, 0.6], [5, 4, 3]),
        "binary",
    );
    let hex = FluidMesh::read(&boxed).expect("box mesh");
    let hex_loc = Locator::new(hex.clone());
    assert_eq!(hex_loc.n_simple_cells(), hex.n_cells());
    let case = block_mesh_case("void-brute", &skewed_block_dict(6, 5, 4), "binary");
    let skew = FluidMesh::read(&case).expect("skewed mesh");
    let skew_loc = Locator::new(skew.clone());
    poly_dual(&case);
    let dual = FluidMesh::read(&case).expect("dual mesh");
    let dual_loc = Locator::new(dual.clone());
    for (mesh, loc) in [(&hex, &hex_loc), (&skew, &skew_loc), (&dual, &dual_loc)] {
        let h = cell_size(mesh);
        let (x, r) = particles(mesh, 300, 0.2 * h, 0.6 * h, 21);
        let mut cells = vec![OUTSIDE; x.len()];
        loc.locate_all(&x, &mut cells);
        for model in [
            VoidageModel::Divided { alpha_min: 0.01 },
            VoidageModel::BigParticle {
                alpha_min: 0.01,
                points_per_diameter: 4,
            },
        ] {
            let mut v = Voidage::new(&model, mesh.n_cells()).expect("model");
            v.compute(loc, &x, &r, &cells).expect("compute");
            let samples = v.samples().to_vec();
            let w = v.weights();
            let mut n_multi = 0;
            for i in 0..x.len() {
                // brute force: every sample point in the lowest-numbered cell containing it
                let mut want: Vec<(u32, usize)> = Vec::new();
                for s in &samples {
                    if let Some(c) = loc.locate_brute_force(&(x[i] + s * r[i])) {
                        match want.iter_mut().find(|e| e.0 == c) {
                            Some(e) => e.1 += 1,
                            None => want.push((c, 1)),
                        }
                    }
                }
                let n_in: usize = want.iter().map(|e| e.1).sum();
                let (cs, ws) = w.of(i);
                assert_eq!(
                    cs.len(),
                    want.len(),
                    "{}: particle {i}: cells {cs:?} vs {want:?}",
                    model.name()
                );
                for (c, n) in &want {
                    let k = cs.iter().position(|d| d == c).unwrap_or_else(|| {
                        panic!(
                            "{}: particle {i}: cell {c} missing from {cs:?}",
                            model.name()
                        )
                    });
                    assert!(
                        (ws[k] - *n as f64 / n_in as f64).abs() <= 1e-15,
                        "{}: particle {i} cell {c}: {} vs {n}/{n_in}",
                        model.name(),
                        ws[k]
                    );
                }
                n_multi += (want.len() > 1) as usize;
            }
            // the test means something only if many particles straddle faces
            assert!(
                n_multi > 100,
                "{}: only {n_multi} particles span cells",
                model.name()
            );
        }
    }
    cleanup(&case);
}

/// On a Cartesian mesh (blockMesh box, graded) the sample points are binned by the grid: the
/// same cells, in the same order, with the same weights to the last bit as the general path;
/// skewed and polyhedral meshes are not taken for grids.
#[test]
fn cartesian_binning_equals_the_general_path() {
    use foamdem::coupling::cartesian::CartesianGrid;
    let boxed = block_mesh_case(
        "void-grid-box",
        &box_dict([1.0, 0.8, 0.6], [7, 5, 4]),
        "binary",
    );
    let hex = FluidMesh::read(&boxed).expect("box mesh");
    let g = CartesianGrid::detect(&hex).expect("a blockMesh box is a grid");
    assert_eq!(g.edges.map(|e| e.len() - 1), [7, 5, 4]);
    assert!((g.min_width - 1.0 / 7.0).abs() < 1e-12, "{}", g.min_width);
    let skewed = block_mesh_case("void-grid-skew", &skewed_block_dict(6, 5, 4), "binary");
    let skew = FluidMesh::read(&skewed).expect("skewed mesh");
    assert!(
        CartesianGrid::detect(&skew).is_none(),
        "a skewed mesh is no grid"
    );
    poly_dual(&skewed);
    let dual = FluidMesh::read(&skewed).expect("dual mesh");
    assert!(
        CartesianGrid::detect(&dual).is_none(),
        "a polyhedral mesh is no grid"
    );

    let loc = Locator::new(hex.clone());
    let h = cell_size(&hex);
    // radii up to past the narrowest cell: the widest particles take the general path
    let (x, r) = particles(&hex, 2000, 0.1 * h, 0.8 * h, 5);
    let mut cells = vec![OUTSIDE; x.len()];
    loc.locate_all(&x, &mut cells);
    for model in [
        VoidageModel::Divided { alpha_min: 0.01 },
        VoidageModel::BigParticle {
            alpha_min: 0.01,
            points_per_diameter: 4,
        },
    ] {
        let mut grid = Voidage::new(&model, hex.n_cells()).expect("model");
        let mut general = Voidage::new(&model, hex.n_cells()).expect("model");
        general.set_use_grid(false);
        let sg = grid.compute(&loc, &x, &r, &cells).expect("grid");
        let sl = general.compute(&loc, &x, &r, &cells).expect("general");
        assert_eq!(sg.outside_points, sl.outside_points, "{}", model.name());
        let (wg, wl) = (grid.weights(), general.weights());
        let mut spanning = 0;
        for i in 0..x.len() {
            assert_eq!(wg.of(i), wl.of(i), "{}: particle {i}", model.name());
            spanning += (wg.of(i).0.len() > 1) as usize;
        }
        assert_eq!(grid.alpha(), general.alpha(), "{}", model.name());
        assert!(
            spanning > 500,
            "{}: only {spanning} particles span cells",
            model.name()
        );
    }
    cleanup(&boxed);
    cleanup(&skewed);
}

/// A small sphere well inside a cell: divided puts all its volume in that cell.
#[test]
fn divided_small_sphere_in_one_cell() {
    let case = block_mesh_case("void-div", &box_dict([1.0, 1.0, 1.0], [4, 4, 4]), "ascii");
    let mesh = FluidMesh::read(&case).expect("mesh");
    let loc = Locator::new(mesh.clone());
    // centre 0.05 from the nearest face: radius 0.049 inside; radius 0.07 reaches the
    // neighbour with the outer shell (at 0.87 r)
    for (rad, whole) in [(0.049, true), (0.07, false)] {
        let x = vec![Vector3::new(0.3, 0.375, 0.375)];
        let mut cells = vec![OUTSIDE; 1];
        loc.locate_all(&x, &mut cells);
        let mut v =
            Voidage::new(&VoidageModel::Divided { alpha_min: 0.1 }, mesh.n_cells()).expect("model");
        v.compute(&loc, &x, &[rad], &cells).expect("compute");
        let (cs, ws) = v.weights().of(0);
        if whole {
            assert_eq!((cs, ws), (&[cells[0] as u32][..], &[1.0][..]));
        } else {
            // the points with x below 0.25 lie in the neighbour cell
            let pts = foamdem::coupling::voidage::divided_points();
            let n_out = pts.iter().filter(|p| 0.3 + p.x * rad < 0.25).count();
            assert!(n_out > 0);
            let w_nb: f64 = cs
                .iter()
                .zip(ws)
                .filter(|(&c, _)| c != cells[0] as u32)
                .map(|(_, w)| w)
                .sum();
            assert!(
                (w_nb - n_out as f64 / 29.0).abs() <= 1e-15,
                "{w_nb} vs {n_out}/29"
            );
        }
    }
    cleanup(&case);
}

/// Decomposed on 3 ranks: per-cell particle volume equals the serial one (cellProcAddressing).
#[test]
fn decomposed_voidage_equals_serial() {
    let case = block_mesh_case("void-dec", &skewed_block_dict(9, 4, 3), "binary");
    poly_dual(&case);
    let serial = FluidMesh::read_serial(&case).expect("serial");
    decompose(&case, 3);
    let dec = FluidMesh::read(&case).expect("decomposed");
    let mut map = Vec::new();
    for rk in 0..3 {
        map.extend(read_label_list(&case.join(format!(
            "processor{rk}/constant/polyMesh/cellProcAddressing"
        ))));
    }
    let h = cell_size(&serial);
    let (x, r) = particles(&serial, 200, 0.2 * h, 0.4 * h, 9);
    let model = VoidageModel::Divided { alpha_min: 0.1 };
    let mut vp = Vec::new();
    for mesh in [&serial, &dec] {
        let loc = Locator::new(mesh.clone());
        let mut cells = vec![OUTSIDE; x.len()];
        loc.locate_all(&x, &mut cells);
        let mut v = Voidage::new(&model, mesh.n_cells()).expect("model");
        v.compute(&loc, &x, &r, &cells).expect("compute");
        vp.push(v.particle_volume().to_vec());
    }
    let scale = vp[0].iter().cloned().fold(0.0, f64::max);
    for (cd, &cs) in map.iter().enumerate() {
        assert!(
            (vp[1][cd] - vp[0][cs]).abs() <= 1e-12 * scale,
            "cell {cd}: {} vs {}",
            vp[1][cd],
            vp[0][cs]
        );
    }
    cleanup(&case);
}

/// Cost of each model for 24,750 particles d = 2.5 mm in the 15 x 150 x 450 mm bed of 5 mm
/// cells (the fluidised-bed case). Benchmark, not a test: run by scripts/bench-coupling.
#[test]
#[ignore]
fn voidage_cost_fluidised_bed_size() {
    let case = block_mesh_case(
        "void-bench",
        &box_dict([0.015, 0.15, 0.45], [3, 30, 90]),
        "binary",
    );
    let mesh = FluidMesh::read(&case).expect("mesh");
    let loc = Locator::new(mesh.clone());
    let mut rng = Rng(4);
    let n = 24_750;
    let lo = Vector3::new(0.00125, 0.00125, 0.00125);
    let hi = Vector3::new(0.015 - 0.00125, 0.15 - 0.00125, 0.15);
    let x: Vec<Vector3<f64>> = (0..n).map(|_| rng.in_box(&lo, &hi)).collect();
    let r = vec![0.00125; n];
    let mut cells = vec![OUTSIDE; n];
    let t0 = std::time::Instant::now();
    loc.locate_all(&x, &mut cells);
    eprintln!(
        "locate (no start cell): {:.2} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );
    let t0 = std::time::Instant::now();
    let s = loc.locate_all(&x, &mut cells);
    eprintln!(
        "locate (same cells): {:.2} ms ({s})",
        t0.elapsed().as_secs_f64() * 1e3
    );
    for model in [
        VoidageModel::Centre { alpha_min: 0.1 },
        VoidageModel::Divided { alpha_min: 0.1 },
        VoidageModel::BigParticle {
            alpha_min: 0.1,
            points_per_diameter: 4,
        },
    ] {
        // the grid binning and the general path, interleaved (a loaded machine slows both)
        let mut v = Voidage::new(&model, mesh.n_cells()).expect("model");
        let mut g = Voidage::new(&model, mesh.n_cells()).expect("model");
        g.set_use_grid(false);
        v.compute(&loc, &x, &r, &cells).expect("warm-up");
        g.compute(&loc, &x, &r, &cells).expect("warm-up");
        // mean over `reps` calls (FOAMDEM_BENCH_REPS, default 20): one call is ~10 ms
        let reps: usize = std::env::var("FOAMDEM_BENCH_REPS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(20);
        let (mut t_grid, mut t_general) = (0.0, 0.0);
        let mut s = v.compute(&loc, &x, &r, &cells).expect("compute");
        for _ in 0..reps {
            let t0 = std::time::Instant::now();
            s = v.compute(&loc, &x, &r, &cells).expect("compute");
            t_grid += t0.elapsed().as_secs_f64();
            let t0 = std::time::Instant::now();
            g.compute(&loc, &x, &r, &cells).expect("compute");
            t_general += t0.elapsed().as_secs_f64();
        }
        eprintln!(
            "{}: {:.2} ms per call with the grid, {:.2} ms general, mean of {reps} ({s})",
            model.name(),
            t_grid * 1e3 / reps as f64,
            t_general * 1e3 / reps as f64
        );
        let total = n as f64 * sphere_volume(0.00125);
        assert!((s.mapped_volume - total).abs() <= CONSERVE * total);
    }
    cleanup(&case);
}
