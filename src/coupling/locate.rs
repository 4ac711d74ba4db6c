//! Locating points (particle centres, voidage sample points) in the cells of the fluid mesh.
//!
//! Point in cell, for general polyhedra: a cell is the union of the tetrahedra
//! (x_c, x_f, p_i, p_{i+1}) over its faces f and the edges (p_i, p_{i+1}) of each face, with x_c
//! the cell centre and x_f the face centre (OpenFOAM's face-centre tet decomposition). Two cells
//! sharing a face share its triangles, so the cells tile the mesh without gaps or overlaps
//! (up to rounding; a point on a shared face belongs to both and the first cell tried wins).
//! Cells whose faces are all planar and that are convex ("simple", e.g. blockMesh boxes) use the
//! equivalent and cheaper face-plane test (x - x_f) . A_f,out <= 0 for every face.
//!
//! Search: a walk from the last known cell, each step crossing the face through which the ray
//! from the current cell centre to the point leaves the cell (processor faces included), so a
//! particle that moved a little costs one or two point-in-cell tests. Without a start cell, after
//! 32 steps, or when the walk leaves through a boundary face (non-convex domains), a uniform bin
//! grid over the mesh bounds gives the candidate cells (those whose bounding box meets the bin),
//! tried in increasing cell order, so results are deterministic.

use crate::coupling::mesh::{dot, Aabb, FluidMesh};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::sync::Arc;

/// Cell value of a point outside the fluid mesh (in `locate_all`'s cell array).
pub const OUTSIDE: i64 = -1;

/// Walk steps tried before falling back to the bin grid.
const MAX_WALK: usize = 32;

/// Relative tolerance for a face to count as planar and a cell as convex (fast test allowed).
const SIMPLE_TOL: f64 = 1e-12;

/// Relative tolerance of point-in-cell (to the cell size): points on a face, up to rounding,
/// count as inside both cells, so rounding never leaves a gap between cells or at the walls.
const INSIDE_TOL: f64 = 1e-12;

/// Counts from one `locate_all` call.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct LocateStats {
    /// Points found in a cell.
    pub located: usize,
    /// Points outside the fluid mesh (cell set to [`OUTSIDE`]).
    pub outside: usize,
    /// Points still in their previous cell.
    pub same_cell: usize,
    /// Points found by walking at least one face from their previous cell.
    pub walked: usize,
    /// Points that needed the bin grid (no previous cell, long or lost walk).
    pub searched: usize,
    /// Faces crossed by all walks.
    pub walk_steps: usize,
}

impl LocateStats {
    /// Adds two sets of counts.
    fn merge(self, o: LocateStats) -> LocateStats {
        LocateStats {
            located: self.located + o.located,
            outside: self.outside + o.outside,
            same_cell: self.same_cell + o.same_cell,
            walked: self.walked + o.walked,
            searched: self.searched + o.searched,
            walk_steps: self.walk_steps + o.walk_steps,
        }
    }
}

impl std::fmt::Display for LocateStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "located {} (same cell {}, walked {} over {} faces, searched {}), outside the fluid mesh {}",
            self.located, self.same_cell, self.walked, self.walk_steps, self.searched, self.outside
        )
    }
}

/// A face plane of a cell seen from a point: outward unit normal and signed distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FacePlane {
    /// Outward unit normal of the face.
    pub normal: Vector3<f64>,
    /// Signed distance (x - x_f) . normal of the point from the face (negative inside).
    pub dist: f64,
    /// The face.
    pub face: u32,
}

/// How a single point was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Found {
    Same(u32),
    Walked(u32, usize),
    Searched(Option<u32>, usize),
}

/// A uniform grid of bins over the mesh bounds, each listing the cells whose box meets it.
#[derive(Debug, Clone)]
struct BinGrid {
    origin: Vector3<f64>,
    inv_size: Vector3<f64>,
    dims: [usize; 3],
    offsets: Vec<usize>,
    cells: Vec<u32>,
}

