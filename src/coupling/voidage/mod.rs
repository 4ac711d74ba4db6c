//! Voidage (fluid volume fraction) from the particles: each particle's volume V_i is shared
//! among cells with weights w_ij (sum_j w_ij = 1), then per cell
//!
//!   Vp_c = sum_i sum_j [c_ij = c] w_ij V_i,   alpha_c = max(1 - Vp_c / V_c, alpha_min),
//!
//! and the volume removed by the floor, sum_c max(0, Vp_c - (1 - alpha_min) V_c), is reported.
//!
//! Models, chosen by name in the case (`{"model": "divided", "alpha_min": 0.1}`):
//! - [`VoidageModel::Centre`]: the whole particle in the cell of its centre;
//! - [`VoidageModel::Divided`]: the sphere cut into 29 sub-volumes of equal volume, each
//!   represented by one point, each point's share to the cell it lies in;
//! - [`VoidageModel::BigParticle`]: the sphere sampled by a cubic lattice of equal-volume points
//!   finer than the cells, for particles larger than cells;
//! - [`VoidageModel::Trilinear`]: the centre's cloud-in-cell weights among the 8 nearest cell
//!   centres, continuous in the particle's position (Cartesian meshes; `coupling::trilinear`);
//! - [`VoidageModel::Kernel`]: a tent of fixed physical width b around the centre, integrated
//!   over the cells, walls by mirror images (Cartesian meshes; `coupling::kernel_voidage`).
//!
//! The weights are kept per particle as flat CSR arrays ([`CellWeights`]), so that forces are
//! distributed onto the same cells with the same weights (sum_j w_ij F_i = F_i exactly up to
//! rounding). Sample points outside the fluid mesh give their share to the particle's other
//! points (weights renormalised over the points inside), so no volume is lost at walls; a particle
//! whose centre is outside is not mapped and its volume is reported as outside.
//!
//! Periodic cases ([`Voidage::set_periodic`], the DEM domain's periodic axes, whose faces the
//! fluid mesh's cyclic patches span): a sample point beyond a periodic face is located through
//! its image x -+ L (`divided`, `bigParticle`, on the general and the Cartesian path), and the
//! `trilinear` and `kernel` weights continue across the face into the cells at the other end,
//! so a particle straddling the face puts its volume on both sides (issue 11). Without periodic
//! axes nothing changes.

use crate::coupling::cartesian::{bin_samples, CartesianGrid};
use crate::coupling::locate::{FacePlane, Locator};
use crate::coupling::mesh::FluidMesh;
use crate::coupling::trilinear;
pub use crate::coupling::weights::CellWeights;
pub use crate::formulas::sphere_volume;
use anyhow::{bail, Result};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Deserialize;
use std::sync::Arc;

mod sample;
pub use sample::{divided_points, lattice_points};
use sample::{grid_weights, sample_weights};

/// The default floor on alpha (as CFDEM tutorials use for the centre model).
pub const DEFAULT_ALPHA_MIN: f64 = 0.1;
/// Default lattice resolution of `bigParticle`: sample points per particle diameter.
pub const DEFAULT_POINTS_PER_DIAMETER: usize = 8;

fn default_alpha_min() -> f64 {
    DEFAULT_ALPHA_MIN
}
fn default_points_per_diameter() -> usize {
    DEFAULT_POINTS_PER_DIAMETER
}

