//! The sampled voidage models' geometry: a particle's sample points (`divided`'s 29 points,
//! `bigParticle`'s cubic lattice) located in the cells and turned into cell weights, with the
//! plane-by-plane shortcut for simple cells and the Cartesian grid's direct path.

use super::*;

/// Locates the particle's sample points x + r s_k, appends one (cell, weight) per distinct cell
/// with weight = points in the cell / points inside the mesh, and returns the number of points
/// outside the mesh.
///
/// In a simple (convex, planar) centre cell only the faces within `reach` are tested, plane by
/// plane over all samples at once (a branch-free loop over the samples' coordinates, `soa`),
/// which tags each point with the set of faces it crosses. The first point of each set is
/// located by a walk from the cell across one of those faces, and the cell found (when also
/// simple) gets its own list of near planes, so later points of the same set are checked
/// against a few planes instead of walked. Every point is still tested exactly: a point that
/// fails the check of its set's cell falls back to the walk. A point outside the mesh is
/// located through its periodic image (`periodic`, none: no image), and the set of such a point
/// is not checked by planes (each of its points is located, through its image).
#[allow(clippy::too_many_arguments)]
pub(super) fn sample_weights(
    locator: &Locator,
    samples: &[Vector3<f64>],
    soa: &[Vec<f64>; 3],
    reach: f64,
    x: &Vector3<f64>,
    r: f64,
    centre_cell: u32,
    periodic: &[Option<(f64, f64)>; 3],
    buf: &mut ChunkBuf,
) -> usize {
    let start = buf.cells.len();
    let mut planes = std::mem::take(&mut buf.planes);
    let tol = locator.near_face_planes(centre_cell, x, reach, &mut planes);
    let n0 = planes.len();
    if tol.is_some() && n0 == 0 {
        // the ball of the samples lies in its (convex) cell: no need to locate them
        buf.cells.push(centre_cell);
        buf.weights.push(1.0);
        buf.planes = planes;
        return 0;
    }
    let mesh = locator.mesh();
    // where a walk starts for a point beyond `face` of the centre cell
    let across = |face: u32| {
        mesh.other_cell(face as usize, centre_cell)
            .unwrap_or(centre_cell)
    };
    let ns = samples.len();
    let mut inside = 0usize;
    match tol {
        Some(tol) if n0 <= 64 => {
            // crossing masks: bit k of masks[j] when sample j lies beyond near plane k
            let masks = &mut buf.masks;
            masks.clear();
            masks.resize(ns, 0);
            let [sx, sy, sz] = soa;
            for (k, p) in planes.iter().enumerate() {
                // r s.n > tol - dist  <=>  the point crosses the plane
                let (nx, ny, nz) = (p.normal.x * r, p.normal.y * r, p.normal.z * r);
                let t = tol - p.dist;
                for (m, ((x, y), z)) in masks.iter_mut().zip(sx.iter().zip(sy).zip(sz)) {
                    let proj = x * nx + y * ny + z * nz;
                    *m |= ((proj > t) as u64) << k;
                }
            }
            let sets = &mut buf.sets;
            sets.clear();
            let mut n_centre = 0usize;
            for j in 0..ns {
                let mask = masks[j];
                if mask == 0 {
                    n_centre += 1;
                    continue;
                }
                let o = samples[j] * r;
                let q = match sets.iter().position(|q| q.mask == mask) {
                    Some(q) => q,
                    None => {
                        // the set's first point: walk from across its first crossed face
                        let from = across(planes[mask.trailing_zeros() as usize].face);
                        // the cell across that face, tested through its own near planes (one
                        // pass for the test and the planes later points need); else a walk
                        let lo = planes.len();
                        let mut extra = std::mem::take(&mut buf.extra);
                        let mut t = locator.near_face_planes(from, x, reach, &mut extra);
                        let mut cell = from;
                        let hit =
                            t.is_some_and(|t| extra.iter().all(|p| p.dist + o.dot(&p.normal) <= t));
                        if !hit {
                            match locator.locate(&(x + o), Some(from)) {
                                Some(c) => {
                                    cell = c;
                                    t = locator.near_face_planes(c, x, reach, &mut extra);
                                }
                                None => {
                                    // through its periodic image, if any; the set's later
                                    // points are each located (no planes: t None)
                                    cell = periodic_image(periodic, &(x + o))
                                        .and_then(|q| locator.locate(&q, None))
                                        .unwrap_or(u32::MAX);
                                    t = None;
                                    extra.clear();
                                }
                            }
                        }
                        planes.extend_from_slice(&extra);
                        buf.extra = extra;
                        let range = lo..planes.len();
                        sets.push(CrossingSet {
                            mask,
                            cell,
                            tol: t,
                            planes: range,
                            count: 0,
                        });
                        let q = sets.len() - 1;
                        if cell != u32::MAX {
                            sets[q].count += 1;
                            inside += 1;
                        }
                        continue;
                    }
                };
                let set = &sets[q];
                // (no tolerance when the set's cell is not simple or outside the mesh)
                let same = set.tol.is_some_and(|t| {
                    planes[set.planes.clone()]
                        .iter()
                        .all(|p| p.dist + o.dot(&p.normal) <= t)
                });
                if same {
                    sets[q].count += 1;
                    inside += 1;
                } else {
                    // not where its set's first point was (a general mesh): walk
                    let from = across(planes[mask.trailing_zeros() as usize].face);
                    if let Some(c) = locate_wrapped(locator, periodic, &(x + o), Some(from)) {
                        inside += 1;
                        add_count(&mut buf.cells, &mut buf.weights, start, c, 1);
                    }
                }
            }
            inside += n_centre;
            if n_centre > 0 {
                add_count(
                    &mut buf.cells,
                    &mut buf.weights,
                    start,
                    centre_cell,
                    n_centre,
                );
            }
            for q in 0..buf.sets.len() {
                let (c, n) = (buf.sets[q].cell, buf.sets[q].count);
                if n > 0 {
                    add_count(&mut buf.cells, &mut buf.weights, start, c, n);
                }
            }
        }
        _ => {
            for s in samples {
                let o = s * r;
                let cell = match tol {
                    Some(tol) => match planes.iter().find(|p| p.dist + o.dot(&p.normal) > tol) {
                        None => Some(centre_cell),
                        Some(p) => {
                            locate_wrapped(locator, periodic, &(x + o), Some(across(p.face)))
                        }
                    },
                    None => locate_wrapped(locator, periodic, &(x + o), Some(centre_cell)),
                };
                if let Some(c) = cell {
                    inside += 1;
                    add_count(&mut buf.cells, &mut buf.weights, start, c, 1);
                }
            }
        }
    }
    buf.planes = planes;
    counts_to_weights(buf, start, centre_cell, inside, ns)
}