impl BinGrid {
    /// Builds about one bin per cell, bins shaped like the mesh's bounding box.
    fn new(bounds: &Aabb, cell_bounds: &[Aabb]) -> BinGrid {
        let n = cell_bounds.len().max(1) as f64;
        let ext = (bounds.max - bounds.min).map(|e| e.max(1e-300));
        let h = (ext.x * ext.y * ext.z / n).cbrt();
        let dims = [0, 1, 2].map(|i| ((ext[i] / h).round() as usize).clamp(1, 1024));
        let inv_size = Vector3::new(
            dims[0] as f64 / ext.x,
            dims[1] as f64 / ext.y,
            dims[2] as f64 / ext.z,
        );
        let mut grid = BinGrid {
            origin: bounds.min,
            inv_size,
            dims,
            offsets: Vec::new(),
            cells: Vec::new(),
        };
        let n_bins = dims[0] * dims[1] * dims[2];
        let ranges: Vec<[usize; 6]> = cell_bounds.iter().map(|b| grid.bin_range(b)).collect();
        // counting pass then filling pass: cells end up in increasing order within each bin
        let mut count = vec![0usize; n_bins + 1];
        for r in &ranges {
            grid.for_bins(r, |b| count[b + 1] += 1);
        }
        for b in 0..n_bins {
            count[b + 1] += count[b];
        }
        let mut cursor = count[..n_bins].to_vec();
        let mut cells = vec![0u32; count[n_bins]];
        for (c, r) in ranges.iter().enumerate() {
            grid.for_bins(r, |b| {
                cells[cursor[b]] = c as u32;
                cursor[b] += 1;
            });
        }
        grid.offsets = count;
        grid.cells = cells;
        grid
    }

    /// Bin index along axis `i` of coordinate `x`, clamped to the grid.
    #[inline]
    fn axis_bin(&self, x: f64, i: usize) -> usize {
        let t = ((x - self.origin[i]) * self.inv_size[i]).floor();
        if t <= 0.0 {
            0
        } else {
            (t as usize).min(self.dims[i] - 1)
        }
    }

    /// Inclusive bin ranges [x0, x1, y0, y1, z0, z1] met by a box.
    fn bin_range(&self, b: &Aabb) -> [usize; 6] {
        [
            self.axis_bin(b.min.x, 0),
            self.axis_bin(b.max.x, 0),
            self.axis_bin(b.min.y, 1),
            self.axis_bin(b.max.y, 1),
            self.axis_bin(b.min.z, 2),
            self.axis_bin(b.max.z, 2),
        ]
    }

    /// Calls `f` with every bin index in a range.
    fn for_bins(&self, r: &[usize; 6], mut f: impl FnMut(usize)) {
        for k in r[4]..=r[5] {
            for j in r[2]..=r[3] {
                for i in r[0]..=r[1] {
                    f(i + self.dims[0] * (j + self.dims[1] * k));
                }
            }
        }
    }

    /// Candidate cells for a point (empty when it lies outside the grid).
    #[inline]
    fn candidates(&self, x: &Vector3<f64>) -> &[u32] {
        let mut idx = [0usize; 3];
        for i in 0..3 {
            let t = (x[i] - self.origin[i]) * self.inv_size[i];
            // points on the upper bound belong to the last bin
            if !(t >= 0.0 && t <= self.dims[i] as f64) {
                return &[];
            }
            idx[i] = (t as usize).min(self.dims[i] - 1);
        }
        let b = idx[0] + self.dims[0] * (idx[1] + self.dims[1] * idx[2]);
        &self.cells[self.offsets[b]..self.offsets[b + 1]]
    }
}

/// Finds the cells of points: exact point-in-polyhedron, a walk from a start cell, a bin grid.
#[derive(Debug, Clone)]
pub struct Locator {
    mesh: Arc<FluidMesh>,
    simple: Vec<bool>,
    cell_bounds: Vec<Aabb>,
    /// Per cell, the point-in-cell tolerance as a length (INSIDE_TOL times the cell size).
    tol: Vec<f64>,
    /// Per cell face (in the order of `FluidMesh::cell_face_range`), the outward unit normal n
    /// and n . x_f: the face-plane test of simple cells streams through this table.
    planes: Vec<CellPlane>,
    grid: BinGrid,
}

/// A face of a cell as a plane n . x = offset, n the outward unit normal.
#[derive(Debug, Clone, Copy)]
struct CellPlane {
    normal: Vector3<f64>,
    offset: f64,
    face: u32,
}

