//! Fluid meshes that are Cartesian grids (blockMesh boxes): every cell an axis-aligned box and
//! the cells a subset of the tensor product of three sorted coordinate lists,
//!
//! ```text
//! cell(i, j, k) = [x_i, x_i+1] x [y_j, y_j+1] x [z_k, z_k+1]
//! ```
//!
//! On such a mesh the cell of a point next to a cell is found by comparing each coordinate with
//! the cell's two bounds, and a voidage sample point that leaves the centre cell through its
//! faces lands in the neighbour (i + di, j + dj, k + dk), di, dj, dk in {-1, 0, 1}, as long as
//! the particle's sample ball is narrower than every cell. The face-plane test of `locate`
//! decides the same (its planes are these bounds; both use the same tolerance), only cheaper:
//! three comparisons per point instead of a plane per near face and a walk per crossing set.
//!
//! May import: `coupling::mesh`, `coupling::locate`.

use crate::coupling::locate::Locator;
use crate::coupling::mesh::FluidMesh;
use nalgebra::Vector3;

/// No cell at a grid position (a hole or beyond the mesh).
const NONE: u32 = u32::MAX;

/// A fluid mesh seen as a Cartesian grid.
#[derive(Debug, Clone)]
pub struct CartesianGrid {
    /// Sorted face coordinates along each axis.
    pub edges: [Vec<f64>; 3],
    /// The cell at (i, j, k), index i + nx (j + ny k); NONE for a hole.
    cell_at: Vec<u32>,
    /// (i, j, k) of each cell.
    ijk: Vec<[u32; 3]>,
    /// The narrowest cell width along any axis [m].
    pub min_width: f64,
}

impl CartesianGrid {
    /// The grid of `mesh` if it is one (every cell a box with six axis-aligned faces whose
    /// bounds are consecutive grid coordinates, no two cells at one position), else None.
    pub fn detect(mesh: &FluidMesh) -> Option<CartesianGrid> {
        let n = mesh.n_cells();
        if n == 0 {
            return None;
        }
        let areas = mesh.face_areas();
        let mut bounds = Vec::with_capacity(n);
        for c in 0..n {
            let faces = mesh.cell_faces(c);
            if faces.len() != 6 {
                return None;
            }
            // each face's area vector along one axis (an axis-aligned quad; the face centre's
            // rounding leaves the other components at round-off)
            let axis_aligned = faces.iter().all(|&f| {
                let a = areas[f as usize];
                let big = a.amax();
                (0..3).filter(|&k| a[k].abs() > 1e-12 * big).count() == 1
            });
            if !axis_aligned {
                return None;
            }
            let b = mesh.cell_bounds(c);
            let vol = (b.max - b.min).product();
            if (vol - mesh.cell_volumes()[c]).abs() > 1e-9 * vol {
                return None;
            }
            bounds.push(b);
        }
        let size = (mesh.bounds().max - mesh.bounds().min).amax();
        let tol = 1e-9 * size;
        let edges: [Vec<f64>; 3] = std::array::from_fn(|a| {
            let mut v: Vec<f64> = bounds.iter().flat_map(|b| [b.min[a], b.max[a]]).collect();
            v.sort_by(f64::total_cmp);
            v.dedup_by(|x, y| (*x - *y).abs() <= tol);
            v
        });
        let index = |a: usize, x: f64| -> Option<usize> {
            let e = &edges[a];
            let k = e.partition_point(|&v| v < x - tol);
            (k < e.len() && (e[k] - x).abs() <= tol).then_some(k)
        };
        let dims = [0, 1, 2].map(|a| edges[a].len() - 1);
        let mut cell_at = vec![NONE; dims[0].checked_mul(dims[1])?.checked_mul(dims[2])?];
        let mut ijk = Vec::with_capacity(n);
        for (c, b) in bounds.iter().enumerate() {
            let mut p = [0u32; 3];
            for a in 0..3 {
                let (lo, hi) = (index(a, b.min[a])?, index(a, b.max[a])?);
                if hi != lo + 1 {
                    return None; // a cell spanning several grid intervals
                }
                p[a] = lo as u32;
            }
            let slot = &mut cell_at[Self::flat(&dims, p)];
            if *slot != NONE {
                return None;
            }
            *slot = c as u32;
            ijk.push(p);
        }
        let min_width = (0..3)
            .flat_map(|a| edges[a].windows(2).map(|w| w[1] - w[0]))
            .fold(f64::INFINITY, f64::min);
        Some(CartesianGrid {
            edges,
            cell_at,
            ijk,
            min_width,
        })
    }

