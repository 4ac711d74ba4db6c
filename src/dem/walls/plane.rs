//! An infinite plane through `point` with unit `normal` pointing to the particles' side.
//! Overlap of a sphere: dn = r - (x - point) . normal; contact normal = `normal`.

use super::{WallCommon, WallContact, WallShape, WallShapeSpec, V3};
use crate::dem::spec::Vec3;
use anyhow::{bail, Result};
use serde::Deserialize;

#[derive(Debug, Clone)]
pub struct Plane {
    pub point: V3,
    pub normal: V3,
}

/// `{"type": "plane", ...}`: an infinite plane through `point`; `normal` points to the side
/// where particles live.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    pub point: Vec3,
    pub normal: Vec3,
    pub material: String,
    /// Translation velocity of the plane [m/s].
    #[serde(default)]
    pub velocity: Option<Vec3>,
    /// Spin of the surface about the normal through `point` [rad/s] (a turntable).
    #[serde(default)]
    pub angular_velocity: Option<f64>,
    #[serde(default)]
    pub name: Option<String>,
}

impl WallShapeSpec for PlaneSpec {
    type Shape = Plane;
    fn common(&self) -> WallCommon<'_> {
        WallCommon {
            material: &self.material,
            velocity: self.velocity,
            angular_velocity: self.angular_velocity,
            name: self.name.as_deref(),
        }
    }
    fn validate(&self, path: &str) -> Result<()> {
        let n = self.normal;
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if !(len > 0.0) || !len.is_finite() {
            bail!(
                "at `{path}.normal`: {:?}: expected a non-zero vector",
                self.normal
            );
        }
        Ok(())
    }
    fn build(&self) -> Plane {
        Plane {
            point: V3::from(self.point),
            normal: V3::from(self.normal).normalize(),
        }
    }
}

impl WallShape for Plane {
    #[inline(always)]
    fn contact(&self, x: &V3, r: f64) -> Option<WallContact> {
        let d = (x - self.point).dot(&self.normal);
        let overlap = r - d;
        // a sphere entirely behind the plane (d < -r) has passed through: no contact
        (overlap > 0.0 && d > -r).then_some(WallContact {
            n: self.normal,
            overlap,
        })
    }

    fn origin(&self) -> V3 {
        self.point
    }

    fn spin_axis(&self) -> V3 {
        self.normal
    }

    fn translate(&mut self, d: &V3) {
        self.point += d;
    }

    fn state(&self) -> Vec<f64> {
        let (p, n) = (self.point, self.normal);
        vec![p[0], p[1], p[2], n[0], n[1], n[2]]
    }

    fn set_state(&mut self, v: &[f64]) -> bool {
        if v.len() != 6 {
            return false;
        }
        self.point = V3::new(v[0], v[1], v[2]);
        self.normal = V3::new(v[3], v[4], v[5]);
        true
    }

    /// A square spanning the domain.
    fn polygons(&self, lo: &V3, hi: &V3) -> Vec<Vec<V3>> {
        let centre = (lo + hi) * 0.5;
        let half = (hi - lo).norm() * 0.5;
        let n = self.normal;
        let a = if n[0].abs() < 0.9 { V3::x() } else { V3::y() };
        let u = n.cross(&a).normalize();
        let v = n.cross(&u);
        let c = centre - n * (centre - self.point).dot(&n);
        vec![vec![
            c + (u + v) * half,
            c + (v - u) * half,
            c - (u + v) * half,
            c + (u - v) * half,
        ]]
    }
}
