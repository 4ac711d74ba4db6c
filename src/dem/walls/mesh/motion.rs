//! Prescribed motion of a mesh wall: pure kinematics, vertex position at time t and surface
//! velocity at a point.
//!
//! With x0 a vertex at t = 0 and y a point of the surface at time t:
//! - `Fixed`: x(t) = x0, u = 0.
//! - `Translation` (velocity v): x(t) = x0 + v t, u = v.
//! - `Rotation` (axis through p with unit direction a, rate w [rad/s]): x(t) = p + R(a, w t)
//!   (x0 - p), R by Rodrigues' formula R(a, th) y = y cos th + (a x y) sin th
//!   + a (a . y)(1 - cos th); u = w a x (y - p) (drums, pulleys).
//! - `Vibration` (unit direction d, amplitude A, frequency f [Hz], phase phi [rad]):
//!   x(t) = x0 + d A sin(2 pi f t + phi), u = d A 2 pi f cos(2 pi f t + phi).
//! - `Belt` (unit direction d, speed s): the geometry stays, the surface moves tangentially:
//!   u = s d_t / |d_t| with d_t = d - (d . n) n the direction projected on the surface (normal
//!   n at y); u = 0 where d is normal to the surface.
//! - `PulleyBelt` (axis through p, unit direction a, speed s): the geometry stays, the surface
//!   moves around the axis at speed s: u = s (a x q) / |a x q| with q = y - p, whatever the
//!   distance to the axis (a belt wrapped round a pulley moves at one speed).
//!
//! The rigid motions are a pose, x(t) = M(t) x0 + b(t): a grid built in the body frame (t = 0)
//! stays valid, queried with `M^T (x - b)`.

use super::V3;
use nalgebra::{Matrix3, Rotation3, Unit};
use std::f64::consts::PI;

/// A prescribed mesh motion (see the module doc for the formulas).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MeshMotion {
    /// No motion.
    Fixed,
    /// Constant translation velocity [m/s].
    Translation {
        /// Velocity [m/s].
        velocity: V3,
    },
    /// Rotation about a fixed axis at a constant rate.
    Rotation {
        /// A point of the axis [m].
        point: V3,
        /// Unit axis direction (right-hand rule).
        axis: V3,
        /// Angular velocity [rad/s].
        omega: f64,
    },
    /// Sinusoidal translation.
    Vibration {
        /// Unit direction.
        direction: V3,
        /// Amplitude [m].
        amplitude: f64,
        /// Frequency [Hz].
        frequency: f64,
        /// Phase [rad].
        phase: f64,
    },
    /// Conveyor surface moving along a direction; the geometry stays.
    Belt {
        /// Unit direction of travel.
        direction: V3,
        /// Surface speed [m/s].
        speed: f64,
    },
    /// Conveyor surface moving round a pulley axis; the geometry stays.
    PulleyBelt {
        /// A point of the axis [m].
        point: V3,
        /// Unit axis direction (right-hand rule gives the direction of travel).
        axis: V3,
        /// Surface speed [m/s].
        speed: f64,
    },
}

/// A rigid placement x = M x0 + b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation matrix M.
    pub rotation: Matrix3<f64>,
    /// Translation b [m].
    pub shift: V3,
}

impl Pose {
    /// The identity.
    pub fn identity() -> Pose {
        Pose {
            rotation: Matrix3::identity(),
            shift: V3::zeros(),
        }
    }
    /// Body-frame (t = 0) point of the world point x: M^T (x - b).
    #[inline(always)]
    pub fn to_body(&self, x: &V3) -> V3 {
        self.rotation.tr_mul(&(x - self.shift))
    }
    /// World point of the body-frame point x0: M x0 + b.
    #[inline(always)]
    pub fn to_world(&self, x0: &V3) -> V3 {
        self.rotation * x0 + self.shift
    }
    /// World direction of a body-frame direction: M v.
    #[inline(always)]
    pub fn dir_to_world(&self, v: &V3) -> V3 {
        self.rotation * v
    }
}

