//! Resolved coupling geometry (issue 14): the volume of each sphere in each cell from exact
//! clipping, on hexahedral (blockMesh) and general polyhedral meshes; the solid fraction, the
//! rigid-body velocity field and the force and torque integrals.

mod common;

use common::*;
use foamdem::coupling::locate::Locator;
use foamdem::coupling::mesh::FluidMesh;
use foamdem::coupling::resolved::{Coverage, Sphere};
use foamdem::formulas::sphere_volume;
use nalgebra::Vector3;

fn sphere(x: Vector3<f64>, r: f64) -> Sphere {
    Sphere {
        x,
        v: Vector3::zeros(),
        w: Vector3::zeros(),
        r,
    }
}

/// A uniform box mesh [0,1]^3 with n cells per direction.
fn box_mesh(name: &str, n: usize) -> (std::path::PathBuf, Locator) {
    let case = block_mesh_case(name, &box_dict([1.0, 1.0, 1.0], [n, n, n]), "binary");
    let mesh = FluidMesh::read(&case).expect("read mesh");
    (case, Locator::new(mesh))
}

/// At 8 cells per diameter on a hex mesh, spheres at random offsets: the summed solid volume
/// equals 4/3 pi r^3 within 0.1% (the clipping is exact: the miss is rounding).
#[test]
fn hex_summed_volume_8_cells_per_diameter() {
    let n = 24;
    let (case, loc) = box_mesh("rgeo-hex8", n);
    let h = 1.0 / n as f64;
    let r = 4.0 * h;
    let mut rng = Rng(7);
    let spheres: Vec<Sphere> = (0..20)
        .map(|_| sphere(rng.in_box(&Vector3::repeat(0.3), &Vector3::repeat(0.7)), r))
        .collect();
    let cov = Coverage::compute(&loc, &spheres);
    let vs = sphere_volume(r);
    let worst = (0..spheres.len())
        .map(|p| (cov.solid_volume(p, loc.mesh()) / vs - 1.0).abs())
        .fold(0.0, f64::max);
    let pass = worst < 1e-3;
    println!(
        "figure: resolved_geometry/hex_volume_error_8cpd = {worst:.3e} (relative, worst of 20); \
         reference 0 (4/3 pi r^3); tolerance 1e-3; {}",
        if pass { "pass" } else { "MISS" }
    );
    assert!(pass);
    cleanup(&case);
}

fn figure(name: &str, value: f64, unit: &str, reference: &str, tol: f64) -> bool {
    let pass = value.abs() <= tol;
    println!(
        "figure: resolved_geometry/{name} = {value:.3e} {unit}; reference {reference}; \
         tolerance {tol:e}; {}",
        if pass { "pass" } else { "MISS" }
    );
    pass
}

/// The skewed, graded block with arc edges turned into its polyhedral dual: general polyhedra
/// with non-planar faces, cells of 0.03 to 0.08 (graded 2, 0.5, 3).
fn dual_mesh(name: &str, n: usize) -> (std::path::PathBuf, Locator) {
    let case = block_mesh_case(name, &skewed_block_dict(n, n, n), "binary");
    poly_dual(&case);
    let mesh = FluidMesh::read(&case).expect("read mesh");
    (case, Locator::new(mesh))
}

/// The median cell size V_c^(1/3) of the cells within `r` of `x`.
fn local_h(mesh: &FluidMesh, x: &Vector3<f64>, r: f64) -> f64 {
    let mut h: Vec<f64> = mesh
        .cell_centres()
        .iter()
        .zip(mesh.cell_volumes())
        .filter(|(c, _)| (*c - x).norm() < r)
        .map(|(_, v)| v.cbrt())
        .collect();
    h.sort_by(f64::total_cmp);
    h[h.len() / 2]
}

/// Per cell, the volume of the ball found by a lattice of n points per diameter, each located
/// by the Locator's own point-in-cell test (an independent reference for each cell's share).
fn lattice_volumes(loc: &Locator, s: &Sphere, n: usize) -> std::collections::HashMap<u32, f64> {
    let d = 2.0 * s.r / n as f64;
    let mut out = std::collections::HashMap::new();
    let mut start = None;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                let o = Vector3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * d
                    - Vector3::repeat(s.r);
                if o.norm() > s.r {
                    continue;
                }
                if let Some(c) = loc.locate(&(s.x + o), start) {
                    start = Some(c);
                    *out.entry(c).or_insert(0.0) += d * d * d;
                }
            }
        }
    }
    out
}

