//! Run-time guards: a run that goes wrong stops with a message instead of reporting success.
//!
//! Checked at every neighbour build (a pass over the particles that costs far less than the
//! build itself) and at the end of every `advance` call:
//! ```text
//! finite:        x, v, w, F of every particle finite
//! step length:   |v| dt <= STEP_FRACTION r            (each particle, its own radius)
//! lost:          removed <= lost_fraction (removed + present)
//! overlap:       (r_i + r_j - |x_i - x_j|) / min(r_i, r_j) <= accepted_overlap
//!                (at the start and after each insertion, minimum image)
//! wall:          wall overlap <= r (the centre has not reached the surface; a plane lets a
//!                sphere go once it is wholly behind, at overlap 2 r)
//! mesh wall:     the centre's path since the last build crosses none of its triangles
//!                (mesh contacts are two-sided: the overlap cannot tell the side)
//! ```
//! Why the build is often enough: the skin check rebuilds the lists at the step after some
//! particle drifted further than `rebuild_distance` since the last build, and that distance is
//! at most `STEP_FRACTION r_min`; so a particle whose step is longer than the limit is seen at
//! the next step. A non-finite position fails the skin comparison (`!(d2 <= lim2)`), so it
//! triggers a build too. A particle moving less than half its radius per step cannot cross a
//! wall in one step; a contact resolved that coarsely blows up within a few steps, and the
//! guard stops it there. A particle pressed through a wall slowly must move a radius from
//! overlap r to 2 r, more than the rebuild distance, so a build sees it on the way.
//!
//! May import: `dem::particles`, `dem::neighbours`, `dem::walls`, serde.

use crate::dem::neighbours::{Domain, NeighbourList};
use crate::dem::particles::{Particles, V3};
use crate::dem::walls::{Shape, Wall, WallContacts};
use serde::Deserialize;

/// Largest displacement per step, as a fraction of the particle's radius.
pub const STEP_FRACTION: f64 = 0.5;

/// The `guards` section of the case.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GuardSpec {
    /// Largest particle-particle overlap accepted at the start and after an insertion, as a
    /// fraction of the smaller radius (default 0.05).
    #[serde(default = "default_accepted_overlap")]
    pub accepted_overlap: f64,
    /// Largest fraction of the particles that may leave the domain before the run stops with
    /// an error (default: 0 in a closed domain, whose every non-periodic face is closed by a
    /// plane, a capped cylinder or a closed mesh wall (`closed_domain`); no limit in an open
    /// one, where leaving is outflow).
    #[serde(default)]
    pub lost_fraction: Option<f64>,
}

impl Default for GuardSpec {
    fn default() -> Self {
        GuardSpec {
            accepted_overlap: default_accepted_overlap(),
            lost_fraction: None,
        }
    }
}

fn default_accepted_overlap() -> f64 {
    0.05
}

impl GuardSpec {
    /// Checks the fields (`path`: the section's JSON path).
    pub fn validate(&self, path: &str) -> anyhow::Result<()> {
        if !(self.accepted_overlap.is_finite() && self.accepted_overlap >= 0.0) {
            anyhow::bail!(
                "at `{path}.accepted_overlap`: {}: expected a fraction of the radius >= 0",
                self.accepted_overlap
            );
        }
        if let Some(f) = self.lost_fraction {
            if !(0.0..=1.0).contains(&f) {
                anyhow::bail!("at `{path}.lost_fraction`: {f}: expected a fraction in [0, 1]");
            }
        }
        Ok(())
    }
}

/// A guard stopped the run: what `Simulation::advance` (and `start`) return when a check
/// fails; the run loop writes what was computed, then reports it (downcast an
/// `anyhow::Error` to tell it from other errors).
#[derive(Debug, Clone)]
pub struct Stop {
    pub step: u64,
    pub time: f64,
    pub reason: String,
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.step == 0 {
            write!(f, "refused at the start: {}", self.reason)
        } else {
            write!(
                f,
                "stopped at step {} (t = {:.6e} s): {}",
                self.step, self.time, self.reason
            )
        }
    }
}

impl std::error::Error for Stop {}

