//! `kernel` voidage: each particle's volume spread by a kernel of fixed physical width and
//! integrated exactly over the fluid cells; one set of weights for the voidage, the fluid at the
//! particle and the force's reaction (issue 16: a mesh-independent, two-scale voidage).
//!
//! The idea is the two-grid / kernel coarse graining of the literature, written here from the
//! equations: the particle phase is averaged over a length set in metres, not over the fluid
//! cell, and mapped back onto the fluid cells conservatively (Deb & Tafti 2013, "A novel two-grid
//! formulation for fluid-particle systems using the discrete element method", Powder Technol.
//! 246, 601-616: particle data on a grid coarser than the fluid's; Sun & Xiao 2015, Int. J.
//! Multiphase Flow 77, 142-157: kernel-based coarse graining with a bandwidth independent of the
//! mesh, walls by mirror images; Capecelatro & Desjardins 2013, J. Comput. Phys. 238, 1-31: a
//! filter width of a few diameters). Here the coarse scale is the kernel itself, so it carries no
//! lattice of its own (a coarse grid would lock the bed to its own cells instead):
//!
//! ```text
//!   K(t) = max(0, 1 - |t|/b) / b                       per axis, a tent of half-width b
//!                                                        (full width at half maximum b)
//!   k_a(x, [lo, hi]) = G(hi - x) - G(lo - x)            G the tent's integral:
//!   G(t) = 0 (t <= -b),  (t + b)^2 / (2 b^2) (t <= 0),  1 - (b - t)^2 / (2 b^2) (t < b),  1
//!   w_pc = prod_a [k_a(x_a) + k_a(2 A_a - x_a) + k_a(2 B_a - x_a)]   over cell c's interval
//! ```
//!
//! The last two terms are the mirror images of the particle in the mesh's lower and upper
//! bounds A_a, B_a (walls, inlet, outlet): the part of the kernel beyond a bound is folded back
//! inside, so sum_c w_pc = 1 and a uniform particle density gives a uniform alpha up to the
//! walls (b must be below the mesh's width along every axis, so one image per side suffices).
//! Along a periodic axis (the mesh spanning the periodic box, issue 11) the images are x -+ L
//! instead, unmirrored: the part of the tent beyond a periodic face lands in the cells at the
//! other end, as it would across an interior face.
//! Then, as for every model, Vp_c = sum_p w_pc V_p, alpha_c = 1 - Vp_c / V_c, the fluid at the
//! particle alpha_p = sum_c w_pc alpha_c and u_p = sum_c w_pc alpha_c U_c / alpha_p (the
//! superficial gather of `trilinear::TrilinearSampler`), and the drag's reaction D_c =
//! sum_p w_pc F_p: assignment and interpolation by one set of weights conserve momentum.
//!
//! Why: with `divided` a cell's alpha is the volume of the few particles whose sample points lie
//! in it, and with `trilinear` the particle is shared among the nearest cell centres: either way
//! the averaging length is the cell, and the bed of issue 16 layers with the cell layers (the
//! bands move with the mesh, cases/liquidBed README item 7). Here the averaging length is b on
//! every mesh finer than b; w_pc is continuous (piecewise quadratic, C1) in the particle's
//! position, so nothing a particle feels jumps at a face.
//!
//! Cartesian meshes only (the cells' intervals per axis). Cost: (2b/h + 1)^3 entries per
//! particle at most (64 at b = 6 mm on 4 mm cells), against 8 for trilinear.
//!
//! May import: `coupling::cartesian`.

use crate::coupling::cartesian::CartesianGrid;
use nalgebra::Vector3;

/// The tent's integral from -infinity to t, for a tent of half-width b (unit area).
#[inline]
pub fn tent_integral(t: f64, b: f64) -> f64 {
    if t <= -b {
        0.0
    } else if t <= 0.0 {
        (t + b) * (t + b) / (2.0 * b * b)
    } else if t < b {
        1.0 - (b - t) * (b - t) / (2.0 * b * b)
    } else {
        1.0
    }
}