impl Locator {
    /// Prepares the per-cell tests and the bin grid for `mesh` (a `FluidMesh` or an `Arc` of one).
    pub fn new(mesh: impl Into<Arc<FluidMesh>>) -> Locator {
        let mesh: Arc<FluidMesh> = mesh.into();
        let n = mesh.n_cells();
        let planar: Vec<bool> = (0..mesh.n_faces())
            .into_par_iter()
            .map(|f| face_is_planar(&mesh, f))
            .collect();
        let (simple, cell_bounds): (Vec<bool>, Vec<Aabb>) = (0..n)
            .into_par_iter()
            .map(|c| {
                let b = mesh.cell_bounds(c);
                let s = mesh.cell_faces(c).iter().all(|&f| planar[f as usize])
                    && cell_is_convex(&mesh, c, &b);
                (s, inflate(&b))
            })
            .unzip();
        let tol = cell_bounds
            .iter()
            .map(|b| INSIDE_TOL * (b.max - b.min).amax())
            .collect();
        let planes = (0..n)
            .flat_map(|c| {
                let m = &mesh;
                m.cell_faces(c).iter().map(move |&f| {
                    let fi = f as usize;
                    let a = m.face_areas()[fi];
                    let sigma = if m.owner()[fi] as usize == c {
                        1.0
                    } else {
                        -1.0
                    };
                    let normal = a * (sigma / a.norm());
                    CellPlane {
                        normal,
                        offset: dot(&normal, &m.face_centres()[fi]),
                        face: f,
                    }
                })
            })
            .collect();
        let grid = BinGrid::new(&mesh.bounds(), &cell_bounds);
        Locator {
            mesh,
            simple,
            cell_bounds,
            tol,
            planes,
            grid,
        }
    }

    /// The mesh this locator searches.
    pub fn mesh(&self) -> &FluidMesh {
        &self.mesh
    }

    /// The shared handle of the mesh.
    pub fn mesh_arc(&self) -> &Arc<FluidMesh> {
        &self.mesh
    }

    /// Number of cells that use the fast face-plane test (planar faces, convex).
    pub fn n_simple_cells(&self) -> usize {
        self.simple.iter().filter(|&&s| s).count()
    }

    /// True when point `x` lies in cell `c` (inclusive of its faces).
    #[inline]
    pub fn contains(&self, c: u32, x: &Vector3<f64>) -> bool {
        let tol = self.tol[c as usize];
        if self.simple[c as usize] {
            self.planes[self.mesh.cell_face_range(c as usize)]
                .iter()
                .all(|p| dot(&p.normal, x) - p.offset <= tol)
        } else {
            inside_tets(&self.mesh, c, x, tol)
        }
    }

    /// For a simple cell `c` (planar faces, convex), fills `out` with the planes of the faces
    /// within `reach` of `x` and returns the point-in-cell tolerance (a length): a point x + o
    /// is then in `c` exactly when dist + o . normal <= tol for every plane listed. `None` (and
    /// `out` empty) for other cells.
    pub fn near_face_planes(
        &self,
        c: u32,
        x: &Vector3<f64>,
        reach: f64,
        out: &mut Vec<FacePlane>,
    ) -> Option<f64> {
        out.clear();
        if !self.simple[c as usize] {
            return None;
        }
        let tol = self.tol[c as usize];
        for p in &self.planes[self.mesh.cell_face_range(c as usize)] {
            let dist = dot(&p.normal, x) - p.offset;
            if dist + reach > tol {
                out.push(FacePlane {
                    normal: p.normal,
                    dist,
                    face: p.face,
                });
            }
        }
        Some(tol)
    }

    /// The point-in-cell tolerance of cell c [m]: a point up to this far beyond a face counts
    /// as inside.
    #[inline]
    pub fn tolerance(&self, c: u32) -> f64 {
        self.tol[c as usize]
    }

    /// The cell containing `x`, walking from `start` when given; `None` outside the mesh.
    #[inline]
    pub fn locate(&self, x: &Vector3<f64>, start: Option<u32>) -> Option<u32> {
        match self.find(x, start) {
            Found::Same(c) | Found::Walked(c, _) => Some(c),
            Found::Searched(c, _) => c,
        }
    }

