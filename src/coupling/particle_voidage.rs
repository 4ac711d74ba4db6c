//! Voidage and fluid velocity at the particle for the drag, from a kernel centred on it.
//!
//! A cell value of alpha is a mean over the cell. With cells of 2-3 diameters a packed slab in
//! the lower half of a cell and clear fluid in its upper half give one alpha: the slab's
//! particles feel the drag of a looser bed than theirs and nothing pushes them apart, so the bed
//! locks into packed slabs and loose bands at the cell scale (issue 16). Here each particle i
//! sees the solid fraction of its own surroundings, a kernel estimate as in SPH-like
//! coarse-graining of DEM data (Zhu & Yu 2002, "Averaging method of granular materials", Phys.
//! Rev. E 66, 021302; a particle-centred kernel for the drag as in Xiao & Sun 2011, J. Comput.
//! Phys. 230, 7365-7386):
//!
//! ```text
//!   phi_i = sum_j V_j W(x_j - x_i) / I_i,   W(r) = prod_d w(r_d),  w(s) = (1 - |s|/h)/h (|s| < h)
//!   eps_i = max(1 - phi_i, alpha_min)
//! ```
//!
//! (self included), with I_i = integral of W(x - x_i) over the fluid's bounding box, so that
//! a bed against a wall or the floor is not seen as looser there (the box is exact for box
//! columns; for a curved wall it under-corrects within h of it). The fluid velocity at the
//! particle keeps the cell's superficial velocity, which continuity makes smooth, and turns it
//! interstitial with the particle's own voidage:
//!
//! ```text
//!   u_f,i = U_c alpha_c / eps_i
//! ```
//!
//! so that a denser neighbourhood sees the faster interstitial flow it really has. The exchange
//! fields (Ksl, Us) are still averaged from these per-particle drags: momentum is exchanged
//! exactly as before.
//!
//! Switch: `particleVoidageLength h;` in `constant/couplingProperties` (the kernel's half-width
//! in metres; absent or 0: off), used when the DEM's forces have `"fluidVelocity":
//! "interpolated"`.

use crate::coupling::forces::{FluidSampler, OUTSIDE};
use crate::coupling::mesh::FluidMesh;
use crate::coupling::smoothing::dict_entry;
use crate::dem::particles::V3;
use anyhow::{bail, Context, Result};
use rayon::prelude::*;
use std::path::Path;

/// Lower bound on eps_i (as the voidage models' default floor).
const EPS_MIN: f64 = 0.1;

/// The particle-centred voidage of the last exchange and its neighbour bins.
pub struct ParticleVoidage {
    /// Kernel half-width h [m].
    pub length: f64,
    lo: V3,
    hi: V3,
    eps: Vec<f64>,
    scale: Vec<f64>,
    bins: Vec<Vec<u32>>,
    dims: [usize; 3],
}

/// Integral of the 1D hat kernel of half-width h from -inf to t.
fn hat_cdf(t: f64, h: f64) -> f64 {
    if t <= -h {
        0.0
    } else if t <= 0.0 {
        (t + h) * (t + h) / (2.0 * h * h)
    } else if t < h {
        1.0 - (h - t) * (h - t) / (2.0 * h * h)
    } else {
        1.0
    }
}

