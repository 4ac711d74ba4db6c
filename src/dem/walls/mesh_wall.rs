//! A triangle-mesh wall read from an STL file: its input spec (`{"type": "mesh", ...}`), its
//! loading (relative to the case folder, placed, welded, checked) and the shape the step uses.
//!
//! Geometry: vertex x of the file is placed at `x' = R (s x) + t` ([`Placement`]), then moves
//! with the prescribed motion as a rigid pose `y(t) = M(t) x' + b(t)` ([`MeshMotion`]); a belt's
//! geometry stays and only its surface moves. The contacts of a sphere with the mesh are those
//! of [`mesh_contacts`](super::mesh::contact::mesh_contacts) (one per smooth surface), each
//! with overlap `dn = r - d` (d the distance of the centre from the closest point) and normal
//! from the closest point to the centre, as a plane wall's `dn = r - (x - p) . n` on a face.
//!
//! The wall's element k is triangle k: a particle's candidates are the triangles within its
//! radius plus the skin at the neighbour build (the triangle grid's cell, then the exact
//! distance), and a moving mesh triggers a build when a vertex may have moved more than the
//! rebuild distance since the last one: the displacement is affine in the vertex, so its
//! largest value over the mesh is at most its largest over the 8 corners of the body-frame box.

use super::mesh::check::check_mesh;
use super::mesh::closest::closest_point;
use super::mesh::contact::{triangle_contact, ContactScratch, MeshContact};
use super::mesh::motion::{MeshMotion, Pose};
use super::mesh::wall::MeshWall;
use super::mesh::{TriMesh, DEFAULT_SMOOTH_ANGLE_DEG, DEFAULT_WELD_REL};
use super::{WallCommon, WallContact, WallShape, WallShapeSpec, V3};
use crate::dem::spec::Vec3;
use crate::io::stl::{read_stl, Placement};
use anyhow::{bail, Result};
use serde::Deserialize;
use std::path::Path;

/// `"rotate": {"axis": [..], "angle": deg}`: rotation about an axis through the origin.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotateSpec {
    pub axis: Vec3,
    /// Angle [deg], right-hand rule about `axis`.
    pub angle: f64,
}

/// `"motion": {"type": ...}`: the prescribed motion of a mesh wall (formulas in
/// [`MeshMotion`]).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(remote = "Self", rename_all = "camelCase", deny_unknown_fields)]
pub enum MotionSpec {
    Fixed {},
    Translation {
        velocity: Vec3,
    },
    Rotation {
        point: Vec3,
        axis: Vec3,
        /// [rad/s]
        omega: f64,
    },
    Vibration {
        direction: Vec3,
        /// [m]
        amplitude: f64,
        /// [Hz]
        frequency: f64,
        /// [rad]
        #[serde(default)]
        phase: f64,
    },
    Belt {
        direction: Vec3,
        /// [m/s]
        speed: f64,
    },
    PulleyBelt {
        point: Vec3,
        axis: Vec3,
        /// [m/s]
        speed: f64,
    },
}
crate::internally_tagged!(MotionSpec, "type");

impl MotionSpec {
    /// The motion, its directions normalised, or what is wrong with it.
    pub fn motion(&self) -> Result<MeshMotion, String> {
        let v = V3::from;
        let m = match *self {
            MotionSpec::Fixed {} => MeshMotion::Fixed,
            MotionSpec::Translation { velocity } => MeshMotion::Translation {
                velocity: v(velocity),
            },
            MotionSpec::Rotation { point, axis, omega } => MeshMotion::Rotation {
                point: v(point),
                axis: v(axis),
                omega,
            },
            MotionSpec::Vibration {
                direction,
                amplitude,
                frequency,
                phase,
            } => MeshMotion::Vibration {
                direction: v(direction),
                amplitude,
                frequency,
                phase,
            },
            MotionSpec::Belt { direction, speed } => MeshMotion::Belt {
                direction: v(direction),
                speed,
            },
            MotionSpec::PulleyBelt { point, axis, speed } => MeshMotion::PulleyBelt {
                point: v(point),
                axis: v(axis),
                speed,
            },
        };
        let finite = match m {
            MeshMotion::Fixed => true,
            MeshMotion::Translation { velocity } => velocity.iter().all(|c| c.is_finite()),
            MeshMotion::Rotation { point, omega, .. } => {
                point.iter().all(|c| c.is_finite()) && omega.is_finite()
            }
            MeshMotion::Vibration {
                amplitude,
                frequency,
                phase,
                ..
            } => amplitude.is_finite() && frequency.is_finite() && phase.is_finite(),
            MeshMotion::Belt { speed, .. } => speed.is_finite(),
            MeshMotion::PulleyBelt { point, speed, .. } => {
                point.iter().all(|c| c.is_finite()) && speed.is_finite()
            }
        };
        if !finite {
            return Err(format!("{self:?}: expected finite numbers"));
        }
        m.normalised()
    }
}

