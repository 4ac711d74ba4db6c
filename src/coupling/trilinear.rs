//! `trilinear` voidage: cloud-in-cell weights, one set for the voidage, the fluid at the
//! particle and the force's reaction (Hockney & Eastwood 1988, "Computer Simulation Using
//! Particles", ch. 5, the CIC assignment and interpolation; Birdsall & Langdon 1991, "Plasma
//! Physics via Computer Simulation", ch. 8: interpolation and assignment with the same weights
//! conserve momentum and give a particle no force on itself).
//!
//! On a Cartesian mesh with cell centres c_i along each axis, a particle at x with c_i <= x_a <
//! c_i+1 shares itself between the two centres by the hat function
//!
//! ```text
//!   s_a = (x_a - c_i) / (c_i+1 - c_i),   w(i) = 1 - s_a,   w(i+1) = s_a,
//!   w_pc = w_x(i) w_y(j) w_z(k)           (8 cells, sum = 1)
//! ```
//!
//! and the same w_pc give
//!
//! ```text
//!   Vp_c = sum_p w_pc V_p,           alpha_c = 1 - Vp_c / V_c            (voidage)
//!   q(x_p) = sum_c w_pc q_c          (alpha, grad p, div tau at the particle)
//!   u(x_p) = sum_c w_pc alpha_c U_c / alpha(x_p)   (the fluid velocity: [`TrilinearSampler`])
//!   D_c    = sum_p w_pc F_p          (the drag's reaction, in `averaging`)
//! ```
//!
//! Beyond the outermost centre (the half cell next to a wall, inlet or outlet) the weight stays
//! with the outermost cell (s_a clamped to 0 or 1): sum_p w_pc over a uniform particle density is
//! then the same for every cell, so a uniform bed gives a uniform alpha up to the walls. Across a
//! periodic face (the mesh spanning the periodic box, issue 11) the neighbour is the cell at the
//! other end, at its periodic image, so nothing is clamped there.
//!
//! Why: with the cell weights of `divided` the fluid a particle sees, its fraction and the
//! pressure-gradient force jump when its centre crosses a face, and a cell's alpha jumps as its
//! sample points do. In a liquid-fluidised bed at 2-3 diameters per cell that left the solid
//! fraction layered by cell (issue 16). Here every quantity a particle sees and every cell's
//! alpha is continuous (piecewise linear) in the particle's position. Gathering grad p with the
//! voidage's own weights also makes the particles' pressure force the exact complement of the
//! fluid's in every cell: sum_p V_p (w grad p) = sum_c (1 - alpha_c) V_c grad p_c.
//!
//! May import: `coupling::cartesian`, `coupling::forces` (the sampler trait), `coupling::weights`.

use crate::coupling::cartesian::CartesianGrid;
use crate::coupling::forces::FluidSampler;
use crate::coupling::weights::CellWeights;
use nalgebra::Vector3;

