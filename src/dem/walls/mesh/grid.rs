//! Triangle binning: a uniform grid over the mesh's bounding box, stored sparsely, each
//! occupied cell listing the triangles whose bounding box, inflated by the reach, meets it.
//!
//! Algorithm: with reach `R` (largest particle radius plus the neighbour skin) and cell size
//! `h` (default `2 R`), triangle t goes into every cell its box `[lo_t - R, hi_t + R]` meets,
//! except cells whose centre lies farther than `R + sqrt(3) h / 2` from the triangle's plane or
//! from its bounding sphere (no point of such a cell is within R of the triangle). A
//! sphere of radius r <= R centred at x touches t only if x lies in that inflated box (the
//! distance to t is at least the distance to its box), so the one cell containing x lists every
//! triangle the sphere can touch: a query is one hash lookup, with no duplicates to remove.
//! Cells are keyed by their integer coordinates `i = floor((x - o) / h)` (21 bits per axis) in
//! an open-addressing hash table (linear probing, load <= 1/2), so a thin surface mesh in a large
//! box costs memory in proportion to its area, not to the box's volume.
//!
//! A moving mesh keeps its grid in its body frame: query with the centre mapped into the body
//! frame ([`Pose::to_body`](super::motion::Pose::to_body)).

use super::{TriMesh, V3};

const EMPTY: u64 = u64::MAX;

/// The sparse triangle grid of one mesh.
#[derive(Debug, Clone)]
pub struct TriangleGrid {
    origin: V3,
    inv_cell: f64,
    cell: f64,
    reach: f64,
    dims: [i64; 3],
    mask: usize,
    keys: Vec<u64>,
    ranges: Vec<[u32; 2]>,
    tris: Vec<u32>,
}

impl TriangleGrid {
    /// Grid for spheres of radius at most `reach`, with the default cell `2 reach`.
    pub fn build(mesh: &TriMesh, reach: f64) -> TriangleGrid {
        TriangleGrid::with_cell(mesh, reach, 2.0 * reach)
    }

    /// Grid for spheres of radius at most `reach` with cell size `cell` (enlarged if needed so
    /// that the box spans at most 2^21 cells per axis).
    pub fn with_cell(mesh: &TriMesh, reach: f64, cell: f64) -> TriangleGrid {
        assert!(
            reach > 0.0 && cell > 0.0,
            "triangle grid: reach and cell must be > 0"
        );
        let (lo, hi) = mesh.bounds();
        let (lo, hi) = if mesh.vertices.is_empty() {
            (V3::zeros(), V3::zeros())
        } else {
            (lo, hi)
        };
        let origin = lo - V3::repeat(reach);
        let span = hi - lo + V3::repeat(2.0 * reach);
        let cell = cell.max(span.max() / (1u64 << 21) as f64);
        let inv_cell = 1.0 / cell;
        let dims = [0, 1, 2].map(|a| ((span[a] * inv_cell).floor() as i64 + 1).max(1));
        let idx = |p: &V3, a: usize| {
            (((p[a] - origin[a]) * inv_cell).floor() as i64).clamp(0, dims[a] - 1)
        };
        let mut pairs: Vec<(u64, u32)> = Vec::new();
        // a cell whose centre is farther than reach + half its diagonal from the triangle's
        // plane or bounding sphere holds no point within reach of it: skipped, so a large
        // tilted plate fills a slab of cells, not its whole box
        let half_diag = 0.5 * 3f64.sqrt() * cell;
        let slack = reach + half_diag;
        for t in 0..mesh.triangles.len() as u32 {
            let c = mesh.corners(t);
            let n = mesh.normals[t as usize];
            let (m, rb) = mesh.bsphere[t as usize];
            let blo = c[0].inf(&c[1]).inf(&c[2]) - V3::repeat(reach);
            let bhi = c[0].sup(&c[1]).sup(&c[2]) + V3::repeat(reach);
            let (i0, i1) = (
                [0, 1, 2].map(|a| idx(&blo, a)),
                [0, 1, 2].map(|a| idx(&bhi, a)),
            );
            for i in i0[0]..=i1[0] {
                for j in i0[1]..=i1[1] {
                    for k in i0[2]..=i1[2] {
                        let centre =
                            origin + V3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * cell;
                        let far_plane = n.dot(&(centre - c[0])).abs() > slack * (1.0 + 1e-12);
                        let far_sphere = (centre - m).norm() > (slack + rb) * (1.0 + 1e-12);
                        if !far_plane && !far_sphere {
                            pairs.push((key(i, j, k), t));
                        }
                    }
                }
            }
        }
        pairs.sort_unstable();
        let n_cells = pairs.windows(2).filter(|w| w[0].0 != w[1].0).count() + 1;
        let size = (2 * n_cells).next_power_of_two().max(2);
        let mut g = TriangleGrid {
            origin,
            inv_cell,
            cell,
            reach,
            dims,
            mask: size - 1,
            keys: vec![EMPTY; size],
            ranges: vec![[0, 0]; size],
            tris: pairs.iter().map(|p| p.1).collect(),
        };
        let mut s = 0;
        while s < pairs.len() {
            let k = pairs[s].0;
            let mut e = s;
            while e < pairs.len() && pairs[e].0 == k {
                e += 1;
            }
            let mut h = hash(k) & g.mask;
            while g.keys[h] != EMPTY {
                h = (h + 1) & g.mask;
            }
            g.keys[h] = k;
            g.ranges[h] = [s as u32, e as u32];
            s = e;
        }
        g
    }

    /// The triangles a sphere of radius <= reach centred at `x` may touch (each once).
    #[inline(always)]
    pub fn candidates(&self, x: &V3) -> &[u32] {
        let mut c = [0i64; 3];
        for a in 0..3 {
            let y = (x[a] - self.origin[a]) * self.inv_cell;
            // also rejects NaN: the comparisons are false; for 0 <= y < dims the truncating
            // cast is the floor (no libm call on baseline x86-64)
            if !(y >= 0.0 && y < self.dims[a] as f64) {
                return &[];
            }
            c[a] = y as i64;
        }
        let k = key(c[0], c[1], c[2]);
        let mut h = hash(k) & self.mask;
        loop {
            let s = self.keys[h];
            if s == k {
                let [a, b] = self.ranges[h];
                return &self.tris[a as usize..b as usize];
            }
            if s == EMPTY {
                return &[];
            }
            h = (h + 1) & self.mask;
        }
    }

    /// The reach the grid was built for [m].
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// The cell size [m].
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Stored (cell, triangle) entries: the memory the grid costs, in u32s.
    pub fn entries(&self) -> usize {
        self.tris.len()
    }
}

#[inline(always)]
fn key(i: i64, j: i64, k: i64) -> u64 {
    (i as u64) | ((j as u64) << 21) | ((k as u64) << 42)
}

#[inline(always)]
fn hash(k: u64) -> usize {
    (k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32) as usize
}
