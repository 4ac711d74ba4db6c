//! Walls: infinite planes and finite axis-aligned cylinders, each with a material. A wall may
//! translate with a prescribed velocity (its geometry moves) and spin about its own axis with a
//! prescribed angular velocity (its surface moves, its geometry stays: turntables, drums).

pub mod cylinder;
pub mod mesh;
pub mod plane;

pub use cylinder::Cylinder;
pub use plane::Plane;

use crate::dem::materials::MaterialTable;
use crate::io::config::{Config, CylinderSide, WallSpec};
use nalgebra::Vector3;

pub type V3 = Vector3<f64>;

/// Where a sphere touches a wall.
#[derive(Debug, Clone, Copy)]
pub struct WallContact {
    /// Unit normal from the wall to the sphere centre.
    pub n: V3,
    /// Overlap r - distance [m], > 0.
    pub overlap: f64,
}

/// The shape of a wall.
#[derive(Debug, Clone)]
pub enum Shape {
    Plane(Plane),
    Cylinder(Cylinder),
}

/// One wall with its material and motion.
#[derive(Debug, Clone)]
pub struct Wall {
    pub name: String,
    pub shape: Shape,
    pub material: u16,
    /// Translation velocity [m/s].
    pub velocity: V3,
    /// Angular velocity vector of the surface [rad/s] (about the wall's own axis).
    pub omega: V3,
}

impl Wall {
    /// Contact of a sphere (centre x, radius r) with this wall, if they overlap.
    #[inline(always)]
    pub fn contact(&self, x: &V3, r: f64) -> Option<WallContact> {
        match &self.shape {
            Shape::Plane(p) => p.contact(x, r),
            Shape::Cylinder(c) => c.contact(x, r),
        }
    }

    /// Velocity of the wall surface at point p: translation plus spin about the wall's axis.
    #[inline(always)]
    pub fn surface_velocity(&self, p: &V3) -> V3 {
        let origin = match &self.shape {
            Shape::Plane(pl) => pl.point,
            Shape::Cylinder(c) => c.axis_point(),
        };
        self.velocity + self.omega.cross(&(p - origin))
    }

    /// Moves the wall's geometry by its translation over dt.
    pub fn advance(&mut self, dt: f64) {
        let d = self.velocity * dt;
        match &mut self.shape {
            Shape::Plane(p) => p.point += d,
            Shape::Cylinder(c) => c.translate(&d),
        }
    }
}

/// CSV columns of the wall loads, `,<name>_Fx,<name>_Fy,<name>_Fz` per wall (after a time
/// column), for the DEM's `post/wall_loads.csv` and the coupled `post/dem_monitor.csv`.
pub fn load_columns(walls: &[Wall]) -> String {
    walls
        .iter()
        .map(|w| format!(",{0}_Fx,{0}_Fy,{0}_Fz", w.name))
        .collect()
}

/// The values of [`load_columns`]: the force of the particles on each wall [N].
pub fn load_values(loads: &[V3]) -> String {
    loads
        .iter()
        .map(|f| format!(",{:.9e},{:.9e},{:.9e}", f[0], f[1], f[2]))
        .collect()
}

/// Builds the walls of a case (materials by index in `mats`).
pub fn from_config(cfg: &Config, mats: &MaterialTable) -> Vec<Wall> {
    cfg.walls
        .iter()
        .enumerate()
        .map(|(k, w)| match w {
            WallSpec::Plane {
                point,
                normal,
                material,
                velocity,
                angular_velocity,
                name,
            } => {
                let n = V3::from(*normal).normalize();
                Wall {
                    name: name.clone().unwrap_or_else(|| format!("wall{k}")),
                    shape: Shape::Plane(Plane {
                        point: V3::from(*point),
                        normal: n,
                    }),
                    material: mats.index(material).expect("validated") as u16,
                    velocity: velocity.map(V3::from).unwrap_or_else(V3::zeros),
                    omega: n * angular_velocity.unwrap_or(0.0),
                }
            }
            WallSpec::Cylinder {
                axis,
                centre,
                radius,
                min,
                max,
                side,
                material,
                velocity,
                angular_velocity,
                name,
            } => {
                let a = axis.index();
                let mut e = V3::zeros();
                e[a] = 1.0;
                Wall {
                    name: name.clone().unwrap_or_else(|| format!("wall{k}")),
                    shape: Shape::Cylinder(Cylinder {
                        axis: a,
                        centre: *centre,
                        radius: *radius,
                        min: *min,
                        max: *max,
                        inside: *side == CylinderSide::Inside,
                    }),
                    material: mats.index(material).expect("validated") as u16,
                    velocity: velocity.map(V3::from).unwrap_or_else(V3::zeros),
                    omega: e * angular_velocity.unwrap_or(0.0),
                }
            }
        })
        .collect()
}