/// The voidage model as configured in the case, chosen by `"model"`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(remote = "Self", deny_unknown_fields)]
pub enum VoidageModel {
    /// `centre`: w = 1 for the cell containing the particle centre, so Vp_c = sum of V_i over
    /// the particles centred in c.
    #[serde(rename = "centre")]
    Centre {
        /// Floor on alpha.
        #[serde(default = "default_alpha_min")]
        alpha_min: f64,
    },
    /// `divided`: the sphere split into a centre ball and two shells of equal volume per point
    /// (1 + 8 + 20 = 29 sub-volumes of V_i/29, see [`divided_points`]); w_ij = (points of i in
    /// cell j) / (points of i inside the mesh).
    #[serde(rename = "divided")]
    Divided {
        /// Floor on alpha.
        #[serde(default = "default_alpha_min")]
        alpha_min: f64,
    },
    /// `bigParticle`: points of a cubic lattice of spacing d/n inside the sphere, each of equal
    /// volume V_i/N (see [`lattice_points`]); w_ij = (points in cell j)/(points inside the mesh).
    /// Choose n so that d/n is at most about half the cell size.
    #[serde(rename = "bigParticle")]
    BigParticle {
        /// Floor on alpha.
        #[serde(default = "default_alpha_min")]
        alpha_min: f64,
        /// Lattice points per particle diameter, n.
        #[serde(default = "default_points_per_diameter")]
        points_per_diameter: usize,
    },
    /// `trilinear`: cloud-in-cell weights of the particle's centre among the 8 nearest cell
    /// centres (see [`crate::coupling::trilinear`]), used alike for the voidage, the fluid at
    /// the particle and the force's reaction; Cartesian meshes only.
    #[serde(rename = "trilinear")]
    Trilinear {
        /// Floor on alpha.
        #[serde(default = "default_alpha_min")]
        alpha_min: f64,
    },
    /// `kernel`: a tent of half-width `bandwidth` [m] around the centre, integrated over the
    /// cells (see [`crate::coupling::kernel_voidage`]), used alike for the voidage, the fluid at
    /// the particle and the force's reaction; Cartesian meshes only.
    #[serde(rename = "kernel")]
    Kernel {
        /// Floor on alpha.
        #[serde(default = "default_alpha_min")]
        alpha_min: f64,
        /// The tent's half-width b [m] (its full width at half maximum).
        bandwidth: f64,
        /// The drag's voidage from the particles themselves by a tent of this half-width [m]
        /// (`coupling::particle_voidage`); absent: the gathered alpha_p.
        #[serde(default)]
        drag_bandwidth: Option<f64>,
    },
}

// `{"model": ...}` whose errors keep the path of the bad field
crate::internally_tagged!(VoidageModel, "model");

impl VoidageModel {
    /// The model's floor on alpha.
    pub fn alpha_min(&self) -> f64 {
        match self {
            VoidageModel::Centre { alpha_min }
            | VoidageModel::Divided { alpha_min }
            | VoidageModel::BigParticle { alpha_min, .. }
            | VoidageModel::Trilinear { alpha_min }
            | VoidageModel::Kernel { alpha_min, .. } => *alpha_min,
        }
    }

    /// The model's name as written in the case.
    pub fn name(&self) -> &'static str {
        match self {
            VoidageModel::Centre { .. } => "centre",
            VoidageModel::Divided { .. } => "divided",
            VoidageModel::BigParticle { .. } => "bigParticle",
            VoidageModel::Trilinear { .. } => "trilinear",
            VoidageModel::Kernel { .. } => "kernel",
        }
    }

    /// Whether the model's own weights give the particle its fluid (`trilinear`, `kernel`).
    pub fn gathers_with_weights(&self) -> bool {
        matches!(
            self,
            VoidageModel::Trilinear { .. } | VoidageModel::Kernel { .. }
        )
    }

    /// Checks the values: 0 < alpha_min < 1, 2 <= points_per_diameter <= 64, bandwidth > 0.
    pub fn validate(&self) -> Result<()> {
        let a = self.alpha_min();
        if !(a > 0.0 && a < 1.0) {
            bail!(
                "voidage model {}: alpha_min is {a}: expected a value between 0 and 1",
                self.name()
            );
        }
        if let VoidageModel::BigParticle {
            points_per_diameter: n,
            ..
        } = self
        {
            if !(2..=64).contains(n) {
                bail!("voidage model bigParticle: points_per_diameter is {n}: expected 2 to 64");
            }
        }
        if let VoidageModel::Kernel {
            bandwidth: b,
            drag_bandwidth,
            ..
        } = self
        {
            if !(b.is_finite() && *b > 0.0) {
                bail!("voidage model kernel: bandwidth is {b}: expected a length > 0 in metres");
            }
            if let Some(bd) = drag_bandwidth {
                if !(bd.is_finite() && *bd > 0.0) {
                    bail!(
                        "voidage model kernel: drag_bandwidth is {bd}: expected a length > 0 in \
                         metres (or the key absent)"
                    );
                }
            }
        }
        Ok(())
    }
}