/// Turns a particle's point counts (entries from `start`) into weights, `inside` points in
/// all; returns the points outside the mesh.
pub(super) fn counts_to_weights(
    buf: &mut ChunkBuf,
    start: usize,
    centre_cell: u32,
    inside: usize,
    ns: usize,
) -> usize {
    if inside == 0 {
        // no point inside although the centre is (a point on the boundary): all to the centre cell
        buf.cells.push(centre_cell);
        buf.weights.push(1.0);
        return ns;
    }
    let inv = 1.0 / inside as f64;
    for w in &mut buf.weights[start..] {
        *w *= inv;
    }
    ns - inside
}

/// `sample_weights` on a Cartesian grid (the same cells and weights, see
/// [`cartesian`](crate::coupling::cartesian)); returns the points outside the mesh.
#[allow(clippy::too_many_arguments)]
pub(super) fn grid_weights(
    grid: &CartesianGrid,
    locator: &Locator,
    soa: &[Vec<f64>; 3],
    reach: f64,
    x: &Vector3<f64>,
    r: f64,
    centre_cell: u32,
    wrap: [bool; 3],
    buf: &mut ChunkBuf,
    ns: usize,
) -> usize {
    let start = buf.cells.len();
    match bin_samples(
        grid,
        locator,
        soa,
        reach,
        x,
        r,
        centre_cell,
        wrap,
        &mut buf.cells,
        &mut buf.weights,
    ) {
        // no face near: every point in the centre cell
        None => {
            buf.cells.push(centre_cell);
            buf.weights.push(1.0);
            0
        }
        Some(inside) => counts_to_weights(buf, start, centre_cell, inside, ns),
    }
}