    /// Locates every position, using `cells` (previous cell or [`OUTSIDE`]) as walk starts and
    /// overwriting it with the new cells; parallel, and the result does not depend on threads.
    pub fn locate_all(&self, positions: &[Vector3<f64>], cells: &mut [i64]) -> LocateStats {
        assert_eq!(
            positions.len(),
            cells.len(),
            "locate_all: one cell per position"
        );
        let n_cells = self.mesh.n_cells() as i64;
        positions
            .par_iter()
            .zip(cells.par_iter_mut())
            .with_min_len(256)
            .map(|(x, cell)| {
                let start = (0..n_cells).contains(cell).then_some(*cell as u32);
                let mut s = LocateStats::default();
                let found = match self.find(x, start) {
                    Found::Same(c) => {
                        s.same_cell = 1;
                        Some(c)
                    }
                    Found::Walked(c, steps) => {
                        s.walked = 1;
                        s.walk_steps = steps;
                        Some(c)
                    }
                    Found::Searched(c, steps) => {
                        s.searched = 1;
                        s.walk_steps = steps;
                        c
                    }
                };
                match found {
                    Some(c) => {
                        s.located = 1;
                        *cell = c as i64;
                    }
                    None => {
                        s.outside = 1;
                        *cell = OUTSIDE;
                    }
                }
                s
            })
            .reduce(LocateStats::default, LocateStats::merge)
    }

    /// Owning OpenFOAM rank of each located cell (-1 for [`OUTSIDE`]).
    pub fn owning_ranks(&self, cells: &[i64], ranks: &mut [i32]) {
        assert_eq!(cells.len(), ranks.len(), "owning_ranks: one rank per cell");
        let cr = self.mesh.cell_rank();
        for (r, &c) in ranks.iter_mut().zip(cells) {
            *r = if c >= 0 { cr[c as usize] as i32 } else { -1 };
        }
    }

    /// The cell of `x` by brute force over all cells (for tests and checks).
    pub fn locate_brute_force(&self, x: &Vector3<f64>) -> Option<u32> {
        (0..self.mesh.n_cells() as u32)
            .find(|&c| self.cell_bounds[c as usize].contains(x) && self.contains(c, x))
    }

    /// Walk, then bin grid when the walk is not possible or gets lost.
    fn find(&self, x: &Vector3<f64>, start: Option<u32>) -> Found {
        let mut steps = 0;
        if let Some(c0) = start {
            let mut c = c0;
            loop {
                if self.contains(c, x) {
                    return if steps == 0 {
                        Found::Same(c)
                    } else {
                        Found::Walked(c, steps)
                    };
                }
                if steps == MAX_WALK {
                    break;
                }
                match self
                    .exit_face(c, x)
                    .and_then(|f| self.mesh.other_cell(f, c))
                {
                    Some(n) => c = n,
                    None => break,
                }
                steps += 1;
            }
        }
        Found::Searched(self.search_grid(x), steps)
    }

    /// The face through which the ray from the centre of `c` towards `x` leaves `c`.
    #[inline]
    fn exit_face(&self, c: u32, x: &Vector3<f64>) -> Option<usize> {
        let m = &*self.mesh;
        let xc = m.cell_centres()[c as usize];
        let d = x - xc;
        let mut best = None;
        let mut best_lambda = f64::INFINITY;
        for &f in m.cell_faces(c as usize) {
            let f = f as usize;
            let sigma = if m.owner()[f] == c { 1.0 } else { -1.0 };
            let q = sigma * dot(&d, &m.face_areas()[f]);
            if q > 0.0 {
                // ray parameter where x_c + lambda d meets the face plane
                let lambda = sigma * dot(&(m.face_centres()[f] - xc), &m.face_areas()[f]) / q;
                if lambda < best_lambda {
                    best_lambda = lambda;
                    best = Some(f);
                }
            }
        }
        best
    }

    /// The lowest-numbered candidate cell of the bin grid containing `x`.
    fn search_grid(&self, x: &Vector3<f64>) -> Option<u32> {
        self.grid
            .candidates(x)
            .iter()
            .copied()
            .find(|&c| self.cell_bounds[c as usize].contains(x) && self.contains(c, x))
    }
}

/// The box grown by a relative 1e-9 of its size, so rounding never drops a candidate.
fn inflate(b: &Aabb) -> Aabb {
    let pad = (b.max - b.min).amax() * 1e-9 + 1e-300;
    Aabb {
        min: b.min.add_scalar(-pad),
        max: b.max.add_scalar(pad),
    }
}