    fn flat(dims: &[usize; 3], p: [u32; 3]) -> usize {
        p[0] as usize + dims[0] * (p[1] as usize + dims[1] * p[2] as usize)
    }

    fn dims(&self) -> [usize; 3] {
        [0, 1, 2].map(|a| self.edges[a].len() - 1)
    }

    /// The cell at grid offset `d` (each -1, 0 or 1) from cell `c`, None beyond the mesh.
    #[inline]
    pub fn neighbour(&self, c: u32, d: [i32; 3]) -> Option<u32> {
        let dims = self.dims();
        let p0 = self.ijk[c as usize];
        let mut p = [0u32; 3];
        for a in 0..3 {
            let q = p0[a] as i64 + d[a] as i64;
            if q < 0 || q >= dims[a] as i64 {
                return None;
            }
            p[a] = q as u32;
        }
        let c = self.cell_at[Self::flat(&dims, p)];
        (c != NONE).then_some(c)
    }

    /// The cell at grid offset `d` from cell `c`, the index wrapped modulo the grid's size along
    /// the axes flagged in `wrap` (periodic axes of a grid that spans the periodic box): across a
    /// periodic face the neighbour is the cell at the other end. None beyond the mesh along the
    /// other axes. With `wrap` all false this is [`neighbour`](Self::neighbour).
    #[inline]
    pub fn neighbour_wrapped(&self, c: u32, d: [i32; 3], wrap: [bool; 3]) -> Option<u32> {
        let dims = self.dims();
        let p0 = self.ijk[c as usize];
        let mut p = [0u32; 3];
        for a in 0..3 {
            let mut q = p0[a] as i64 + d[a] as i64;
            if wrap[a] {
                q = q.rem_euclid(dims[a] as i64);
            }
            if q < 0 || q >= dims[a] as i64 {
                return None;
            }
            p[a] = q as u32;
        }
        let c = self.cell_at[Self::flat(&dims, p)];
        (c != NONE).then_some(c)
    }

    /// Which axes of `periodic` the grid spans end to end: its first and last face coordinates
    /// on the box's bounds `min`, `max` (to 1e-9 of the box). Only there does a point beyond the
    /// last cell wrap into the first.
    pub fn spans(&self, min: &Vector3<f64>, max: &Vector3<f64>, periodic: [bool; 3]) -> [bool; 3] {
        std::array::from_fn(|a| {
            let e = &self.edges[a];
            let tol = 1e-9 * (max[a] - min[a]).abs();
            periodic[a] && (e[0] - min[a]).abs() <= tol && (e[e.len() - 1] - max[a]).abs() <= tol
        })
    }

    /// Bounds of cell c along axis a.
    #[inline]
    pub fn bounds(&self, c: u32, a: usize) -> (f64, f64) {
        let i = self.ijk[c as usize][a] as usize;
        (self.edges[a][i], self.edges[a][i + 1])
    }
}