/// On the polyhedral dual of the skewed block, about 8 cells per diameter: the summed volume of
/// each of 10 spheres at random places is 4/3 pi r^3 within 0.1%, and each cell's share agrees
/// with a lattice of 160 points per diameter located by the Locator (L1 over the cells relative
/// to the sphere within 0.5%), the difference shrinking at least twofold from 80 to 160 points
/// per diameter (the lattice converging to the clipped shares).
#[test]
fn polyhedral_summed_volume_and_each_cells_share() {
    let (case, loc) = dual_mesh("rgeo-dual", 16);
    let mesh = loc.mesh();
    let mut rng = Rng(11);
    let mut worst = 0.0f64;
    let mut worst_l1 = 0.0f64;
    let mut worst_ratio = f64::INFINITY;
    let mut cpd = Vec::new();
    for p in 0..10 {
        let x = rng.in_box(&Vector3::new(0.4, 0.4, 0.4), &Vector3::new(0.6, 0.6, 0.6));
        let h = local_h(mesh, &x, 0.2);
        // 8 cells per diameter of the local cell size
        let s = sphere(x, 4.0 * h);
        cpd.push(2.0 * s.r / h);
        let cov = Coverage::compute(&loc, &[s]);
        let vs = sphere_volume(s.r);
        worst = worst.max((cov.solid_volume(0, mesh) / vs - 1.0).abs());
        if p < 3 {
            let l1 = |m: usize| {
                let lat = lattice_volumes(&loc, &s, m);
                let (cells, phi) = cov.of(0);
                let mut l1 = 0.0;
                let mut seen = std::collections::HashSet::new();
                for (&c, &f) in cells.iter().zip(phi) {
                    let exact = f * mesh.cell_volumes()[c as usize];
                    l1 += (exact - lat.get(&c).copied().unwrap_or(0.0)).abs();
                    seen.insert(c);
                }
                for (c, v) in &lat {
                    if !seen.contains(c) {
                        l1 += v;
                    }
                }
                l1 / vs
            };
            let (l80, l160) = (l1(80), l1(160));
            // the lattice converges to the exact shares at first order in its spacing
            println!("sphere {p}: L1 {l80:.3e} at 80 points per diameter, {l160:.3e} at 160");
            worst_ratio = worst_ratio.min(l80 / l160);
            worst_l1 = worst_l1.max(l160);
        }
    }
    println!(
        "spheres at {:.1} to {:.1} cells per diameter (median cell size about them)",
        cpd.iter().cloned().fold(f64::INFINITY, f64::min),
        cpd.iter().cloned().fold(0.0, f64::max)
    );
    let a = figure(
        "poly_volume_error_8cpd",
        worst,
        "(relative, worst of 10)",
        "0 (4/3 pi r^3)",
        1e-3,
    );
    let b = figure(
        "poly_cell_share_l1_vs_lattice160",
        worst_l1,
        "(sum over cells of |exact - lattice| / V_s, worst of 3)",
        "0 (the lattice of 160 points per diameter)",
        5e-3,
    );
    // halving the lattice spacing at least halves the difference: the lattice converges to
    // the exact shares (the difference is the lattice's error, not the clipping's)
    let pass = worst_ratio >= 2.0;
    println!(
        "figure: resolved_geometry/poly_cell_share_l1_ratio_80_over_160 = {worst_ratio:.2} \
         (least of 3); reference >= 2 (first-order convergence of the lattice); tolerance 0; {}",
        if pass { "pass" } else { "MISS" }
    );
    assert!(a && b && pass);
    cleanup(&case);
}

/// On the uniform hex box, a sphere of radius below the cell size centred on an interior mesh
/// point is split into 8 octants of V_s/8; centred on a face, two halves; inside one cell far
/// from its faces, phi = V_s / V_c exactly.
#[test]
fn octants_halves_and_a_sphere_inside_one_cell() {
    let n = 8;
    let (case, loc) = box_mesh("rgeo-oct", n);
    let mesh = loc.mesh();
    let h = 1.0 / n as f64;
    let r = 0.4 * h;
    let vs = sphere_volume(r);
    let corner = Vector3::new(3.0, 4.0, 5.0) * h;
    let face = Vector3::new(3.5, 4.5, 5.0) * h;
    let cov = Coverage::compute(&loc, &[sphere(corner, r), sphere(face, r)]);
    let (c0, _) = cov.of(0);
    assert_eq!(c0.len(), 8, "a sphere on a mesh point covers 8 cells");
    let oct = (0..8)
        .map(|i| {
            let v = cov.fractions[cov.offsets[0] + i] * mesh.cell_volumes()[c0[i] as usize];
            (v / (vs / 8.0) - 1.0).abs()
        })
        .fold(0.0, f64::max);
    let (c1, _) = cov.of(1);
    assert_eq!(c1.len(), 2, "a sphere on a face covers 2 cells");
    let half = (0..2)
        .map(|i| {
            let v = cov.fractions[cov.offsets[1] + i] * mesh.cell_volumes()[c1[i] as usize];
            (v / (vs / 2.0) - 1.0).abs()
        })
        .fold(0.0, f64::max);
    let a = figure("octant_error", oct, "(relative)", "V_s/8", 1e-12);
    let b = figure("half_error", half, "(relative)", "V_s/2", 1e-12);
    assert!(a && b);
    // wholly inside one cell: exactly V_s / V_c
    let inside = Vector3::new(2.45, 6.55, 1.5) * h;
    let cov = Coverage::compute(&loc, &[sphere(inside, 0.3 * h)]);
    let (cells, phi) = cov.of(0);
    assert_eq!(cells.len(), 1);
    let c = loc.locate(&inside, None).unwrap();
    assert_eq!(cells[0], c);
    assert_eq!(
        phi[0],
        sphere_volume(0.3 * h) / mesh.cell_volumes()[c as usize],
        "phi = V_s / V_c exactly"
    );
    cleanup(&case);
}

