//! Stream insertion (`{"type": "stream"}`, what LIGGGHTS users know as insert/stream):
//! particles enter through a planar face, a rectangle, a disc or a named set of coplanar STL
//! triangles, at a mass or number rate over a time window, with a given velocity and an
//! optional spread.
//!
//! Scheme. The window [t0, t1] is cut into insertion intervals of length T (`interval`, by
//! default the time the stream takes to travel one largest diameter across the face,
//! T = 2 r_max / |v . n|, rounded to a whole number of steps dt, at least one). Interval k,
//! [t_k, t_k + T] with t_k = t0 + k T (the last one ends at t1), is inserted at t_k:
//!
//! ```text
//! D_k = R (min(t_k + T, t1) - t_k) + c_k          what is due (particles or kg)
//! number rate: n_k = floor(D_k),   c_{k+1} = D_k - n_k         (0 <= c < 1)
//! mass rate:   draw particles while  A_k < D_k,  c_{k+1} = D_k - A_k  (-m_max < c <= 0)
//! ```
//!
//! A_k the count or mass drawn in interval k. The carried remainder c makes the total over the
//! window R (t1 - t0) to within one particle (number: exactly floor(R (t1 - t0)); mass: within
//! one particle's mass), whatever T and dt.
//!
//! Each particle, of radius r drawn from the template, gets the velocity
//!
//! ```text
//! v_p = s |v| d,   s uniform in [1 - spread, 1 + spread],
//! d uniform in solid angle within `cone_angle` of v/|v|   (cos of the angle uniform)
//! ```
//!
//! and the position  x = q - v_p tau,  q uniform on the face shrunk by r (a rectangle's edges
//! moved in by r, a disc's radius less r, an STL face's points within r of its outer edges
//! redrawn: no particle reaches past the face's rim, e.g. into a chute's side walls), tau uniform in [0, T]: the particle is behind the face along its
//! velocity, where it would have been had it crossed the face tau after t_k (upstream slab of
//! thickness |v_p . n| T). Moving at its velocity, each interval's particles cross the face
//! during that interval, so the stream arrives continuously (gravity acts from insertion on).
//! A position that overlaps a particle present (earlier intervals included) or touches a wall
//! is redrawn, up to TRIES times; then the particle is not inserted: it is counted (`missed`,
//! its mass in `missed_mass`) and still counts in A_k, so a blocked face does not make up for
//! lost particles in a burst later. The first miss warns, naming the insertion; the progress
//! line and the end summary show the count.

use super::{grid_with_existing, touches_wall, Inserter, Region, Seams, Template};
use crate::dem::neighbours::Domain;
use crate::dem::particles::{Particles, V3};
use crate::dem::rng::Rng;
use crate::dem::spec::Vec3;
use crate::dem::walls::Wall;
use anyhow::{bail, Result};
use serde::Deserialize;

/// Positions tried per particle before it counts as not inserted.
const TRIES: usize = 40;

/// The planar face a stream enters through.
#[derive(Debug, Clone, Deserialize)]
#[serde(remote = "Self", rename_all = "camelCase", deny_unknown_fields)]
pub enum Face {
    /// A rectangle: `centre` and either its two perpendicular full `edges`, or a `normal` and
    /// `sizes` [a, b] along u and v = n x u, u the first coordinate axis least aligned with n,
    /// projected into the face.
    Rectangle {
        centre: Vec3,
        #[serde(default)]
        edges: Option<[Vec3; 2]>,
        #[serde(default)]
        normal: Option<Vec3>,
        #[serde(default)]
        sizes: Option<[f64; 2]>,
    },
    /// A disc: `centre`, `normal`, `radius` [m].
    Disc {
        centre: Vec3,
        normal: Vec3,
        radius: f64,
    },
    /// Coplanar triangles of an STL file relative to the case folder: the whole file, or the
    /// ASCII `solid` of that name; placed as a mesh wall is (`scale`, then `rotate`, then
    /// `translate`). The face need not be convex or connected (an L-shaped chute inlet).
    Stl {
        file: String,
        #[serde(default)]
        solid: Option<String>,
        #[serde(default = "one")]
        scale: f64,
        #[serde(default)]
        rotate: Option<crate::dem::walls::mesh_wall::RotateSpec>,
        #[serde(default)]
        translate: Option<Vec3>,
        /// The placed triangles, read by [`Face::resolve`] when the case is loaded.
        #[serde(skip)]
        triangles: Vec<[V3; 3]>,
    },
}