/// Totals of one voidage evaluation.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct VoidageStats {
    /// Sum of the particles' volumes.
    pub particle_volume: f64,
    /// Sum over cells of the particle volume mapped to them.
    pub mapped_volume: f64,
    /// Volume of the particles whose centre is outside the fluid mesh (not mapped).
    pub outside_volume: f64,
    /// Particles whose centre is outside the fluid mesh.
    pub outside_particles: usize,
    /// Sample points outside the mesh (their share went to the particle's other points).
    pub outside_points: usize,
    /// Particle volume above (1 - alpha_min) V_c, summed over the clipped cells.
    pub clipped_volume: f64,
    /// Cells where alpha was raised to alpha_min.
    pub clipped_cells: usize,
}

impl std::fmt::Display for VoidageStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "particle volume {:.6e}, mapped {:.6e}, outside {:.3e} ({} particles, {} sample points), \
             clipped {:.3e} in {} cells",
            self.particle_volume,
            self.mapped_volume,
            self.outside_volume,
            self.outside_particles,
            self.outside_points,
            self.clipped_volume,
            self.clipped_cells
        )
    }
}

/// Particles per work chunk (each chunk fills its own reusable buffer in parallel).
const CHUNK: usize = 1024;

/// Entries of one chunk of particles, reused between calls.
#[derive(Debug, Default, Clone)]
struct ChunkBuf {
    counts: Vec<u32>,
    cells: Vec<u32>,
    weights: Vec<f64>,
    outside_points: usize,
    planes: Vec<FacePlane>,
    extra: Vec<FacePlane>,
    sets: Vec<CrossingSet>,
    masks: Vec<u64>,
}

/// The sample points of one particle that cross the same set of its centre cell's near faces:
/// the cell the first of them was found in, with that cell's tolerance and near planes (a
/// range of `ChunkBuf::planes`), `u32::MAX` when it was outside the mesh, and how many of the
/// points were confirmed in that cell.
#[derive(Debug, Clone)]
struct CrossingSet {
    mask: u64,
    cell: u32,
    tol: Option<f64>,
    planes: std::ops::Range<usize>,
    count: usize,
}

/// A configured voidage model with its sample points and reusable output arrays.
#[derive(Debug, Clone)]
pub struct Voidage {
    model: VoidageModel,
    /// Unit-sphere sample points (empty for `centre`).
    samples: Vec<Vector3<f64>>,
    /// The samples' x, y and z coordinates as three arrays (for the plane tests).
    soa: [Vec<f64>; 3],
    /// Largest |s_k| of the samples: how far from the centre a sample reaches, per unit radius.
    reach: f64,
    particle_volume: Vec<f64>,
    alpha: Vec<f64>,
    offsets: Vec<usize>,
    cells: Vec<u32>,
    weights: Vec<f64>,
    chunks: Vec<ChunkBuf>,
    /// The Cartesian grid of the locator's mesh (detected at the first `compute` on that mesh,
    /// which is held so the key cannot be reused), for the cheaper binning of sample points;
    /// None inside: not a grid.
    grid: Option<(Arc<FluidMesh>, Option<CartesianGrid>)>,
    /// Whether to use the grid when there is one (the general path otherwise).
    use_grid: bool,
    /// The periodic box: per axis Some((min, length)) when periodic.
    periodic: [Option<(f64, f64)>; 3],
}

/// The image of point `p` wrapped into the periodic box along its periodic axes, None when no
/// coordinate moved (then `p` itself is outside the mesh for another reason).
#[inline]
fn periodic_image(periodic: &[Option<(f64, f64)>; 3], p: &Vector3<f64>) -> Option<Vector3<f64>> {
    let mut q = *p;
    let mut moved = false;
    for a in 0..3 {
        if let Some((min, l)) = periodic[a] {
            if q[a] < min {
                q[a] += l;
                moved = true;
            } else if q[a] > min + l {
                q[a] -= l;
                moved = true;
            }
        }
    }
    moved.then_some(q)
}