/// The six faces of the domain box, in the order of `Guards::lost_by_face`.
pub const FACES: [&str; 6] = ["x-min", "x-max", "y-min", "y-max", "z-min", "z-max"];

/// The guards of a run, resolved against its domain and walls.
#[derive(Debug, Clone)]
pub struct Guards {
    pub accepted_overlap: f64,
    /// Largest fraction that may leave (None: no limit).
    pub lost_fraction: Option<f64>,
    /// No particle can leave through a non-periodic face (`closed_domain`).
    pub closed: bool,
    /// Particles removed through each face (`FACES`) in this process.
    pub lost_by_face: [u64; 6],
    /// The next build checks the overlaps of the particles with ids from this one on (those
    /// inserted since the last check; 0 at the start: every particle). Overlaps of particles
    /// already in the run are the contacts' business: a hard impact of soft spheres may pass
    /// the limit for a few steps, and that is not an insertion's fault.
    pub overlaps_from: Option<u64>,
}

impl Guards {
    /// `inside`: points where particles start (the insertion regions' centres), for a closed
    /// mesh wall around them.
    pub fn new(spec: &GuardSpec, dom: &Domain, walls: &[Wall], inside: &[V3]) -> Guards {
        let closed = closed_domain(dom, walls, inside);
        Guards {
            accepted_overlap: spec.accepted_overlap,
            lost_fraction: spec.lost_fraction.or(if closed { Some(0.0) } else { None }),
            closed,
            lost_by_face: [0; 6],
            overlaps_from: None,
        }
    }

    /// "12 through z-min, 3 through x-max" (empty when nothing was lost).
    pub fn lost_where(&self) -> String {
        let parts: Vec<String> = self
            .lost_by_face
            .iter()
            .zip(FACES)
            .filter(|(n, _)| **n > 0)
            .map(|(n, f)| format!("{n} through {f}"))
            .collect();
        parts.join(", ")
    }
}

/// True when no particle can leave the box through a face that is not periodic (issue 11: a
/// drum, a column or a closed STL counts as well as six planes). A face is closed by
/// - a plane wall facing into the domain (normal along the face's inward axis) on or inside
///   the face (a plane outside lets particles leave before they reach it);
/// - a cylinder wall holding the particles (`inside`) along another axis whose cross-section
///   lies within the box on the face's axis, capped at both ends: an inward plane normal to
///   its axis within its length, or its axis periodic and the cylinder spanning the period;
/// and every face at once by a closed mesh wall (each edge shared by exactly two triangles)
/// around every point of `inside` (where the particles start: the insertion regions'
/// centres; none given, a mesh closes nothing, as it may be an obstacle the particles pass).
pub fn closed_domain(dom: &Domain, walls: &[Wall], inside: &[V3]) -> bool {
    let mesh_closes = !inside.is_empty()
        && walls.iter().any(|w| match &w.shape {
            Shape::Mesh(m) => closed_mesh_holds(&m.wall.mesh, &m.wall.pose, inside),
            _ => false,
        });
    mesh_closes
        || (0..3).all(|k| {
            dom.periodic[k]
                || [1.0, -1.0].iter().all(|&s| {
                    plane_closes(dom, walls, k, s)
                        || walls.iter().any(|w| match &w.shape {
                            Shape::Cylinder(c) => cylinder_closes(dom, walls, c, k, s),
                            _ => false,
                        })
                })
        })
}

/// A plane wall facing +k (`s` = 1, the min face) or -k (`s` = -1, the max face), on or
/// inside that face of the box.
fn plane_closes(dom: &Domain, walls: &[Wall], k: usize, s: f64) -> bool {
    walls.iter().any(|w| match &w.shape {
        Shape::Plane(p) => {
            let n = p.normal / p.normal.norm();
            let inside = if s > 0.0 {
                p.point[k] >= dom.min[k]
            } else {
                p.point[k] <= dom.max[k]
            };
            (n[k] * s - 1.0).abs() < 1e-9 && inside
        }
        _ => false,
    })
}