/// A sphere inside one polyhedral cell (the dual's) gets phi = V_s / V_c exactly too.
#[test]
fn sphere_inside_one_polyhedral_cell() {
    let (case, loc) = dual_mesh("rgeo-dual1", 6);
    let mesh = loc.mesh();
    let c = (0..mesh.n_cells())
        .max_by(|&a, &b| mesh.cell_volumes()[a].total_cmp(&mesh.cell_volumes()[b]))
        .unwrap();
    let x = mesh.cell_centres()[c];
    let r = 0.1 * mesh.cell_volumes()[c].cbrt();
    let cov = Coverage::compute(&loc, &[sphere(x, r)]);
    assert_eq!(cov.cells, vec![c as u32]);
    assert_eq!(cov.fractions[0], sphere_volume(r) / mesh.cell_volumes()[c]);
    cleanup(&case);
}

/// integrate(): a uniform force density gives F = f V_s (0.1%); a rotational one,
/// f = k x (x - x_p), gives the torque T = k int_B |r_perp|^2 dV = (8 pi / 15) R^5 k, sampled at
/// cell centres, within 1% at 16 cells per diameter (the midpoint rule underestimates each
/// cell's int x^2 dV by V h^2 / 12 per direction: -0.65% at 16).
#[test]
fn integrated_force_and_torque() {
    for (n, tol) in [(32usize, 0.01)] {
        let (case, loc) = box_mesh("rgeo-int", n);
        let mesh = loc.mesh();
        let h = 1.0 / n as f64;
        let r = 8.0 * h;
        let mut rng = Rng(5);
        let xp = rng.in_box(&Vector3::repeat(0.45), &Vector3::repeat(0.55));
        let s = Sphere {
            x: xp,
            v: Vector3::new(0.1, 0.0, 0.0),
            w: Vector3::new(0.0, 0.0, 2.0),
            r,
        };
        let cov = Coverage::compute(&loc, &[s]);
        let f0 = Vector3::new(1.0, -2.0, 3.0);
        let uniform = vec![f0; mesh.n_cells()];
        let (fu, _) = cov.integrate(&[s], mesh, &uniform);
        let ef = (fu[0] - f0 * sphere_volume(r)).norm() / (f0.norm() * sphere_volume(r));
        let k = Vector3::new(0.3, -0.2, 1.0);
        let rot: Vec<Vector3<f64>> = mesh
            .cell_centres()
            .iter()
            .map(|x| k.cross(&(x - xp)))
            .collect();
        let (fr, tr) = cov.integrate(&[s], mesh, &rot);
        let want = k * (8.0 * std::f64::consts::PI / 15.0 * r.powi(5));
        let et = (tr[0] - want).norm() / want.norm();
        let a = figure("uniform_force_error_16cpd", ef, "(relative)", "f V_s", 1e-3);
        let b = figure(
            "rotational_torque_error_16cpd",
            et,
            "(relative)",
            "(8 pi/15) R^5 k",
            tol,
        );
        println!(
            "rotational field: net force {:.3e} of |k| R V_s = {:.3e}",
            fr[0].norm(),
            k.norm() * r * sphere_volume(r)
        );
        // the rigid-body velocity in the covered cells, and the solid fraction
        let u = cov.particle_velocity(&[s], mesh);
        let alpha = cov.solid_fraction(mesh.n_cells());
        let (cells, phi) = cov.of(0);
        for (&c, &f) in cells.iter().zip(phi) {
            let c = c as usize;
            let want = s.v + s.w.cross(&(mesh.cell_centres()[c] - s.x));
            assert!((u[c] - want).norm() <= 1e-15 * want.norm().max(1.0));
            assert_eq!(alpha[c], f);
        }
        let covered: std::collections::HashSet<u32> = cells.iter().copied().collect();
        for c in 0..mesh.n_cells() {
            if !covered.contains(&(c as u32)) {
                assert_eq!(u[c], Vector3::zeros());
                assert_eq!(alpha[c], 0.0);
            }
        }
        assert!(a && b);
        cleanup(&case);
    }
}

