//! Neighbour search: linked cells with a Verlet skin.
//!
//! A pair (i, j) is listed once when |x_i - x_j| < r_i + r_j + skin. The list is rebuilt only
//! when some particle has moved more than skin/2 since the last build, which keeps every pair
//! that can touch in between. At each build the particles are sorted by cell (a counting sort
//! that also makes each cell a contiguous index range and keeps neighbours close in memory),
//! particles that left a non-periodic domain are removed, periodic coordinates are wrapped, and
//! contact histories move with their pairs. The cell order puts the axis the particles span
//! most last, so its cell layers (slabs) are contiguous index ranges; a half stencil reaches
//! at most the next slab, which the contact loop's colouring relies on.

use crate::dem::particles::{Particles, V3};
use anyhow::{bail, Result};
use rayon::prelude::*;

/// The domain box with its periodic axes; computes minimum-image separations.
#[derive(Debug, Clone, Copy)]
pub struct Domain {
    pub min: V3,
    pub max: V3,
    pub periodic: [bool; 3],
    any_periodic: bool,
}

impl Domain {
    pub fn new(min: V3, max: V3, periodic: [bool; 3]) -> Domain {
        Domain {
            min,
            max,
            periodic,
            any_periodic: periodic.iter().any(|p| *p),
        }
    }

    pub fn length(&self) -> V3 {
        self.max - self.min
    }

    /// x_a - x_b, by the minimum image along periodic axes.
    #[inline(always)]
    pub fn delta(&self, a: &V3, b: &V3) -> V3 {
        let mut d = a - b;
        if self.any_periodic {
            for k in 0..3 {
                if self.periodic[k] {
                    // one shift suffices: listed pairs are closer than a third of the box
                    let l = self.max[k] - self.min[k];
                    if d[k] > 0.5 * l {
                        d[k] -= l;
                    } else if d[k] < -0.5 * l {
                        d[k] += l;
                    }
                }
            }
        }
        d
    }

    /// Wraps a position into the box along periodic axes.
    #[inline(always)]
    pub fn wrap(&self, x: &mut V3) {
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                let mut y = x[k] - self.min[k];
                y -= l * (y / l).floor();
                if y >= l {
                    y -= l;
                }
                x[k] = self.min[k] + y;
            }
        }
    }

    /// True when x lies outside the box along some non-periodic axis.
    #[inline(always)]
    pub fn outside(&self, x: &V3) -> bool {
        (0..3).any(|k| !self.periodic[k] && (x[k] < self.min[k] || x[k] > self.max[k]))
    }
}

/// The pair list with its contact histories and slabs.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    /// Absolute skin [m].
    pub skin: f64,
    /// Listed pairs (i, j), grouped by i.
    pub pairs: Vec<[u32; 2]>,
    /// Tangential springs, one per pair.
    pub shear: Vec<V3>,
    /// Rolling springs, one per pair (empty unless the rolling law keeps history).
    pub roll: Vec<V3>,
    pub roll_on: bool,
    /// Pairs where a particle comes first: `first[i]..first[i+1]`.
    pub first: Vec<u32>,
    /// Particles of slab s: `slab_start[s]..slab_start[s+1]`. A slab is one layer of cells
    /// across the slowest axis of the cell order; every pair's second member lies in the first
    /// member's slab or the next (the last slab's next is slab 0 when that axis is periodic:
    /// `slab_wrap`), which lets slabs of one colour write both members' forces in parallel.
    pub slab_start: Vec<u32>,
    pub slab_wrap: bool,
    /// Positions at the last build (for the skin criterion).
    pub x0: Vec<V3>,
    /// Number of builds so far.
    pub builds: u64,
}

impl NeighbourList {
    /// The colour of slab `s` (0, 1, or 2 for the last of an odd number of slabs that wrap):
    /// slabs of one colour write disjoint particles (their own and the next slab's).
    #[inline]
    pub fn slab_colour(&self, s: usize) -> usize {
        let n = self.slab_start.len() - 1;
        if self.slab_wrap && n % 2 == 1 && s == n - 1 {
            2
        } else {
            s % 2
        }
    }