/// Whether the cylinder `c` keeps its particles off the min (`s` = 1) or max (`s` = -1) face
/// of the box normal to `k`: particles inside it, its axis another, its cross-section within
/// the box on that side, and both ends capped (an inward plane normal to its axis between its
/// ends, or its axis periodic and the cylinder spanning the period).
fn cylinder_closes(
    dom: &Domain,
    walls: &[Wall],
    c: &crate::dem::walls::cylinder::Cylinder,
    k: usize,
    s: f64,
) -> bool {
    let a = c.axis;
    if !c.inside || a == k {
        return false;
    }
    // the centre's coordinate along k: the other two axes in increasing order
    let ck = c.centre[if k < a { k } else { k - 1 }];
    let eps = 1e-9 * (dom.max[k] - dom.min[k]).abs();
    let within = if s > 0.0 {
        ck - c.radius >= dom.min[k] - eps
    } else {
        ck + c.radius <= dom.max[k] + eps
    };
    let la = 1e-9 * (dom.max[a] - dom.min[a]).abs();
    let spans = c.min <= dom.min[a] + la && c.max >= dom.max[a] - la;
    let capped = |sa: f64| {
        (dom.periodic[a] && spans)
            || walls.iter().any(|w| match &w.shape {
                Shape::Plane(p) => {
                    let n = p.normal / p.normal.norm();
                    (n[a] * sa - 1.0).abs() < 1e-9
                        && p.point[a] >= c.min - la
                        && p.point[a] <= c.max + la
                }
                _ => false,
            })
    };
    within && capped(1.0) && capped(-1.0)
}

/// Whether `mesh` (placed by `pose`) is a closed surface (every edge shared by exactly two
/// triangles) with every point of `points` inside it (an odd number of crossings along a ray).
fn closed_mesh_holds(
    mesh: &crate::dem::walls::mesh::TriMesh,
    pose: &crate::dem::walls::mesh::motion::Pose,
    points: &[V3],
) -> bool {
    let closed = !mesh.edges.is_empty() && mesh.edge_tri_start.windows(2).all(|w| w[1] - w[0] == 2);
    if !closed {
        return false;
    }
    let verts: Vec<V3> = mesh.vertices.iter().map(|v| pose.to_world(v)).collect();
    // a direction no axis-aligned face or edge of a box-like mesh lies along
    let d = V3::new(0.3141, 0.5926, 0.7413).normalize();
    points.iter().all(|p| {
        let crossings = mesh
            .triangles
            .iter()
            .filter(|t| {
                ray_hits(
                    p,
                    &d,
                    &verts[t[0] as usize],
                    &verts[t[1] as usize],
                    &verts[t[2] as usize],
                )
            })
            .count();
        crossings % 2 == 1
    })
}

/// Whether the ray p + t d (t > 0) crosses the triangle (a, b, c) (Moller-Trumbore).
fn ray_hits(p: &V3, d: &V3, a: &V3, b: &V3, c: &V3) -> bool {
    let (e1, e2) = (b - a, c - a);
    let h = d.cross(&e2);
    let det = e1.dot(&h);
    if det.abs() < 1e-300 {
        return false;
    }
    let s = p - a;
    let u = s.dot(&h) / det;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(&e1);
    let v = d.dot(&q) / det;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    e2.dot(&q) / det > 0.0
}

/// The face (index into `FACES`) a position outside the box left through.
pub fn face_left(dom: &Domain, x: &V3) -> Option<usize> {
    (0..3).find_map(|k| {
        if dom.periodic[k] {
            None
        } else if x[k] < dom.min[k] {
            Some(2 * k)
        } else if x[k] > dom.max[k] {
            Some(2 * k + 1)
        } else {
            None
        }
    })
}

/// Is every component finite.
#[inline(always)]
fn finite(v: &V3) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// What one pass over the particles found (before a neighbour build).
#[derive(Debug, Default)]
pub struct Scan {
    /// First particle with a non-finite position, velocity, spin or force.
    pub non_finite: Option<usize>,
    /// The particle of largest |v| dt / r, if that exceeds `STEP_FRACTION`, and the ratio.
    pub too_fast: Option<(usize, f64)>,
    /// Particles outside the box by face (those the build will remove).
    pub leaving: [u64; 6],
}