/// Appends the (cell, weight) entries of a particle at `x` whose centre is in cell `c`: up to 8
/// cells, weights summing to 1 (a cell missing from the grid gives its weight to `c`). Along the
/// axes flagged in `wrap` (periodic, the grid spanning the box) the neighbour beyond the last
/// centre is the first cell at the other end, its centre taken one half-width of each cell
/// away (the periodic image), so no weight is clamped there (issue 11).
pub fn weights(
    grid: &CartesianGrid,
    x: &Vector3<f64>,
    c: u32,
    wrap: [bool; 3],
    cells: &mut Vec<u32>,
    w: &mut Vec<f64>,
) {
    // per axis: the neighbour offset (-1 or +1) towards the particle and its weight
    let mut off = [0i32; 3];
    let mut s = [0.0f64; 3];
    for a in 0..3 {
        let (lo, hi) = grid.bounds(c, a);
        let centre = 0.5 * (lo + hi);
        let d = if x[a] >= centre { 1 } else { -1 };
        let mut d_ = [0i32; 3];
        d_[a] = d;
        let nb = grid.neighbour(c, d_).map(|nb| (nb, false)).or_else(|| {
            grid.neighbour_wrapped(c, d_, wrap)
                .filter(|&nb| nb != c)
                .map(|nb| (nb, true))
        });
        if let Some((nb, wrapped)) = nb {
            let (nlo, nhi) = grid.bounds(nb, a);
            // the image of a wrapped neighbour's centre, next to c
            let nc = if wrapped {
                centre + d as f64 * 0.5 * ((hi - lo) + (nhi - nlo))
            } else {
                0.5 * (nlo + nhi)
            };
            off[a] = d;
            s[a] = ((x[a] - centre) / (nc - centre)).clamp(0.0, 1.0);
        }
    }
    let start = cells.len();
    cells.push(c);
    w.push(1.0);
    for corner in 1..8u32 {
        let mut d = [0i32; 3];
        let mut wt = 1.0;
        let mut used = true;
        for a in 0..3 {
            if corner & (1 << a) != 0 {
                if off[a] == 0 {
                    used = false;
                    break;
                }
                d[a] = off[a];
                wt *= s[a];
            } else {
                wt *= 1.0 - s[a];
            }
        }
        if !used || wt == 0.0 {
            continue;
        }
        // a cell missing from the grid: its weight stays with c
        if let Some(nb) = grid.neighbour_wrapped(c, d, wrap) {
            cells.push(nb);
            w.push(wt);
        }
    }
    // the centre cell's weight: what the others leave (exactly 1 in total)
    let others: f64 = w[start + 1..].iter().sum();
    w[start] = 1.0 - others;
}

/// The voidage's weights as the sampler of every fluid field at the particle, the local forces'
/// (grad p, div tau) included (`gathers_local` says so to the forces). The fluid velocity is
/// gathered as the superficial velocity over the fluid fraction, both with the same weights:
///
/// ```text
///   alpha_p = sum_c w_pc alpha_c,   u_p = sum_c w_pc alpha_c U_c / alpha_p
/// ```
///
/// (a fluid-volume-weighted mean). Why: continuity makes alpha U continuous from cell to cell
/// (in a 1-D bed it is the superficial velocity everywhere), while U itself jumps as 1/alpha;
/// the mean of U over cells of different alpha exceeds the superficial velocity over the mean
/// alpha, and the drag at alpha_p would see too fast a fluid (a bed expanded 2-6 % too much in
/// the screens of issue 16). In a 1-D bed this u_p is exactly U_s / alpha_p.
#[derive(Debug, Clone, Copy)]
pub struct TrilinearSampler<'a> {
    weights: CellWeights<'a>,
    alpha: &'a [f64],
    u_ptr: usize,
}

impl<'a> TrilinearSampler<'a> {
    /// The sampler of the voidage's `weights`, with the fluid fraction `alpha` and velocity `u`
    /// per cell that the forces will be given (U is recognised by its slice).
    pub fn new(weights: CellWeights<'a>, alpha: &'a [f64], u: &[Vector3<f64>]) -> Self {
        TrilinearSampler {
            weights,
            alpha,
            u_ptr: u.as_ptr() as usize,
        }
    }
}

impl FluidSampler for TrilinearSampler<'_> {
    fn vector(&self, particle: usize, cell: usize, field: &[Vector3<f64>]) -> Vector3<f64> {
        if field.as_ptr() as usize != self.u_ptr {
            return self.weights.vector(particle, cell, field);
        }
        let (cs, ws) = self.weights.of(particle);
        let (mut flux, mut a) = (Vector3::zeros(), 0.0);
        for (&c, &w) in cs.iter().zip(ws) {
            let ac = self.alpha[c as usize] * w;
            flux += field[c as usize] * ac;
            a += ac;
        }
        flux / a
    }
    fn scalar(&self, particle: usize, cell: usize, field: &[f64]) -> f64 {
        self.weights.scalar(particle, cell, field)
    }
    fn gathers_local(&self) -> bool {
        true
    }
}
