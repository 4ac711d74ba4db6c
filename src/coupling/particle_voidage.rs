//! The drag's voidage at the particle from the particles themselves, a single kernel of its own
//! width (issue 16: the `kernel` voidage's `drag_bandwidth`).
//!
//! ```text
//!   eps_p = max(alpha_min, 1 - sum_j V_j prod_a S_a(x_p,a - x_j,a))      j over all particles, p included
//!   S_a(t; x_j) = k(x_p - x_j) + k(x_p - (2 A_a - x_j)) + k(x_p - (2 B_a - x_j))
//!   k(t) = max(0, 1 - |t|/b_d) / b_d                                      the tent of half-width b_d
//!   u_p  = (sum_c w_pc alpha_c U_c) / eps_d,p                              the superficial velocity over it
//!   eps_d,p = alpha_p + eps_p - sum_c w_pc E_c                             the drag's: the cell field's value at p
//!   E_c  = sum_p w_pc V_p eps_p / sum_p w_pc V_p                           plus p's deviation from its neighbours'
//! ```
//! (`around_cell_field`: eps_p sampled at the particles is biased dense by the bed's density
//! fluctuations; the cell field alpha_c keeps the mean, eps_p - E only the deviation.)
//!
//! A_a, B_a are the mesh's bounds (walls, inlet, outlet): the particles' mirror images in them,
//! as in `kernel_voidage`, so a uniform density reads uniform up to a wall. The drag law is then
//! evaluated at eps_p with the slip u_p - v_p; the fluid cells keep the `kernel` voidage alpha_c
//! (half-width b) and the weights w_pc, which also share the drag's reaction (momentum is
//! conserved whatever eps_p is: the reaction is the force the particle got).
//!
//! Why: with `kernel` the drag's voidage alpha_p = sum_c w_pc alpha_c is the tent applied twice
//! (scatter, then gather) and averaged over the cells, so a loose band a cell or two wide inside a
//! packed plug reaches neither the plug's drag nor the band's: the plug's particles get 0.55-0.85
//! of Di Felice at their own voidage and rest packed, the band's 1.2-1.5 x and stay loose
//! (cases/liquidBed README item 9), and the top cell's particles, whose alpha averages bed and
//! clear liquid, the least (0.43-0.53). The force that should close a band and open a plug is
//! the drag's dependence on the local voidage; a particle-centred voidage gives it back at the
//! scale b_d instead of (2 b + h). This is the particle-centred kernel voidage of the smoothed
//! (kernel-based) CFD-DEM literature (Sun & Xiao 2015, Int. J. Multiphase Flow 77, 142-157: the
//! kernel centred on the particle, bandwidth in metres; Zhu & Yu 2002, Physica A 312, 291-308:
//! the averaging volume centred on the point where the drag is wanted), used here for the drag
//! only while the fluid keeps the cell field, and the particle's interstitial velocity taken from
//! the continuity that makes alpha U smooth (a 1-D bed: u_p = U_s / eps_p exactly).
//!
//! Bias: with the particle's own volume included, the mean of the sum over a random packing is
//! (1 - eps) + V_p (2 pi)^-3 int K^(k) S(k) dk (S the structure factor, K^ the kernel's
//! transform, both >= 0): the self term fills the hole g(r) = 0 for r < d, and what is left is
//! small for a dense packing (S(k) << 1 below 2 pi / d) and a kernel of b_d >= 2 d; it reads a
//! little denser, never looser. A lattice of spacing s dividing b_d reads exactly 1 - V_p / s^3
//! (the tent sampled on such a lattice sums to its integral): tested in tests/voidage_kernel.rs.
//!
//! Cost: the particles within b_d along every axis, about (2 b_d)^3 n (225 at b_d = 6 mm in the
//! bed of issue 16), binned by a lattice of side b_d. Cartesian meshes, no periodic axis.
//!
//! May import: nothing from `dem`.

use anyhow::{bail, Result};
use nalgebra::Vector3;
use rayon::prelude::*;

use crate::coupling::forces::FluidSampler;
use crate::coupling::weights::CellWeights;
use crate::formulas::sphere_volume;