/// The divided-voidage sample binning on a Cartesian grid: counts the sample points
/// x + r s_k of a particle in its centre cell and in the neighbours they cross into, with the
/// locator's tolerance (a point within `tol` beyond a face stays in the centre cell, as in
/// `Locator::near_face_planes`). Appends (cell, count) to `cells`/`counts`, the centre cell
/// first, then the neighbours in the order their first point appears; returns the points
/// inside the mesh, or None (nothing appended) when no face of the centre cell comes within
/// `reach` r of the centre, as `Locator::near_face_planes` decides: then every point is in the
/// centre cell. Needs `reach` r below every cell width (the caller checks). Along the axes
/// flagged in `wrap` (periodic, the grid spanning the box: [`CartesianGrid::spans`]) a point
/// beyond the mesh's last face lands in the cell at the other end (issue 11).
#[allow(clippy::too_many_arguments)]
pub fn bin_samples(
    grid: &CartesianGrid,
    locator: &Locator,
    soa: &[Vec<f64>; 3],
    reach: f64,
    x: &Vector3<f64>,
    r: f64,
    centre: u32,
    wrap: [bool; 3],
    cells: &mut Vec<u32>,
    counts: &mut Vec<f64>,
) -> Option<usize> {
    let tol = locator.tolerance(centre);
    // per axis the sample coordinate range that stays in the centre cell: (lo - tol, hi + tol)
    let lim: [(f64, f64); 3] = std::array::from_fn(|a| {
        let (lo, hi) = grid.bounds(centre, a);
        ((lo - x[a] - tol) / r, (hi - x[a] + tol) / r)
    });
    // no face within the ball of the samples (the near-plane test: dist + reach r > tol)
    let ball = reach * r;
    let near = (0..3).any(|a| {
        let (lo, hi) = grid.bounds(centre, a);
        (x[a] - hi) + ball > tol || (lo - x[a]) + ball > tol
    });
    if !near {
        return None;
    }
    // 27 bins of offsets (di, dj, dk), bin 13 the centre; first-seen order of the others.
    // An axis whose sample range [-reach, reach] (|s_a| <= |s| <= reach) lies within the
    // centre cell's (lo - tol, hi + tol) puts every sample at offset 0: only the axes the ball
    // crosses are tested, block by block of samples (the usual particle crosses one face).
    let cross: [bool; 3] = std::array::from_fn(|a| !(lim[a].0 <= -reach && reach <= lim[a].1));
    const BLOCK: usize = 64;
    let mut bin_count = [0u32; 27];
    let mut order = [0u8; 27];
    let mut n_order = 0;
    let ns = soa[0].len();
    let n_cross = cross.iter().filter(|&&c| c).count();
    // one axis crossed (the usual particle): one pass over that axis' coordinates gives the
    // two outer bins' counts and which appears first
    let mut j0 = if n_cross == 1 { ns } else { 0 };
    if n_cross == 1 {
        let a = cross.iter().position(|&c| c).unwrap_or(0);
        let (lo, hi) = lim[a];
        let (mut n_lo, mut n_hi) = (0u32, 0u32);
        let (mut first_lo, mut first_hi) = (usize::MAX, usize::MAX);
        for (j, &s) in soa[a].iter().enumerate() {
            if s > hi {
                first_hi = first_hi.min(j);
                n_hi += 1;
            } else if s < lo {
                first_lo = first_lo.min(j);
                n_lo += 1;
            }
        }
        let w = [1usize, 3, 9][a];
        let (b_lo, b_hi) = (13 - w, 13 + w);
        bin_count[13] = ns as u32 - n_lo - n_hi;
        bin_count[b_lo] = n_lo;
        bin_count[b_hi] = n_hi;
        let mut outer = [(first_lo, b_lo), (first_hi, b_hi)];
        outer.sort_unstable();
        for (first, b) in outer {
            if first != usize::MAX {
                order[n_order] = b as u8;
                n_order += 1;
            }
        }
    }
    while j0 < ns {
        let m = (ns - j0).min(BLOCK);
        let mut bins = [13u8; BLOCK];
        let mut w = 1u8;
        for a in 0..3 {
            if cross[a] {
                let (lo, hi) = lim[a];
                for (b, &s) in bins[..m].iter_mut().zip(&soa[a][j0..j0 + m]) {
                    let d = (s > hi) as u8 + (s >= lo) as u8; // 0, 1, 2 = -1, 0, +1
                    *b = *b + d * w - w;
                }
            }
            w *= 3;
        }
        for &b in &bins[..m] {
            let b = b as usize;
            if bin_count[b] == 0 && b != 13 {
                order[n_order] = b as u8;
                n_order += 1;
            }
            bin_count[b] += 1;
        }
        j0 += m;
    }
    let mut inside = 0;
    let start = cells.len();
    if bin_count[13] > 0 {
        cells.push(centre);
        counts.push(bin_count[13] as f64);
        inside += bin_count[13] as usize;
    }
    for &b in &order[..n_order] {
        let b = b as i32;
        let d = [b % 3 - 1, (b / 3) % 3 - 1, b / 9 - 1];
        if let Some(c) = grid.neighbour_wrapped(centre, d, wrap) {
            // (wrapped round a short periodic axis, two bins may share a cell: add them up)
            match cells[start..].iter().position(|&e| e == c) {
                Some(k) => counts[start + k] += bin_count[b as usize] as f64,
                None => {
                    cells.push(c);
                    counts.push(bin_count[b as usize] as f64);
                }
            }
            inside += bin_count[b as usize] as usize;
        }
    }
    Some(inside)
}
