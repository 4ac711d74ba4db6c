//! Insertion regions (a box or a cylinder): their bounds and volume, the seams where a region
//! face lies on a periodic face of the domain, and sampling a sphere wholly inside.

use crate::dem::neighbours::Domain;
use crate::dem::particles::V3;
use crate::dem::rng::Rng;
use crate::dem::spec::{Axis, Vec3};
use serde::Deserialize;
use std::f64::consts::PI;

/// An insertion region.
#[derive(Debug, Clone, Deserialize)]
#[serde(remote = "Self", rename_all = "camelCase", deny_unknown_fields)]
pub enum Region {
    Box {
        min: Vec3,
        max: Vec3,
    },
    Cylinder {
        axis: Axis,
        centre: [f64; 2],
        radius: f64,
        min: f64,
        max: f64,
    },
}

/// Axis-aligned bounds of a region.
pub fn region_bounds(r: &Region) -> (Vec3, Vec3) {
    match r {
        Region::Box { min, max } => (*min, *max),
        Region::Cylinder {
            axis,
            centre,
            radius,
            min,
            max,
        } => {
            let a = axis.index();
            let (u, v) = axis.others();
            let mut lo = [0.0; 3];
            let mut hi = [0.0; 3];
            lo[a] = *min;
            hi[a] = *max;
            lo[u] = centre[0] - radius;
            hi[u] = centre[0] + radius;
            lo[v] = centre[1] - radius;
            hi[v] = centre[1] + radius;
            (lo, hi)
        }
    }
}

/// Volume of a region.
pub fn region_volume(r: &Region) -> f64 {
    match r {
        Region::Box { min, max } => (max[0] - min[0]) * (max[1] - min[1]) * (max[2] - min[2]),
        Region::Cylinder {
            radius, min, max, ..
        } => PI * radius * radius * (max - min),
    }
}

/// Where a region's faces lie on periodic faces of the domain (per axis: low face, high
/// face), so that spheres continue through them; and the domain, to wrap into.
#[derive(Debug, Clone, Copy)]
pub struct Seams {
    pub lo: [bool; 3],
    pub hi: [bool; 3],
    pub domain: Domain,
}

impl Seams {
    /// The seams of region `reg` in `dom` (a cylinder's only along its axis).
    pub fn of(reg: &Region, dom: &Domain) -> Seams {
        let (lo, hi) = region_bounds(reg);
        let along = |k: usize| match reg {
            Region::Box { .. } => true,
            Region::Cylinder { axis, .. } => axis.index() == k,
        };
        let tol = |k: usize| 1e-9 * (dom.max[k] - dom.min[k]);
        Seams {
            lo: std::array::from_fn(|k| {
                dom.periodic[k] && along(k) && lo[k] <= dom.min[k] + tol(k)
            }),
            hi: std::array::from_fn(|k| {
                dom.periodic[k] && along(k) && hi[k] >= dom.max[k] - tol(k)
            }),
            domain: *dom,
        }
    }

    /// The margins of a sphere of radius r from the region's low and high face along axis k.
    pub(super) fn margins(&self, k: usize, r: f64) -> (f64, f64) {
        (
            if self.lo[k] { 0.0 } else { r },
            if self.hi[k] { 0.0 } else { r },
        )
    }

    /// The shifts (multiples of the period) that bring x[k] into [a, b], along axis k, into
    /// `out`; returns how many (none: no image of x reaches the range).
    #[inline]
    pub(super) fn shifts(&self, k: usize, x: f64, a: f64, b: f64, out: &mut [f64; 3]) -> usize {
        let mut n = 0;
        if x >= a && x <= b {
            out[0] = 0.0;
            n = 1;
        }
        if self.domain.periodic[k] {
            let l = self.domain.max[k] - self.domain.min[k];
            for s in [l, -l] {
                let y = x + s;
                if y >= a && y <= b {
                    out[n] = s;
                    n += 1;
                }
            }
        }
        n
    }
}

/// A random point where a sphere of radius r lies wholly inside the region (or continues
/// through its seams); None if it cannot fit.
pub(super) fn sample_in_region(reg: &Region, r: f64, rng: &mut Rng, seams: &Seams) -> Option<V3> {
    let mut p = sample_unwrapped(reg, r, rng, seams)?;
    // (a region reaching beyond a periodic face; a point inside is left to the last bit)
    if (0..3).any(|k| {
        seams.domain.periodic[k] && !(p[k] >= seams.domain.min[k] && p[k] < seams.domain.max[k])
    }) {
        seams.domain.wrap(&mut p);
    }
    Some(p)
}

pub(super) fn sample_unwrapped(reg: &Region, r: f64, rng: &mut Rng, seams: &Seams) -> Option<V3> {
    match reg {
        Region::Box { min, max } => {
            let mut p = V3::zeros();
            for k in 0..3 {
                let (a, b) = seams.margins(k, r);
                if max[k] - min[k] < a + b {
                    return None;
                }
                p[k] = rng.range(min[k] + a, max[k] - b);
            }
            Some(p)
        }
        Region::Cylinder {
            axis,
            centre,
            radius,
            min,
            max,
        } => {
            let a = axis.index();
            let (ma, mb) = seams.margins(a, r);
            if radius < &r || max - min < ma + mb {
                return None;
            }
            let (u, v) = axis.others();
            let rr = radius - r;
            loop {
                let du = rng.range(-rr, rr);
                let dv = rng.range(-rr, rr);
                if du * du + dv * dv <= rr * rr {
                    let mut p = V3::zeros();
                    p[a] = rng.range(min + ma, max - mb);
                    p[u] = centre[0] + du;
                    p[v] = centre[1] + dv;
                    return Some(p);
                }
            }
        }
    }
}

pub(super) fn inside_region(reg: &Region, p: &V3, r: f64, seams: &Seams) -> bool {
    match reg {
        Region::Box { min, max } => (0..3).all(|k| {
            let (a, b) = seams.margins(k, r);
            p[k] - a >= min[k] - 1e-15 && p[k] + b <= max[k] + 1e-15
        }),
        Region::Cylinder {
            axis,
            centre,
            radius,
            min,
            max,
        } => {
            let a = axis.index();
            let (u, v) = axis.others();
            let du = p[u] - centre[0];
            let dv = p[v] - centre[1];
            let (ma, mb) = seams.margins(a, r);
            p[a] - ma >= *min && p[a] + mb <= *max && (du * du + dv * dv).sqrt() + r <= *radius
        }
    }
}

// `{"type": ...}` objects whose errors keep the path of the bad field
crate::internally_tagged!(Region, "type");