impl MeshMotion {
    /// Checks the parameters: unit directions normalised here; a name for errors.
    pub fn normalised(self) -> Result<MeshMotion, String> {
        let unit = |v: V3, what: &str| {
            let l = v.norm();
            if l > 0.0 && l.is_finite() {
                Ok(v / l)
            } else {
                Err(format!("{what} = {v:?}: expected a non-zero finite vector"))
            }
        };
        Ok(match self {
            MeshMotion::Rotation { point, axis, omega } => MeshMotion::Rotation {
                point,
                axis: unit(axis, "axis")?,
                omega,
            },
            MeshMotion::Vibration {
                direction,
                amplitude,
                frequency,
                phase,
            } => MeshMotion::Vibration {
                direction: unit(direction, "direction")?,
                amplitude,
                frequency,
                phase,
            },
            MeshMotion::Belt { direction, speed } => MeshMotion::Belt {
                direction: unit(direction, "direction")?,
                speed,
            },
            MeshMotion::PulleyBelt { point, axis, speed } => MeshMotion::PulleyBelt {
                point,
                axis: unit(axis, "axis")?,
                speed,
            },
            m => m,
        })
    }

    /// The rigid pose at time t (the identity for belts, whose geometry stays).
    pub fn pose(&self, t: f64) -> Pose {
        match *self {
            MeshMotion::Translation { velocity } => Pose {
                rotation: Matrix3::identity(),
                shift: velocity * t,
            },
            MeshMotion::Rotation { point, axis, omega } => {
                let m = *Rotation3::from_axis_angle(&Unit::new_unchecked(axis), omega * t).matrix();
                Pose {
                    rotation: m,
                    shift: point - m * point,
                }
            }
            MeshMotion::Vibration {
                direction,
                amplitude,
                frequency,
                phase,
            } => Pose {
                rotation: Matrix3::identity(),
                shift: direction * (amplitude * (2.0 * PI * frequency * t + phase).sin()),
            },
            _ => Pose::identity(),
        }
    }

    /// Position at time t of the vertex that was at x0 at t = 0.
    pub fn position(&self, x0: &V3, t: f64) -> V3 {
        self.pose(t).to_world(x0)
    }

    /// Velocity of the surface at point y (current position, unit surface normal n) at time t.
    #[inline(always)]
    pub fn surface_velocity(&self, y: &V3, n: &V3, t: f64) -> V3 {
        match *self {
            MeshMotion::Fixed => V3::zeros(),
            MeshMotion::Translation { velocity } => velocity,
            MeshMotion::Rotation { point, axis, omega } => axis.cross(&(y - point)) * omega,
            MeshMotion::Vibration {
                direction,
                amplitude,
                frequency,
                phase,
            } => {
                let w = 2.0 * PI * frequency;
                direction * (amplitude * w * (w * t + phase).cos())
            }
            MeshMotion::Belt { direction, speed } => {
                let dt = direction - n * direction.dot(n);
                let l = dt.norm();
                if l > 0.0 {
                    dt * (speed / l)
                } else {
                    V3::zeros()
                }
            }
            MeshMotion::PulleyBelt { point, axis, speed } => {
                let c = axis.cross(&(y - point));
                let l = c.norm();
                if l > 0.0 {
                    c * (speed / l)
                } else {
                    V3::zeros()
                }
            }
        }
    }

