//! The DEM domain's periodic axes against the fluid mesh's cyclic patches (`check` and the
//! coupled run's connect both call [`check_axes`]):
//!
//!   mesh cyclic along k  <=>  the boundary faces on the mesh's two planes normal to k
//!                             (x_k = min_k and x_k = max_k) are all of cyclic patches
//!                             (cyclic, cyclicAMI, cyclicSlip, processorCyclic):
//!                             A_cyclic(plane) = A_boundary(plane) > 0 on both planes
//!
//! A periodic DEM axis without such a pair lets particles pass where the fluid meets a wall (or
//! leaves through an outlet); a cyclic pair on an axis the DEM does not treat as periodic lets
//! the fluid flow through faces where the particles meet the domain's end (removed, or stopped
//! by a wall). Both are errors naming both files and the axis, except that a cyclic pair beside
//! a non-periodic DEM axis is accepted when no particle can move along it (every template held
//! by a prescribed motion with no velocity along k: cases/periodicArray's fixed sphere). Along
//! an axis periodic on both sides the DEM's period must be the mesh's extent (else the two wrap
//! at different places).

use crate::coupling::mesh::FluidMesh;
use anyhow::{bail, Result};

const AXES: [&str; 3] = ["x", "y", "z"];

/// What the mesh's boundary holds on its two planes normal to one axis.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct AxisFaces {
    /// Area of the cyclic faces on the min and the max plane [m^2].
    pub cyclic: [f64; 2],
    /// Area of all boundary faces on the min and the max plane [m^2].
    pub total: [f64; 2],
    /// The patches with faces on the two planes, as `name (type)`.
    pub patches: Vec<String>,
}

impl AxisFaces {
    /// Both planes wholly of cyclic faces.
    pub fn cyclic(&self) -> bool {
        (0..2).all(|s| self.total[s] > 0.0 && self.cyclic[s] >= self.total[s] * (1.0 - 1e-9))
    }
    /// Some cyclic faces on a plane, but not both planes wholly.
    pub fn partly(&self) -> bool {
        !self.cyclic() && self.cyclic.iter().any(|a| *a > 0.0)
    }
}

/// Whether a patch type is a cyclic one (its faces are periodic images of its partner's).
fn is_cyclic(kind: &str) -> bool {
    kind.starts_with("cyclic") || kind == "processorCyclic"
}

/// The boundary faces of `mesh` on its bounding planes, per axis (processor faces are inside
/// the mesh and not counted).
pub fn mesh_axes(mesh: &FluidMesh) -> [AxisFaces; 3] {
    let b = mesh.bounds();
    let mut out: [AxisFaces; 3] = Default::default();
    let (centres, areas) = (mesh.face_centres(), mesh.face_areas());
    for p in mesh.patches() {
        if p.kind == "processor" {
            continue;
        }
        let cyc = is_cyclic(&p.kind);
        for f in p.start..p.start + p.size {
            let (c, a) = (centres[f], areas[f]);
            let mag = a.norm();
            if mag == 0.0 {
                continue;
            }
            for k in 0..3 {
                let tol = 1e-9 * (b.max[k] - b.min[k]).abs().max(1e-300);
                if (a[k].abs() - mag).abs() > 1e-6 * mag {
                    continue;
                }
                let side = if (c[k] - b.min[k]).abs() <= tol {
                    0
                } else if (c[k] - b.max[k]).abs() <= tol {
                    1
                } else {
                    continue;
                };
                out[k].total[side] += mag;
                if cyc {
                    out[k].cyclic[side] += mag;
                }
                let name = format!("{} ({})", p.name, p.kind);
                if !out[k].patches.contains(&name) {
                    out[k].patches.push(name);
                }
            }
        }
    }
    out
}

/// The DEM domain (`min`, `max`, `periodic` of `dem_file`) against the cyclic patches of
/// `mesh` (read from `mesh_file`): the lines to print, or an error naming both files and the
/// axis. `held[k]`: no particle can move along k (every template held, no velocity along k).
pub fn check_axes(
    mesh: &FluidMesh,
    mesh_file: &str,
    dem_file: &str,
    min: [f64; 3],
    max: [f64; 3],
    periodic: [bool; 3],
    held: [bool; 3],
) -> Result<Vec<String>> {
    let axes = mesh_axes(mesh);
    let b = mesh.bounds();
    let mut lines = Vec::new();
    for k in 0..3 {
        let (ax, f) = (AXES[k], &axes[k]);
        let there = if f.patches.is_empty() {
            "no boundary faces".to_string()
        } else {
            f.patches.join(", ")
        };
        let planes = format!("{ax} = {:e} and {:e} m", b.min[k], b.max[k]);
        if periodic[k] && !f.cyclic() {
            bail!(
                "{dem_file}: `domain.periodic` is true along {ax}, but the fluid mesh \
                 ({mesh_file}) has {} on its faces normal to {ax} ({planes}; patches there: \
                 {there}): the particles would pass through faces where the fluid does not: \
                 expected a cyclic patch pair spanning both faces (`type cyclic; neighbourPatch \
                 ...;`) or `periodic` false along {ax}",
                if f.partly() {
                    "cyclic faces on only part of the planes"
                } else {
                    "no cyclic patch pair"
                }
            );
        }
        if !periodic[k] && (f.cyclic() || f.partly()) {
            if held[k] {
                lines.push(format!(
                    "coupling: the fluid mesh is cyclic along {ax} and the DEM domain is not; \
                     accepted as no particle can move along {ax} (every template held by a \
                     prescribed motion)"
                ));
                continue;
            }
            bail!(
                "{mesh_file}: the fluid mesh has cyclic patches on its faces normal to {ax} \
                 ({planes}; patches there: {there}), but {dem_file}'s `domain.periodic` is \
                 false along {ax}: the fluid flows through those faces where the particles meet \
                 the domain's end (removed, or stopped by a wall): expected `periodic` true \
                 along {ax} with the domain's min and max on those faces (or wall or patch types \
                 there in the mesh)"
            );
        }
        if periodic[k] {
            let l = max[k] - min[k];
            let tol = 1e-9 * l.abs();
            if (b.min[k] - min[k]).abs() > tol || (b.max[k] - max[k]).abs() > tol {
                bail!(
                    "{dem_file}: the domain is periodic along {ax} over [{:e}, {:e}] m, but the \
                     cyclic faces of the fluid mesh ({mesh_file}) lie at {planes}: the two would \
                     wrap at different places: expected `domain.min[{k}]` {:e} and \
                     `domain.max[{k}]` {:e}",
                    min[k],
                    max[k],
                    b.min[k],
                    b.max[k]
                );
            }
            lines.push(format!(
                "coupling: periodic along {ax} on both sides (the mesh's cyclic faces at {planes})"
            ));
        }
    }
    Ok(lines)
}

/// Per axis, whether no particle of these templates can move along it: every template held by
/// a prescribed motion with no velocity along the axis (true with no template).
pub fn held_axes<'a>(
    motions: impl Iterator<Item = &'a Option<crate::dem::insertion::Motion>> + Clone,
) -> [bool; 3] {
    std::array::from_fn(|k| {
        motions.clone().all(|m| {
            matches!(m, Some(crate::dem::insertion::Motion::Prescribed { velocity, .. }) if velocity[k] == 0.0)
        })
    })
}