/// Adds `n` points to cell `c` in the particle's list (entries from `start`): counts first,
/// turned into weights at the end; distinct cells are few, a scan is cheapest.
#[inline]
pub(super) fn add_count(
    cells: &mut Vec<u32>,
    weights: &mut Vec<f64>,
    start: usize,
    c: u32,
    n: usize,
) {
    match cells[start..].iter().position(|&d| d == c) {
        Some(k) => weights[start + k] += n as f64,
        None => {
            cells.push(c);
            weights.push(n as f64);
        }
    }
}

/// Radius of the outer sphere of shell k holding the first `n_inner` of `n` equal-volume parts:
/// rho = (n_inner / n)^(1/3) (unit sphere).
pub(super) fn shell_radius(n_inner: usize, n: usize) -> f64 {
    (n_inner as f64 / n as f64).cbrt()
}

/// Radius halving the volume between shells of radii a and b: ((a^3 + b^3) / 2)^(1/3).
pub(super) fn volume_median_radius(a: f64, b: f64) -> f64 {
    ((a * a * a + b * b * b) / 2.0).cbrt()
}

/// The 29 sample points of `divided` on the unit sphere: the centre (for the core ball of
/// volume 1/29), 8 cube-vertex directions turned 45 degrees about z (shell holding 8/29), and
/// the 20 vertices of a dodecahedron (outer shell, 20/29); each shell's points sit at the radius
/// that halves the shell's volume. Every point stands for 1/29 of the volume; the set is
/// centrally symmetric (first moment zero) with an isotropic second moment.
pub fn divided_points() -> Vec<Vector3<f64>> {
    let n = 29;
    let rho0 = shell_radius(1, n);
    let rho1 = shell_radius(9, n);
    let (r1, r2) = (
        volume_median_radius(rho0, rho1),
        volume_median_radius(rho1, 1.0),
    );
    let mut pts = vec![Vector3::zeros()];
    // cube vertices (+-1, +-1, +-1)/sqrt3 turned by 45 degrees about z
    let s2 = std::f64::consts::SQRT_2;
    for &(x, y) in &[(s2, 0.0), (-s2, 0.0), (0.0, s2), (0.0, -s2)] {
        for z in [1.0, -1.0] {
            pts.push(Vector3::new(x, y, z).normalize() * r1);
        }
    }
    // dodecahedron: (+-1, +-1, +-1), (0, +-1/phi, +-phi) and cyclic permutations
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    for x in [1.0, -1.0] {
        for y in [1.0, -1.0] {
            for z in [1.0, -1.0] {
                pts.push(Vector3::new(x, y, z).normalize() * r2);
            }
        }
    }
    for a in [1.0 / phi, -1.0 / phi] {
        for b in [phi, -phi] {
            pts.push(Vector3::new(0.0, a, b).normalize() * r2);
            pts.push(Vector3::new(a, b, 0.0).normalize() * r2);
            pts.push(Vector3::new(b, 0.0, a).normalize() * r2);
        }
    }
    pts
}

/// Points of the cubic lattice ((i + 1/2) 2/n - 1, ...) for i, j, k in 0..n that lie inside the
/// unit sphere: the `bigParticle` samples, each standing for an equal share of the volume.
pub fn lattice_points(n: usize) -> Vec<Vector3<f64>> {
    let h = 2.0 / n as f64;
    let coord = |i: usize| (i as f64 + 0.5) * h - 1.0;
    let mut pts = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let p = Vector3::new(coord(i), coord(j), coord(k));
                if p.norm_squared() <= 1.0 {
                    pts.push(p);
                }
            }
        }
    }
    pts
}