/// Locates `p` from `start`; a point outside the mesh is then located through its periodic
/// image (a search without a start: the image is at the other end of the mesh).
#[inline]
fn locate_wrapped(
    locator: &Locator,
    periodic: &[Option<(f64, f64)>; 3],
    p: &Vector3<f64>,
    start: Option<u32>,
) -> Option<u32> {
    locator
        .locate(p, start)
        .or_else(|| periodic_image(periodic, p).and_then(|q| locator.locate(&q, None)))
}

impl Voidage {
    /// Builds the model for a mesh of `n_cells` cells (after checking its values).
    pub fn new(model: &VoidageModel, n_cells: usize) -> Result<Voidage> {
        model.validate()?;
        let samples = match model {
            VoidageModel::Centre { .. }
            | VoidageModel::Trilinear { .. }
            | VoidageModel::Kernel { .. } => Vec::new(),
            VoidageModel::Divided { .. } => divided_points(),
            VoidageModel::BigParticle {
                points_per_diameter,
                ..
            } => lattice_points(*points_per_diameter),
        };
        let reach = samples.iter().map(|s| s.norm()).fold(0.0, f64::max);
        let soa = [0, 1, 2].map(|a| samples.iter().map(|s| s[a]).collect());
        Ok(Voidage {
            model: model.clone(),
            samples,
            soa,
            reach,
            particle_volume: vec![0.0; n_cells],
            alpha: vec![1.0; n_cells],
            offsets: Vec::new(),
            cells: Vec::new(),
            weights: Vec::new(),
            chunks: Vec::new(),
            grid: None,
            use_grid: true,
            periodic: [None; 3],
        })
    }

    /// Makes the box [min, max] periodic along the axes flagged (the DEM domain's `periodic`;
    /// the fluid mesh's cyclic patches must span the same box): sample points and weights beyond
    /// a periodic face go to the cells at the other end. On a Cartesian mesh the weights wrap
    /// only along the axes the mesh spans end to end (elsewhere a sample point is still located
    /// through its image).
    pub fn set_periodic(&mut self, min: &Vector3<f64>, max: &Vector3<f64>, periodic: [bool; 3]) {
        self.periodic = std::array::from_fn(|a| periodic[a].then_some((min[a], max[a] - min[a])));
    }

    /// A note for each periodic axis along which the fluid mesh's bounds `mesh_min`, `mesh_max`
    /// are not the periodic box's (to 1e-9 of its length): there a point beyond a periodic face
    /// is placed by its image only where that lies in the mesh, and the Cartesian weights do not
    /// wrap. Empty when they match (or nothing is periodic).
    pub fn periodic_mismatch(
        &self,
        mesh_min: &Vector3<f64>,
        mesh_max: &Vector3<f64>,
    ) -> Vec<String> {
        let mut notes = Vec::new();
        for (a, p) in self.periodic.iter().enumerate() {
            if let Some((min, l)) = *p {
                let tol = 1e-9 * l;
                if (mesh_min[a] - min).abs() > tol || (mesh_max[a] - (min + l)).abs() > tol {
                    notes.push(format!(
                        "the DEM domain is periodic along {} over [{min:e}, {:e}] m but the fluid \
                         mesh spans [{:e}, {:e}] m: expected its cyclic patches on the domain's \
                         faces (particles straddling a periodic face put their volume beyond it \
                         only where the image lies in the mesh)",
                        ["x", "y", "z"][a],
                        min + l,
                        mesh_min[a],
                        mesh_max[a]
                    ));
                }
            }
        }
        notes
    }

    /// Whether a Cartesian mesh's sample points are binned by the grid (default) or located
    /// as on any mesh (the same cells and weights; for tests and comparison).
    pub fn set_use_grid(&mut self, on: bool) {
        self.use_grid = on;
    }

    /// The Cartesian grid of the mesh of the last `compute`, if it is one.
    pub fn grid(&self) -> Option<&CartesianGrid> {
        self.grid.as_ref().and_then(|g| g.1.as_ref())
    }

    /// Whether any axis is periodic.
    pub fn is_periodic(&self) -> bool {
        self.periodic.iter().any(Option::is_some)
    }

    /// The configured model.
    pub fn model(&self) -> &VoidageModel {
        &self.model
    }

