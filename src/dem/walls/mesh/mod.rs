//! Triangle-mesh walls: an indexed triangle mesh (welded vertices, edge and vertex adjacency,
//! smooth patches), its checks, sphere-triangle contact geometry, the per-mesh contact set,
//! triangle binning and prescribed motion. Pure geometry: nothing here knows the particles,
//! the contact laws or the case schema.
//!
//! Mesh data (flat arrays, `u32` indices):
//! - vertices `x_v`, triangles `[v0, v1, v2]` wound counter-clockwise seen from the front;
//!   unit normal `n_t = (x1 - x0) x (x2 - x0) / |...|`, area `A_t = |...| / 2`;
//! - edge `k` of a triangle joins its vertices `k` and `(k + 1) mod 3`; each undirected edge is
//!   listed once with the triangles that share it (one: open, two: manifold, more: non-manifold);
//! - a manifold edge is *smooth* when the angle between its two triangles' normals (the second
//!   one flipped if the two triangles are wound inconsistently) is at most the mesh's smooth
//!   angle, else *convex* or *concave* seen from the front side of the first triangle: convex
//!   when the far vertex of the second triangle lies behind the first one's plane;
//! - a *patch* is a set of triangles connected through smooth edges (union-find); contacts on
//!   one patch are one smooth surface (see [`contact`]).
//!
//! Welding: vertices closer than `tol = weld_rel * |bbox diagonal|` are merged into the first
//! one met (a hash grid of cell `tol`, 27 neighbouring cells searched), so an STL soup becomes
//! an indexed mesh; `weld_rel = 0` welds exactly equal coordinates only.

pub mod check;
pub mod closest;
pub mod contact;
pub mod grid;
pub mod hits;
pub mod loads;
pub mod motion;
pub mod wall;

use super::V3;
use std::collections::HashMap;

/// "No index" marker in the `u32` adjacency arrays.
pub const NONE: u32 = u32::MAX;

/// Default relative weld tolerance (times the bounding-box diagonal): STL stores f32, whose
/// relative precision is 6e-8, so coordinates meant to coincide agree to this.
pub const DEFAULT_WELD_REL: f64 = 1e-7;

/// Default smooth angle [deg]: edges whose normals differ by less are one smooth surface.
pub const DEFAULT_SMOOTH_ANGLE_DEG: f64 = 15.0;

/// Unindexed triangles as read from a file, with the solid (region) each belongs to.
#[derive(Debug, Clone, Default)]
pub struct TriangleSoup {
    /// Corner coordinates of each triangle [m].
    pub triangles: Vec<[V3; 3]>,
    /// Region (ASCII STL `solid` block) index of each triangle.
    pub region: Vec<u16>,
    /// Region names, indexed by `region`.
    pub region_names: Vec<String>,
    /// Triangles whose stored facet normal points against their winding's normal.
    pub normal_mismatches: usize,
}

/// What an edge of the mesh is, from the triangles sharing it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeKind {
    /// One triangle only: the rim of a sheet.
    Open,
    /// Three or more triangles share the edge.
    NonManifold,
    /// Two triangles whose normals differ by at most the smooth angle.
    Smooth,
    /// Two triangles folding away from the first one's front side.
    Convex,
    /// Two triangles folding towards the first one's front side.
    Concave,
}