/// `{"type": "mesh", ...}`: a wall of the triangles of an STL file (ASCII or binary).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// STL file, relative to the case folder (e.g. `constant/triSurface/hood.stl`).
    pub file: String,
    /// Scale applied to the file's coordinates first (0.001 for millimetres).
    #[serde(default = "one")]
    pub scale: f64,
    /// Rotation about an axis through the origin, after the scale.
    #[serde(default)]
    pub rotate: Option<RotateSpec>,
    /// Translation [m], last.
    #[serde(default)]
    pub translate: Option<Vec3>,
    pub material: String,
    #[serde(default)]
    pub name: Option<String>,
    /// Edges whose triangles' normals differ by at most this [deg] join one smooth surface
    /// (one contact, the spring carried across).
    #[serde(default)]
    pub smooth_angle: Option<f64>,
    #[serde(default)]
    pub motion: Option<MotionSpec>,
}

fn one() -> f64 {
    1.0
}

/// The placement an STL file gets from the case's `scale`, `rotate` and `translate` (a mesh
/// wall's, a stream's or an opening's STL face): no rotation and no translation by default.
pub fn placement(scale: f64, rotate: Option<RotateSpec>, translate: Option<Vec3>) -> Placement {
    let r = rotate.unwrap_or(RotateSpec {
        axis: [0.0, 0.0, 1.0],
        angle: 0.0,
    });
    Placement {
        scale,
        axis: r.axis,
        angle_deg: r.angle,
        translation: translate.unwrap_or([0.0; 3]),
    }
}

impl MeshSpec {
    /// The placement of the file's vertices.
    pub fn placement(&self) -> Placement {
        placement(self.scale, self.rotate, self.translate)
    }

    /// The prescribed motion (validated).
    pub fn mesh_motion(&self) -> MeshMotion {
        self.motion
            .map_or(MeshMotion::Fixed, |m| m.motion().expect("validated"))
    }

    fn smooth_angle_deg(&self) -> f64 {
        self.smooth_angle.unwrap_or(DEFAULT_SMOOTH_ANGLE_DEG)
    }
}

impl WallShapeSpec for MeshSpec {
    type Shape = MeshShape;
    fn common(&self) -> WallCommon<'_> {
        WallCommon {
            material: &self.material,
            velocity: None,
            angular_velocity: None,
            name: self.name.as_deref(),
        }
    }
    fn validate(&self, path: &str) -> Result<()> {
        if self.file.trim().is_empty() {
            bail!("at `{path}.file`: \"{}\": expected the path of an STL file relative to the case folder", self.file);
        }
        if !(self.scale > 0.0 && self.scale.is_finite()) {
            bail!(
                "at `{path}.scale`: {}: expected a finite number > 0 (0.001 for a file in millimetres)",
                self.scale
            );
        }
        if let Some(r) = &self.rotate {
            let a = V3::from(r.axis);
            if !(a.norm() > 0.0 && a.norm().is_finite()) || !r.angle.is_finite() {
                bail!(
                    "at `{path}.rotate`: axis {:?}, angle {}: expected a non-zero finite axis and a finite angle [deg]",
                    r.axis,
                    r.angle
                );
            }
        }
        if let Some(t) = &self.translate {
            if !t.iter().all(|c| c.is_finite()) {
                bail!("at `{path}.translate`: {t:?}: expected finite numbers [m]");
            }
        }
        if let Some(a) = self.smooth_angle {
            if !(0.0..90.0).contains(&a) {
                bail!("at `{path}.smooth_angle`: {a}: expected an angle in [0, 90) degrees");
            }
        }
        if let Some(m) = &self.motion {
            m.motion()
                .map_err(|e| anyhow::anyhow!("at `{path}.motion`: {e}"))?;
        }
        Ok(())
    }
    /// The shape without its triangles: [`MeshShape::load`] reads them (it needs the case
    /// folder and the particles' reach, which the spec does not know).
    fn build(&self) -> MeshShape {
        let mesh = TriMesh::from_indexed(Vec::new(), Vec::new(), self.smooth_angle_deg());
        MeshShape::new(
            MeshWall::new(
                self.name.as_deref().unwrap_or("mesh"),
                mesh,
                self.mesh_motion(),
                1.0,
            ),
            Vec::new(),
        )
    }
}