    /// True when the geometry moves (the pose is not constant).
    pub fn moves_geometry(&self) -> bool {
        matches!(
            self,
            MeshMotion::Translation { .. }
                | MeshMotion::Rotation { .. }
                | MeshMotion::Vibration { .. }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::rng::Rng;

    fn rand_v(rng: &mut Rng, s: f64) -> V3 {
        V3::new(rng.range(-s, s), rng.range(-s, s), rng.range(-s, s))
    }

    /// Central difference of the position against the surface velocity.
    fn check_velocity(m: &MeshMotion, rng: &mut Rng) {
        for _ in 0..100 {
            let x0 = rand_v(rng, 2.0);
            let t = rng.range(0.0, 3.0);
            let h = 1e-6;
            let fd = (m.position(&x0, t + h) - m.position(&x0, t - h)) / (2.0 * h);
            let y = m.position(&x0, t);
            let u = m.surface_velocity(&y, &V3::z(), t);
            assert!(
                (fd - u).norm() < 1e-7 * (1.0 + u.norm()),
                "{m:?}: {fd:?} vs {u:?}"
            );
        }
    }

    #[test]
    fn rotation_keeps_distances_to_the_axis_and_its_velocity_is_the_derivative() {
        let mut rng = Rng::new(3);
        let m = MeshMotion::Rotation {
            point: V3::new(0.3, -0.2, 1.0),
            axis: V3::new(1.0, 2.0, -0.5),
            omega: 2.7,
        }
        .normalised()
        .unwrap();
        let MeshMotion::Rotation { point, axis, .. } = m else {
            unreachable!()
        };
        for _ in 0..1000 {
            let x0 = rand_v(&mut rng, 2.0);
            let t = rng.range(0.0, 100.0);
            let x = m.position(&x0, t);
            let r0 = (x0 - point).cross(&axis).norm();
            let r = (x - point).cross(&axis).norm();
            assert!((r - r0).abs() < 1e-12, "{r} vs {r0}");
            // and the axial coordinate stays
            assert!(((x - point).dot(&axis) - (x0 - point).dot(&axis)).abs() < 1e-12);
            // the body-frame map inverts the pose
            assert!((m.pose(t).to_body(&x) - x0).norm() < 1e-12);
        }
        // a quarter turn about z maps x to y
        let q = MeshMotion::Rotation {
            point: V3::zeros(),
            axis: V3::z(),
            omega: PI / 2.0,
        };
        assert!((q.position(&V3::x(), 1.0) - V3::y()).norm() < 1e-15);
        check_velocity(&m, &mut rng);
    }

    #[test]
    fn translation_and_vibration_velocities_are_the_derivatives() {
        let mut rng = Rng::new(5);
        check_velocity(
            &MeshMotion::Translation {
                velocity: V3::new(0.1, -2.0, 0.5),
            },
            &mut rng,
        );
        let v = MeshMotion::Vibration {
            direction: V3::new(0.0, 0.0, 2.0),
            amplitude: 1e-3,
            frequency: 50.0,
            phase: 0.3,
        }
        .normalised()
        .unwrap();
        check_velocity(&v, &mut rng);
        // the peak displacement is the amplitude
        let x = v.position(&V3::zeros(), (PI / 2.0 - 0.3) / (2.0 * PI * 50.0));
        assert!((x[2] - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn belt_velocity_is_tangent_with_the_given_speed() {
        let mut rng = Rng::new(11);
        let b = MeshMotion::Belt {
            direction: V3::new(1.0, 0.2, 0.3),
            speed: 3.5,
        }
        .normalised()
        .unwrap();
        let p = MeshMotion::PulleyBelt {
            point: V3::new(1.0, 0.0, 0.5),
            axis: V3::new(0.0, 1.0, 0.0),
            speed: 3.5,
        }
        .normalised()
        .unwrap();
        for _ in 0..1000 {
            let n = rand_v(&mut rng, 1.0).normalize();
            let y = rand_v(&mut rng, 2.0);
            let u = b.surface_velocity(&y, &n, 0.7);
            assert!(u.dot(&n).abs() < 1e-12 && (u.norm() - 3.5).abs() < 1e-12);
            // on a pulley of any radius: the outward radial normal
            let q = y - V3::new(1.0, 0.0, 0.5);
            let radial = (q - V3::y() * q.dot(&V3::y())).normalize();
            let u = p.surface_velocity(&y, &radial, 0.7);
            assert!(u.dot(&radial).abs() < 1e-12 && (u.norm() - 3.5).abs() < 1e-12);
            assert!(u.dot(&V3::y()).abs() < 1e-12);
        }
        // a belt's geometry stays
        assert_eq!(
            b.position(&V3::new(1.0, 2.0, 3.0), 5.0),
            V3::new(1.0, 2.0, 3.0)
        );
        // over the pulley top (z above the axis) with axis +y, travel is +x
        let top = p.surface_velocity(&V3::new(1.0, 0.0, 1.0), &V3::z(), 0.0);
        assert!((top - V3::new(3.5, 0.0, 0.0)).norm() < 1e-12);
    }
}