/// One pass over the particles: finiteness, step length (not for the particles `exempt`
/// marks: contact-free dust; empty: none), faces of those outside.
pub fn scan(p: &Particles, dom: &Domain, dt: f64, exempt: &[bool]) -> Scan {
    let mut s = Scan::default();
    let mut worst = STEP_FRACTION * STEP_FRACTION;
    for i in 0..p.len() {
        if s.non_finite.is_none()
            && !(finite(&p.x[i]) && finite(&p.v[i]) && finite(&p.w[i]) && finite(&p.f[i]))
        {
            s.non_finite = Some(i);
        }
        let r = p.radius[i];
        let q = p.v[i].norm_squared() * (dt * dt) / (r * r);
        if q > worst && !exempt.get(i).copied().unwrap_or(false) {
            worst = q;
            s.too_fast = Some((i, q.sqrt()));
        }
        if let Some(k) = face_left(dom, &p.x[i]) {
            s.leaving[k] += 1;
        }
    }
    s
}

/// First particle with a non-finite position, velocity, spin or force.
pub fn first_non_finite(p: &Particles) -> Option<usize> {
    (0..p.len())
        .find(|&i| !(finite(&p.x[i]) && finite(&p.v[i]) && finite(&p.w[i]) && finite(&p.f[i])))
}

/// The message for a non-finite particle i: its id and last state (and where it was at the
/// last neighbour build, the last position known good).
pub fn non_finite_message(p: &Particles, nbr: &NeighbourList, i: usize) -> String {
    let at_build = nbr
        .x0
        .get(i)
        .map(|x| format!("; at the last neighbour build it was at {}", fmt_v(x)))
        .unwrap_or_default();
    format!(
        "particle {} has a non-finite state: x = {} m, v = {} m/s, w = {} rad/s, F = {} N (radius {:e} m){at_build}. Usually two particles lie (almost) on top of each other, or dt is far too large for the contact stiffness: check the insertions and dt",
        p.id[i],
        fmt_v(&p.x[i]),
        fmt_v(&p.v[i]),
        fmt_v(&p.w[i]),
        fmt_v(&p.f[i]),
        p.radius[i]
    )
}

/// The message for a particle moving `ratio` radii per step.
pub fn too_fast_message(p: &Particles, i: usize, ratio: f64, dt: f64) -> String {
    let speed = p.v[i].norm();
    let r = p.radius[i];
    format!(
        "particle {} moves {:.3e} m per step (speed {speed:.3e} m/s, dt = {dt:.4e} s), {ratio:.3} of its radius {r:e} m, above the limit {STEP_FRACTION}: particles this fast pass through walls and each other. Reduce dt below {:.3e} s, or the speed that drives them (insertion velocity, wall motion, gravity, fluid); a velocity growing over a run means the contacts are not resolved (dt against the Rayleigh and Hertz times)",
        p.id[i],
        speed * dt,
        STEP_FRACTION * r / speed.max(1e-300)
    )
}

/// The first particle whose centre has reached a wall's surface (overlap above its radius:
/// it is passing through; one more radius and the wall lets it go): (particle, wall, overlap).
pub fn through_wall(
    p: &Particles,
    wc: &WallContacts,
    walls: &[Wall],
) -> Option<(usize, usize, f64)> {
    if wc.first.len() != p.len() + 1 {
        return None;
    }
    for i in 0..p.len() {
        let r = p.radius[i];
        for el in &wc.element[wc.first[i] as usize..wc.first[i + 1] as usize] {
            let w = el.wall as usize;
            if let Some(c) = walls[w].element_contact(el.element, &p.x[i], r) {
                if c.overlap > r {
                    return Some((i, w, c.overlap));
                }
            }
        }
    }
    None
}