/// The mesh wall as the step uses it: the wall (mesh, grid, motion, pose) and the pose of the
/// last neighbour build.
#[derive(Debug, Clone)]
pub struct MeshShape {
    pub wall: MeshWall,
    /// Time of the last neighbour build [s] (its pose is the motion's then).
    pub build_time: f64,
    build_pose: Pose,
    /// Corners of the body-frame bounding box (the displacement bound).
    corners: [V3; 8],
    /// What the mesh checks found (printed by `foamdem check` and `run`).
    pub report: Vec<String>,
}

impl MeshShape {
    /// The shape of a wall, at t = 0.
    pub fn new(mut wall: MeshWall, report: Vec<String>) -> MeshShape {
        wall.set_time(0.0);
        let (lo, hi) = if wall.mesh.vertices.is_empty() {
            (V3::zeros(), V3::zeros())
        } else {
            wall.mesh.bounds()
        };
        let corners = std::array::from_fn(|k| {
            V3::new(
                if k & 1 == 0 { lo[0] } else { hi[0] },
                if k & 2 == 0 { lo[1] } else { hi[1] },
                if k & 4 == 0 { lo[2] } else { hi[2] },
            )
        });
        MeshShape {
            build_time: 0.0,
            build_pose: wall.pose,
            corners,
            wall,
            report,
        }
    }

    /// Reads the spec's STL file (relative to `case_dir`), places and welds it, runs the mesh
    /// checks (against the domain box `lo..hi`) and builds its grid for spheres of radius up
    /// to `reach`. Errors name the file and what was wrong; `path` is the wall's input path.
    pub fn load(
        spec: &MeshSpec,
        path: &str,
        case_dir: &Path,
        domain: (V3, V3),
        reach: f64,
    ) -> Result<MeshShape> {
        let file = case_dir.join(&spec.file);
        if !file.is_file() {
            bail!(
                "at `{path}.file`: {}: no such file (the path is relative to the case folder {}): expected an STL file",
                file.display(),
                case_dir.display()
            );
        }
        let mesh = read_stl(
            &file,
            &spec.placement(),
            DEFAULT_WELD_REL,
            spec.smooth_angle_deg(),
        )
        .map_err(|e| anyhow::anyhow!("at `{path}.file`: {e:#}"))?;
        let name = spec
            .name
            .clone()
            .unwrap_or_else(|| file.display().to_string());
        let report = check_mesh(&mesh, &file.display().to_string(), Some(domain));
        if !report.ok() {
            bail!(
                "at `{path}.file`: {}: the mesh cannot be used:\n{}",
                file.display(),
                report.lines(&name).join("\n")
            );
        }
        let lines = report.lines(&name);
        Ok(MeshShape::new(
            MeshWall::new(&name, mesh, spec.mesh_motion(), reach),
            lines,
        ))
    }

    /// Moves the mesh to time t.
    #[inline]
    pub fn set_time(&mut self, t: f64) {
        if self.wall.motion.moves_geometry() {
            self.wall.set_time(t);
        } else {
            self.wall.time = t;
        }
    }

    /// Records the current pose as that of the neighbour build.
    pub fn mark_built(&mut self) {
        self.build_time = self.wall.time;
        self.build_pose = self.wall.pose;
    }

    /// The pose of the last neighbour build (the frame of the positions recorded then).
    pub fn build_pose(&self) -> &Pose {
        &self.build_pose
    }

    /// Whether the segment from body-frame point `a` to `b` crosses triangle t (its plane,
    /// inside its closed edges): a sphere centre that does has passed through the surface.
    pub fn segment_crosses(&self, t: u32, a: &V3, b: &V3) -> bool {
        let [p0, p1, p2] = self.wall.mesh.corners(t);
        let n = (p1 - p0).cross(&(p2 - p0));
        let (da, db) = ((a - p0).dot(&n), (b - p0).dot(&n));
        // strictly opposite sides: a centre that ends on the plane has not passed yet
        if !(da * db < 0.0) {
            return false;
        }
        let q = a + (b - a) * (da / (da - db));
        // inside: q on the inner side of every edge (a shared edge counts for both triangles)
        let tol = -1e-12 * n.norm_squared();
        [(p0, p1), (p1, p2), (p2, p0)]
            .iter()
            .all(|(u, v)| (v - u).cross(&(q - u)).dot(&n) >= tol)
    }