/// An indexed triangle mesh with its adjacency (see the module doc for the conventions).
#[derive(Debug, Clone)]
pub struct TriMesh {
    /// Vertex coordinates [m].
    pub vertices: Vec<V3>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
    /// Unit normal of each triangle (zero for a degenerate triangle).
    pub normals: Vec<V3>,
    /// Area of each triangle [m^2].
    pub areas: Vec<f64>,
    /// Bounding sphere of each triangle: centroid and largest centroid-corner distance [m]
    /// (a cheap exact rejection before the closest point).
    pub bsphere: Vec<(V3, f64)>,
    /// Plane of each triangle: the triangles of a smooth patch that lie in one plane share one
    /// (a flat face however finely tessellated is one plane), others have their own.
    pub plane: Vec<u32>,
    /// Unit normal n and offset d (n . p = d on the plane) of each plane.
    pub planes: Vec<(V3, f64)>,
    /// Centre and diagonal of the vertices' bounds when the planes were grouped (the
    /// rejection margin of [`Self::plane_margin`] grows with the distance from them).
    pub plane_centre: V3,
    pub plane_size: f64,
    /// Region index of each triangle.
    pub region: Vec<u16>,
    /// Region names, indexed by `region`.
    pub region_names: Vec<String>,
    /// Undirected edges as vertex pairs `[lo, hi]`.
    pub edges: Vec<[u32; 2]>,
    /// Kind of each edge.
    pub edge_kind: Vec<EdgeKind>,
    /// CSR start of each edge's triangles in `edge_tris` (length `edges.len() + 1`).
    pub edge_tri_start: Vec<u32>,
    /// Triangles of each edge, ascending.
    pub edge_tris: Vec<u32>,
    /// Edge index of each triangle's edge k.
    pub tri_edges: Vec<[u32; 3]>,
    /// Triangle across each triangle's edge k when that edge is manifold, else [`NONE`].
    pub tri_neighbours: Vec<[u32; 3]>,
    /// CSR start of each vertex's triangles in `vert_tris` (length `vertices.len() + 1`).
    pub vert_tri_start: Vec<u32>,
    /// Triangles of each vertex, ascending.
    pub vert_tris: Vec<u32>,
    /// Smooth patch of each triangle (numbered from 0 in order of the lowest triangle).
    pub patch: Vec<u32>,
    /// Number of patches.
    pub n_patches: u32,
    /// Manifold edges whose two triangles run along them in the same direction.
    pub misoriented_edges: usize,
    /// The smooth angle the edges were classified with [deg].
    pub smooth_angle_deg: f64,
    /// Triangles collapsed by welding (two corners on one vertex): kept, reported by the checks.
    pub collapsed: usize,
}

/// Welds a soup's corners (tolerance `weld_rel` times the bounding-box diagonal) into shared
/// vertices. Returns the vertices and the triangles' vertex indices.
pub fn weld(soup: &[[V3; 3]], weld_rel: f64) -> (Vec<V3>, Vec<[u32; 3]>) {
    let (lo, hi) = bounds(soup.iter().flatten());
    let tol = weld_rel * (hi - lo).norm();
    let mut vertices: Vec<V3> = Vec::with_capacity(soup.len() / 2 + 3);
    let mut tris = Vec::with_capacity(soup.len());
    if tol > 0.0 && tol.is_finite() {
        let inv = 1.0 / tol;
        let mut cells: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let key = |p: &V3| [0, 1, 2].map(|a| ((p[a] - lo[a]) * inv).floor() as i64);
        for t in soup {
            let mut idx = [0u32; 3];
            for (k, p) in t.iter().enumerate() {
                let c = key(p);
                let mut found = NONE;
                'search: for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            if let Some(list) = cells.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                                for &v in list {
                                    if (vertices[v as usize] - p).norm() <= tol {
                                        found = v;
                                        break 'search;
                                    }
                                }
                            }
                        }
                    }
                }
                if found == NONE {
                    found = vertices.len() as u32;
                    vertices.push(*p);
                    cells.entry(c).or_default().push(found);
                }
                idx[k] = found;
            }
            tris.push(idx);
        }
    } else {
        let mut exact: HashMap<[u64; 3], u32> = HashMap::new();
        for t in soup {
            let idx = t.map(|p| {
                *exact
                    .entry([p[0].to_bits(), p[1].to_bits(), p[2].to_bits()])
                    .or_insert_with(|| {
                        vertices.push(p);
                        (vertices.len() - 1) as u32
                    })
            });
            tris.push(idx);
        }
    }
    (vertices, tris)
}

