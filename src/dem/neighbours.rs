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

/// The `neighbours` section of the case.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeighbourSpec {
    /// Verlet skin as a fraction of the largest particle diameter.
    #[serde(default = "default_skin")]
    pub skin: f64,
}

impl Default for NeighbourSpec {
    fn default() -> Self {
        NeighbourSpec {
            skin: default_skin(),
        }
    }
}

fn default_skin() -> f64 {
    0.3
}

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
    /// The particles with pairs are `0..n_pairing`; those after have none (no pair names
    /// them: `dust.rs` removes from that block without a build).
    pub n_pairing: usize,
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
            // for y >= 0 the truncating cast is the floor: no libm call (baseline x86-64 has
            // no rounding instruction); a negative or NaN y gives cell 0, as before
            let y = (x[k] - self.origin[k]) * self.inv_size[k];
            c[k] = if y < 0.0 {
                0
            } else {
                (y as usize).min(self.dims[k] - 1)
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

/// The particles of cell `lc`'s forward half stencil (the 13 cells after it: +1 along the
/// fastest axis; the next row's three; the next layer's nine), as runs of contiguous particle
/// indices: the cells of one row are consecutive in the cell order, so a row's up to three
/// cells are one run (two where a periodic axis wraps). Returns the end of the first run,
/// which starts inside the own cell (pairs j > i of the own cell and its forward neighbour);
/// the other runs go to `runs`. No cell appears twice (periodic axes have at least 3 cells).
fn forward_runs(
    grid: &Grid,
    dom: &Domain,
    lc: usize,
    cell_start: &[u32],
    runs: &mut Vec<(u32, u32)>,
) -> usize {
    let [fa, fb, fz] = grid.ax;
    let (na, nb, nz) = (grid.dims[fa], grid.dims[fb], grid.dims[fz]);
    let (pa, pb, pz) = (dom.periodic[fa], dom.periodic[fb], dom.periodic[fz]);
    let a = lc % na;
    let b = (lc / na) % nb;
    let z = lc / (na * nb);
    let row = |b: usize, z: usize| (b + nb * z) * na;
    runs.clear();
    // the cells lo..hi (clamped, or wrapped along a periodic fastest axis) of a row, as runs
    let push_row = |runs: &mut Vec<(u32, u32)>, base: usize, lo: isize, hi: isize| {
        let mut add = |c0: usize, c1: usize| {
            let (s0, s1) = (cell_start[base + c0], cell_start[base + c1]);
            if s1 > s0 {
                runs.push((s0, s1));
            }
        };
        if pa {
            if lo < 0 {
                add(na - 1, na);
                add(0, hi as usize);
            } else if hi > na as isize {
                add(lo as usize, na);
                add(0, hi as usize - na);
            } else {
                add(lo as usize, hi as usize);
            }
        } else {
            add(lo.max(0) as usize, hi.min(na as isize) as usize);
        }
    };
    // own row: the own cell (j > i, by the caller) and the next one
    let own_end;
    if a + 1 < na {
        own_end = cell_start[lc + 2] as usize;
    } else {
        own_end = cell_start[lc + 1] as usize;
        if pa {
            push_row(runs, row(b, z), 0, 1);
        }
    }
    let a = a as isize;
    // the next row of this layer
    if b + 1 < nb {
        push_row(runs, row(b + 1, z), a - 1, a + 2);
    } else if pb {
        push_row(runs, row(0, z), a - 1, a + 2);
    }
    // the three rows around b in the next layer
    let z1 = if z + 1 < nz {
        Some(z + 1)
    } else if pz {
        Some(0)
    } else {
        None
    };
    if let Some(z1) = z1 {
        for db in [-1isize, 0, 1] {
            let bb = b as isize + db;
            let bb = if bb < 0 {
                if pb {
                    nb - 1
                } else {
                    continue;
                }
            } else if bb as usize >= nb {
                if pb {
                    0
                } else {
                    continue;
                }
            } else {
                bb as usize
            };
            push_row(runs, row(bb, z1), a - 1, a + 2);
        }
    }
    own_end
}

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

    /// Renumbers the listed pairs and build positions after the particles were reordered by
    /// a permutation (new particle k is old particle `order[k]`). The offsets and slabs are
    /// stale until the next `build`, which must come before the next force evaluation; it
    /// carries the springs by the renumbered pairs.
    pub fn renumber(&mut self, order: &[u32]) {
        let mut new_of_old = vec![u32::MAX; order.len()];
        for (k, &o) in order.iter().enumerate() {
            new_of_old[o as usize] = k as u32;
        }
        assert!(
            new_of_old.iter().all(|&k| k != u32::MAX),
            "renumber: the order is not a permutation"
        );
        for pr in &mut self.pairs {
            *pr = [new_of_old[pr[0] as usize], new_of_old[pr[1] as usize]];
        }
        if self.x0.len() == order.len() {
            self.x0 = crate::dem::particles::gather(&self.x0, order);
        }
    }

    /// Rebuilds the list; returns the number of particles removed (for leaving the domain,
    /// or marked in `gone`) and the permutation applied to the particles (new particle k was
    /// particle `order[k]`). Particles marked in `no_pairs` (dust without pair contacts; empty
    /// slices: none) are sorted after all others, by cell in a block of their own, and get no
    /// pairs: the pair search never visits them; the last slab reaches over them.
    pub fn build(
        &mut self,
        p: &mut Particles,
        dom: &Domain,
        gone: &[bool],
        no_pairs: &[bool],
    ) -> Result<(usize, Vec<u32>)> {
        let n_old = p.len();
        // removal of particles outside, wrapping of periodic coordinates; the bounds of the
        // particles kept
        let mut keep = vec![true; n_old];
        let (mut x_lo, mut x_hi) = (V3::repeat(f64::INFINITY), V3::repeat(f64::NEG_INFINITY));
        let mut any_kept = false;
        for i in 0..n_old {
            if dom.outside(&p.x[i])
                || !p.x[i].iter().all(|c| c.is_finite())
                || gone.get(i).copied().unwrap_or(false)
            {
                keep[i] = false;
            } else {
                dom.wrap(&mut p.x[i]);
                x_lo = x_lo.inf(&p.x[i]);
                x_hi = x_hi.sup(&p.x[i]);
                any_kept = true;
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
        let (lo, hi) = (grid.cell_of(&x_lo), grid.cell_of(&x_hi));
        let span = |k: usize| if any_kept { hi[k] - lo[k] + 1 } else { 0 };
        let slow = (0..3).rev().max_by_key(|&k| span(k)).unwrap_or(2);
        let rest: Vec<usize> = (0..3).filter(|&k| k != slow).collect();
        grid.ax = [rest[0], rest[1], slow];
        // The slabs: threads share each colour's slabs by their pairs, so an even number of
        // equal slabs per colour balances 2 or 4 threads. Along a closed axis the cells span
        // the particles only (no empty slabs at the ends); their count is rounded down to a
        // multiple of 4 (wider cells, still at least one cut-off: the same pairs).
        let mut extent = len[slow];
        if !dom.periodic[slow] && any_kept {
            grid.origin[slow] = x_lo[slow];
            extent = x_hi[slow] - x_lo[slow];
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

        // counting sort by cell: the new order of particles (those without pairs after all
        // others, keyed n_cells + their cell)
        let cell: Vec<u32> = (p.x.iter().enumerate())
            .map(|(i, x)| {
                let c = grid.linear(grid.cell_of(x));
                (if no_pairs.get(i).copied().unwrap_or(false) {
                    n_cells + c
                } else {
                    c
                }) as u32
            })
            .collect();
        let mut cell_start = vec![0u32; 2 * n_cells + 1];
        for i in 0..n_old {
            if keep[i] {
                cell_start[cell[i] as usize + 1] += 1;
            }
        }
        for c in 0..2 * n_cells {
            cell_start[c + 1] += cell_start[c];
        }
        let n_new = cell_start[2 * n_cells] as usize;
        // the particles with pair contacts: 0..n_pairing
        let n_pairing = cell_start[n_cells] as usize;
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

        // pair search over the own cell and the forward half stencil, cell by cell: the
        // stencil's cells merged into runs of contiguous particles (see `forward_runs`)
        let x = &p.x;
        let rad = &p.radius;
        let skin = self.skin;
        let cells_per_chunk = (2048 * n_cells).div_ceil(n_pairing.max(1)).max(1);
        let per_chunk: Vec<(Vec<u32>, Vec<[u32; 2]>)> = (0..n_cells.div_ceil(cells_per_chunk))
            .into_par_iter()
            .map(|ch| {
                let c_lo = ch * cells_per_chunk;
                let c_hi = (c_lo + cells_per_chunk).min(n_cells);
                let n_here = (cell_start[c_hi] - cell_start[c_lo]) as usize;
                let mut counts = Vec::with_capacity(n_here);
                let mut prs = Vec::with_capacity(n_here * 8);
                let mut runs = Vec::with_capacity(16);
                for lc in c_lo..c_hi {
                    let (a, b) = (cell_start[lc] as usize, cell_start[lc + 1] as usize);
                    if a == b {
                        continue;
                    }
                    let own_end = forward_runs(&grid, dom, lc, &cell_start, &mut runs);
                    for i in a..b {
                        let before = prs.len();
                        let xi = x[i];
                        let ri = rad[i] + skin;
                        let mut test = |j: usize| {
                            let d = dom.delta(&xi, &x[j]);
                            let rc = ri + rad[j];
                            if d.norm_squared() < rc * rc {
                                prs.push([i as u32, j as u32]);
                            }
                        };
                        for j in i + 1..own_end {
                            test(j);
                        }
                        for &(lo, hi) in &runs {
                            for j in lo as usize..hi as usize {
                                test(j);
                            }
                        }
                        counts.push((prs.len() - before) as u32);
                    }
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
        // no pairs for the particles after n_pairing
        let last = *self.first.last().unwrap();
        self.first.resize(n_new + 1, last);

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
        // the last slab reaches over the particles without pairs
        if let Some(end) = self.slab_start.last_mut() {
            *end = n_new as u32;
        }
        self.slab_wrap = dom.periodic[grid.ax[2]];
        self.check_slabs()?;
        self.x0 = p.x.clone();
        self.n_pairing = n_pairing;
        self.builds += 1;
        Ok((removed, order))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::rng::Rng;

    /// The list holds exactly the pairs closer than r_i + r_j + skin (minimum image along
    /// periodic axes), each once: brute force over all pairs, polydisperse spheres, on a closed
    /// box, a box periodic along x only, and a fully periodic box with 3 cells along one axis.
    #[test]
    fn list_equals_brute_force_pairs() {
        let cases: [(V3, [bool; 3]); 3] = [
            (V3::new(0.012, 0.009, 0.007), [false; 3]),
            (V3::new(0.012, 0.009, 0.007), [true, false, false]),
            (V3::new(0.012, 0.0045, 0.009), [true, true, true]),
        ];
        for (k, (len, periodic)) in cases.iter().enumerate() {
            let dom = Domain::new(V3::zeros(), *len, *periodic);
            let mut p = Particles::default();
            let mut rng = Rng::new(3 + k as u64);
            for _ in 0..1500 {
                let x = V3::new(
                    rng.uniform() * len[0],
                    rng.uniform() * len[1],
                    rng.uniform() * len[2],
                );
                p.push(x, V3::zeros(), 0.0002 + 0.0003 * rng.uniform(), 2500.0, 0);
            }
            let mut nbr = NeighbourList::new(0.0002, false);
            nbr.build(&mut p, &dom, &[], &[]).unwrap();
            let mut listed: Vec<(u32, u32)> = nbr
                .pairs
                .iter()
                .map(|&[i, j]| (i.min(j), i.max(j)))
                .collect();
            listed.sort_unstable();
            let n_listed = listed.len();
            listed.dedup();
            assert_eq!(listed.len(), n_listed, "case {k}: a pair listed twice");
            let mut brute = Vec::new();
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    let rc = p.radius[i] + p.radius[j] + nbr.skin;
                    if dom.delta(&p.x[i], &p.x[j]).norm() < rc * (1.0 - 1e-12) {
                        brute.push((i as u32, j as u32));
                    }
                }
            }
            // pairs within round-off of the cut-off may go either way; none else may differ
            let listed_set: std::collections::HashSet<_> = listed.iter().copied().collect();
            let missing = brute.iter().filter(|pr| !listed_set.contains(pr)).count();
            let brute_loose: std::collections::HashSet<_> = (0..p.len())
                .flat_map(|i| (i + 1..p.len()).map(move |j| (i, j)))
                .filter(|&(i, j)| {
                    let rc = p.radius[i] + p.radius[j] + nbr.skin;
                    dom.delta(&p.x[i], &p.x[j]).norm() < rc * (1.0 + 1e-12)
                })
                .map(|(i, j)| (i as u32, j as u32))
                .collect();
            let extra = listed.iter().filter(|pr| !brute_loose.contains(pr)).count();
            assert!(brute.len() > 1500, "case {k}: only {} pairs", brute.len());
            assert_eq!(
                (missing, extra),
                (0, 0),
                "case {k}: {} brute-force pairs",
                brute.len()
            );
        }
    }
}