/// The first particle whose centre crossed a mesh wall's surface since the last neighbour
/// build: the segment from its position then (`x0`, in the build's pose of the mesh) to its
/// position now (in the mesh's pose now) passes through one of its candidate triangles
/// (those within r + skin of `x0`, so every triangle the centre can reach before the next
/// build). A mesh contact is two-sided (a plate is hit from either side), so its overlap
/// never tells that the centre went through, as a plane's does: (particle, wall, triangle).
pub fn through_mesh(
    p: &Particles,
    x0: &[V3],
    wc: &WallContacts,
    walls: &[Wall],
) -> Option<(usize, usize, u32)> {
    // particles inserted since the last build are appended: they have neither x0 nor slots
    let n = p.len().min(x0.len()).min(wc.first.len().saturating_sub(1));
    for i in 0..n {
        for el in &wc.element[wc.first[i] as usize..wc.first[i + 1] as usize] {
            let w = el.wall as usize;
            let Some(m) = walls[w].mesh() else { continue };
            let a = m.build_pose().to_body(&x0[i]);
            let b = m.wall.pose.to_body(&p.x[i]);
            if m.segment_crosses(el.element, &a, &b) {
                return Some((i, w, el.element));
            }
        }
    }
    None
}

/// The message for particle i whose centre went through triangle t of mesh wall w.
pub fn through_mesh_message(
    p: &Particles,
    walls: &[Wall],
    x0: &V3,
    i: usize,
    w: usize,
    t: u32,
) -> String {
    format!(
        "particle {} (radius {:e} m) has passed through mesh wall `{}`: its centre crossed triangle {t} between {} m (at the last neighbour build) and {} m, v = {} m/s. The contact is far too soft or too coarsely resolved for the speeds and loads: reduce dt or the speeds, or raise the wall's stiffness",
        p.id[i],
        p.radius[i],
        walls[w].name,
        fmt_v(x0),
        fmt_v(&p.x[i]),
        fmt_v(&p.v[i]),
    )
}

/// The message for particle i passing through wall w.
pub fn through_wall_message(
    p: &Particles,
    walls: &[Wall],
    i: usize,
    w: usize,
    overlap: f64,
) -> String {
    let r = p.radius[i];
    format!(
        "particle {} (radius {r:e} m) is passing through wall `{}`: its centre is {:.3e} m beyond the surface (overlap {:.3} radii), at x = {} m, v = {} m/s. The contact is far too soft or too coarsely resolved for the load: reduce dt or the speeds, or raise the wall's stiffness",
        p.id[i],
        walls[w].name,
        overlap - r,
        overlap / r,
        fmt_v(&p.x[i]),
        fmt_v(&p.v[i])
    )
}

/// The listed pairs overlapping by more than `limit` of the smaller radius: (i, j, fraction),
/// deepest first.
pub fn deep_overlaps(
    p: &Particles,
    nbr: &NeighbourList,
    dom: &Domain,
    limit: f64,
    from_id: u64,
) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    for pr in &nbr.pairs {
        let (i, j) = (pr[0] as usize, pr[1] as usize);
        if p.id[i] < from_id && p.id[j] < from_id {
            continue;
        }
        let (ri, rj) = (p.radius[i], p.radius[j]);
        let dist = dom.delta(&p.x[i], &p.x[j]).norm();
        let frac = (ri + rj - dist) / ri.min(rj);
        if frac > limit {
            out.push((i, j, frac));
        }
    }
    out.sort_by(|a, b| b.2.total_cmp(&a.2));
    out
}

/// The message for deep overlaps found.
pub fn overlap_message(p: &Particles, deep: &[(usize, usize, f64)], limit: f64) -> String {
    let list: Vec<String> = deep
        .iter()
        .take(5)
        .map(|&(i, j, f)| {
            format!(
                "particles {} and {} overlap by {:.3} of the smaller radius",
                p.id[i], p.id[j], f
            )
        })
        .collect();
    format!(
        "{} pairs overlap by more than {limit} of the smaller radius ({}{}): insertions must not place particles into others (two insertions into one region?); if the overlaps are meant, raise `guards.accepted_overlap`",
        deep.len(),
        list.join("; "),
        if deep.len() > 5 { "; ..." } else { "" }
    )
}

fn fmt_v(v: &V3) -> String {
    format!("({:e}, {:e}, {:e})", v[0], v[1], v[2])
}