/// Axis-aligned bounds of points (`(+inf, -inf)` when there are none).
pub fn bounds<'a>(pts: impl Iterator<Item = &'a V3>) -> (V3, V3) {
    let mut lo = V3::repeat(f64::INFINITY);
    let mut hi = V3::repeat(f64::NEG_INFINITY);
    for p in pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

/// Unit normal and area of the triangle (a, b, c); zero normal when degenerate.
#[inline(always)]
pub fn normal_area(a: &V3, b: &V3, c: &V3) -> (V3, f64) {
    let m = (b - a).cross(&(c - a));
    let l = m.norm();
    if l > 0.0 && l.is_finite() {
        (m / l, 0.5 * l)
    } else {
        (V3::zeros(), 0.0)
    }
}

/// Builds a CSR list: `start[i]..start[i+1]` of `items` holds what `pairs` gave key i.
fn csr(n: usize, pairs: &[(u32, u32)]) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; n + 1];
    for &(k, _) in pairs {
        start[k as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut items = vec![0u32; pairs.len()];
    for &(k, v) in pairs {
        items[fill[k as usize] as usize] = v;
        fill[k as usize] += 1;
    }
    (start, items)
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        parent[i as usize] = parent[parent[i as usize] as usize];
        i = parent[i as usize];
    }
    i
}

impl TriMesh {
    /// Indexed mesh from a soup: welded (`weld_rel`, see [`weld`]), adjacency built, edges
    /// classified with `smooth_angle_deg`.
    pub fn from_soup(soup: &TriangleSoup, weld_rel: f64, smooth_angle_deg: f64) -> TriMesh {
        let (vertices, triangles) = weld(&soup.triangles, weld_rel);
        let mut m = TriMesh::from_indexed(vertices, triangles, smooth_angle_deg);
        if soup.region.len() == m.triangles.len() {
            m.region = soup.region.clone();
            m.region_names = soup.region_names.clone();
        }
        m
    }

