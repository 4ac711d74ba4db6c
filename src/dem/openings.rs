//! Named openings: planar faces (a rectangle or a disc) a particle leaves the run through.
//!
//! `openings: [{"name": "skirt", "face": {"type": "rectangle", "centre": [..], "normal": [..],
//! "sizes": [a, b]}}]` (the face is a stream's `face`, `insertion/stream.rs`: `edges` instead of
//! `normal` and `sizes`, or `{"type": "disc", "centre", "normal", "radius"}`).
//!
//! A particle whose centre crosses an opening's face, either way, between two checks is removed
//! and counted on that opening. With c the face's centre, n its unit normal and u, v its
//! in-plane axes, the path from x0 to x1 crosses when
//!
//! ```text
//! s0 = (x0 - c) . n,  s1 = (x1 - c) . n,  (s0 > 0) != (s1 > 0)
//! q  = x0 + (x1 - x0) s0 / (s0 - s1)                      (where the path meets the plane)
//! rectangle: |(q - c) . u| <= a/2 and |(q - c) . v| <= b/2;  disc: |q - c| <= R
//! ```
//!
//! Checks: dust (templates with `pair_contacts: false`) at every step, along the straight
//! path of that step (the drift is straight: exact); every other particle at every neighbour
//! build, along the straight line from its position at the last build (a path at most half
//! the skin long, so its straightness is what the neighbour list assumes already). Openings
//! are tested in their input order (the first crossed counts); the open faces of the domain
//! stay the fallback ("left through x-max"): a particle that leaves the box through an opening
//! lying on a domain face counts on the opening.
//!
//! May import: the rest of `dem`.

use crate::dem::insertion::stream::{Face, FaceGeom};
use crate::dem::particles::V3;
use anyhow::{bail, Result};
use serde::Deserialize;

/// An opening as the input names it (`openings[i]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OpeningSpec {
    pub name: String,
    pub face: Face,
}

/// An opening's name and face.
#[derive(Debug, Clone)]
pub struct Opening {
    pub name: String,
    pub geom: FaceGeom,
}

/// Checks the openings (`openings`): names non-empty, unique and not a domain face's name;
/// faces valid and inside the domain (within 1e-9 of its size: an opening may lie on a face).
pub fn validate(specs: &[OpeningSpec], min: [f64; 3], max: [f64; 3]) -> Result<Vec<Opening>> {
    let mut out: Vec<Opening> = Vec::with_capacity(specs.len());
    for (i, s) in specs.iter().enumerate() {
        let p = format!("openings[{i}]");
        if s.name.trim().is_empty() {
            bail!("at `{p}.name`: \"{}\": expected a non-empty name", s.name);
        }
        if crate::dem::guards::FACES.contains(&s.name.as_str()) {
            bail!(
                "at `{p}.name`: \"{}\": expected a name other than a domain face's ({}): those count what leaves through the open faces",
                s.name,
                crate::dem::guards::FACES.join(", ")
            );
        }
        if let Some(k) = out.iter().position(|o| o.name == s.name) {
            bail!(
                "at `{p}.name`: \"{}\": expected a unique name (openings[{k}] has it)",
                s.name
            );
        }
        let geom = FaceGeom::of(&s.face, &format!("{p}.face"))?;
        for q in geom.outline() {
            for k in 0..3 {
                let tol = 1e-9 * (max[k] - min[k]).abs();
                if q[k] < min[k] - tol || q[k] > max[k] + tol {
                    bail!(
                        "at `{p}.face`: reaches {:?}: expected a face inside the domain [{:?}, {:?}]",
                        [q[0], q[1], q[2]],
                        min,
                        max
                    );
                }
            }
        }
        out.push(Opening {
            name: s.name.clone(),
            geom,
        });
    }
    Ok(out)
}

impl Opening {
    /// Whether the straight path x0 -> x1 crosses the face (module doc).
    #[inline]
    pub fn crossed(&self, x0: &V3, x1: &V3) -> bool {
        let g = &self.geom;
        let s0 = (x0 - g.centre).dot(&g.n);
        let s1 = (x1 - g.centre).dot(&g.n);
        if (s0 > 0.0) == (s1 > 0.0) {
            return false;
        }
        let q = x0 + (x1 - x0) * (s0 / (s0 - s1)) - g.centre;
        g.contains(q.dot(&g.u), q.dot(&g.v))
    }
}

/// The run's openings, what left through each (the particles that are not dust: the dust is
/// counted in `dust.rs`'s account) and the dust's positions at its last check.
#[derive(Debug, Clone, Default)]
pub struct Openings {
    pub list: Vec<Opening>,
    /// Particles other than dust removed through each opening, and their mass [kg].
    pub left: Vec<u64>,
    pub left_mass: Vec<f64>,
    /// Per particle (current order): the position at its last check (dust: the last step).
    pub prev: Vec<V3>,
}