fn one() -> f64 {
    1.0
}

impl Face {
    /// Reads an STL face's triangles (file relative to `case_dir`, the named solid, placed);
    /// other faces need nothing. Errors name the field at `path`, the file and the solid.
    pub fn resolve(&mut self, case_dir: &std::path::Path, path: &str) -> Result<()> {
        let Face::Stl {
            file,
            solid,
            scale,
            rotate,
            translate,
            triangles,
        } = self
        else {
            return Ok(());
        };
        let full = case_dir.join(&*file);
        let mut soup = crate::io::stl::read_soup(&full)
            .map_err(|e| anyhow::anyhow!("at `{path}.file`: {e:#}"))?;
        crate::dem::walls::mesh_wall::placement(*scale, *rotate, *translate)
            .apply(&mut soup)
            .map_err(|e| anyhow::anyhow!("at `{path}`: {}: placement: {e}", full.display()))?;
        let picked: Vec<[V3; 3]> = match solid {
            None => soup.triangles.clone(),
            Some(name) => {
                let Some(k) = soup.region_names.iter().position(|n| n == name) else {
                    bail!(
                        "at `{path}.solid`: \"{name}\": {} has no solid of that name (it has: {})",
                        full.display(),
                        soup.region_names
                            .iter()
                            .map(|n| format!("\"{n}\""))
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                };
                soup.triangles
                    .iter()
                    .zip(&soup.region)
                    .filter(|(_, &g)| g as usize == k)
                    .map(|(t, _)| *t)
                    .collect()
            }
        };
        if picked.is_empty() {
            bail!(
                "at `{path}`: {}: no triangles to make a face of",
                full.display()
            );
        }
        *triangles = picked;
        Ok(())
    }
}

crate::internally_tagged!(Face, "type");

/// A stream insertion command.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StreamSpec {
    pub template: String,
    pub face: Face,
    #[serde(default)]
    pub particles_per_second: Option<f64>,
    #[serde(default)]
    pub kg_per_second: Option<f64>,
    pub start: f64,
    pub end: f64,
    /// The stream's velocity [m/s]; it must cross the face.
    pub velocity: Vec3,
    /// Relative speed spread: speeds uniform in |v| [1 - s, 1 + s].
    #[serde(default)]
    pub speed_spread: f64,
    /// Half angle [degrees] of the cone of directions around `velocity`.
    #[serde(default)]
    pub cone_angle: f64,
    /// The insertion interval T [s] (default: one largest diameter of travel across the face).
    #[serde(default)]
    pub interval: Option<f64>,
    #[serde(default = "super::default_seed")]
    pub seed: u64,
}

/// A face as a centre, its unit normal and in-plane axes, and its shape.
#[derive(Debug, Clone)]
pub struct FaceGeom {
    pub centre: V3,
    pub n: V3,
    pub u: V3,
    pub v: V3,
    /// Half sizes along u and v (a rectangle), or the radius (a disc: `disc` true); an STL
    /// face's extent about its centre.
    pub half: [f64; 2],
    pub disc: bool,
    /// An STL face's triangles in (u, v) about the centre.
    pub poly: Option<Poly>,
}

/// Coplanar triangles in face coordinates (u, v): the triangles, their cumulative areas for
/// sampling, and the outer edges (edges of one triangle only) for the distance to the rim.
#[derive(Debug, Clone)]
pub struct Poly {
    pub tris: Vec<[[f64; 2]; 3]>,
    pub cdf: Vec<f64>,
    pub rim: Vec<[[f64; 2]; 2]>,
}