    /// An upper bound of the largest vertex displacement since the last neighbour build [m]
    /// (0 for a mesh whose geometry stays).
    pub fn moved_since_build(&self) -> f64 {
        if !self.wall.motion.moves_geometry() {
            return 0.0;
        }
        let (a, b) = (&self.wall.pose, &self.build_pose);
        self.corners
            .iter()
            .map(|c| (a.to_world(c) - b.to_world(c)).norm())
            .fold(0.0, f64::max)
    }

    /// Angular velocity of the surface at world point p [rad/s] (the rolling resistance's
    /// relative spin): the rotation's, a pulley belt's speed over the distance from its axis,
    /// else zero.
    #[inline(always)]
    pub fn omega_at(&self, p: &V3) -> V3 {
        match self.wall.motion {
            MeshMotion::Rotation { axis, omega, .. } => axis * omega,
            MeshMotion::PulleyBelt { point, axis, speed } => {
                let q = p - point;
                let rho = (q - axis * q.dot(&axis)).norm();
                if rho > 0.0 {
                    axis * (speed / rho)
                } else {
                    V3::zeros()
                }
            }
            _ => V3::zeros(),
        }
    }

    /// Appends the triangles within `reach` of a sphere centred at world point x (at the
    /// current pose), ascending, as elements of wall `wall`.
    pub fn candidates(&self, wall: u32, x: &V3, reach: f64, out: &mut Vec<super::ElementId>) {
        let xb = self.wall.pose.to_body(x);
        let m = &self.wall.mesh;
        let start = out.len();
        let r2 = reach * reach;
        for &t in self.wall.grid.candidates(&xb) {
            let (c, rb) = m.bsphere[t as usize];
            if (xb - c).norm_squared() >= (reach + rb) * (reach + rb) {
                continue;
            }
            let cl = closest_point(&xb, &m.corners(t), &m.normals[t as usize]);
            if cl.dist2 < r2 {
                out.push(super::ElementId { wall, element: t });
            }
        }
        out[start..].sort_unstable();
    }

    /// The contact of a sphere with triangle `t` alone (world frame).
    pub fn triangle_contact(&self, t: u32, x: &V3, r: f64) -> Option<WallContact> {
        let xb = self.wall.pose.to_body(x);
        let (_, c) = triangle_contact(&self.wall.mesh, t, &xb, r)?;
        Some(WallContact {
            n: self.wall.pose.dir_to_world(&c.n),
            overlap: c.overlap,
        })
    }
}

impl WallShape for MeshShape {
    /// The deepest contact (checks and insertion; the step takes every contact).
    #[inline(never)]
    fn contact(&self, x: &V3, r: f64) -> Option<WallContact> {
        let mut scratch = ContactScratch::default();
        let mut out: Vec<MeshContact> = Vec::new();
        self.wall.contacts(x, r, &mut scratch, &mut out);
        out.first().map(|c| WallContact {
            n: c.n,
            overlap: c.overlap,
        })
    }

    fn origin(&self) -> V3 {
        match self.wall.motion {
            MeshMotion::Rotation { point, .. } | MeshMotion::PulleyBelt { point, .. } => point,
            _ => V3::zeros(),
        }
    }

    fn spin_axis(&self) -> V3 {
        match self.wall.motion {
            MeshMotion::Rotation { axis, .. } | MeshMotion::PulleyBelt { axis, .. } => axis,
            _ => V3::z(),
        }
    }

    /// A mesh moves by its motion (a function of time), not by a wall velocity.
    fn translate(&mut self, _d: &V3) {}

    /// The time of the pose and of the last neighbour build: the pose is the motion's then.
    fn state(&self) -> Vec<f64> {
        vec![self.wall.time, self.build_time]
    }

    fn set_state(&mut self, v: &[f64]) -> bool {
        if v.len() != 2 || !v.iter().all(|t| t.is_finite()) {
            return false;
        }
        self.set_time(v[1]);
        self.mark_built();
        self.set_time(v[0]);
        true
    }

    /// The triangles at their current positions.
    fn polygons(&self, _lo: &V3, _hi: &V3) -> Vec<Vec<V3>> {
        let w = &self.wall;
        w.mesh
            .triangles
            .iter()
            .map(|t| {
                t.iter()
                    .map(|&v| w.pose.to_world(&w.mesh.vertices[v as usize]))
                    .collect()
            })
            .collect()
    }
}
