//! Per-particle (cell, weight) lists, the one map from particles to cells that voidage builds
//! and that interpolation (forces) and averaging use, so a particle's volume, the fluid it sees
//! and its force reaction go to the same cells with the same weights:
//!
//! ```text
//! particle i -> { (c_ij, w_ij) },  sum_j w_ij = 1   (no entries: centre outside the mesh)
//! ```
//! May import nothing from the rest of `coupling`.

use anyhow::{bail, ensure, Result};

/// Largest deviation of a particle's weight sum from 1 that is accepted.
pub const WEIGHT_SUM_TOLERANCE: f64 = 1e-9;

/// Per-particle (cell, weight) lists as CSR: particle i's entries are
/// `offsets[i]..offsets[i+1]` of `cells` and `weights`; its weights sum to 1 (none if its centre
/// is outside the mesh). Cells are global cell indices (see the mesh's numbering contract).
#[derive(Debug, Clone, Copy)]
pub struct CellWeights<'a> {
    /// Start of each particle's entries, len n_particles + 1.
    pub offsets: &'a [usize],
    /// Cell of each entry.
    pub cells: &'a [u32],
    /// Fraction of the particle's volume in that cell.
    pub weights: &'a [f64],
}

impl<'a> CellWeights<'a> {
    /// The (cells, weights) of particle `i`.
    #[inline]
    pub fn of(&self, i: usize) -> (&'a [u32], &'a [f64]) {
        let r = self.offsets[i]..self.offsets[i + 1];
        (&self.cells[r.clone()], &self.weights[r])
    }

    /// Number of particles described.
    pub fn n_particles(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Adds sum_j w_ij v_i to `out[c_ij]` for every particle i, in particle order
    /// (deterministic; the total added equals sum_i v_i up to rounding for mapped particles).
    pub fn scatter<T>(&self, values: &[T], out: &mut [T])
    where
        T: Copy + std::ops::AddAssign + std::ops::Mul<f64, Output = T>,
    {
        assert_eq!(
            values.len(),
            self.n_particles(),
            "scatter: one value per particle"
        );
        for (i, &v) in values.iter().enumerate() {
            let (cs, ws) = self.of(i);
            for (&c, &w) in cs.iter().zip(ws) {
                out[c as usize] += v * w;
            }
        }
    }

    /// Checks the CSR shape against the particle count in O(1): offsets' length and ends, one
    /// weight per cell entry. For a map `check` has already passed (an entry's cell out of
    /// range then still panics at its use rather than corrupting memory).
    pub fn check_shape(&self, n_particles: usize) -> Result<()> {
        ensure!(
            self.offsets.len() == n_particles + 1,
            "cell weights: offsets has {} entries, expected n_particles + 1 = {}",
            self.offsets.len(),
            n_particles + 1
        );
        ensure!(
            self.offsets[0] == 0
                && self.cells.len() == self.weights.len()
                && self.offsets[n_particles] == self.cells.len(),
            "cell weights: offsets[0] = {}, offsets[{n_particles}] = {}, {} cells, {} weights: \
             expected 0 and offsets[{n_particles}] = cells = weights",
            self.offsets[0],
            self.offsets[n_particles],
            self.cells.len(),
            self.weights.len()
        );
        Ok(())
    }

    /// Checks the CSR structure against the particle and cell counts.
    pub fn check(&self, n_particles: usize, n_cells: usize) -> Result<()> {
        self.check_shape(n_particles)?;
        for p in 0..n_particles {
            let (a, b) = (self.offsets[p], self.offsets[p + 1]);
            ensure!(
                a <= b,
                "cell weights: offsets[{p}] = {a} > offsets[{}] = {b}, expected non-decreasing",
                p + 1
            );
            if a == b {
                // a particle outside the mesh has no entries
                continue;
            }
            let mut sum = 0.0;
            for k in a..b {
                let (c, w) = (self.cells[k], self.weights[k]);
                ensure!(
                    (c as usize) < n_cells,
                    "cell weights: particle {p} entry {k} cell {c}: the mesh has {n_cells} cells"
                );
                ensure!(
                    w.is_finite() && w >= 0.0,
                    "cell weights: particle {p} entry {k} weight {w}: expected >= 0"
                );
                sum += w;
            }
            if (sum - 1.0).abs() > WEIGHT_SUM_TOLERANCE {
                bail!(
                    "cell weights: particle {p} weights sum to {sum}, expected 1 within \
                     {WEIGHT_SUM_TOLERANCE:e}"
                );
            }
        }
        Ok(())
    }
}