/// The 1-D weight of the interval [lo, hi] for a particle at x, the kernel's parts beyond the
/// bounds [a, z] folded back inside (mirror images at 2a - x and 2z - x).
#[inline]
pub fn axis_weight(x: f64, lo: f64, hi: f64, a: f64, z: f64, b: f64) -> f64 {
    let part = |c: f64| tent_integral(hi - c, b) - tent_integral(lo - c, b);
    part(x) + part(2.0 * a - x) + part(2.0 * z - x)
}

/// The 1-D weights along a periodic axis of length L = z - a (the grid spanning it): the tent
/// of x and of its images x -+ L, no mirror, each cell [lo, hi] getting
/// sum_images G(hi - x') - G(lo - x'). Appends (index of the cell along the axis, weight).
fn periodic_axis(e: &[f64], x: f64, b: f64, list: &mut Vec<(usize, f64)>) {
    let (first, last) = (e[0], e[e.len() - 1]);
    let l = last - first;
    for image in [x, x - l, x + l] {
        // only the part of this image's tent within [first, last]
        if image + b <= first || image - b >= last {
            continue;
        }
        let i_lo = e.partition_point(|&f| f <= image - b).saturating_sub(1);
        let i_hi = e.partition_point(|&f| f < image + b).min(e.len() - 1);
        for i in i_lo..i_hi {
            let wt = tent_integral(e[i + 1] - image, b) - tent_integral(e[i] - image, b);
            if wt > 0.0 {
                match list.iter().position(|&(j, _)| j == i) {
                    Some(k) => list[k].1 += wt,
                    None => list.push((i, wt)),
                }
            }
        }
    }
}

/// Appends the (cell, weight) entries of a particle at `x` whose centre is in cell `c`, for a
/// tent of half-width `b` [m]: the cells within b of x along every axis, weights summing to 1 (a
/// cell missing from the grid gives its weight to `c`). Along the axes flagged in `wrap`
/// (periodic, the grid spanning the box) the part of the tent beyond a bound goes to the cells
/// at the other end (the periodic image of x) instead of being mirrored back (issue 11).
pub fn weights(
    grid: &CartesianGrid,
    x: &Vector3<f64>,
    c: u32,
    b: f64,
    wrap: [bool; 3],
    cells: &mut Vec<u32>,
    w: &mut Vec<f64>,
) {
    // per axis: the offsets from c of the cells the kernel reaches, and their 1-D weights
    let mut axis: [Vec<(i32, f64)>; 3] = Default::default();
    for (a, list) in axis.iter_mut().enumerate() {
        let e = &grid.edges[a];
        let (first, last) = (e[0], e[e.len() - 1]);
        let (lo, _) = grid.bounds(c, a);
        // c's index along a: its lower face in the sorted edges
        let i0 = e.partition_point(|&f| f < lo - 1e-12 * (last - first));
        if wrap[a] {
            let mut idx = Vec::new();
            periodic_axis(e, x[a], b, &mut idx);
            list.extend(idx.iter().map(|&(i, wt)| (i as i32 - i0 as i32, wt)));
            continue;
        }
        let i_lo = e.partition_point(|&f| f <= x[a] - b).saturating_sub(1);
        let i_hi = e.partition_point(|&f| f < x[a] + b).min(e.len() - 1);
        for i in i_lo..i_hi {
            let wt = axis_weight(x[a], e[i], e[i + 1], first, last, b);
            if wt > 0.0 {
                list.push((i as i32 - i0 as i32, wt));
            }
        }
    }
    let start = cells.len();
    cells.push(c);
    w.push(0.0);
    let mut kept = 0.0;
    for &(dx, wx) in &axis[0] {
        for &(dy, wy) in &axis[1] {
            for &(dz, wz) in &axis[2] {
                if [dx, dy, dz] == [0, 0, 0] {
                    continue;
                }
                // a cell missing from the grid: its weight stays with c
                if let Some(nb) = grid.neighbour(c, [dx, dy, dz]) {
                    let wt = wx * wy * wz;
                    cells.push(nb);
                    w.push(wt);
                    kept += wt;
                }
            }
        }
    }
    // the centre cell's weight: what the others leave (exactly 1 in total)
    w[start] = 1.0 - kept;
}