impl Poly {
    fn area(&self) -> f64 {
        *self.cdf.last().unwrap_or(&0.0)
    }

    /// Whether (a, b) lies on one of the triangles (edges included).
    fn contains(&self, a: f64, b: f64) -> bool {
        self.tris.iter().any(|t| {
            let s =
                |p: [f64; 2], q: [f64; 2]| (q[0] - p[0]) * (b - p[1]) - (q[1] - p[1]) * (a - p[0]);
            let (d0, d1, d2) = (s(t[0], t[1]), s(t[1], t[2]), s(t[2], t[0]));
            (d0 >= 0.0 && d1 >= 0.0 && d2 >= 0.0) || (d0 <= 0.0 && d1 <= 0.0 && d2 <= 0.0)
        })
    }

    /// Distance from (a, b) to the nearest outer edge.
    fn rim_distance(&self, a: f64, b: f64) -> f64 {
        self.rim
            .iter()
            .map(|[p, q]| {
                let (ex, ey) = (q[0] - p[0], q[1] - p[1]);
                let l2 = ex * ex + ey * ey;
                let t = if l2 > 0.0 {
                    (((a - p[0]) * ex + (b - p[1]) * ey) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (dx, dy) = (a - p[0] - t * ex, b - p[1] - t * ey);
                (dx * dx + dy * dy).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The largest rim distance over each triangle's centroid and incentre (a lower bound of
    /// the face's inscribed radius: whether a sphere fits is judged on the safe side).
    fn room(&self) -> f64 {
        self.tris
            .iter()
            .flat_map(|t| {
                let l = |i: usize, j: usize| {
                    ((t[i][0] - t[j][0]).powi(2) + (t[i][1] - t[j][1]).powi(2)).sqrt()
                };
                let (la, lb, lc) = (l(1, 2), l(2, 0), l(0, 1));
                let w = (la + lb + lc).max(f64::MIN_POSITIVE);
                let inc = [
                    (la * t[0][0] + lb * t[1][0] + lc * t[2][0]) / w,
                    (la * t[0][1] + lb * t[1][1] + lc * t[2][1]) / w,
                ];
                let cen = [
                    (t[0][0] + t[1][0] + t[2][0]) / 3.0,
                    (t[0][1] + t[1][1] + t[2][1]) / 3.0,
                ];
                [inc, cen]
            })
            .map(|p| self.rim_distance(p[0], p[1]))
            .fold(0.0, f64::max)
    }
}

/// The geometry of an STL face: common plane (within 1e-6 of its size), centre of area,
/// triangles in (u, v), outer edges.
fn stl_geom(tris: &[[V3; 3]], path: &str) -> Result<FaceGeom> {
    if tris.is_empty() {
        bail!("at `{path}`: the STL face's triangles were not read (the case folder is needed)");
    }
    // the area-weighted normal, each triangle's turned to the first one's side
    let cross = |t: &[V3; 3]| (t[1] - t[0]).cross(&(t[2] - t[0]));
    let first = cross(&tris[0]);
    let mut nsum = V3::zeros();
    let (mut area, mut centre) = (0.0, V3::zeros());
    for t in tris {
        let c = cross(t);
        nsum += if c.dot(&first) < 0.0 { -c } else { c };
        let a = 0.5 * c.norm();
        area += a;
        centre += (t[0] + t[1] + t[2]) * (a / 3.0);
    }
    let Some(n) = unit([nsum[0], nsum[1], nsum[2]]) else {
        bail!("at `{path}`: the STL face's triangles have no area: expected a planar face");
    };
    centre /= area;
    let size = tris
        .iter()
        .flatten()
        .map(|p| (p - centre).norm())
        .fold(0.0, f64::max);
    let off = tris
        .iter()
        .flatten()
        .map(|p| (p - centre).dot(&n).abs())
        .fold(0.0, f64::max);
    if !(off <= 1e-6 * size) {
        bail!(
            "at `{path}`: the STL face's corners lie up to {off:e} m off its plane (size {size:e} m): expected coplanar triangles (within 1e-6 of the size)"
        );
    }
    let u = in_plane_axis(&n);
    let v = n.cross(&u);
    let uv = |p: &V3| [(p - centre).dot(&u), (p - centre).dot(&v)];
    let tris_uv: Vec<[[f64; 2]; 3]> = tris
        .iter()
        .map(|t| [uv(&t[0]), uv(&t[1]), uv(&t[2])])
        .collect();
    let mut cdf = Vec::with_capacity(tris_uv.len());
    let mut acc = 0.0;
    for t in tris {
        acc += 0.5 * cross(t).norm();
        cdf.push(acc);
    }
    // outer edges: those of one triangle only (corners matched to 1e-9 of the size)
    let key = |p: &[f64; 2]| {
        let q = 1e-9 * size.max(f64::MIN_POSITIVE);
        ((p[0] / q).round() as i64, (p[1] / q).round() as i64)
    };
    let mut count: std::collections::HashMap<((i64, i64), (i64, i64)), (usize, [[f64; 2]; 2])> =
        std::collections::HashMap::new();
    for t in &tris_uv {
        for k in 0..3 {
            let (p, q) = (t[k], t[(k + 1) % 3]);
            let (kp, kq) = (key(&p), key(&q));
            let e = if kp <= kq { (kp, kq) } else { (kq, kp) };
            count.entry(e).or_insert((0, [p, q])).0 += 1;
        }
    }
    let mut rim: Vec<[[f64; 2]; 2]> = count
        .into_values()
        .filter(|(c, _)| *c == 1)
        .map(|(_, e)| e)
        .collect();
    rim.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let half = [0, 1].map(|k| {
        tris_uv
            .iter()
            .flatten()
            .map(|p| p[k].abs())
            .fold(0.0, f64::max)
    });
    Ok(FaceGeom {
        centre,
        n,
        u,
        v,
        half,
        disc: false,
        poly: Some(Poly {
            tris: tris_uv,
            cdf,
            rim,
        }),
    })
}

fn unit(a: Vec3) -> Option<V3> {
    let v = V3::from(a);
    let l = v.norm();
    (l > 0.0 && l.is_finite()).then(|| v / l)
}

impl FaceGeom {
    /// The geometry of a face; an error names the field at `path` (`insertion[0].face`).
    pub fn of(face: &Face, path: &str) -> Result<FaceGeom> {
        match face {
            Face::Rectangle {
                centre,
                edges,
                normal,
                sizes,
            } => match (edges, normal, sizes) {
                (Some([e1, e2]), None, None) => {
                    let (a, b) = (V3::from(*e1), V3::from(*e2));
                    let (la, lb) = (a.norm(), b.norm());
                    if !(la > 0.0 && lb > 0.0 && la.is_finite() && lb.is_finite()) {
                        bail!("at `{path}.edges`: {e1:?}, {e2:?}: expected two non-zero finite edge vectors");
                    }
                    if a.dot(&b).abs() > 1e-9 * la * lb {
                        bail!("at `{path}.edges`: {e1:?}, {e2:?}: expected perpendicular edges (a rectangle)");
                    }
                    let (u, v) = (a / la, b / lb);
                    Ok(FaceGeom {
                        centre: V3::from(*centre),
                        n: u.cross(&v),
                        u,
                        v,
                        half: [0.5 * la, 0.5 * lb],
                        disc: false,
                        poly: None,
                    })
                }
                (None, Some(nn), Some(s)) => {
                    let Some(n) = unit(*nn) else {
                        bail!("at `{path}.normal`: {nn:?}: expected a non-zero finite vector");
                    };
                    for (k, x) in s.iter().enumerate() {
                        crate::dem::spec::positive(&format!("{path}.sizes[{k}]"), *x)?;
                    }
                    let u = in_plane_axis(&n);
                    Ok(FaceGeom {
                        centre: V3::from(*centre),
                        n,
                        u,
                        v: n.cross(&u),
                        half: [0.5 * s[0], 0.5 * s[1]],
                        disc: false,
                        poly: None,
                    })
                }
                _ => bail!(
                    "at `{path}`: expected either `edges` or both `normal` and `sizes` for a rectangle"
                ),
            },
            Face::Disc {
                centre,
                normal,
                radius,
            } => {
                let Some(n) = unit(*normal) else {
                    bail!("at `{path}.normal`: {normal:?}: expected a non-zero finite vector");
                };
                crate::dem::spec::positive(&format!("{path}.radius"), *radius)?;
                let u = in_plane_axis(&n);
                Ok(FaceGeom {
                    centre: V3::from(*centre),
                    n,
                    u,
                    v: n.cross(&u),
                    half: [*radius, *radius],
                    disc: true,
                    poly: None,
                })
            }
            Face::Stl { triangles, .. } => stl_geom(triangles, path),
        }
    }

    /// Face area [m^2].
    pub fn area(&self) -> f64 {
        if let Some(p) = &self.poly {
            return p.area();
        }
        if self.disc {
            std::f64::consts::PI * self.half[0] * self.half[0]
        } else {
            4.0 * self.half[0] * self.half[1]
        }
    }

    /// Whether a particle of radius r fits on the face shrunk by r.
    pub fn fits(&self, r: f64) -> bool {
        match &self.poly {
            Some(p) => p.room() > r,
            None => self.half[0] > r && self.half[1] > r,
        }
    }

    /// Whether the point (a, b) of the face's plane, in (u, v) about the centre, is on the
    /// face (its rim included).
    #[inline]
    pub fn contains(&self, a: f64, b: f64) -> bool {
        match &self.poly {
            Some(p) => p.contains(a, b),
            None if self.disc => a * a + b * b <= self.half[0] * self.half[0],
            None => a.abs() <= self.half[0] && b.abs() <= self.half[1],
        }
    }

    /// A uniform point on the face shrunk by r (a rectangle's edges in by r, a disc's radius).
    fn sample(&self, r: f64, rng: &mut Rng) -> V3 {
        if let Some(p) = &self.poly {
            // a triangle by area, a point uniform in it; within r of the rim: drawn again
            // (`fits` made sure there is room, so this ends)
            loop {
                let x = rng.range(0.0, p.area());
                let k = p.cdf.partition_point(|&c| c < x).min(p.tris.len() - 1);
                let t = &p.tris[k];
                let (mut s1, mut s2) = (rng.uniform(), rng.uniform());
                if s1 + s2 > 1.0 {
                    (s1, s2) = (1.0 - s1, 1.0 - s2);
                }
                let a = t[0][0] + s1 * (t[1][0] - t[0][0]) + s2 * (t[2][0] - t[0][0]);
                let b = t[0][1] + s1 * (t[1][1] - t[0][1]) + s2 * (t[2][1] - t[0][1]);
                if p.rim_distance(a, b) >= r {
                    return self.centre + self.u * a + self.v * b;
                }
            }
        }
        let (a, b) = (self.half[0] - r, self.half[1] - r);
        if self.disc {
            loop {
                let x = rng.range(-a, a);
                let y = rng.range(-a, a);
                if x * x + y * y <= a * a {
                    return self.centre + self.u * x + self.v * y;
                }
            }
        }
        self.centre + self.u * rng.range(-a, a) + self.v * rng.range(-b, b)
    }

    /// Points spanning the face: a rectangle's corners, a disc's rim at 16 angles plus the
    /// axis-aligned extremes (its bounding box exactly).
    pub fn outline(&self) -> Vec<V3> {
        if let Some(p) = &self.poly {
            return p
                .rim
                .iter()
                .flatten()
                .map(|q| self.centre + self.u * q[0] + self.v * q[1])
                .collect();
        }
        if self.disc {
            let r = self.half[0];
            let mut pts: Vec<V3> = (0..16)
                .map(|k| {
                    let a = k as f64 * std::f64::consts::PI / 8.0;
                    self.centre + (self.u * a.cos() + self.v * a.sin()) * r
                })
                .collect();
            // the disc's axis-aligned extent: r sqrt(1 - n_k^2) about the centre
            for k in 0..3 {
                let e = r * (1.0 - self.n[k] * self.n[k]).max(0.0).sqrt();
                for s in [-1.0, 1.0] {
                    let mut p = self.centre;
                    p[k] += s * e;
                    pts.push(p);
                }
            }
            pts
        } else {
            let mut pts = Vec::with_capacity(4);
            for su in [-1.0, 1.0] {
                for sv in [-1.0, 1.0] {
                    pts.push(
                        self.centre + self.u * (su * self.half[0]) + self.v * (sv * self.half[1]),
                    );
                }
            }
            pts
        }
    }
}

impl StreamSpec {
    /// The rate as (per second, true for kg).
    fn rate(&self) -> (f64, bool) {
        match (self.particles_per_second, self.kg_per_second) {
            (Some(r), _) => (r, false),
            (_, Some(r)) => (r, true),
            _ => (0.0, false),
        }
    }

    /// The largest particle speed [m/s].
    pub fn max_speed(&self) -> f64 {
        V3::from(self.velocity).norm() * (1.0 + self.speed_spread)
    }

    /// The insertion interval [s] for time step dt (see the module doc), given the face.
    pub fn interval(&self, face: &FaceGeom, r_max: f64, dt: f64) -> f64 {
        let t = self.interval.unwrap_or_else(|| {
            let vn = V3::from(self.velocity).dot(&face.n).abs();
            2.0 * r_max / vn
        });
        (t / dt).round().max(1.0) * dt
    }

    /// The axis-aligned box of the face and the slab behind it (every centre lies inside).
    pub fn slab_bounds(&self, face: &FaceGeom, r_max: f64, dt: f64) -> (Vec3, Vec3) {
        let t = self.interval(face, r_max, dt);
        let vmax = self.max_speed();
        let vhat = V3::from(self.velocity) / V3::from(self.velocity).norm();
        let cone = self.cone_angle.to_radians();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for q in face.outline() {
            // the face's outline and its farthest upstream image (the largest speed along the
            // cone's axis), widened by the cone's reach sideways
            for p in [q, q - vhat * (vmax * t)] {
                for k in 0..3 {
                    let side = vmax * t * cone.sin();
                    lo[k] = lo[k].min(p[k] - side);
                    hi[k] = hi[k].max(p[k] + side);
                }
            }
        }
        (lo, hi)
    }

    /// The checks of `validate` (`path`: `insertion[i]`): rates, window inside the run, face
    /// inside the domain with room for the largest particle, velocity crossing the face,
    /// spreads in range, the slab behind the face inside the domain.
    #[allow(clippy::too_many_arguments)]
    pub fn validate(
        &self,
        path: &str,
        r_max: f64,
        dt: f64,
        end_time: f64,
        dom_min: Vec3,
        dom_max: Vec3,
    ) -> Result<()> {
        use crate::dem::spec::{non_negative, positive};
        match (self.particles_per_second, self.kg_per_second) {
            (Some(r), None) => positive(&format!("{path}.particles_per_second"), r)?,
            (None, Some(r)) => positive(&format!("{path}.kg_per_second"), r)?,
            _ => bail!(
                "at `{path}`: expected exactly one of `particles_per_second` or `kg_per_second`"
            ),
        }
        let (start, end) = (self.start, self.end);
        if !(end > start) || !(start >= 0.0) {
            bail!("at `{path}.end`: {end}: expected a time window with 0 <= start ({start}) < end");
        }
        if end > end_time * (1.0 + 1e-12) {
            bail!(
                "at `{path}.end`: {end} s: expected the window inside the run (end <= end_time = {end_time} s)"
            );
        }
        let fp = format!("{path}.face");
        let face = FaceGeom::of(&self.face, &fp)?;
        if !face.fits(r_max) {
            bail!(
                "at `{fp}`: half sizes {:e}, {:e} m: expected room for the largest particle (radius {r_max:e} m) on the face",
                face.half[0],
                face.half[1]
            );
        }
        let speed = V3::from(self.velocity).norm();
        if !(speed > 0.0 && speed.is_finite()) {
            bail!(
                "at `{path}.velocity`: {:?}: expected a non-zero finite velocity",
                self.velocity
            );
        }
        non_negative(&format!("{path}.cone_angle"), self.cone_angle)?;
        if self.cone_angle >= 90.0 {
            bail!(
                "at `{path}.cone_angle`: {} degrees: expected a half angle in [0, 90)",
                self.cone_angle
            );
        }
        if !(self.speed_spread >= 0.0 && self.speed_spread < 1.0) {
            bail!(
                "at `{path}.speed_spread`: {}: expected a relative spread in [0, 1)",
                self.speed_spread
            );
        }
        let out_of_plane = (V3::from(self.velocity).dot(&face.n).abs() / speed)
            .min(1.0)
            .asin()
            .to_degrees();
        if out_of_plane < 1.0 || out_of_plane <= self.cone_angle {
            bail!(
                "at `{path}.velocity`: {:?} is {out_of_plane:.3} degrees out of the face's plane (normal {:?}): \
                 expected a velocity crossing the face, at least 1 degree and more than `cone_angle` ({} degrees) out of its plane",
                self.velocity,
                [face.n[0], face.n[1], face.n[2]],
                self.cone_angle
            );
        }
        if let Some(t) = self.interval {
            positive(&format!("{path}.interval"), t)?;
        }
        let tol = 1e-9 * (0..3).map(|k| dom_max[k] - dom_min[k]).fold(0.0, f64::max);
        for q in face.outline() {
            if (0..3).any(|k| q[k] < dom_min[k] - tol || q[k] > dom_max[k] + tol) {
                bail!(
                    "at `{fp}`: reaches [{:.6e}, {:.6e}, {:.6e}] outside the domain {dom_min:?} .. {dom_max:?}: expected the face inside the domain",
                    q[0], q[1], q[2]
                );
            }
        }
        let (lo, hi) = self.slab_bounds(&face, r_max, dt);
        for k in 0..3 {
            if lo[k] < dom_min[k] - tol || hi[k] > dom_max[k] + tol {
                bail!(
                    "at `{path}`: the slab behind the face (one interval of travel, {:.3e} s) spans [{:.6e}, {:.6e}] along axis {k}, \
                     outside the domain [{}, {}]: expected the face that far inside the domain (particles start behind the face, upstream)",
                    self.interval(&face, r_max, dt),
                    lo[k], hi[k], dom_min[k], dom_max[k]
                );
            }
        }
        Ok(())
    }
}

/// A random direction within `cone` [rad] of the unit vector `a` (uniform in solid angle).
fn in_cone(a: &V3, cone: f64, rng: &mut Rng) -> V3 {
    if cone <= 0.0 {
        return *a;
    }
    let k = (0..3)
        .min_by(|&i, &j| a[i].abs().partial_cmp(&a[j].abs()).unwrap())
        .unwrap();
    let mut e = V3::zeros();
    e[k] = 1.0;
    let p = (e - a * a.dot(&e)).normalize();
    let q = a.cross(&p);
    let c = 1.0 - rng.uniform() * (1.0 - cone.cos());
    let s = (1.0 - c * c).max(0.0).sqrt();
    let phi = 2.0 * std::f64::consts::PI * rng.uniform();
    a * c + (p * phi.cos() + q * phi.sin()) * s
}

impl Inserter {
    /// A stream's intervals due by time t (see the module doc); returns the number inserted.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn stream_due(
        &mut self,
        s: &StreamSpec,
        index: usize,
        t: f64,
        dt: f64,
        parts: &mut Particles,
        tpl: &Template,
        walls: &[Wall],
        dom: &Domain,
    ) -> Result<usize> {
        if t + 0.5 * dt < self.next_time {
            return Ok(0);
        }
        let face = match self.face.take() {
            Some(f) => f,
            None => FaceGeom::of(&s.face, &format!("insertion[{index}].face"))?,
        };
        let r_max = tpl.max_radius();
        let period = s.interval(&face, r_max, dt);
        let (lo, hi) = s.slab_bounds(&face, r_max, dt);
        let region = Region::Box { min: lo, max: hi };
        let seams = Seams::of(&region, dom);
        let bounds = (lo, hi);
        let (mut grid, reach) = grid_with_existing(parts, &region, r_max, &seams);
        let (rate, by_mass) = s.rate();
        let vel = V3::from(s.velocity);
        let speed = vel.norm();
        let axis = vel / speed;
        let cone = s.cone_angle.to_radians();
        let mut placed = 0;
        // every interval whose start has come (one per step at most, as T >= dt)
        while self.next_time <= t + 0.5 * dt && self.next_time < s.end - 1e-12 * s.end.max(1.0) {
            let t_k = self.next_time;
            let t_next = (t_k + period).min(s.end);
            let due = rate * (t_next - t_k) + self.carry;
            let target = if by_mass { due } else { (due + 1e-9).floor() };
            let mut drawn = 0.0;
            while drawn < target - if by_mass { 0.0 } else { 0.5 } {
                let r = tpl.sample_radius(&mut self.rng);
                let mass = tpl.density * super::sphere_volume(r);
                drawn += if by_mass { mass } else { 1.0 };
                let mut ok = false;
                for _ in 0..TRIES {
                    let vp = in_cone(&axis, cone, &mut self.rng)
                        * (speed * (1.0 + s.speed_spread * (2.0 * self.rng.uniform() - 1.0)));
                    let q = face.sample(r, &mut self.rng);
                    let tau = self.rng.range(0.0, period);
                    let mut p = q - vp * tau;
                    if (0..3).any(|k| dom.periodic[k]) {
                        dom.wrap(&mut p);
                    }
                    if grid.overlaps(&p, r) || touches_wall(walls, &p, r) {
                        continue;
                    }
                    grid.insert_images(p, r, &seams, &bounds, reach);
                    parts.push(p, vp, r, tpl.density, tpl.material);
                    tpl.place(parts);
                    self.inserted += 1;
                    self.inserted_mass += *parts.mass.last().unwrap();
                    placed += 1;
                    ok = true;
                    break;
                }
                if !ok {
                    self.missed += 1;
                    self.missed_mass += mass;
                    if !self.warned {
                        self.warned = true;
                        eprintln!(
                            "warning: insertion[{index}] (stream) at t = {t:.4e} s: no room at the face for a particle of radius {r:e} m \
                             ({TRIES} positions tried); particles not inserted are counted (progress line, end summary)"
                        );
                    }
                }
            }
            self.carry = due - drawn;
            self.next_time = t_k + period;
        }
        if self.next_time >= s.end - 1e-12 * s.end.max(1.0) {
            self.done = true;
        }
        self.face = Some(face);
        Ok(placed)
    }
}

/// The particles the insertions could not place (no room) and their mass [kg], summed.
pub fn uninserted(ins: &[Inserter]) -> (u64, f64) {
    ins.iter()
        .fold((0, 0.0), |(n, m), i| (n + i.missed, m + i.missed_mass))
}

/// The end-of-run lines for the insertions that could not place every particle (none if all
/// did): each names the insertion.
pub fn uninserted_lines(ins: &[Inserter]) -> Vec<String> {
    ins.iter()
        .enumerate()
        .filter(|(_, i)| i.missed > 0)
        .map(|(k, i)| {
            format!(
                "warning: insertion[{k}] (stream): {} particles ({:.4e} kg) could not be inserted for lack of room at the face \
                 ({} inserted, {:.4e} kg): expected a lower rate, a larger face or a faster stream",
                i.missed, i.missed_mass, i.inserted, i.inserted_mass
            )
        })
        .collect()
}

/// A face's first in-plane axis: the first coordinate axis least aligned with the unit normal
/// n, projected into the face (normal z: x).
fn in_plane_axis(n: &V3) -> V3 {
    let k = (0..3)
        .min_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
        .unwrap();
    let mut e = V3::zeros();
    e[k] = 1.0;
    (e - n * n.dot(&e)).normalize()
}