    /// Sample points of the unit sphere used by the model (empty for `centre`).
    pub fn samples(&self) -> &[Vector3<f64>] {
        &self.samples
    }

    /// Particle volume per cell, Vp_c, from the last `compute`.
    pub fn particle_volume(&self) -> &[f64] {
        &self.particle_volume
    }

    /// Fluid volume fraction per cell, alpha_c, from the last `compute`.
    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }

    /// Per-particle (cell, weight) lists from the last `compute`.
    pub fn weights(&self) -> CellWeights<'_> {
        CellWeights {
            offsets: &self.offsets,
            cells: &self.cells,
            weights: &self.weights,
        }
    }

    /// Maps the particles (centres `positions`, `radii`, centre cells `cells` from
    /// `Locator::locate_all`, -1 outside) to Vp_c and alpha_c, and records the weights.
    pub fn compute(
        &mut self,
        locator: &Locator,
        positions: &[Vector3<f64>],
        radii: &[f64],
        cells: &[i64],
    ) -> Result<VoidageStats> {
        self.compute_with(locator, positions, radii, cells, &[])
    }

    /// `compute`, the particles marked in `volumeless` (one-way coupled dust: the fluid does
    /// not feel them, `dem/dust.rs`) weighted as the others (their forces are interpolated
    /// with the same weights) but adding no volume to any cell (empty: none marked).
    pub fn compute_with(
        &mut self,
        locator: &Locator,
        positions: &[Vector3<f64>],
        radii: &[f64],
        cells: &[i64],
        volumeless: &[bool],
    ) -> Result<VoidageStats> {
        let mesh = locator.mesh();
        let n = positions.len();
        if radii.len() != n || cells.len() != n {
            bail!(
                "voidage: {} positions, {} radii and {} cells: expected one of each per particle",
                n,
                radii.len(),
                cells.len()
            );
        }
        if self.particle_volume.len() != mesh.n_cells() {
            bail!(
                "voidage: built for {} cells but the locator's mesh has {}",
                self.particle_volume.len(),
                mesh.n_cells()
            );
        }
        if let Some(i) = radii.iter().position(|r| !(r.is_finite() && *r > 0.0)) {
            bail!(
                "voidage: particle {i} has radius {}: expected a positive finite value",
                radii[i]
            );
        }
        if let Some(i) = cells
            .iter()
            .position(|&c| c < -1 || c >= mesh.n_cells() as i64)
        {
            bail!(
                "voidage: particle {i} has cell {}: expected -1 or 0..{}",
                cells[i],
                mesh.n_cells()
            );
        }

        // per-particle weights, chunk by chunk in parallel, into reusable buffers
        let n_chunks = n.div_ceil(CHUNK);
        if self.chunks.len() < n_chunks {
            self.chunks.resize_with(n_chunks, ChunkBuf::default);
        }
        let same_mesh = |g: &(Arc<FluidMesh>, _)| Arc::ptr_eq(&g.0, locator.mesh_arc());
        if !self.grid.as_ref().is_some_and(same_mesh) {
            self.grid = Some((locator.mesh_arc().clone(), CartesianGrid::detect(mesh)));
        }
        let grid = match &self.grid {
            Some((_, Some(g))) if self.use_grid => Some(g),
            _ => None,
        };
        let trilinear = matches!(self.model, VoidageModel::Trilinear { .. });
        let kernel_b = match self.model {
            VoidageModel::Kernel { bandwidth, .. } => Some(bandwidth),
            _ => None,
        };
        // the trilinear weights need the grid, whatever use_grid says
        let tri_grid = match &self.grid {
            Some((_, Some(g))) => Some(g),
            _ => None,
        };
        if (trilinear || kernel_b.is_some()) && tri_grid.is_none() {
            bail!(
                "voidage model {}: the fluid mesh ({} cells) is not a Cartesian grid \
                 (every cell an axis-aligned box, as blockMesh writes a box): expected one, or \
                 use the divided model",
                self.model.name(),
                mesh.n_cells()
            );
        }
        if let (Some(b), Some(g)) = (kernel_b, tri_grid) {
            let w = (0..3)
                .map(|a| g.edges[a][g.edges[a].len() - 1] - g.edges[a][0])
                .fold(f64::INFINITY, f64::min);
            if b >= w {
                bail!(
                    "voidage model kernel: bandwidth is {b} m, the mesh's narrowest width {w} m: \
                     expected a bandwidth below it (one mirror image per side)"
                );
            }
        }
        let (samples, soa, reach) = (&self.samples, &self.soa, self.reach);
        let periodic = &self.periodic;
        // the grid's axes that wrap: periodic and spanned by the grid end to end
        let wrap = match (tri_grid, periodic.iter().any(Option::is_some)) {
            (Some(g), true) => {
                let lo = Vector3::from_fn(|a, _| periodic[a].map_or(0.0, |p| p.0));
                let hi = Vector3::from_fn(|a, _| periodic[a].map_or(0.0, |p| p.0 + p.1));
                g.spans(&lo, &hi, periodic.map(|p| p.is_some()))
            }
            _ => [false; 3],
        };
        // the binned path only when it wraps every periodic axis (else points are located)
        let grid = grid.filter(|_| (0..3).all(|a| periodic[a].is_none() || wrap[a]));
        self.chunks[..n_chunks]
            .par_iter_mut()
            .enumerate()
            .for_each(|(k, buf)| {
                let r = k * CHUNK..((k + 1) * CHUNK).min(n);
                buf.counts.clear();
                buf.cells.clear();
                buf.weights.clear();
                buf.outside_points = 0;
                for i in r {
                    let before = buf.cells.len();
                    if cells[i] >= 0 {
                        let c = cells[i] as u32;
                        if let (Some(g), Some(b)) = (tri_grid, kernel_b) {
                            crate::coupling::kernel_voidage::weights(
                                g,
                                &positions[i],
                                c,
                                b,
                                wrap,
                                &mut buf.cells,
                                &mut buf.weights,
                            );
                        } else if let Some(g) = tri_grid.filter(|_| trilinear) {
                            trilinear::weights(
                                g,
                                &positions[i],
                                c,
                                wrap,
                                &mut buf.cells,
                                &mut buf.weights,
                            );
                        } else if samples.is_empty() {
                            buf.cells.push(c);
                            buf.weights.push(1.0);
                        } else {
                            let (x, r) = (&positions[i], radii[i]);
                            match grid.filter(|g| reach * r < g.min_width) {
                                Some(g) => {
                                    buf.outside_points += grid_weights(
                                        g,
                                        locator,
                                        soa,
                                        reach,
                                        x,
                                        r,
                                        c,
                                        wrap,
                                        buf,
                                        samples.len(),
                                    )
                                }
                                None => {
                                    buf.outside_points += sample_weights(
                                        locator,
                                        samples,
                                        soa,
                                        reach * r,
                                        x,
                                        r,
                                        c,
                                        periodic,
                                        buf,
                                    )
                                }
                            }
                        }
                    }
                    buf.counts.push((buf.cells.len() - before) as u32);
                }
            });

        // concatenate the chunks in particle order
        self.offsets.clear();
        self.offsets.reserve(n + 1);
        self.offsets.push(0);
        self.cells.clear();
        self.weights.clear();
        let mut outside_points = 0;
        for buf in &self.chunks[..n_chunks] {
            for &c in &buf.counts {
                let last = *self.offsets.last().unwrap_or(&0);
                self.offsets.push(last + c as usize);
            }
            self.cells.extend_from_slice(&buf.cells);
            self.weights.extend_from_slice(&buf.weights);
            outside_points += buf.outside_points;
        }

        // scatter w_ij V_i onto the cells, in particle order (deterministic)
        self.particle_volume.fill(0.0);
        let mut stats = VoidageStats {
            outside_points,
            ..Default::default()
        };
        for i in 0..n {
            if volumeless.get(i).copied().unwrap_or(false) {
                continue;
            }
            let v = sphere_volume(radii[i]);
            stats.particle_volume += v;
            let r = self.offsets[i]..self.offsets[i + 1];
            if r.is_empty() {
                stats.outside_volume += v;
                stats.outside_particles += 1;
            }
            for (&c, &w) in self.cells[r.clone()].iter().zip(&self.weights[r]) {
                self.particle_volume[c as usize] += w * v;
            }
        }

        // alpha with its floor, and the clipped volume
        let alpha_min = self.model.alpha_min();
        let vc = mesh.cell_volumes();
        for c in 0..vc.len() {
            let vp = self.particle_volume[c];
            stats.mapped_volume += vp;
            let a = fluid_fraction(vp, vc[c]);
            if a < alpha_min {
                stats.clipped_volume += vp - (1.0 - alpha_min) * vc[c];
                stats.clipped_cells += 1;
                self.alpha[c] = alpha_min;
            } else {
                self.alpha[c] = a;
            }
        }
        Ok(stats)
    }
}