impl Openings {
    pub fn new(list: Vec<Opening>) -> Openings {
        let n = list.len();
        Openings {
            list,
            left: vec![0; n],
            left_mass: vec![0.0; n],
            prev: Vec::new(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// The first opening (input order) the path x0 -> x1 crosses.
    #[inline]
    pub fn first_crossed(&self, x0: &V3, x1: &V3) -> Option<usize> {
        self.list.iter().position(|o| o.crossed(x0, x1))
    }

    /// `check`'s lines: one per opening.
    pub fn report(&self) -> Vec<String> {
        self.list
            .iter()
            .map(|o| {
                let g = &o.geom;
                let shape = if let Some(p) = &g.poly {
                    format!("STL face of {} triangles", p.tris.len())
                } else if g.disc {
                    format!("disc of radius {:.4e} m", g.half[0])
                } else {
                    format!(
                        "rectangle {:.4e} x {:.4e} m",
                        2.0 * g.half[0],
                        2.0 * g.half[1]
                    )
                };
                format!(
                    "opening \"{}\": {shape} at ({:.4}, {:.4}, {:.4}) m, normal ({:.3}, {:.3}, {:.3}), area {:.4e} m^2: particles whose centre crosses it leave the run, counted on it",
                    o.name,
                    g.centre[0],
                    g.centre[1],
                    g.centre[2],
                    g.n[0],
                    g.n[1],
                    g.n[2],
                    g.area()
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn opening(face: serde_json::Value) -> Opening {
        let s: OpeningSpec =
            serde_json::from_value(serde_json::json!({"name": "o", "face": face})).unwrap();
        validate(&[s], [-1.0; 3], [1.0; 3]).unwrap().remove(0)
    }

    /// A path through a rectangle's inside crosses it, either way; one beside it, one that
    /// stops short and one along the plane do not; a disc's rim bounds it.
    #[test]
    fn crossing_rectangle_and_disc() {
        let r = opening(
            serde_json::json!({"type": "rectangle", "centre": [0.0, 0.0, 0.5],
            "normal": [0.0, 0.0, 1.0], "sizes": [0.2, 0.4]}),
        );
        let p = |x: f64, y: f64, z: f64| V3::new(x, y, z);
        assert!(r.crossed(&p(0.05, 0.15, 0.49), &p(0.05, 0.15, 0.51)));
        assert!(r.crossed(&p(0.05, 0.15, 0.51), &p(0.05, 0.15, 0.49)));
        assert!(!r.crossed(&p(0.15, 0.0, 0.49), &p(0.15, 0.0, 0.51)));
        assert!(!r.crossed(&p(0.0, 0.0, 0.40), &p(0.0, 0.0, 0.49)));
        assert!(!r.crossed(&p(0.0, 0.0, 0.45), &p(0.05, 0.0, 0.45)));
        // a slanted path: meets the plane at x = 0.09 (inside), then at x = 0.11 (outside)
        assert!(r.crossed(&p(0.08, 0.0, 0.49), &p(0.10, 0.0, 0.51)));
        assert!(!r.crossed(&p(0.10, 0.0, 0.49), &p(0.12, 0.0, 0.51)));
        let d = opening(
            serde_json::json!({"type": "disc", "centre": [0.0, 0.0, 0.0],
            "normal": [1.0, 0.0, 0.0], "radius": 0.1}),
        );
        assert!(d.crossed(&p(-0.01, 0.07, 0.07), &p(0.01, 0.07, 0.07)));
        assert!(!d.crossed(&p(-0.01, 0.08, 0.07), &p(0.01, 0.08, 0.07)));
    }

    /// Errors name the field, the value and what was expected.
    #[test]
    fn bad_openings_are_refused_by_field() {
        let f = serde_json::json!({"type": "disc", "centre": [0.0, 0.0, 0.0], "normal": [1.0, 0.0, 0.0], "radius": 0.1});
        let spec = |name: &str, face: &serde_json::Value| -> OpeningSpec {
            serde_json::from_value(serde_json::json!({"name": name, "face": face})).unwrap()
        };
        let e = validate(&[spec("a", &f), spec("a", &f)], [-1.0; 3], [1.0; 3]).unwrap_err();
        assert!(
            e.to_string()
                .contains("at `openings[1].name`: \"a\": expected a unique name"),
            "{e}"
        );
        let e = validate(&[spec("x-max", &f)], [-1.0; 3], [1.0; 3]).unwrap_err();
        assert!(e.to_string().contains("at `openings[0].name`"), "{e}");
        let big = serde_json::json!({"type": "disc", "centre": [0.0, 0.0, 0.0], "normal": [1.0, 0.0, 0.0], "radius": 2.0});
        let e = validate(&[spec("b", &big)], [-1.0; 3], [1.0; 3]).unwrap_err();
        assert!(
            e.to_string().contains("at `openings[0].face`: reaches"),
            "{e}"
        );
        let zero = serde_json::json!({"type": "disc", "centre": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 0.0], "radius": 0.1});
        let e = validate(&[spec("c", &zero)], [-1.0; 3], [1.0; 3]).unwrap_err();
        assert!(
            e.to_string().contains("at `openings[0].face.normal`"),
            "{e}"
        );
    }
}
