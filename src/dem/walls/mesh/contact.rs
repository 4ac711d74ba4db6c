//! The contacts of one sphere with one mesh: one contact per touching smooth surface, the
//! contacts the geometry has across sharp edges.
//!
//! Each triangle within reach gives its closest point (see [`closest`](super::closest)) with
//! distance d_t and region. The contact *feature* is what that point lies on: the face, the
//! mesh edge, or the mesh vertex (a point on a shared edge or vertex is found from every
//! triangle that shares it). The rule, applied in this order:
//!
//! 1. **Overlap.** A candidate touches when d_t < r (overlap `delta = r - d_t > 0`). The
//!    contact is two-sided: the normal points from the closest point to the centre,
//!    `n = sign(h) n_t` on a face (h the signed height over the face, exactly the plane-wall
//!    formula), `n = (x - c) / |x - c|` on an edge or a vertex.
//! 2. **One contact per feature.** Duplicates of an edge or vertex feature are dropped; the
//!    contact's element is the lowest triangle sharing the feature, so it does not depend on
//!    the order triangles were met in.
//! 3. **Local minima only.** A contact on an edge or a vertex is kept only if no triangle
//!    sharing that feature is strictly nearer (`d_s < d_t (1 - 1e-12)`): then the feature point
//!    is a local minimum of the distance over the whole surface. This drops the edge contacts
//!    of a flat tessellation (the neighbour's face is nearer) and of a convex edge seen from
//!    over a face, and keeps a convex edge or corner when the centre is in its wedge (every
//!    sharing triangle's nearest point is the edge itself). Face contacts are always minima.
//! 4. **Merge within a smooth surface.** The survivors, deepest first, are merged greedily: a
//!    contact whose normal is within the mesh's smooth angle of an already kept one
//!    (`n_i . n_j >= cos(smooth angle)`) is dropped. Ties of a flat tessellation (a centre
//!    over a shared edge gives two face contacts or a face and an edge one, all with the same
//!    normal and overlap to round-off) become one contact, as do the several face contacts of
//!    a finely tessellated concave surface; a concave corner sharper than the smooth angle
//!    (two perpendicular plates) keeps two contacts, exactly like two plane walls. The merge
//!    looks at normals only, not at connectivity: two overlapping sheets touching a sphere
//!    from one side (a duplicated liner in a bad STL) also give one contact, the deeper.
//!    A concave fold whose angle is close to the smooth angle switches between one and two
//!    contacts as its tessellation crosses it: choose the smooth angle away from the
//!    geometry's fold angles.
//!
//! A centre exactly on the surface (distance 0) has no normal and gets no contact.
//!
//! Each contact carries its element (triangle) and its patch: when the element of a
//! particle's contact changes from one step to the next within one patch
//! ([`TriMesh::same_patch`]), it is the same contact crossing a smooth edge and keeps its
//! tangential history; [`inherited`] picks the previous contact a new one continues.
//!
//! Allocation-free after warm-up: the caller owns the scratch and output vectors.

use super::closest::{closest_point, Region};
use super::{TriMesh, V3};

/// What a contact point lies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// The interior of a triangle (its index).
    Face(u32),
    /// A mesh edge (index into `TriMesh::edges`).
    Edge(u32),
    /// A mesh vertex.
    Vertex(u32),
}

/// One contact of a sphere with a mesh.
#[derive(Debug, Clone, Copy)]
pub struct MeshContact {
    /// Element id: the triangle (the lowest one sharing an edge or vertex feature).
    pub element: u32,
    /// Smooth patch of the element.
    pub patch: u32,
    /// What the contact point lies on.
    pub feature: Feature,
    /// Contact point on the mesh [m].
    pub point: V3,
    /// Unit normal from the contact point to the sphere centre.
    pub n: V3,
    /// Overlap r - distance [m], > 0.
    pub overlap: f64,
}

/// Settings of the contact-set rule.
#[derive(Debug, Clone, Copy)]
pub struct ContactRule {
    /// Contacts whose normals' dot product is at least this are one (cosine of the smooth
    /// angle).
    pub merge_cos: f64,
}

impl ContactRule {
    /// The rule for a mesh: merge within its smooth angle.
    pub fn for_mesh(mesh: &TriMesh) -> ContactRule {
        ContactRule {
            merge_cos: mesh.smooth_angle_deg.to_radians().cos(),
        }
    }
}

/// A candidate contact from one triangle, before the rule is applied.
#[derive(Debug, Clone, Copy)]
pub struct Candidate {
    tri: u32,
    dist: f64,
    contact: MeshContact,
    alive: bool,
}

/// Reusable buffers of [`mesh_contacts`].
#[derive(Debug, Default, Clone)]
pub struct ContactScratch {
    cands: Vec<Candidate>,
}

/// Which of a particle's previous contacts with this mesh (their elements, `old`) a new
/// contact on `element` continues, so that it keeps that contact's tangential history: the one
/// on the same element, else one on the same smooth patch (the contact point crossed an edge
/// of a smooth surface); `None` for a new contact.
#[inline]
pub fn inherited(mesh: &TriMesh, element: u32, old: &[u32]) -> Option<usize> {
    old.iter()
        .position(|&e| e == element)
        .or_else(|| old.iter().position(|&e| mesh.same_patch(e, element)))
}

