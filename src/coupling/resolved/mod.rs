//! Resolved coupling, the particle side: which cells each sphere covers and how much, the
//! rigid-body velocity the fluid solver imposes there, and the force and torque on each sphere
//! from the fluid's force density (issue 14).
//!
//! ```text
//! phi_pc = |B_p ∩ cell c| / V_c                     exact clipping, see clip.rs
//! alpha_s(c) = min(1, sum_p phi_pc)                 solid fraction
//! u_p(c) = sum_p phi_pc (v_p + w_p x (x_c - x_p)) / sum_p phi_pc
//! F_p = sum_c phi_pc V_c f_c,   T_p = sum_c phi_pc V_c (x_c - x_p) x f_c
//! ```
//! The force comes from the momentum-exchange integral over the covered cells: f is the force
//! density the fluid side sends per cell (N/m^3, e.g. the direct-forcing term, or
//! -grad p + div tau), not a surface stress.
//!
//! Cells covered by a sphere are found by a flood from the cell of its centre across the faces
//! that meet the ball, so the work per sphere is the number of cells it covers. Spheres whose
//! part inside the mesh is not connected to the rest through cell faces (a sphere straddling a
//! thin wall of a non-convex domain) keep only the part on the side of their centre. Periodic
//! (cyclic) patches are not crossed: a sphere cut by one counts only its part in the mesh.

pub mod clip;
pub mod resolution;

use crate::coupling::locate::Locator;
use crate::coupling::mesh::FluidMesh;
use crate::formulas::sphere_volume;
use clip::{face_term, is_planar, point_triangle_distance, Ball, FaceTerm};
use nalgebra::Vector3;
use rayon::prelude::*;

/// How the fluid sees the particles: `coupling.mode` in the case.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CouplingMode {
    /// Cells of several particle diameters: voidage per cell, drag from a correlation.
    #[default]
    Unresolved,
    /// Cells much smaller than the particles: the solid fraction and rigid-body velocity per
    /// cell (this module), the force from the resolved flow.
    Resolved,
}

impl CouplingMode {
    /// The name as the case writes it.
    pub fn name(self) -> &'static str {
        match self {
            CouplingMode::Unresolved => "unresolved",
            CouplingMode::Resolved => "resolved",
        }
    }
}

/// A rigid sphere of the DEM: centre, velocity, angular velocity, radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre [m].
    pub x: Vector3<f64>,
    /// Velocity [m/s].
    pub v: Vector3<f64>,
    /// Angular velocity [rad/s].
    pub w: Vector3<f64>,
    /// Radius [m].
    pub r: f64,
}

/// Which cells each sphere covers and how much: CSR per sphere.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Coverage {
    /// Sphere p covers `cells[offsets[p]..offsets[p+1]]`.
    pub offsets: Vec<usize>,
    /// Covered cells, increasing within each sphere.
    pub cells: Vec<u32>,
    /// phi_pc = |sphere p ∩ cell c| / V_c, in (0, 1].
    pub fractions: Vec<f64>,
}

/// What the coverage needs of a mesh beyond the mesh itself, computed once per mesh: each
/// cell's and each face's bounding sphere about its centre (cells wholly inside or outside a
/// ball and faces wholly inside it are known without clipping) and each face's planarity.
#[derive(Debug, Clone, Default)]
pub struct MeshGeometry {
    /// max |p - x_c| over the cell's points [m].
    cell_radius: Vec<f64>,
    /// max |p - x_f| over the face's points [m].
    face_radius: Vec<f64>,
    /// The face lies in one plane to clip::PLANAR_TOL (one polygon, not its triangles).
    face_planar: Vec<bool>,
}

