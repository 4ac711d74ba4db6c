//! The voidage of particles straddling a periodic face (issue 11), on a 4 x 4 x 4 box of 1 mm
//! cells, cyclic in x (walls in y and z), for `divided` (Cartesian binned and general path),
//! `bigParticle`, `trilinear` and `kernel`:
//!
//! - a sphere straddling the face x = 0 puts in the cells beyond it (the column at x = L) what
//!   the model puts beyond an interior face: per cell, the same sphere shifted by two cells
//!   (1e-12 relative to the sphere's volume), and against the model's own sampling: the share of
//!   sample points beyond the face (`divided`, `bigParticle`), the hat weight of the image
//!   centre (`trilinear`) or the tent's mass beyond the face (`kernel`), 1e-12 relative; for the
//!   sampled models also against the geometric cap (one sample point's volume, V/29 for
//!   `divided`); the total is the sphere's volume (1e-12);
//! - a uniform suspension, a periodic lattice at an offset that puts particles across x = 0 but
//!   none across x = L: every x-slab of cells holds the same solid volume (1e-12 of the slab
//!   mean: the lattice is invariant under a one-cell shift, so any dip or excess is the model's);
//! - a random suspension and the same suspension shifted by half the box along x (wrapped): the
//!   same volume cell by cell, two columns on (1e-12 of the mean per cell); the slab profile is
//!   reported against its binomial noise (a profile measure the old code also passes: its
//!   excess at one face and dip at the other cancel for a uniform random suspension);
//! - a periodic box the mesh does not span is noted (the driver warns with it).
//!
//! Today's code (no periodic box given to the voidage) keeps the part beyond the face on the
//! near side: it fails all three.

mod common;

use common::*;
use foamdem::coupling::locate::{Locator, OUTSIDE};
use foamdem::coupling::mesh::FluidMesh;
use foamdem::coupling::voidage::{sphere_volume, Voidage, VoidageModel};
use nalgebra::Vector3;

const L: f64 = 0.004;
const N: usize = 4;
const H: f64 = L / N as f64;

/// A cube of side L, N cells per side, cyclic in x, walls elsewhere.
fn periodic_x_dict() -> String {
    format!(
        "FoamFile {{ version 2.0; format ascii; class dictionary; object blockMeshDict; }}\n\
         convertToMeters 1;\n\
         vertices ( (0 0 0) ({L} 0 0) ({L} {L} 0) (0 {L} 0) (0 0 {L}) ({L} 0 {L}) ({L} {L} {L}) (0 {L} {L}) );\n\
         blocks ( hex (0 1 2 3 4 5 6 7) ({N} {N} {N}) simpleGrading (1 1 1) );\n\
         edges ( );\n\
         boundary (\n\
           xmin {{ type cyclic; neighbourPatch xmax; faces ( (0 4 7 3) ); }}\n\
           xmax {{ type cyclic; neighbourPatch xmin; faces ( (1 2 6 5) ); }}\n\
           walls {{ type wall; faces ( (0 1 5 4) (3 7 6 2) (0 3 2 1) (4 5 6 7) ); }}\n\
         );\n"
    )
}

/// The models, by label, and whether the Cartesian binning is used.
fn models() -> Vec<(&'static str, VoidageModel, bool)> {
    let a = 1e-6;
    vec![
        ("divided", VoidageModel::Divided { alpha_min: a }, true),
        (
            "divided-general",
            VoidageModel::Divided { alpha_min: a },
            false,
        ),
        (
            "bigParticle",
            VoidageModel::BigParticle {
                alpha_min: a,
                points_per_diameter: 8,
            },
            true,
        ),
        (
            "bigParticle-general",
            VoidageModel::BigParticle {
                alpha_min: a,
                points_per_diameter: 8,
            },
            false,
        ),
        ("trilinear", VoidageModel::Trilinear { alpha_min: a }, true),
        (
            "kernel",
            VoidageModel::Kernel {
                alpha_min: a,
                bandwidth: 0.0015,
                drag_bandwidth: None,
            },
            true,
        ),
    ]
}