    /// Checks that every pair's second member lies in its first member's slab or the next:
    /// what the parallel contact loop relies on for disjoint writes.
    pub fn check_slabs(&self) -> Result<()> {
        let ns = self.slab_start.len().saturating_sub(1);
        let n = *self.slab_start.last().unwrap_or(&0) as usize;
        if self.first.len() != n + 1 || self.slab_start.first().copied().unwrap_or(0) != 0 {
            bail!(
                "neighbour list: {} pair offsets and slabs ending at {n}: inconsistent",
                self.first.len()
            );
        }
        let mut slab_of = vec![0u32; n];
        for s in 0..ns {
            let (a, b) = (self.slab_start[s] as usize, self.slab_start[s + 1] as usize);
            if a > b || b > n {
                bail!("neighbour list: slab {s} spans {a}..{b} of {n} particles");
            }
            slab_of[a..b].fill(s as u32);
        }
        for s in 0..ns {
            let (a, b) = (self.slab_start[s] as usize, self.slab_start[s + 1] as usize);
            for k in self.first[a] as usize..self.first[b] as usize {
                let j = self.pairs[k][1] as usize;
                let sj = *slab_of.get(j).unwrap_or(&u32::MAX) as usize;
                let next = if s + 1 < ns {
                    s + 1
                } else if self.slab_wrap {
                    0
                } else {
                    s
                };
                if sj != s && sj != next {
                    bail!("neighbour list: pair {k} joins slab {s} to slab {sj}: expected {s} or {next}");
                }
            }
        }
        Ok(())
    }
}

/// Cell grid of a build.
#[derive(Debug, Clone, Copy)]
struct Grid {
    origin: V3,
    inv_size: V3,
    dims: [usize; 3],
    /// Axes from fastest to slowest in the cell order (the slowest cuts the slabs).
    ax: [usize; 3],
}

impl Grid {
    #[inline(always)]
    fn cell_of(&self, x: &V3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = ((x[k] - self.origin[k]) * self.inv_size[k]).floor();
            c[k] = if f < 0.0 {
                0
            } else {
                (f as usize).min(self.dims[k] - 1)
            };
        }
        c
    }

    #[inline(always)]
    fn linear(&self, c: [usize; 3]) -> usize {
        let [a, b, z] = self.ax;
        c[a] + self.dims[a] * (c[b] + self.dims[b] * c[z])
    }
}

/// The 13 forward cell offsets of a half stencil (plus the own cell, handled apart), along the
/// (fastest, middle, slowest) axes of the cell order: none reaches beyond the next slab.
const HALF_STENCIL: [[i32; 3]; 13] = [
    [1, 0, 0],
    [-1, 1, 0],
    [0, 1, 0],
    [1, 1, 0],
    [-1, -1, 1],
    [0, -1, 1],
    [1, -1, 1],
    [-1, 0, 1],
    [0, 0, 1],
    [1, 0, 1],
    [-1, 1, 1],
    [0, 1, 1],
    [1, 1, 1],
];

impl NeighbourList {
    pub fn new(skin: f64, roll_on: bool) -> Self {
        NeighbourList {
            skin,
            roll_on,
            ..Default::default()
        }
    }

    /// True when some particle moved more than skin/2 since the last build, or particles
    /// were added or removed.
    pub fn needs_rebuild(&self, p: &Particles) -> bool {
        if self.x0.len() != p.len() || self.builds == 0 {
            return true;
        }
        let lim2 = 0.25 * self.skin * self.skin;
        p.x.par_iter()
            .zip(self.x0.par_iter())
            .with_min_len(4096)
            .any(|(x, x0)| (x - x0).norm_squared() > lim2)
    }