impl ParticleVoidage {
    /// The kernel the case asks for in `constant/couplingProperties`, or None (off).
    pub fn from_case(case_dir: &Path, mesh: &FluidMesh) -> Result<Option<ParticleVoidage>> {
        let path = case_dir.join("constant").join("couplingProperties");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let h = match dict_entry(&text, "particleVoidageLength") {
            None => return Ok(None),
            Some(v) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() && x >= 0.0 => x,
                _ => bail!(
                    "{}: particleVoidageLength is `{v}`: expected a length >= 0 in metres (0 is off)",
                    path.display()
                ),
            },
        };
        if h == 0.0 {
            return Ok(None);
        }
        let b = mesh.bounds();
        let dims = [0, 1, 2].map(|d| (((b.max[d] - b.min[d]) / h).floor() as usize).max(1));
        eprintln!(
            "coupled: drag with the particle-centred voidage, kernel half-width {h:.3e} m ({})",
            path.display()
        );
        Ok(Some(ParticleVoidage {
            length: h,
            lo: b.min,
            hi: b.max,
            eps: Vec::new(),
            scale: Vec::new(),
            bins: vec![Vec::new(); dims[0] * dims[1] * dims[2]],
            dims,
        }))
    }

    fn bin_of(&self, x: &V3) -> [usize; 3] {
        [0, 1, 2].map(|d| {
            let s = ((x[d] - self.lo[d]) / (self.hi[d] - self.lo[d]) * self.dims[d] as f64).floor();
            (s.max(0.0) as usize).min(self.dims[d] - 1)
        })
    }

    /// eps_i of every particle and its velocity factor alpha_c / eps_i (`alpha` per cell,
    /// as the fluid has it).
    pub fn compute(&mut self, x: &[V3], radius: &[f64], cell: &[u32], alpha: &[f64]) {
        let n = x.len();
        for b in self.bins.iter_mut() {
            b.clear();
        }
        for (i, p) in x.iter().enumerate() {
            let [a, b, c] = self.bin_of(p);
            self.bins[(c * self.dims[1] + b) * self.dims[0] + a].push(i as u32);
        }
        let h = self.length;
        let w1 = |s: f64| if s.abs() < h { (1.0 - s.abs() / h) / h } else { 0.0 };
        let mut eps = std::mem::take(&mut self.eps);
        let mut scale = std::mem::take(&mut self.scale);
        let this = &*self;
        eps.resize(n, 1.0);
        scale.resize(n, 1.0);
        eps.par_iter_mut()
            .zip(scale.par_iter_mut())
            .enumerate()
            .for_each(|(i, (e, s))| {
                let xi = x[i];
                let bi = this.bin_of(&xi);
                let mut phi = 0.0;
                let lo = |d: usize| bi[d].saturating_sub(1);
                let hi = |d: usize| (bi[d] + 1).min(this.dims[d] - 1);
                for c in lo(2)..=hi(2) {
                    for b in lo(1)..=hi(1) {
                        for a in lo(0)..=hi(0) {
                            for &j in &this.bins[(c * this.dims[1] + b) * this.dims[0] + a] {
                                let r = x[j as usize] - xi;
                                let w = w1(r[0]) * w1(r[1]) * w1(r[2]);
                                if w > 0.0 {
                                    let rj = radius[j as usize];
                                    phi += w * 4.0 / 3.0 * std::f64::consts::PI * rj * rj * rj;
                                }
                            }
                        }
                    }
                }
                // the kernel's share inside the fluid's box
                let inside: f64 = (0..3)
                    .map(|d| hat_cdf(this.hi[d] - xi[d], h) - hat_cdf(this.lo[d] - xi[d], h))
                    .product();
                *e = (1.0 - phi / inside.max(1e-3)).max(EPS_MIN);
                let c = cell[i];
                *s = if c == OUTSIDE { 1.0 } else { alpha[c as usize] / *e };
            });
        self.eps = eps;
        self.scale = scale;
    }

    /// The sampler that gives the drag eps_i and u_f,i (other fields: the cell value).
    pub fn sampler<'a>(&'a self, u: &'a [V3], alpha: &'a [f64]) -> KernelSampler<'a> {
        KernelSampler {
            eps: &self.eps,
            scale: &self.scale,
            u: u.as_ptr() as usize,
            alpha: alpha.as_ptr() as usize,
        }
    }
}

/// [`FluidSampler`] of the particle-centred voidage (fields told apart by their address).
pub struct KernelSampler<'a> {
    eps: &'a [f64],
    scale: &'a [f64],
    u: usize,
    alpha: usize,
}

impl FluidSampler for KernelSampler<'_> {
    fn vector(&self, particle: usize, cell: usize, field: &[V3]) -> V3 {
        if field.as_ptr() as usize == self.u {
            field[cell] * self.scale[particle]
        } else {
            field[cell]
        }
    }
    fn scalar(&self, particle: usize, cell: usize, field: &[f64]) -> f64 {
        if field.as_ptr() as usize == self.alpha {
            self.eps[particle]
        } else {
            field[cell]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::hat_cdf;

    #[test]
    fn hat_kernel_integrates_to_one() {
        let h = 0.004;
        assert!((hat_cdf(h, h) - 1.0).abs() < 1e-15);
        assert!((hat_cdf(0.0, h) - 0.5).abs() < 1e-15);
        // a point on the floor sees half the kernel
        assert!((hat_cdf(1.0, h) - hat_cdf(0.0, h) - 0.5).abs() < 1e-15);
    }
}