impl MeshGeometry {
    /// The bounding spheres and planarity of `mesh`'s cells and faces.
    pub fn new(mesh: &FluidMesh) -> MeshGeometry {
        let pts = mesh.points();
        let (xf, af) = (mesh.face_centres(), mesh.face_areas());
        let (face_radius, face_planar): (Vec<f64>, Vec<bool>) = (0..mesh.n_faces())
            .into_par_iter()
            .map(|f| {
                let fp = mesh.face_points(f);
                let rad = fp
                    .iter()
                    .map(|&p| (pts[p as usize] - xf[f]).norm())
                    .fold(0.0, f64::max);
                let rel: Vec<Vector3<f64>> = fp.iter().map(|&p| pts[p as usize]).collect();
                (rad, is_planar(&rel, &xf[f], &af[f]))
            })
            .unzip();
        let xc = mesh.cell_centres();
        let cell_radius = (0..mesh.n_cells())
            .into_par_iter()
            .map(|c| {
                mesh.cell_faces(c)
                    .iter()
                    .flat_map(|&f| mesh.face_points(f as usize))
                    .map(|&p| (pts[p as usize] - xc[c]).norm())
                    .fold(0.0, f64::max)
            })
            .collect();
        MeshGeometry {
            cell_radius,
            face_radius,
            face_planar,
        }
    }

    /// True when this was made for a mesh of `mesh`'s size.
    pub fn fits(&self, mesh: &FluidMesh) -> bool {
        self.cell_radius.len() == mesh.n_cells() && self.face_radius.len() == mesh.n_faces()
    }
}

impl Coverage {
    /// phi_pc = (volume of sphere p inside cell c) / V_c. Computes the mesh's geometry first:
    /// callers that cover spheres on one mesh repeatedly keep a MeshGeometry and call
    /// `compute_with`.
    pub fn compute(locator: &Locator, spheres: &[Sphere]) -> Coverage {
        Coverage::compute_with(&MeshGeometry::new(locator.mesh()), locator, spheres)
    }

    /// `compute` with the mesh's geometry made once (`MeshGeometry::new` of the locator's mesh).
    pub fn compute_with(geom: &MeshGeometry, locator: &Locator, spheres: &[Sphere]) -> Coverage {
        let mesh = locator.mesh();
        assert!(
            geom.fits(mesh),
            "Coverage::compute_with: the MeshGeometry was made for another mesh"
        );
        let per: Vec<Vec<(u32, f64)>> = spheres
            .par_iter()
            .with_min_len(1)
            .map(|s| sphere_cells(geom, locator, mesh, s))
            .collect();
        let mut cov = Coverage {
            offsets: Vec::with_capacity(spheres.len() + 1),
            cells: Vec::new(),
            fractions: Vec::new(),
        };
        cov.offsets.push(0);
        let vols = mesh.cell_volumes();
        for list in per {
            for (c, v) in list {
                cov.cells.push(c);
                cov.fractions.push((v / vols[c as usize]).clamp(0.0, 1.0));
            }
            cov.offsets.push(cov.cells.len());
        }
        cov
    }