/// The contact (overlap > 0) of a sphere (centre x, radius r) with triangle t alone, before
/// the rule. Returns (distance, contact).
#[inline(always)]
pub fn triangle_contact(mesh: &TriMesh, t: u32, x: &V3, r: f64) -> Option<(f64, MeshContact)> {
    // cheap exact rejections: outside the bounding sphere widened by r, or the plane too far
    let (m, rb) = mesh.bsphere[t as usize];
    if (x - m).norm_squared() >= (r + rb) * (r + rb) {
        return None;
    }
    let c = mesh.corners(t);
    let nt = mesh.normals[t as usize];
    if nt.dot(&(x - c[0])).abs() >= r {
        return None;
    }
    let cl = closest_point(x, &c, &nt);
    if cl.dist2 >= r * r {
        return None;
    }
    let tri = mesh.triangles[t as usize];
    let (feature, dist, n) = match cl.region {
        Region::Face => {
            let d = cl.height.abs();
            let n = if cl.height >= 0.0 { nt } else { -nt };
            (Feature::Face(t), d, n)
        }
        Region::Edge(k) => {
            let d = cl.dist2.sqrt();
            (
                Feature::Edge(mesh.tri_edges[t as usize][k as usize]),
                d,
                (x - cl.point) / d,
            )
        }
        Region::Vertex(k) => {
            let d = cl.dist2.sqrt();
            (Feature::Vertex(tri[k as usize]), d, (x - cl.point) / d)
        }
    };
    if !(dist > 0.0) {
        return None; // centre on the surface: no direction, the contact is undefined
    }
    let element = match feature {
        Feature::Face(t) => t,
        Feature::Edge(e) => mesh.edge_triangles(e)[0],
        Feature::Vertex(v) => mesh.vertex_triangles(v)[0],
    };
    Some((
        dist,
        MeshContact {
            element,
            patch: mesh.patch[element as usize],
            feature,
            point: cl.point,
            n,
            overlap: r - dist,
        },
    ))
}

/// The contacts of a sphere (centre x, radius r) with a mesh, from the candidate triangles
/// (a superset of those within r, e.g. from the triangle grid), by the rule of the module doc.
/// `out` is cleared and filled, deepest contact first.
pub fn mesh_contacts(
    mesh: &TriMesh,
    candidates: &[u32],
    x: &V3,
    r: f64,
    rule: &ContactRule,
    scratch: &mut ContactScratch,
    out: &mut Vec<MeshContact>,
) {
    out.clear();
    let cands = &mut scratch.cands;
    cands.clear();
    // the triangles of a plane that the sphere does not reach are rejected by one test of
    // that plane (a flat face's candidates share it), with a margin that keeps every
    // rejection one the triangle's own test would make
    let reach = r + mesh.plane_margin(x);
    let (mut last_plane, mut last_far) = (u32::MAX, false);
    // 1. overlap; 2. one candidate per feature (duplicates stay listed, dead, for step 3)
    for &t in candidates {
        let p = mesh.plane[t as usize];
        if p != last_plane {
            let (n, d) = mesh.planes[p as usize];
            last_plane = p;
            last_far = (n.dot(x) - d).abs() >= reach;
        }
        if last_far {
            continue;
        }
        if let Some((dist, contact)) = triangle_contact(mesh, t, x, r) {
            let dup = !matches!(contact.feature, Feature::Face(_))
                && cands
                    .iter()
                    .any(|c| c.alive && c.contact.feature == contact.feature);
            cands.push(Candidate {
                tri: t,
                dist,
                contact,
                alive: !dup,
            });
        }
    }
    if cands.len() == 1 {
        out.push(cands[0].contact);
        return;
    }
    // 3. an edge or vertex point survives when no triangle sharing it is strictly nearer
    for i in 0..cands.len() {
        if !cands[i].alive {
            continue;
        }
        let sharing = match cands[i].contact.feature {
            Feature::Face(_) => continue,
            Feature::Edge(e) => mesh.edge_triangles(e),
            Feature::Vertex(v) => mesh.vertex_triangles(v),
        };
        let limit = cands[i].dist * (1.0 - 1e-12);
        let nearer = cands
            .iter()
            .any(|c| c.dist < limit && sharing.binary_search(&c.tri).is_ok());
        if nearer {
            cands[i].alive = false;
        }
    }
    // 4. deepest first, merge normals within the smooth angle (ties: faces, then lowest id)
    cands.retain(|c| c.alive);
    let rank = |f: &Feature| match f {
        Feature::Face(_) => 0,
        Feature::Edge(_) => 1,
        Feature::Vertex(_) => 2,
    };
    cands.sort_unstable_by(|a, b| {
        a.dist
            .total_cmp(&b.dist)
            .then(rank(&a.contact.feature).cmp(&rank(&b.contact.feature)))
            .then(a.contact.element.cmp(&b.contact.element))
    });
    for c in cands.iter() {
        if !out.iter().any(|k| k.n.dot(&c.contact.n) >= rule.merge_cos) {
            out.push(c.contact);
        }
    }
}
