//! Mesh checks, as `foamdem check` prints them: errors (a mesh that cannot be used) and
//! warnings (one that probably is not what was meant).
//!
//! - Error: a non-finite vertex; a degenerate triangle, area `A_t <= 1e-12 L^2` with `L` the
//!   longest edge of the triangle (zero area, or corners collapsed by welding).
//! - Counts: open edges (one triangle), non-manifold edges (three or more), edges whose two
//!   triangles are wound inconsistently, facets whose stored normal contradicts the winding.
//! - Scale: `s = |mesh bbox diagonal| / |domain bbox diagonal|`; when `s > 10` or `s < 0.1`, a
//!   warning naming the likely unit and the `scale` to set: the candidate unit factor
//!   (0.001 mm, 0.01 cm, 0.0254 in, 0.3048 ft, or a power of ten) nearest to `1 / s` in log.
//!   A mesh wholly outside the domain is a warning too.

use super::{EdgeKind, TriMesh, V3};

/// What the checks found in one mesh.
#[derive(Debug, Clone, Default)]
pub struct MeshReport {
    /// Things that make the mesh unusable.
    pub errors: Vec<String>,
    /// Things that are probably wrong.
    pub warnings: Vec<String>,
    /// Triangles.
    pub n_triangles: usize,
    /// Welded vertices.
    pub n_vertices: usize,
    /// Degenerate triangles (zero area or collapsed corners).
    pub degenerate: usize,
    /// Vertices with a non-finite coordinate.
    pub non_finite: usize,
    /// Edges of one triangle.
    pub open_edges: usize,
    /// Edges of three or more triangles.
    pub non_manifold_edges: usize,
    /// Manifold edges whose triangles are wound inconsistently.
    pub misoriented_edges: usize,
    /// Smooth patches.
    pub patches: u32,
    /// Mesh bounding box [m].
    pub bounds: (V3, V3),
    /// Mesh diagonal over the domain's (1 when no domain was given).
    pub scale_ratio: f64,
}

impl MeshReport {
    /// True when the mesh has no errors.
    pub fn ok(&self) -> bool {
        self.errors.is_empty()
    }

    /// The lines `foamdem check` prints for this mesh: a summary, then each error and warning.
    pub fn lines(&self, name: &str) -> Vec<String> {
        let (lo, hi) = self.bounds;
        let mut out = vec![format!(
            "mesh {name}: {} triangles, {} vertices, {} smooth patches, {} open and {} \
             non-manifold edges, box ({:.4}, {:.4}, {:.4}) to ({:.4}, {:.4}, {:.4}) m",
            self.n_triangles,
            self.n_vertices,
            self.patches,
            self.open_edges,
            self.non_manifold_edges,
            lo[0],
            lo[1],
            lo[2],
            hi[0],
            hi[1],
            hi[2]
        )];
        out.extend(self.errors.iter().map(|e| format!("error: {e}")));
        out.extend(self.warnings.iter().map(|w| format!("warning: {w}")));
        out
    }
}

/// The unit factor to suggest for a mesh `ratio` times the domain's size, with its name.
pub fn suggest_scale(ratio: f64) -> (f64, String) {
    let want = 1.0 / ratio;
    let units: [(f64, &str); 4] = [
        (0.001, "millimetres"),
        (0.01, "centimetres"),
        (0.0254, "inches"),
        (0.3048, "feet"),
    ];
    let pow10 = 10f64.powi(want.log10().round() as i32);
    let mut best = (pow10, format!("units of {pow10} m"));
    for (f, name) in units {
        if (f.ln() - want.ln()).abs() <= (best.0.ln() - want.ln()).abs() {
            best = (f, name.to_string());
        }
    }
    best
}

/// Checks a mesh (named `name` in the messages) against an optional domain box.
pub fn check_mesh(mesh: &TriMesh, name: &str, domain: Option<(V3, V3)>) -> MeshReport {
    let mut r = MeshReport {
        n_triangles: mesh.triangles.len(),
        n_vertices: mesh.vertices.len(),
        patches: mesh.n_patches,
        bounds: mesh.bounds(),
        scale_ratio: 1.0,
        misoriented_edges: mesh.misoriented_edges,
        ..Default::default()
    };
    if mesh.triangles.is_empty() {
        r.errors.push(format!("{name}: the mesh has no triangles"));
        return r;
    }
    r.non_finite = mesh
        .vertices
        .iter()
        .filter(|v| !v.iter().all(|c| c.is_finite()))
        .count();
    if r.non_finite > 0 {
        r.errors.push(format!(
            "{name}: {} vertices have non-finite coordinates (expected finite numbers)",
            r.non_finite
        ));
    }
    let mut first = Vec::new();
    for t in 0..mesh.triangles.len() as u32 {
        let c = mesh.corners(t);
        let l2 = (0..3)
            .map(|k| (c[(k + 1) % 3] - c[k]).norm_squared())
            .fold(0.0, f64::max);
        let a = mesh.areas[t as usize];
        let collapsed = {
            let v = mesh.triangles[t as usize];
            v[0] == v[1] || v[1] == v[2] || v[2] == v[0]
        };
        if collapsed || a.partial_cmp(&(1e-12 * l2)) != Some(std::cmp::Ordering::Greater) {
            r.degenerate += 1;
            if first.len() < 5 {
                first.push(t);
            }
        }
    }
    if r.degenerate > 0 {
        r.errors.push(format!(
            "{name}: {} degenerate (zero-area) triangles, first {:?} (expected every triangle \
             to have three distinct corners not on one line)",
            r.degenerate, first
        ));
    }
    for k in &mesh.edge_kind {
        match k {
            EdgeKind::Open => r.open_edges += 1,
            EdgeKind::NonManifold => r.non_manifold_edges += 1,
            _ => {}
        }
    }
    if r.non_manifold_edges > 0 {
        r.warnings.push(format!(
            "{name}: {} non-manifold edges (shared by three or more triangles)",
            r.non_manifold_edges
        ));
    }
    if r.misoriented_edges > 0 {
        r.warnings.push(format!(
            "{name}: {} edges between inconsistently wound triangles (contacts are two-sided, \
             so only the front/back labels of the edges are affected)",
            r.misoriented_edges
        ));
    }
    if let Some((dlo, dhi)) = domain {
        let (lo, hi) = r.bounds;
        let ratio = (hi - lo).norm() / (dhi - dlo).norm();
        r.scale_ratio = ratio;
        if !(0.1..=10.0).contains(&ratio) {
            let (f, unit) = suggest_scale(ratio);
            let size = if ratio >= 1.0 {
                format!("{ratio:.3}x")
            } else {
                format!("1/{:.3} of", 1.0 / ratio)
            };
            r.warnings.push(format!(
                "{name}: the mesh is {size} the domain's size: is it in {unit}? set scale {f}"
            ));
        }
        let apart = (0..3).any(|a| hi[a] < dlo[a] || lo[a] > dhi[a]);
        if apart {
            r.warnings.push(format!(
                "{name}: the mesh (box {:?} to {:?}) lies wholly outside the domain \
                 ({:?} to {:?}): check its translation and scale",
                lo.as_slice(),
                hi.as_slice(),
                dlo.as_slice(),
                dhi.as_slice()
            ));
        }
    }
    r
}