/// A face is planar when every point lies within 1e-12 sqrt|A_f| of its plane through x_f.
fn face_is_planar(m: &FluidMesh, f: usize) -> bool {
    let a = m.face_areas()[f];
    let area = a.norm();
    if area == 0.0 {
        return false;
    }
    let n = a / area;
    let tol = SIMPLE_TOL * area.sqrt();
    let xf = m.face_centres()[f];
    m.face_points(f)
        .iter()
        .all(|&p| dot(&(m.points()[p as usize] - xf), &n).abs() <= tol)
}

/// A cell is convex when all its points lie on the inner side of each of its face planes.
fn cell_is_convex(m: &FluidMesh, c: usize, b: &Aabb) -> bool {
    let tol = SIMPLE_TOL * (b.max - b.min).amax();
    let faces = m.cell_faces(c);
    faces.iter().all(|&f| {
        let f = f as usize;
        let sigma = if m.owner()[f] as usize == c {
            1.0
        } else {
            -1.0
        };
        let n = m.face_areas()[f] * (sigma / m.face_areas()[f].norm());
        let xf = m.face_centres()[f];
        faces.iter().all(|&g| {
            m.face_points(g as usize)
                .iter()
                .all(|&p| dot(&(m.points()[p as usize] - xf), &n) <= tol)
        })
    })
}

/// Tet-decomposition test: x is in one of the tets (x_c, x_f, p_i, p_{i+1}) of cell c.
///
/// With d = x - x_c, e = x_f - x_c, a = p_i - x_c, b = p_{i+1} - x_c (face order outward, sign
/// sigma otherwise), x is in the tet when its three cone volumes d.(a x b), d.(e x a),
/// -d.(e x b) and the volume beyond the face, (x_f - x).((p_i - x) x (p_{i+1} - x)), are >= 0
/// (each to -tol |e| |a| or alike: a tolerance as a length times the two other edge lengths).
fn inside_tets(m: &FluidMesh, c: u32, x: &Vector3<f64>, tol: f64) -> bool {
    let xc = m.cell_centres()[c as usize];
    let d = x - xc;
    let pts = m.points();
    for &f in m.cell_faces(c as usize) {
        let f = f as usize;
        let sigma = if m.owner()[f] == c { 1.0 } else { -1.0 };
        let xf = m.face_centres()[f];
        let e = xf - xc;
        let fp = m.face_points(f);
        let n = fp.len();
        let a_of = |i: usize| pts[fp[i % n] as usize] - xc;
        // cone side of the radial plane (x_c, x_f, p_i): sigma d.(e x a_i)
        let side = |a: &Vector3<f64>| {
            let radial = e.cross(a);
            (sigma * dot(&d, &radial), tol * radial.norm())
        };
        let mut a = a_of(0);
        let mut s_a = side(&a);
        for i in 0..n {
            let b = a_of(i + 1);
            let s_b = side(&b);
            let ab = a.cross(&b);
            if s_a.0 >= -s_a.1 && s_b.0 <= s_b.1 && sigma * dot(&d, &ab) >= -tol * ab.norm() {
                let (pa, pb) = (pts[fp[i] as usize], pts[fp[(i + 1) % n] as usize]);
                let nb = (pa - x).cross(&(pb - x));
                let beyond = sigma * dot(&(xf - x), &nb);
                // the tolerance is measured against the face triangle's own normal
                let tri = (pa - xf).cross(&(pb - xf));
                if beyond >= -tol * tri.norm() {
                    return true;
                }
            }
            a = b;
            s_a = s_b;
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bins: a point maps to the bin containing it, the upper bound to the last bin.
    #[test]
    fn bin_index() {
        let bounds = Aabb {
            min: Vector3::zeros(),
            max: Vector3::new(1.0, 2.0, 4.0),
        };
        let cells = vec![bounds; 8];
        let g = BinGrid::new(&bounds, &cells);
        // 8 cells over a 1x2x4 box: h = 1, dims (1, 2, 4)
        assert_eq!(g.dims, [1, 2, 4]);
        assert_eq!(g.axis_bin(3.999, 2), 3);
        assert_eq!(g.axis_bin(4.0, 2), 3);
        assert_eq!(g.candidates(&Vector3::new(1.0, 2.0, 4.0)).len(), 8);
        assert!(g.candidates(&Vector3::new(1.0 + 1e-9, 0.0, 0.0)).is_empty());
    }
}