    /// Number of spheres.
    pub fn n_spheres(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The covered cells and fractions of sphere p.
    pub fn of(&self, p: usize) -> (&[u32], &[f64]) {
        let r = self.offsets[p]..self.offsets[p + 1];
        (&self.cells[r.clone()], &self.fractions[r])
    }

    /// Volume of sphere p inside the mesh, sum_c phi_pc V_c [m^3].
    pub fn solid_volume(&self, p: usize, mesh: &FluidMesh) -> f64 {
        let (cells, phi) = self.of(p);
        let v = mesh.cell_volumes();
        cells.iter().zip(phi).map(|(&c, f)| f * v[c as usize]).sum()
    }

    /// Solid fraction per cell: sum over spheres of phi_pc, capped at 1.
    pub fn solid_fraction(&self, n_cells: usize) -> Vec<f64> {
        let mut a = vec![0.0; n_cells];
        for (&c, &f) in self.cells.iter().zip(&self.fractions) {
            a[c as usize] += f;
        }
        for x in &mut a {
            *x = x.min(1.0);
        }
        a
    }

    /// Rigid-body particle velocity per cell, v + w x (x_c - x), phi-weighted when spheres
    /// share a cell; zero where no sphere covers.
    pub fn particle_velocity(&self, spheres: &[Sphere], mesh: &FluidMesh) -> Vec<Vector3<f64>> {
        assert_eq!(
            spheres.len(),
            self.n_spheres(),
            "particle_velocity: one sphere per coverage row"
        );
        let n = mesh.n_cells();
        let xc = mesh.cell_centres();
        let mut u = vec![Vector3::zeros(); n];
        let mut wsum = vec![0.0; n];
        for (p, s) in spheres.iter().enumerate() {
            let (cells, phi) = self.of(p);
            for (&c, &f) in cells.iter().zip(phi) {
                let c = c as usize;
                u[c] += (s.v + s.w.cross(&(xc[c] - s.x))) * f;
                wsum[c] += f;
            }
        }
        for (ui, &w) in u.iter_mut().zip(&wsum) {
            if w > 0.0 {
                *ui /= w;
            }
        }
        u
    }

    /// `particle_velocity`, and beyond the covered cells the rigid-body velocity of the nearest
    /// sphere (smallest |x_c - x_p| - r) in the cells whose centre lies within `band` cell sizes
    /// (V_c^(1/3)) of its surface. demIBFoam's sub-cell forcing takes the fluid's velocity
    /// relative to the sphere, U - Up, at a point about a cell off the surface: Up must be the
    /// sphere's motion there too, not zero. Cells reached by a flood across faces from the
    /// covered ones.
    pub fn particle_velocity_band(
        &self,
        spheres: &[Sphere],
        mesh: &FluidMesh,
        band: f64,
    ) -> Vec<Vector3<f64>> {
        let mut u = self.particle_velocity(spheres, mesh);
        let n = mesh.n_cells();
        let xc = mesh.cell_centres();
        let vol = mesh.cell_volumes();
        let mut covered = vec![false; n];
        for &c in &self.cells {
            covered[c as usize] = true;
        }
        // the surface distance of the sphere whose velocity a band cell has so far
        let mut best = vec![f64::INFINITY; n];
        let mut seen = vec![usize::MAX; n];
        let mut stack = Vec::new();
        for (p, s) in spheres.iter().enumerate() {
            let (cells, _) = self.of(p);
            stack.clear();
            for &c in cells {
                seen[c as usize] = p;
                stack.push(c);
            }
            while let Some(c) = stack.pop() {
                for &f in mesh.cell_faces(c as usize) {
                    let Some(nb) = mesh.other_cell(f as usize, c) else {
                        continue;
                    };
                    let k = nb as usize;
                    if seen[k] == p || covered[k] {
                        continue;
                    }
                    seen[k] = p;
                    let d = (xc[k] - s.x).norm() - s.r;
                    if d > band * vol[k].cbrt() {
                        continue;
                    }
                    if d < best[k] {
                        best[k] = d;
                        u[k] = s.v + s.w.cross(&(xc[k] - s.x));
                    }
                    stack.push(nb);
                }
            }
        }
        u
    }

    /// F_p = sum_c phi_pc V_c f_c and T_p = sum_c phi_pc V_c (x_c - x_p) x f_c for a force
    /// density field f (N/m^3, per cell), e.g. -grad p + div(tau) from the fluid side.
    pub fn integrate(
        &self,
        spheres: &[Sphere],
        mesh: &FluidMesh,
        f: &[Vector3<f64>],
    ) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        assert_eq!(
            spheres.len(),
            self.n_spheres(),
            "integrate: one sphere per coverage row"
        );
        assert_eq!(
            f.len(),
            mesh.n_cells(),
            "integrate: one force density per cell"
        );
        let xc = mesh.cell_centres();
        let vol = mesh.cell_volumes();
        spheres
            .par_iter()
            .enumerate()
            .map(|(p, s)| {
                let (cells, phi) = self.of(p);
                let mut force = Vector3::zeros();
                let mut torque = Vector3::zeros();
                for (&c, &fr) in cells.iter().zip(phi) {
                    let c = c as usize;
                    let df = f[c] * (fr * vol[c]);
                    force += df;
                    torque += (xc[c] - s.x).cross(&df);
                }
                (force, torque)
            })
            .unzip()
    }
}