/// Fluid volume fraction of a cell: alpha = 1 - Vp / V_cell.
#[inline]
pub fn fluid_fraction(vp: f64, v_cell: f64) -> f64 {
    1.0 - vp / v_cell
}

#[cfg(test)]
mod tests {
    use super::sample::{shell_radius, volume_median_radius};
    use super::*;

    /// The divided set: 29 points, within the sphere, first moment 0 and isotropic second
    /// moment (to 1e-15), equal-volume shells: 1/29, 9/29 of the volume inside rho0, rho1.
    #[test]
    fn divided_points_moments() {
        let p = divided_points();
        assert_eq!(p.len(), 29);
        assert!(p.iter().all(|x| x.norm() <= 1.0));
        let m1: Vector3<f64> = p.iter().sum();
        assert!(m1.norm() < 1e-15, "first moment {m1:?}");
        let m2 = p
            .iter()
            .fold(nalgebra::Matrix3::zeros(), |m, x| m + x * x.transpose());
        let tr = m2.trace() / 3.0;
        assert!(
            (m2 - nalgebra::Matrix3::identity() * tr).amax() < 1e-15,
            "second moment {m2}"
        );
        assert!((shell_radius(1, 29).powi(3) - 1.0 / 29.0).abs() < 1e-16);
        let (a, b) = (shell_radius(1, 29), shell_radius(9, 29));
        let m = volume_median_radius(a, b);
        assert!((m.powi(3) - a.powi(3) - (b.powi(3) - m.powi(3))).abs() < 1e-15);
    }