    /// Rebuilds the list; returns the number of particles removed for leaving the domain.
    pub fn build(&mut self, p: &mut Particles, dom: &Domain) -> Result<usize> {
        let n_old = p.len();
        // removal of particles outside, wrapping of periodic coordinates
        let mut keep = vec![true; n_old];
        for i in 0..n_old {
            if dom.outside(&p.x[i]) || !p.x[i].iter().all(|c| c.is_finite()) {
                keep[i] = false;
            } else {
                dom.wrap(&mut p.x[i]);
            }
        }
        // grid: cells at least as large as the longest cut-off
        let cut = 2.0 * p.max_radius() + self.skin;
        let len = dom.length();
        let mut dims = [1usize; 3];
        let mut inv_size = V3::zeros();
        for k in 0..3 {
            let nk = ((len[k] / cut).floor() as usize).clamp(1, 1 << 10);
            if dom.periodic[k] && nk < 3 && n_old > 0 {
                bail!(
                    "the periodic domain is {:.4e} m long along axis {k}: expected at least 3 neighbour cut-offs (3 x {:.4e} m = 2 r_max + skin)",
                    len[k],
                    cut
                );
            }
            dims[k] = nk;
            inv_size[k] = nk as f64 / len[k];
        }
        // keep total cell count moderate for very sparse scenes
        while dims[0] * dims[1] * dims[2] > 4 * n_old.max(1024) {
            let k = (0..3).max_by_key(|&k| dims[k]).unwrap();
            if dims[k] <= 3 {
                break;
            }
            dims[k] = dims[k].div_ceil(2);
            inv_size[k] = dims[k] as f64 / len[k];
        }
        // the slowest axis of the cell order (the slab axis): the one the particles span with
        // the most cells, so that there are many slabs to share between threads
        let mut grid = Grid {
            origin: dom.min,
            inv_size,
            dims,
            ax: [0, 1, 2],
        };
        let (mut lo, mut hi) = ([usize::MAX; 3], [0usize; 3]);
        for i in 0..n_old {
            if keep[i] {
                let c = grid.cell_of(&p.x[i]);
                for k in 0..3 {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
        }
        let span = |k: usize| if hi[k] >= lo[k] { hi[k] - lo[k] + 1 } else { 0 };
        let slow = (0..3).rev().max_by_key(|&k| span(k)).unwrap_or(2);
        let rest: Vec<usize> = (0..3).filter(|&k| k != slow).collect();
        grid.ax = [rest[0], rest[1], slow];
        // The slabs: threads share each colour's slabs by their pairs, so an even number of
        // equal slabs per colour balances 2 or 4 threads. Along a closed axis the cells span
        // the particles only (no empty slabs at the ends); their count is rounded down to a
        // multiple of 4 (wider cells, still at least one cut-off: the same pairs).
        let mut extent = len[slow];
        if !dom.periodic[slow] && hi[slow] >= lo[slow] {
            let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
            for i in 0..n_old {
                if keep[i] {
                    a = a.min(p.x[i][slow]);
                    b = b.max(p.x[i][slow]);
                }
            }
            grid.origin[slow] = a;
            extent = b - a;
            dims[slow] = ((extent / cut).floor() as usize).clamp(1, 1 << 10);
        }
        if dims[slow] >= 8 {
            dims[slow] -= dims[slow] % 4;
        }
        // cells at least one cut-off wide (one cell when the particles lie in a thinner layer)
        grid.inv_size[slow] = if extent > cut {
            dims[slow] as f64 / extent
        } else {
            1.0 / cut
        };
        grid.dims = dims;
        let grid = grid;
        let n_cells = dims[0] * dims[1] * dims[2];

        // counting sort by cell: the new order of particles
        let cell: Vec<u32> =
            p.x.iter()
                .map(|x| grid.linear(grid.cell_of(x)) as u32)
                .collect();
        let mut cell_start = vec![0u32; n_cells + 1];
        for i in 0..n_old {
            if keep[i] {
                cell_start[cell[i] as usize + 1] += 1;
            }
        }
        for c in 0..n_cells {
            cell_start[c + 1] += cell_start[c];
        }
        let n_new = cell_start[n_cells] as usize;
        let mut fill = cell_start.clone();
        let mut order = vec![0u32; n_new];
        let mut new_of_old = vec![u32::MAX; n_old];
        for i in 0..n_old {
            if keep[i] {
                let c = cell[i] as usize;
                order[fill[c] as usize] = i as u32;
                new_of_old[i] = fill[c];
                fill[c] += 1;
            }
        }

        // contact histories to carry: keyed by the smaller new index of the pair
        let mut carry_count = vec![0u32; n_new + 1];
        let mut carried: Vec<(u32, u32, usize)> = Vec::new();
        for (k, pr) in self.pairs.iter().enumerate() {
            let has_hist =
                self.shear[k] != V3::zeros() || (self.roll_on && self.roll[k] != V3::zeros());
            if !has_hist {
                continue;
            }
            let (a, b) = (new_of_old[pr[0] as usize], new_of_old[pr[1] as usize]);
            if a == u32::MAX || b == u32::MAX {
                continue;
            }
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            carry_count[lo as usize + 1] += 1;
            carried.push((lo, hi, k));
        }
        for i in 0..n_new {
            carry_count[i + 1] += carry_count[i];
        }
        let mut carry = vec![(0u32, V3::zeros(), V3::zeros()); carried.len()];
        {
            let mut cf = carry_count.clone();
            for &(lo, hi, k) in &carried {
                let r = if self.roll_on {
                    self.roll[k]
                } else {
                    V3::zeros()
                };
                carry[cf[lo as usize] as usize] = (hi, self.shear[k], r);
                cf[lo as usize] += 1;
            }
        }

        p.permute(&order);
        let removed = n_old - n_new;

        // pair search over the own cell and the forward half stencil
        let x = &p.x;
        let rad = &p.radius;
        let skin = self.skin;
        let chunk = 2048usize;
        let per_chunk: Vec<(Vec<u32>, Vec<[u32; 2]>)> = (0..n_new.div_ceil(chunk))
            .into_par_iter()
            .map(|ch| {
                let lo = ch * chunk;
                let hi = (lo + chunk).min(n_new);
                let mut counts = Vec::with_capacity(hi - lo);
                let mut prs = Vec::new();
                for i in lo..hi {
                    let before = prs.len();
                    let ci = grid.cell_of(&x[i]);
                    let own = grid.linear(ci);
                    let test = |j: usize, prs: &mut Vec<[u32; 2]>| {
                        let d = dom.delta(&x[i], &x[j]);
                        let rc = rad[i] + rad[j] + skin;
                        if d.norm_squared() < rc * rc {
                            prs.push([i as u32, j as u32]);
                        }
                    };
                    for j in (i + 1)..cell_start[own + 1] as usize {
                        test(j, &mut prs);
                    }
                    'stencil: for off in HALF_STENCIL.iter() {
                        let mut c = [0usize; 3];
                        for (m, &k) in grid.ax.iter().enumerate() {
                            let v = ci[k] as i64 + off[m] as i64;
                            let d = dims[k] as i64;
                            if v < 0 || v >= d {
                                if dom.periodic[k] {
                                    c[k] = v.rem_euclid(d) as usize;
                                } else {
                                    continue 'stencil;
                                }
                            } else {
                                c[k] = v as usize;
                            }
                        }
                        let lc = grid.linear(c);
                        if lc == own {
                            continue;
                        }
                        for j in cell_start[lc] as usize..cell_start[lc + 1] as usize {
                            test(j, &mut prs);
                        }
                    }
                    counts.push((prs.len() - before) as u32);
                }
                (counts, prs)
            })
            .collect();

        let total: usize = per_chunk.iter().map(|c| c.1.len()).sum();
        self.pairs.clear();
        self.pairs.reserve(total);
        self.first.clear();
        self.first.push(0);
        for (counts, prs) in per_chunk {
            for c in counts {
                let last = *self.first.last().unwrap();
                self.first.push(last + c);
            }
            self.pairs.extend_from_slice(&prs);
        }

        // histories back onto their pairs
        self.shear = vec![V3::zeros(); total];
        self.roll = if self.roll_on {
            vec![V3::zeros(); total]
        } else {
            Vec::new()
        };
        if !carry.is_empty() {
            for (k, pr) in self.pairs.iter().enumerate() {
                let (lo, hi) = if pr[0] < pr[1] {
                    (pr[0], pr[1])
                } else {
                    (pr[1], pr[0])
                };
                let range =
                    carry_count[lo as usize] as usize..carry_count[lo as usize + 1] as usize;
                if let Some(c) = carry[range].iter().find(|c| c.0 == hi) {
                    self.shear[k] = c.1;
                    if self.roll_on {
                        self.roll[k] = c.2;
                    }
                }
            }
        }

        // slabs: the cell layers across the slowest axis
        let layer = dims[grid.ax[0]] * dims[grid.ax[1]];
        let n_slabs = dims[grid.ax[2]];
        self.slab_start = (0..=n_slabs).map(|s| cell_start[s * layer]).collect();
        self.slab_wrap = dom.periodic[grid.ax[2]];
        self.check_slabs()?;
        self.x0 = p.x.clone();
        self.builds += 1;
        Ok(removed)
    }
}