/// Two overlapping spheres: the shared cells' velocity is the phi-weighted mean of the two
/// rigid-body velocities, and the solid fraction is capped at 1.
#[test]
fn shared_cells_weight_the_velocities_and_cap_the_fraction() {
    let n = 16;
    let (case, loc) = box_mesh("rgeo-share", n);
    let mesh = loc.mesh();
    let h = 1.0 / n as f64;
    let a = Sphere {
        x: Vector3::new(0.5, 0.5, 0.5),
        v: Vector3::new(1.0, 0.0, 0.0),
        w: Vector3::zeros(),
        r: 3.0 * h,
    };
    let b = Sphere {
        x: Vector3::new(0.5 + 2.0 * h, 0.5, 0.5),
        v: Vector3::new(0.0, 1.0, 0.0),
        w: Vector3::new(0.0, 0.0, 1.0),
        r: 3.0 * h,
    };
    let cov = Coverage::compute(&loc, &[a, b]);
    let u = cov.particle_velocity(&[a, b], mesh);
    let alpha = cov.solid_fraction(mesh.n_cells());
    let phi_of = |p: usize, c: u32| {
        let (cells, phi) = cov.of(p);
        cells.iter().position(|&x| x == c).map_or(0.0, |i| phi[i])
    };
    let mut shared = 0;
    for c in 0..mesh.n_cells() as u32 {
        let (pa, pb) = (phi_of(0, c), phi_of(1, c));
        if pa > 0.0 && pb > 0.0 {
            shared += 1;
            let xc = mesh.cell_centres()[c as usize];
            let ua = a.v + a.w.cross(&(xc - a.x));
            let ub = b.v + b.w.cross(&(xc - b.x));
            let want = (ua * pa + ub * pb) / (pa + pb);
            assert!((u[c as usize] - want).norm() < 1e-14, "cell {c}");
            assert_eq!(alpha[c as usize], (pa + pb).min(1.0));
        }
    }
    assert!(shared > 20, "{shared} shared cells");
    assert!(alpha.iter().all(|&x| x <= 1.0));
    assert!(alpha.iter().filter(|&&x| x == 1.0).count() > 0);
    cleanup(&case);
}

/// The band of Up beyond the covered cells (demIBFoam's sub-cell forcing takes U - Up a cell or
/// two off the surface): the covered cells keep the covering velocity; every uncovered cell
/// whose centre lies within the band of a sphere's surface, and only those, gets the rigid-body
/// velocity of the nearest sphere; beyond, Up is 0. Two spheres, a gap of 3 cells between them.
#[test]
fn up_band_is_the_nearest_spheres_motion() {
    let n = 24;
    let (case, loc) = box_mesh("rgeo-band", n);
    let mesh = loc.mesh();
    let h = 1.0 / n as f64;
    let a = Sphere {
        x: Vector3::new(0.3, 0.5, 0.5),
        v: Vector3::new(1.0, 0.0, 0.0),
        w: Vector3::new(0.0, 0.0, 2.0),
        r: 3.0 * h,
    };
    let b = Sphere {
        x: Vector3::new(0.3 + 9.0 * h, 0.5, 0.5),
        v: Vector3::new(0.0, -1.0, 0.0),
        w: Vector3::new(1.0, 0.0, 0.0),
        r: 3.0 * h,
    };
    let band = 4.0;
    let cov = Coverage::compute(&loc, &[a, b]);
    let inner = cov.particle_velocity(&[a, b], mesh);
    let u = cov.particle_velocity_band(&[a, b], mesh, band);
    let alpha = cov.solid_fraction(mesh.n_cells());
    let (mut in_band, mut beyond) = (0, 0);
    for c in 0..mesh.n_cells() {
        let xc = mesh.cell_centres()[c];
        if alpha[c] > 0.0 {
            assert_eq!(u[c], inner[c], "covered cell {c}");
            continue;
        }
        let (da, db) = ((xc - a.x).norm() - a.r, (xc - b.x).norm() - b.r);
        let near = if da <= db { &a } else { &b };
        if da.min(db) <= band * h * (1.0 - 1e-9) {
            in_band += 1;
            let want = near.v + near.w.cross(&(xc - near.x));
            assert!(
                (u[c] - want).norm() <= 1e-15 * want.norm().max(1.0),
                "band cell {c}"
            );
        } else if da.min(db) > band * h * (1.0 + 1e-9) {
            beyond += 1;
            assert_eq!(u[c], Vector3::zeros(), "cell {c} beyond the band");
        }
    }
    assert!(
        in_band > 500 && beyond > 1000,
        "{in_band} band cells, {beyond} beyond"
    );
    cleanup(&case);
}