struct Setup {
    mesh: FluidMesh,
    loc: Locator,
    /// (i, j, k) of every cell.
    ijk: Vec<[usize; 3]>,
    /// The cell at (i, j, k).
    at: Vec<usize>,
}

impl Setup {
    fn new(name: &str) -> (Setup, std::path::PathBuf) {
        let case = block_mesh_case(name, &periodic_x_dict(), "ascii");
        let mesh = FluidMesh::read(&case).expect("read mesh");
        let loc = Locator::new(mesh.clone());
        let ijk: Vec<[usize; 3]> = mesh
            .cell_centres()
            .iter()
            .map(|c| [0, 1, 2].map(|a| (c[a] / H).floor() as usize))
            .collect();
        let mut at = vec![usize::MAX; N * N * N];
        for (c, p) in ijk.iter().enumerate() {
            at[p[0] + N * (p[1] + N * p[2])] = c;
        }
        assert!(at.iter().all(|&c| c != usize::MAX), "a 4^3 grid");
        (Setup { mesh, loc, ijk, at }, case)
    }

    /// The cell `shift` columns on along x from cell c (periodic).
    fn shifted(&self, c: usize, shift: usize) -> usize {
        let [i, j, k] = self.ijk[c];
        self.at[(i + shift) % N + N * (j + N * k)]
    }

    /// Particle volume per cell of `model` for the particles at `x`, radii `r`, with the box
    /// periodic in x.
    fn volumes(&self, model: &VoidageModel, grid: bool, x: &[Vector3<f64>], r: &[f64]) -> Vec<f64> {
        let mut cells = vec![OUTSIDE; x.len()];
        let s = self.loc.locate_all(x, &mut cells);
        assert_eq!(s.outside, 0, "test particle centres inside the mesh: {s}");
        let mut v = Voidage::new(model, self.mesh.n_cells()).expect("model");
        v.set_use_grid(grid);
        v.set_periodic(
            &Vector3::zeros(),
            &Vector3::new(L, L, L),
            [true, false, false],
        );
        let stats = v.compute(&self.loc, x, r, &cells).expect("compute");
        assert_eq!(stats.outside_particles, 0, "{stats}");
        v.particle_volume().to_vec()
    }

    /// Solid volume per x-slab (column i of cells).
    fn slabs(&self, vp: &[f64]) -> [f64; N] {
        let mut s = [0.0; N];
        for (c, v) in vp.iter().enumerate() {
            s[self.ijk[c][0]] += v;
        }
        s
    }
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "pass"
    } else {
        "MISS"
    }
}

use foamdem::coupling::kernel_voidage::tent_integral;