/// Per-thread work arrays of the flood, marked by a stamp per sphere so that nothing is
/// cleared between spheres: visited cells, computed faces, points inside the ball.
#[derive(Default)]
struct Scratch {
    stamp: u32,
    cell: Vec<u32>,
    face: Vec<u32>,
    face_term: Vec<FaceTerm>,
    point: Vec<u32>,
    point_in: Vec<bool>,
    rel: Vec<Vector3<f64>>,
    stack: Vec<u32>,
}

impl Scratch {
    /// Ready for a new sphere on `mesh` (arrays sized to it, a fresh stamp).
    fn next(&mut self, mesh: &FluidMesh) {
        let (nc, nf, np) = (mesh.n_cells(), mesh.n_faces(), mesh.n_points());
        if self.cell.len() != nc || self.face.len() != nf || self.point.len() != np {
            *self = Scratch {
                cell: vec![0; nc],
                face: vec![0; nf],
                face_term: vec![
                    FaceTerm {
                        volume: 0.0,
                        touches: false
                    };
                    nf
                ],
                point: vec![0; np],
                point_in: vec![false; np],
                ..Scratch::default()
            };
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.cell.iter_mut().for_each(|x| *x = 0);
            self.face.iter_mut().for_each(|x| *x = 0);
            self.point.iter_mut().for_each(|x| *x = 0);
            self.stamp = 1;
        }
    }
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The cells sphere `s` covers, increasing, with the volume of the sphere in each.
fn sphere_cells(
    geom: &MeshGeometry,
    locator: &Locator,
    mesh: &FluidMesh,
    s: &Sphere,
) -> Vec<(u32, f64)> {
    if !(s.r > 0.0) {
        return Vec::new();
    }
    let Some((start, centre_in)) = start_cell(locator, s) else {
        return Vec::new();
    };
    SCRATCH.with(|cell| {
        let mut sc = cell.borrow_mut();
        sc.next(mesh);
        flood(geom, mesh, s, start, centre_in, &mut sc)
    })
}

/// The flood from `start` across the faces that meet the ball, each cell's volume the sum of
/// its faces' terms (each face computed once, for its owner; the neighbour takes the negative).
fn flood(
    geom: &MeshGeometry,
    mesh: &FluidMesh,
    s: &Sphere,
    start: u32,
    centre_in: bool,
    sc: &mut Scratch,
) -> Vec<(u32, f64)> {
    let r2 = s.r * s.r;
    let stamp = sc.stamp;
    let owner = mesh.owner();
    let points = mesh.points();
    let xc = mesh.cell_centres();
    let mut out = Vec::new();
    sc.stack.clear();
    sc.stack.push(start);
    sc.cell[start as usize] = stamp;
    while let Some(c) = sc.stack.pop() {
        let cf = mesh.cell_faces(c as usize);
        // a cell whose every point is in the ball is wholly in it (the ball is convex): first
        // by its bounding sphere, then point by point
        let dc = (xc[c as usize] - s.x).norm();
        let rc = geom.cell_radius[c as usize];
        if dc - rc > s.r {
            // wholly outside (its bounding sphere misses the ball): no volume, no face met
            continue;
        }
        let mut all_in = dc + rc <= s.r;
        if !all_in {
            all_in = true;
            'faces: for &f in cf {
                for &p in mesh.face_points(f as usize) {
                    let p = p as usize;
                    if sc.point[p] != stamp {
                        sc.point[p] = stamp;
                        sc.point_in[p] = (points[p] - s.x).norm_squared() <= r2;
                    }
                    if !sc.point_in[p] {
                        all_in = false;
                        break 'faces;
                    }
                }
            }
        }
        if all_in {
            for &f in cf {
                if let Some(n) = mesh.other_cell(f as usize, c) {
                    if sc.cell[n as usize] != stamp {
                        sc.cell[n as usize] = stamp;
                        sc.stack.push(n);
                    }
                }
            }
            out.push((c, mesh.cell_volumes()[c as usize]));
            continue;
        }
        let mut vol = 0.0;
        let mut touched_any = false;
        for &f in cf {
            let fi = f as usize;
            if sc.face[fi] != stamp {
                sc.face[fi] = stamp;
                sc.face_term[fi] = face_value(geom, mesh, s, fi, &mut sc.rel);
            }
            let t = sc.face_term[fi];
            let sign = if owner[fi] == c { 1.0 } else { -1.0 };
            vol += sign * t.volume;
            if t.touches {
                touched_any = true;
                if let Some(n) = mesh.other_cell(fi, c) {
                    if sc.cell[n as usize] != stamp {
                        sc.cell[n as usize] = stamp;
                        sc.stack.push(n);
                    }
                }
            }
        }
        if !touched_any {
            // no face meets the ball: it is wholly inside this cell, or misses it
            let ball = Ball { c: s.x, r: s.r };
            vol = if c == start && centre_in && ball_inside_cell(mesh, c, &ball) {
                sphere_volume(s.r)
            } else {
                0.0
            };
        }
        if vol > 0.0 {
            out.push((c, vol.min(mesh.cell_volumes()[c as usize])));
        }
    }
    out.sort_unstable_by_key(|e| e.0);
    out
}