    /// Indexed mesh from vertices and triangles; adjacency built, edges classified.
    pub fn from_indexed(
        vertices: Vec<V3>,
        triangles: Vec<[u32; 3]>,
        smooth_angle_deg: f64,
    ) -> TriMesh {
        let nt = triangles.len();
        let mut m = TriMesh {
            vertices,
            region: vec![0; nt],
            region_names: vec![String::new()],
            normals: Vec::new(),
            areas: Vec::new(),
            bsphere: Vec::new(),
            plane: Vec::new(),
            planes: Vec::new(),
            plane_centre: V3::zeros(),
            plane_size: 0.0,
            edges: Vec::new(),
            edge_kind: Vec::new(),
            edge_tri_start: Vec::new(),
            edge_tris: Vec::new(),
            tri_edges: vec![[NONE; 3]; nt],
            tri_neighbours: vec![[NONE; 3]; nt],
            vert_tri_start: Vec::new(),
            vert_tris: Vec::new(),
            patch: Vec::new(),
            n_patches: 0,
            misoriented_edges: 0,
            smooth_angle_deg,
            collapsed: 0,
            triangles,
        };
        m.update_normals();
        m.collapsed = m
            .triangles
            .iter()
            .filter(|t| t[0] == t[1] || t[1] == t[2] || t[2] == t[0])
            .count();

        // edges: directed half-edges sorted by their undirected key
        let mut half: Vec<(u64, u32, u8)> = Vec::with_capacity(3 * nt);
        for (t, tri) in m.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if a == b {
                    continue; // a collapsed edge is no edge
                }
                let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
                half.push((key, t as u32, k as u8));
            }
        }
        half.sort_unstable();
        let mut pairs = Vec::with_capacity(half.len());
        for (i, &(key, t, k)) in half.iter().enumerate() {
            if i == 0 || half[i - 1].0 != key {
                m.edges.push([(key >> 32) as u32, key as u32]);
            }
            let e = (m.edges.len() - 1) as u32;
            m.tri_edges[t as usize][k as usize] = e;
            pairs.push((e, t));
        }
        let ne = m.edges.len();
        (m.edge_tri_start, m.edge_tris) = csr(ne, &pairs);

        let vpairs: Vec<(u32, u32)> = m
            .triangles
            .iter()
            .enumerate()
            .flat_map(|(t, tri)| {
                let mut v = *tri;
                v.sort_unstable();
                let mut out = vec![(v[0], t as u32)];
                if v[1] != v[0] {
                    out.push((v[1], t as u32));
                }
                if v[2] != v[1] {
                    out.push((v[2], t as u32));
                }
                out
            })
            .collect();
        (m.vert_tri_start, m.vert_tris) = csr(m.vertices.len(), &vpairs);
        m.classify_edges();
        m.update_planes();
        m
    }

    /// Recomputes normals, areas and bounding spheres from the vertices (after a vertex
    /// update).
    pub fn update_normals(&mut self) {
        let (normals, areas): (Vec<V3>, Vec<f64>) = self
            .triangles
            .iter()
            .map(|t| {
                normal_area(
                    &self.vertices[t[0] as usize],
                    &self.vertices[t[1] as usize],
                    &self.vertices[t[2] as usize],
                )
            })
            .unzip();
        self.normals = normals;
        self.areas = areas;
        self.bsphere = (0..self.triangles.len() as u32)
            .map(|t| {
                let c = self.corners(t);
                let m = (c[0] + c[1] + c[2]) / 3.0;
                let r = c.iter().map(|p| (p - m).norm()).fold(0.0, f64::max);
                // widened by a few ulps so that rounding never rejects a true contact
                (m, r * (1.0 + 1e-12))
            })
            .collect();
        if self.patch.len() == self.triangles.len() {
            self.update_planes();
        }
    }

    /// Groups the triangles of each smooth patch that lie in the plane of the patch's first
    /// triangle (normals within 1e-11 up to sign, corners within 1e-11 of the mesh's size): one plane
    /// test then rejects a whole flat face's candidates for a sphere that does not reach it
    /// ([`contact::mesh_contacts`]), which is what makes a finely tessellated wall cost about
    /// what a plane costs. A triangle off its patch's plane (a curved patch) gets a plane of
    /// its own.
    pub fn update_planes(&mut self) {
        let (lo, hi) = bounds(self.vertices.iter());
        let size = (hi - lo).norm().max(f64::MIN_POSITIVE);
        let (tol_n, tol_d) = (1e-11, 1e-11 * size);
        let nt = self.triangles.len();
        self.plane = vec![NONE; nt];
        self.planes.clear();
        let mut patch_plane: Vec<u32> = vec![NONE; self.n_patches as usize];
        for t in 0..nt {
            let n = self.normals[t];
            let c = self.corners(t as u32);
            let p = self.patch.get(t).copied().unwrap_or(NONE);
            let shared = (p != NONE)
                .then(|| patch_plane[p as usize])
                .filter(|&q| q != NONE)
                .filter(|&q| {
                    let (nq, dq) = self.planes[q as usize];
                    // either winding: a flipped triangle (a bad STL) lies in the same plane
                    ((n - nq).amax() <= tol_n || (n + nq).amax() <= tol_n)
                        && c.iter().all(|x| (nq.dot(x) - dq).abs() <= tol_d)
                });
            self.plane[t] = match shared {
                Some(q) => q,
                None => {
                    let q = self.planes.len() as u32;
                    self.planes.push((n, n.dot(&c[0])));
                    if p != NONE && patch_plane[p as usize] == NONE {
                        patch_plane[p as usize] = q;
                    }
                    q
                }
            };
        }
        self.plane_centre = (lo + hi) * 0.5;
        self.plane_size = size;
    }

    /// The margin a plane rejection keeps for a sphere centre x: a bound on how much a
    /// triangle's own plane distance h_t = n_t . (x - c_t) can differ from its shared plane's
    /// h_p = n_p . x - d_p. h_t - h_p = (n_t - n_p) . (x - c_t) + (d_p - n_p . c_t), at most
    /// sqrt(3) 1e-11 (|x - centre| + size) + 1e-11 size, plus rounding of both (a few ulps of
    /// the coordinates); bounded here with a factor 2 to spare.
    #[inline]
    pub fn plane_margin(&self, x: &V3) -> f64 {
        4e-11 * ((x - self.plane_centre).norm() + 2.0 * self.plane_size)
            + 1e-14 * (x.norm() + self.plane_centre.norm())
    }

    /// Edge kinds, neighbours across manifold edges, orientation count and smooth patches.
    fn classify_edges(&mut self) {
        let cos_smooth = self.smooth_angle_deg.to_radians().cos();
        let nt = self.triangles.len();
        let mut parent: Vec<u32> = (0..nt as u32).collect();
        self.edge_kind = Vec::with_capacity(self.edges.len());
        self.misoriented_edges = 0;
        for e in 0..self.edges.len() {
            let ts = self.edge_triangles(e as u32).to_vec();
            let kind = match ts.len() {
                1 => EdgeKind::Open,
                2 => {
                    let (a, b) = (ts[0], ts[1]);
                    let ka = self.tri_edges[a as usize]
                        .iter()
                        .position(|&x| x == e as u32);
                    let kb = self.tri_edges[b as usize]
                        .iter()
                        .position(|&x| x == e as u32);
                    let (ka, kb) = (ka.unwrap(), kb.unwrap());
                    self.tri_neighbours[a as usize][ka] = b;
                    self.tri_neighbours[b as usize][kb] = a;
                    // consistent winding runs the shared edge in opposite directions
                    let ta = self.triangles[a as usize];
                    let tb = self.triangles[b as usize];
                    let same_dir = ta[ka] == tb[kb];
                    if same_dir {
                        self.misoriented_edges += 1;
                    }
                    let na = self.normals[a as usize];
                    let nb = if same_dir {
                        -self.normals[b as usize]
                    } else {
                        self.normals[b as usize]
                    };
                    if na.dot(&nb) >= cos_smooth {
                        EdgeKind::Smooth
                    } else {
                        let far = tb[(kb + 2) % 3];
                        let base = self.vertices[ta[ka] as usize];
                        if (self.vertices[far as usize] - base).dot(&na) < 0.0 {
                            EdgeKind::Convex
                        } else {
                            EdgeKind::Concave
                        }
                    }
                }
                _ => EdgeKind::NonManifold,
            };
            if kind == EdgeKind::Smooth {
                let (ra, rb) = (find(&mut parent, ts[0]), find(&mut parent, ts[1]));
                if ra != rb {
                    parent[ra.max(rb) as usize] = ra.min(rb);
                }
            }
            self.edge_kind.push(kind);
        }
        // roots are the lowest triangle of each component: number patches in that order
        self.patch = vec![NONE; nt];
        let mut next = 0;
        for t in 0..nt as u32 {
            let r = find(&mut parent, t);
            if self.patch[r as usize] == NONE {
                self.patch[r as usize] = next;
                next += 1;
            }
            self.patch[t as usize] = self.patch[r as usize];
        }
        self.n_patches = next;
    }

    /// Triangles sharing edge `e`, ascending.
    #[inline(always)]
    pub fn edge_triangles(&self, e: u32) -> &[u32] {
        let (s, t) = (
            self.edge_tri_start[e as usize] as usize,
            self.edge_tri_start[e as usize + 1] as usize,
        );
        &self.edge_tris[s..t]
    }

    /// Triangles sharing vertex `v`, ascending.
    #[inline(always)]
    pub fn vertex_triangles(&self, v: u32) -> &[u32] {
        let (s, t) = (
            self.vert_tri_start[v as usize] as usize,
            self.vert_tri_start[v as usize + 1] as usize,
        );
        &self.vert_tris[s..t]
    }

    /// Corner coordinates of triangle `t`.
    #[inline(always)]
    pub fn corners(&self, t: u32) -> [V3; 3] {
        self.triangles[t as usize].map(|v| self.vertices[v as usize])
    }

    /// True when triangles `a` and `b` lie on one smooth patch: a contact moving from one to
    /// the other is the same contact and keeps its tangential history.
    #[inline(always)]
    pub fn same_patch(&self, a: u32, b: u32) -> bool {
        self.patch[a as usize] == self.patch[b as usize]
    }

    /// True when triangles `a` and `b` share a smooth (nearly flat) edge.
    pub fn adjacent_across_smooth_edge(&self, a: u32, b: u32) -> bool {
        (0..3).any(|k| {
            self.tri_neighbours[a as usize][k] == b
                && self.edge_kind[self.tri_edges[a as usize][k] as usize] == EdgeKind::Smooth
        })
    }

    /// Axis-aligned bounds of the vertices.
    pub fn bounds(&self) -> (V3, V3) {
        bounds(self.vertices.iter())
    }

    /// Total area [m^2].
    pub fn area(&self) -> f64 {
        self.areas.iter().sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube of 12 triangles wound outwards.
    pub fn cube() -> TriMesh {
        let v: Vec<V3> = (0..8)
            .map(|i| V3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        let quads = [
            [0, 2, 3, 1], // z = 0, normal -z
            [4, 5, 7, 6], // z = 1
            [0, 1, 5, 4], // y = 0
            [2, 6, 7, 3], // y = 1
            [0, 4, 6, 2], // x = 0
            [1, 3, 7, 5], // x = 1
        ];
        let t = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        TriMesh::from_indexed(v, t, DEFAULT_SMOOTH_ANGLE_DEG)
    }

    #[test]
    fn cube_adjacency_closed_convex_six_patches() {
        let m = cube();
        assert_eq!(m.edges.len(), 18); // 12 cube edges + 6 diagonals
        let count = |k| m.edge_kind.iter().filter(|&&x| x == k).count();
        assert_eq!(count(EdgeKind::Convex), 12);
        assert_eq!(count(EdgeKind::Smooth), 6);
        assert_eq!(count(EdgeKind::Open), 0);
        assert_eq!(m.misoriented_edges, 0);
        assert_eq!(m.n_patches, 6);
        assert!((m.area() - 6.0).abs() < 1e-15);
        assert!(m.same_patch(0, 1) && !m.same_patch(1, 2));
        assert!(m.adjacent_across_smooth_edge(0, 1) && !m.adjacent_across_smooth_edge(0, 2));
        for v in 0..8 {
            assert_eq!(m.vertex_triangles(v).len() >= 3, true);
        }
        // each outward normal points away from the centre
        for t in 0..12u32 {
            let c = m.corners(t);
            let mid = (c[0] + c[1] + c[2]) / 3.0 - V3::repeat(0.5);
            assert!(mid.dot(&m.normals[t as usize]) > 0.0);
        }
    }

    #[test]
    fn inside_view_of_the_cube_is_concave_and_flips_are_counted() {
        let mut m = cube();
        for t in &mut m.triangles {
            t.swap(1, 2); // wound inwards: seen from the front (inside) every edge is concave
        }
        let m2 = TriMesh::from_indexed(m.vertices.clone(), m.triangles.clone(), 15.0);
        assert_eq!(
            m2.edge_kind
                .iter()
                .filter(|&&k| k == EdgeKind::Concave)
                .count(),
            12
        );
        let mut t3 = m2.triangles.clone();
        t3[0].swap(1, 2); // one triangle flipped: its 3 edges run the same way as neighbours'
        let m3 = TriMesh::from_indexed(m2.vertices.clone(), t3, 15.0);
        assert_eq!(m3.misoriented_edges, 3);
        // the flip is seen through: the diagonal stays smooth, the patch count stays 6
        assert_eq!(m3.n_patches, 6);
    }

    #[test]
    fn welding_exact_and_within_tolerance() {
        let a = V3::new(0.0, 0.0, 0.0);
        let b = V3::new(1.0, 0.0, 0.0);
        let c = V3::new(0.0, 1.0, 0.0);
        let d = V3::new(1.0, 1.0, 0.0);
        let eps = V3::new(3e-8, -2e-8, 0.0); // below 1e-7 * sqrt(2)
        let soup = [[a, b, d], [a, d + eps, c]];
        let (v, t) = weld(&soup, DEFAULT_WELD_REL);
        assert_eq!(v.len(), 4);
        assert_eq!(t[1][1], t[0][2]);
        let (v0, _) = weld(&soup, 0.0);
        assert_eq!(v0.len(), 5);
    }
}
