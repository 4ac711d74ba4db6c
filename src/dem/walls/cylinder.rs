//! A finite axis-aligned cylinder, particles inside or outside it. With rho the distance of
//! the sphere centre from the axis and R the cylinder radius:
//!   inside:  dn = r - (R - rho), normal towards the axis;
//!   outside: dn = r - (rho - R), normal away from the axis;
//! only where the centre's axial coordinate lies in [min, max] (end caps are separate planes).

use super::{WallCommon, WallContact, WallShape, WallShapeSpec, V3};
use crate::dem::spec::{positive, Axis, Vec3};
use anyhow::{bail, Result};
use serde::Deserialize;

#[derive(Debug, Clone)]
pub struct Cylinder {
    /// Axis index (0 x, 1 y, 2 z).
    pub axis: usize,
    /// Centre coordinates on the two other axes, in increasing axis order.
    pub centre: [f64; 2],
    pub radius: f64,
    pub min: f64,
    pub max: f64,
    pub inside: bool,
}

/// Which side of a cylinder wall the particles are on.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum CylinderSide {
    Inside,
    Outside,
}

/// `{"type": "cylinder", ...}`: a finite axis-aligned cylinder; particles on the `side` given.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSpec {
    pub axis: Axis,
    pub centre: [f64; 2],
    pub radius: f64,
    pub min: f64,
    pub max: f64,
    pub side: CylinderSide,
    pub material: String,
    #[serde(default)]
    pub velocity: Option<Vec3>,
    /// Spin of the surface about the axis [rad/s] (a rotating drum).
    #[serde(default)]
    pub angular_velocity: Option<f64>,
    #[serde(default)]
    pub name: Option<String>,
}

impl WallShapeSpec for CylinderSpec {
    type Shape = Cylinder;
    fn common(&self) -> WallCommon<'_> {
        WallCommon {
            material: &self.material,
            velocity: self.velocity,
            angular_velocity: self.angular_velocity,
            name: self.name.as_deref(),
        }
    }
    fn validate(&self, path: &str) -> Result<()> {
        positive(&format!("{path}.radius"), self.radius)?;
        if !(self.max > self.min) {
            bail!(
                "at `{path}.max`: {}: expected a value above min = {}",
                self.max,
                self.min
            );
        }
        Ok(())
    }
    fn build(&self) -> Cylinder {
        Cylinder {
            axis: self.axis.index(),
            centre: self.centre,
            radius: self.radius,
            min: self.min,
            max: self.max,
            inside: self.side == CylinderSide::Inside,
        }
    }
}

impl Cylinder {
    #[inline(always)]
    fn others(&self) -> (usize, usize) {
        match self.axis {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        }
    }

    /// A point on the axis (at `min`).
    pub fn axis_point(&self) -> V3 {
        let (u, v) = self.others();
        let mut p = V3::zeros();
        p[self.axis] = self.min;
        p[u] = self.centre[0];
        p[v] = self.centre[1];
        p
    }
}

impl WallShape for Cylinder {
    #[inline(always)]
    fn contact(&self, x: &V3, r: f64) -> Option<WallContact> {
        let a = x[self.axis];
        if a < self.min || a > self.max {
            return None;
        }
        let (u, v) = self.others();
        let du = x[u] - self.centre[0];
        let dv = x[v] - self.centre[1];
        let rho = (du * du + dv * dv).sqrt();
        let overlap = if self.inside {
            r - (self.radius - rho)
        } else {
            r - (rho - self.radius)
        };
        if overlap <= 0.0 || rho == 0.0 {
            return None;
        }
        // radial unit vector
        let mut e = V3::zeros();
        e[u] = du / rho;
        e[v] = dv / rho;
        let n = if self.inside { -e } else { e };
        // a sphere that went through the wall to the other side has no contact
        if overlap > 2.0 * r {
            return None;
        }
        Some(WallContact { n, overlap })
    }

    fn origin(&self) -> V3 {
        self.axis_point()
    }

    fn spin_axis(&self) -> V3 {
        let mut e = V3::zeros();
        e[self.axis] = 1.0;
        e
    }

    fn translate(&mut self, d: &V3) {
        let (u, v) = self.others();
        self.centre[0] += d[u];
        self.centre[1] += d[v];
        self.min += d[self.axis];
        self.max += d[self.axis];
    }

    fn state(&self) -> Vec<f64> {
        vec![self.centre[0], self.centre[1], self.min, self.max]
    }

    fn set_state(&mut self, v: &[f64]) -> bool {
        if v.len() != 4 {
            return false;
        }
        self.centre = [v[0], v[1]];
        self.min = v[2];
        self.max = v[3];
        true
    }

    /// A 48-sided prism.
    fn polygons(&self, _lo: &V3, _hi: &V3) -> Vec<Vec<V3>> {
        let p0 = self.axis_point();
        let e = self.spin_axis();
        let (iu, iv) = self.others();
        let seg = 48;
        let rad = |a: f64| {
            let mut r = V3::zeros();
            r[iu] = self.radius * a.cos();
            r[iv] = self.radius * a.sin();
            r
        };
        let h = e * (self.max - self.min);
        (0..seg)
            .map(|k| {
                let a0 = 2.0 * std::f64::consts::PI * k as f64 / seg as f64;
                let a1 = 2.0 * std::f64::consts::PI * (k + 1) as f64 / seg as f64;
                vec![
                    p0 + rad(a0),
                    p0 + rad(a1),
                    p0 + rad(a1) + h,
                    p0 + rad(a0) + h,
                ]
            })
            .collect()
    }
}