/// A sphere r = 0.4 mm centred 0.1 mm inside the periodic face x = 0 (cell centre in y, z).
#[test]
fn a_sphere_straddling_the_periodic_face_shares_its_volume_across_it() {
    let (s, case) = Setup::new("voidage-periodic-sphere");
    let r = 0.0004;
    let x0 = 0.0001;
    let v = sphere_volume(r);
    let at = |x: f64| vec![Vector3::new(x, 1.5 * H, 1.5 * H)];
    let mut failed = Vec::new();
    for (name, model, grid) in models() {
        let vp = s.volumes(&model, grid, &at(x0), &[r]);
        // the same sphere two cells on, across the interior face x = 2h
        let vi = s.volumes(&model, grid, &at(x0 + 2.0 * H), &[r]);
        let shift_dev = (0..vp.len())
            .map(|c| (vp[c] - vi[s.shifted(c, 2)]).abs())
            .fold(0.0, f64::max)
            / v;
        let total_dev = (vp.iter().sum::<f64>() - v).abs() / v;
        // the cells whose image lies beyond x = 0: the far half of the box (nothing reaches
        // x = 2h from the near side: x0 + max(r, b) < 2h)
        let sl = s.slabs(&vp);
        let beyond = sl[N / 2..].iter().sum::<f64>();
        // the model's own share beyond x = 0
        let own = match &model {
            VoidageModel::Divided { .. } | VoidageModel::BigParticle { .. } => {
                let vd = Voidage::new(&model, 1).expect("model");
                let pts = vd.samples();
                let n_beyond = pts.iter().filter(|p| x0 + r * p.x < 0.0).count();
                v * n_beyond as f64 / pts.len() as f64
            }
            // the image centre at -h/2, the particle's cell centre at h/2
            VoidageModel::Trilinear { .. } => v * (H / 2.0 - x0) / H,
            VoidageModel::Kernel { bandwidth, .. } => v * tent_integral(-x0, *bandwidth),
            _ => unreachable!(),
        };
        let own_dev = (beyond - own).abs() / v;
        let ok = shift_dev <= 1e-12 && total_dev <= 1e-12 && own_dev <= 1e-12;
        eprintln!(
            "figure: periodicSphere/{name}/beyond_face_vs_interior_face = {shift_dev:.2e} V (max per cell); reference 0 (the sphere across the interior face x = 2h); tolerance 1e-12; {}",
            verdict(shift_dev <= 1e-12)
        );
        eprintln!(
            "figure: periodicSphere/{name}/beyond_face = {:.6} V; reference {:.6} V (the model's own share beyond the face); tolerance 1e-12; {}",
            beyond / v,
            own / v,
            verdict(own_dev <= 1e-12)
        );
        eprintln!(
            "figure: periodicSphere/{name}/total = {:.3e} relative deviation; reference 0 (sphere volume {v:.4e} m3); tolerance 1e-12; {}",
            total_dev,
            verdict(total_dev <= 1e-12)
        );
        if let VoidageModel::Divided { .. } | VoidageModel::BigParticle { .. } = model {
            // the geometric cap beyond x = 0, height r - x0
            let hc = r - x0;
            let cap = std::f64::consts::PI * hc * hc * (3.0 * r - hc) / 3.0;
            let n_s = Voidage::new(&model, 1).expect("model").samples().len();
            let tol = 1.0 / 29.0;
            let dev = (beyond - cap).abs() / v;
            eprintln!(
                "figure: periodicSphere/{name}/beyond_face_vs_cap = {:.4} V; reference {:.4} V (spherical cap of height 0.3 mm); tolerance {tol:.4} V (one divided sample point; {n_s} points); {}",
                beyond / v,
                cap / v,
                verdict(dev <= tol)
            );
            if dev > tol {
                failed.push(format!(
                    "{name}: beyond the face {beyond:.4e} m3, cap {cap:.4e}"
                ));
            }
        }
        if !ok {
            failed.push(format!(
                "{name}: per-cell deviation from the interior face {shift_dev:.2e} V, total {total_dev:.2e}, beyond the face {beyond:.4e} m3 against the model's own {own:.4e}"
            ));
        }
    }
    cleanup(&case);
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// A periodic lattice (spacing h/2 in x, h in y and z) offset so that its first plane straddles
/// x = 0 and its last does not reach x = L: every slab holds the same volume.
#[test]
fn a_periodic_lattice_fills_the_boundary_slabs_as_the_others() {
    let (s, case) = Setup::new("voidage-periodic-lattice");
    let r = 0.0002;
    let mut x = Vec::new();
    for i in 0..2 * N {
        for j in 0..N {
            for k in 0..N {
                x.push(Vector3::new(
                    0.00005 + i as f64 * H / 2.0,
                    (j as f64 + 0.5) * H,
                    (k as f64 + 0.5) * H,
                ));
            }
        }
    }
    let radii = vec![r; x.len()];
    let mut failed = Vec::new();
    for (name, model, grid) in models() {
        let vp = s.volumes(&model, grid, &x, &radii);
        let sl = s.slabs(&vp);
        let mean = sl.iter().sum::<f64>() / N as f64;
        let dev = sl
            .iter()
            .map(|v| (v / mean - 1.0).abs())
            .fold(0.0, f64::max);
        let total_dev = (sl.iter().sum::<f64>() / (x.len() as f64 * sphere_volume(r)) - 1.0).abs();
        eprintln!(
            "figure: periodicLattice/{name}/slab_excess = {dev:.2e} of the slab mean (slabs x = 0..L: {:?}); reference 0 (the lattice is invariant under a one-cell shift); tolerance 1e-12; {}",
            sl.map(|v| format!("{:.6}", v / mean)),
            verdict(dev <= 1e-12)
        );
        if dev > 1e-12 || total_dev > 1e-12 {
            failed.push(format!(
                "{name}: slab volumes / mean {:?}, total deviation {total_dev:.2e}",
                sl.map(|v| v / mean)
            ));
        }
    }
    cleanup(&case);
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// 2000 random spheres (r = 0.3 mm, centres uniform in x over [0, L), in y and z at least r
/// from the walls) and the same spheres moved by L/2 along x and wrapped: the solid volume per
/// cell is the same, two columns on.
#[test]
fn a_random_suspension_is_invariant_under_a_periodic_shift() {
    let (s, case) = Setup::new("voidage-periodic-random");
    let r = 0.0003;
    let n = 2000;
    let mut rng = Rng(11);
    let lo = Vector3::new(0.0, r, r);
    let hi = Vector3::new(L, L - r, L - r);
    let x: Vec<Vector3<f64>> = (0..n).map(|_| rng.in_box(&lo, &hi)).collect();
    let moved: Vec<Vector3<f64>> = x
        .iter()
        .map(|p| {
            let mut q = *p;
            q.x += L / 2.0;
            if q.x >= L {
                q.x -= L;
            }
            q
        })
        .collect();
    let radii = vec![r; n];
    let vs = sphere_volume(r);
    let mut failed = Vec::new();
    for (name, model, grid) in models() {
        let a = s.volumes(&model, grid, &x, &radii);
        let b = s.volumes(&model, grid, &moved, &radii);
        let mean = n as f64 * vs / a.len() as f64;
        let dev = (0..a.len())
            .map(|c| (a[c] - b[s.shifted(c, 2)]).abs())
            .fold(0.0, f64::max)
            / mean;
        // the slab profile against binomial noise: centres per slab ~ Binomial(n, 1/N)
        let sl = s.slabs(&a);
        let sigma = (n as f64 * 0.25 * 0.75).sqrt() * vs;
        let prof = sl.map(|v| (v - n as f64 * vs / N as f64) / sigma);
        let worst = prof.iter().map(|z| z.abs()).fold(0.0, f64::max);
        eprintln!(
            "figure: periodicRandom/{name}/shift_deviation = {dev:.2e} of the mean cell volume (max per cell); reference 0 (the suspension moved by L/2); tolerance 1e-12; {}",
            verdict(dev <= 1e-12)
        );
        eprintln!(
            "figure: periodicRandom/{name}/slab_profile = {worst:.2} sigma (largest of {:?}); reference 0 (uniform); tolerance 3 sigma (binomial count per slab, sigma = sqrt(n p (1-p)) V); {}",
            prof.map(|z| format!("{z:+.2}")),
            verdict(worst <= 3.0)
        );
        if dev > 1e-12 || worst > 3.0 {
            failed.push(format!(
                "{name}: shift deviation {dev:.2e} of the mean cell volume, slab profile {prof:?} sigma"
            ));
        }
    }
    cleanup(&case);
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

/// A periodic box the mesh does not span is named (axis, both ranges); a matching one is not.
#[test]
fn a_mesh_not_spanning_the_periodic_box_is_noted() {
    let mut v = Voidage::new(&VoidageModel::Divided { alpha_min: 0.1 }, 8).expect("model");
    let (lo, hi) = (Vector3::zeros(), Vector3::new(L, L, L));
    assert!(v.periodic_mismatch(&lo, &hi).is_empty(), "nothing periodic");
    v.set_periodic(&lo, &hi, [true, false, true]);
    assert!(v.periodic_mismatch(&lo, &hi).is_empty(), "the same box");
    let notes = v.periodic_mismatch(&lo, &Vector3::new(L, L, 0.5 * L));
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert!(
        notes[0].contains("along z") && notes[0].contains("4e-3") && notes[0].contains("2e-3"),
        "{}",
        notes[0]
    );
}