/// The tent of half-width b, unit area.
#[inline]
fn tent(t: f64, b: f64) -> f64 {
    let s = 1.0 - t.abs() / b;
    if s > 0.0 {
        s / b
    } else {
        0.0
    }
}

/// The particle-centred voidage of every particle, recomputed each coupling step.
#[derive(Debug, Clone, Default)]
pub struct ParticleVoidage {
    /// The tent's half-width b_d [m].
    pub bandwidth: f64,
    /// eps_p of each particle from the last `compute`.
    pub eps: Vec<f64>,
    bins: Vec<Vec<u32>>,
}

impl ParticleVoidage {
    /// Of half-width `bandwidth` [m].
    pub fn new(bandwidth: f64) -> Self {
        ParticleVoidage {
            bandwidth,
            ..Default::default()
        }
    }

    /// eps_p for particles at `x` with radii `r`, inside the mesh's bounds [`lo`, `hi`]; those
    /// with `inside[i]` false (outside the mesh) neither count nor get one (eps 1).
    pub fn compute(
        &mut self,
        x: &[Vector3<f64>],
        r: &[f64],
        inside: &[bool],
        lo: &Vector3<f64>,
        hi: &Vector3<f64>,
        alpha_min: f64,
    ) -> Result<()> {
        let b = self.bandwidth;
        let n = x.len();
        if r.len() != n || inside.len() != n {
            bail!(
                "particle voidage: {} positions, {} radii, {} inside flags: expected as many",
                n,
                r.len(),
                inside.len()
            );
        }
        for a in 0..3 {
            if !(hi[a] - lo[a] > b) {
                bail!(
                    "voidage model kernel: drag_bandwidth is {b} m, the mesh's width along axis {a} \
                     {} m: expected a bandwidth below it (one mirror image per side)",
                    hi[a] - lo[a]
                );
            }
        }
        // bins of side >= b, so every particle within b along each axis is in the 27 around
        let nb: [usize; 3] =
            std::array::from_fn(|a| (((hi[a] - lo[a]) / b).floor() as usize).max(1));
        let side: [f64; 3] = std::array::from_fn(|a| (hi[a] - lo[a]) / nb[a] as f64);
        let bin_of = |p: &Vector3<f64>| -> [usize; 3] {
            std::array::from_fn(|a| {
                (((p[a] - lo[a]) / side[a]).floor().max(0.0) as usize).min(nb[a] - 1)
            })
        };
        let total = nb[0] * nb[1] * nb[2];
        self.bins.resize_with(total, Vec::new);
        for bin in &mut self.bins {
            bin.clear();
        }
        for i in 0..n {
            if inside[i] {
                let k = bin_of(&x[i]);
                self.bins[k[0] + nb[0] * (k[1] + nb[1] * k[2])].push(i as u32);
            }
        }
        let bins = &self.bins;
        self.eps.resize(n, 1.0);
        self.eps.par_iter_mut().enumerate().for_each(|(i, e)| {
            if !inside[i] {
                *e = 1.0;
                return;
            }
            let xi = &x[i];
            let k = bin_of(xi);
            let mut solid = 0.0;
            let range = |a: usize| k[a].saturating_sub(1)..(k[a] + 2).min(nb[a]);
            for kz in range(2) {
                for ky in range(1) {
                    for kx in range(0) {
                        for &j in &bins[kx + nb[0] * (ky + nb[1] * kz)] {
                            let xj = &x[j as usize];
                            let mut w = 1.0;
                            for a in 0..3 {
                                let s = tent(xi[a] - xj[a], b)
                                    + tent(xi[a] - (2.0 * lo[a] - xj[a]), b)
                                    + tent(xi[a] - (2.0 * hi[a] - xj[a]), b);
                                w *= s;
                                if w == 0.0 {
                                    break;
                                }
                            }
                            solid += w * sphere_volume(r[j as usize]);
                        }
                    }
                }
            }
            *e = (1.0 - solid).max(alpha_min);
        });
        Ok(())
    }