/// The face's term for its owner side; `rel` a buffer for its points relative to the centre.
fn face_value(
    geom: &MeshGeometry,
    mesh: &FluidMesh,
    s: &Sphere,
    f: usize,
    rel: &mut Vec<Vector3<f64>>,
) -> FaceTerm {
    let xf = mesh.face_centres()[f] - s.x;
    let af = mesh.face_areas()[f];
    let planar = geom.face_planar[f];
    if planar && xf.norm() + geom.face_radius[f] <= s.r {
        // a planar face wholly in the ball: its pyramid from the centre, (x_f - s) . A_f / 3
        return FaceTerm {
            volume: xf.dot(&af) / 3.0,
            touches: true,
        };
    }
    let pts = mesh.points();
    rel.clear();
    rel.extend(mesh.face_points(f).iter().map(|&p| pts[p as usize] - s.x));
    face_term(s.r, rel, &xf, &af, planar)
}

/// True when every face triangle of cell c is at least r from the centre.
fn ball_inside_cell(mesh: &FluidMesh, c: u32, ball: &Ball) -> bool {
    mesh.cell_faces(c as usize).iter().all(|&f| {
        let fp = mesh.face_points(f as usize);
        let xf = mesh.face_centres()[f as usize];
        let m = fp.len();
        (0..m).all(|i| {
            let a = mesh.points()[fp[i] as usize];
            let b = mesh.points()[fp[(i + 1) % m] as usize];
            point_triangle_distance(&ball.c, &xf, &a, &b) >= ball.r
        })
    })
}

/// A cell the sphere meets: the cell of its centre, else of a point of the ball inside the
/// mesh (a sphere whose centre is just outside); the flag tells the centre was found.
fn start_cell(locator: &Locator, s: &Sphere) -> Option<(u32, bool)> {
    if let Some(c) = locator.locate(&s.x, None) {
        return Some((c, true));
    }
    // points of the ball on shells of 0.5 r and 0.95 r along 26 directions
    for shell in [0.5, 0.95] {
        for i in -1i32..=1 {
            for j in -1i32..=1 {
                for k in -1i32..=1 {
                    if i == 0 && j == 0 && k == 0 {
                        continue;
                    }
                    let d = Vector3::new(i as f64, j as f64, k as f64).normalize();
                    if let Some(c) = locator.locate(&(s.x + d * (shell * s.r)), None) {
                        return Some((c, false));
                    }
                }
            }
        }
    }
    None
}
