//! What the models' input specs share: the JSON vector type, axis names, and the checks whose
//! messages every spec uses (`at `path`: value: expected ...`). Each model's spec lives beside
//! the model (contact/<law>.rs, walls/<shape>.rs, insertion.rs, materials.rs, neighbours.rs);
//! the case schema (the `case` module at the crate root) aggregates them.

use anyhow::{bail, Result};
use serde::Deserialize;

/// A vector as written in the input, `[x, y, z]`.
pub type Vec3 = [f64; 3];

/// A coordinate axis, `"x"`, `"y"` or `"z"`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The two other axes in increasing order: the coordinates of a cylinder's `centre`.
    pub fn others(self) -> (usize, usize) {
        match self {
            Axis::X => (1, 2),
            Axis::Y => (0, 2),
            Axis::Z => (0, 1),
        }
    }
}

/// `v` > 0 and finite.
pub fn positive(path: &str, v: f64) -> Result<()> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        bail!("at `{path}`: {v}: expected a positive number")
    }
}

/// `v` >= 0 and finite.
pub fn non_negative(path: &str, v: f64) -> Result<()> {
    if v >= 0.0 && v.is_finite() {
        Ok(())
    } else {
        bail!("at `{path}`: {v}: expected a number >= 0")
    }
}

/// A coefficient of restitution in (0, 1].
pub fn restitution(path: &str, e: f64) -> Result<()> {
    if e > 0.0 && e <= 1.0 {
        Ok(())
    } else {
        bail!("at `{path}`: {e}: expected a coefficient of restitution in (0, 1]")
    }
}

/// A registered model: its name in the input and its source file (relative to the crate),
/// whose module doc carries the model's equations.
#[derive(Debug, Clone, Copy)]
pub struct Registered {
    pub name: &'static str,
    pub file: &'static str,
}