    /// Replaces each eps_p by the cell field's value at the particle plus the particle's
    /// deviation from its neighbourhood's particle-weighted mean:
    ///
    /// ```text
    ///   E_c     = sum_p w_pc V_p eps_p / sum_p w_pc V_p        the particle-volume-weighted mean per cell
    ///   eps_d,p = alpha_p + eps_p - sum_c w_pc E_c,            alpha_p = sum_c w_pc alpha_c
    /// ```
    ///
    /// floored at `alpha_min`, at most 1. Why: eps_p sampled at the particles reads denser than
    /// the bed's volume mean, by V_p (2 pi)^-3 int K^ S dk, and a fluidised bed's density
    /// fluctuations make S large: 0.067 at 0.07 m/s in issue 16's bed (mid-bed eps 0.678, the
    /// particles' mean eps_p 0.611 at b_d = 6 mm), and Di Felice's law, fitted to a bed's mean
    /// voidage, then over-expands the bed (+8 % at 0.07 m/s). The cell field alpha_c keeps
    /// the mean (it conserves the particle volume); the deviation keeps what a band or a plug
    /// narrower than the cells does to its own particles' drag.
    pub fn around_cell_field(
        &mut self,
        weights: &CellWeights,
        alpha: &[f64],
        r: &[f64],
        inside: &[bool],
        alpha_min: f64,
    ) {
        let nc = alpha.len();
        let (mut num, mut den) = (vec![0.0; nc], vec![0.0; nc]);
        for i in 0..self.eps.len() {
            if !inside[i] {
                continue;
            }
            let v = sphere_volume(r[i]);
            let (cs, ws) = weights.of(i);
            for (&c, &w) in cs.iter().zip(ws) {
                num[c as usize] += w * v * self.eps[i];
                den[c as usize] += w * v;
            }
        }
        let mean: Vec<f64> = (0..nc)
            .map(|c| if den[c] > 0.0 { num[c] / den[c] } else { 1.0 })
            .collect();
        for i in 0..self.eps.len() {
            if !inside[i] {
                continue;
            }
            let (cs, ws) = weights.of(i);
            let (mut a, mut e) = (0.0, 0.0);
            for (&c, &w) in cs.iter().zip(ws) {
                a += w * alpha[c as usize];
                e += w * mean[c as usize];
            }
            self.eps[i] = (a + self.eps[i] - e).clamp(alpha_min, 1.0);
        }
    }
}

/// The `kernel` voidage's weights as the sampler of the fluid at the particle, with the drag's
/// voidage eps_p from [`ParticleVoidage`]: the cell fluid fraction field (recognised by its
/// slice) reads eps_p, U reads the gathered superficial velocity over eps_p, every other field
/// the weights' gather (as `trilinear::TrilinearSampler`, whose U is the same superficial
/// velocity over the gathered alpha_p).
#[derive(Debug, Clone, Copy)]
pub struct ParticleVoidageSampler<'a> {
    weights: CellWeights<'a>,
    alpha: &'a [f64],
    u_ptr: usize,
    eps_p: &'a [f64],
}

impl<'a> ParticleVoidageSampler<'a> {
    /// The sampler of `weights` with the cells' fluid fraction `alpha` and velocity `u` that the
    /// forces will be given, and the particles' `eps_p`.
    pub fn new(
        weights: CellWeights<'a>,
        alpha: &'a [f64],
        u: &[Vector3<f64>],
        eps_p: &'a [f64],
    ) -> Self {
        ParticleVoidageSampler {
            weights,
            alpha,
            u_ptr: u.as_ptr() as usize,
            eps_p,
        }
    }
}

impl FluidSampler for ParticleVoidageSampler<'_> {
    fn vector(&self, particle: usize, cell: usize, field: &[Vector3<f64>]) -> Vector3<f64> {
        if field.as_ptr() as usize != self.u_ptr {
            return self.weights.vector(particle, cell, field);
        }
        let (cs, ws) = self.weights.of(particle);
        let mut flux = Vector3::zeros();
        for (&c, &w) in cs.iter().zip(ws) {
            flux += field[c as usize] * (self.alpha[c as usize] * w);
        }
        flux / self.eps_p[particle]
    }
    fn scalar(&self, particle: usize, cell: usize, field: &[f64]) -> f64 {
        if std::ptr::eq(field.as_ptr(), self.alpha.as_ptr()) {
            return self.eps_p[particle];
        }
        self.weights.scalar(particle, cell, field)
    }
    fn gathers_local(&self) -> bool {
        true
    }
}