    /// The lattice fills the sphere: its cells (side 2/n) centred inside lie within radius
    /// 1 + d and cover radius 1 - d, d = sqrt(3)/n half their diagonal, so
    /// (1 - d)^3 <= N (2/n)^3 / (4/3 pi) <= (1 + d)^3.
    #[test]
    fn lattice_volume() {
        for n in [4, 8, 16, 32] {
            let p = lattice_points(n);
            let ratio = p.len() as f64 * (2.0 / n as f64).powi(3) / sphere_volume(1.0);
            let d = 3f64.sqrt() / n as f64;
            assert!(
                (1.0 - d).powi(3) <= ratio && ratio <= (1.0 + d).powi(3),
                "n {n}: ratio {ratio}"
            );
        }
    }

    /// Models parse by name; unknown fields and models are refused naming them.
    #[test]
    fn config_by_name() {
        let m: VoidageModel =
            serde_json::from_str(r#"{"model": "divided", "alpha_min": 0.2}"#).expect("parse");
        assert_eq!(m, VoidageModel::Divided { alpha_min: 0.2 });
        let m: VoidageModel = serde_json::from_str(r#"{"model": "bigParticle"}"#).expect("parse");
        assert_eq!(
            m,
            VoidageModel::BigParticle {
                alpha_min: 0.1,
                points_per_diameter: 8
            }
        );
        let e = serde_json::from_str::<VoidageModel>(r#"{"model": "centre", "alphaMn": 0.2}"#)
            .unwrap_err();
        assert!(e.to_string().contains("alphaMn"), "{e}");
        let e = serde_json::from_str::<VoidageModel>(r#"{"model": "engulfed"}"#).unwrap_err();
        assert!(e.to_string().contains("engulfed"), "{e}");
        let e = VoidageModel::Centre { alpha_min: 1.5 }
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("alpha_min is 1.5"), "{e}");
    }
}
