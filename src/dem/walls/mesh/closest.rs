//! Closest point of a triangle to a point, with the region of the triangle it lies in.
//!
//! Algorithm: project p onto the triangle's plane, `q = p - n (n . (p - a))` with the unit
//! normal `n`; its barycentric weights are the signed sub-areas
//! `w_a = n . ((c - b) x (q - b)) / (2 A)` (and cyclically for b, c). When all are >= 0, q is
//! the closest point (region `Face`). Otherwise the closest point lies on the boundary, on an
//! edge opposite a negative weight (at most two such edges): on the segment `a + s (b - a)`
//! the closest point has `s = clamp((p - a) . (b - a) / |b - a|^2, 0, 1)`, an `Edge` when
//! 0 < s < 1, a `Vertex` at an end. The nearer candidate wins.
//!
//! Face-region distances are `|n . (p - a)|` exactly as for a plane wall through `a` with
//! normal `n`, so a sphere on a face sees the same overlap and normal as on that plane.

use super::V3;

/// Where on a triangle the closest point lies; edge k joins corners k and (k + 1) mod 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Region {
    /// The interior of the face.
    Face,
    /// Edge k (corners k and k + 1).
    Edge(u8),
    /// Corner k.
    Vertex(u8),
}

/// The closest point of a triangle to a point.
#[derive(Debug, Clone, Copy)]
pub struct Closest {
    /// The closest point [m].
    pub point: V3,
    /// Its region.
    pub region: Region,
    /// Squared distance from the query point [m^2].
    pub dist2: f64,
    /// Signed distance along the face normal, `n . (p - a)` [m].
    pub height: f64,
}

/// Closest point on the segment a + s (b - a): (point, s clamped to [0, 1], squared distance).
#[inline(always)]
fn on_segment(p: &V3, a: &V3, b: &V3) -> (V3, f64, f64) {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let s = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = a + ab * s;
    (q, s, (p - q).norm_squared())
}

/// Closest point of triangle `c` (corners) with unit normal `n` to point `p`.
#[inline(always)]
pub fn closest_point(p: &V3, c: &[V3; 3], n: &V3) -> Closest {
    let height = n.dot(&(p - c[0]));
    let q = p - n * height;
    // twice the signed sub-area opposite each corner, along n
    let w = [
        n.dot(&(c[2] - c[1]).cross(&(q - c[1]))),
        n.dot(&(c[0] - c[2]).cross(&(q - c[2]))),
        n.dot(&(c[1] - c[0]).cross(&(q - c[0]))),
    ];
    // a degenerate triangle (n = 0) has no face: its closest point is on its three segments
    let degenerate = n.norm_squared() == 0.0;
    if !degenerate && w[0] >= 0.0 && w[1] >= 0.0 && w[2] >= 0.0 {
        return Closest {
            point: q,
            region: Region::Face,
            dist2: height * height,
            height,
        };
    }
    let mut best = Closest {
        point: q,
        region: Region::Face,
        dist2: f64::INFINITY,
        height,
    };
    // corner j's weight negative: q is outside the edge opposite j, edge k = (j + 1) mod 3
    for j in 0..3 {
        if w[j] < 0.0 || degenerate {
            let k = (j + 1) % 3;
            let (a, b) = (&c[k], &c[(k + 1) % 3]);
            let (pt, s, d2) = on_segment(p, a, b);
            if d2 < best.dist2 {
                // at an end the point is the corner itself, exactly
                let (region, pt) = if s <= 0.0 {
                    (Region::Vertex(k as u8), *a)
                } else if s >= 1.0 {
                    (Region::Vertex(((k + 1) % 3) as u8), *b)
                } else {
                    (Region::Edge(k as u8), pt)
                };
                best = Closest {
                    point: pt,
                    region,
                    dist2: d2,
                    height,
                };
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::rng::Rng;

    fn tri() -> ([V3; 3], V3) {
        let c = [
            V3::new(0.1, -0.2, 0.3),
            V3::new(1.3, 0.1, 0.2),
            V3::new(0.4, 0.9, -0.1),
        ];
        let n = (c[1] - c[0]).cross(&(c[2] - c[0])).normalize();
        (c, n)
    }

    /// Brute force: the minimum over a fine barycentric lattice and the exact edge/vertex
    /// minima agrees with the algorithm, and the region matches the geometry.
    #[test]
    fn closest_point_is_the_minimum_and_region_is_right() {
        let (c, n) = tri();
        let mut rng = Rng::new(7);
        for _ in 0..20000 {
            let p = V3::new(
                rng.range(-1.0, 2.0),
                rng.range(-1.0, 2.0),
                rng.range(-1.0, 1.0),
            );
            let r = closest_point(&p, &c, &n);
            // exact minimum: the face projection if inside, else the three segments
            let mut best = f64::INFINITY;
            for k in 0..3 {
                best = best.min(on_segment(&p, &c[k], &c[(k + 1) % 3]).2);
            }
            let h = n.dot(&(p - c[0]));
            let q = p - n * h;
            let m = nalgebra::Matrix3::from_columns(&[c[1] - c[0], c[2] - c[0], n]);
            let bary = m.lu().solve(&(q - c[0])).unwrap();
            let inside = bary[0] >= 0.0 && bary[1] >= 0.0 && bary[0] + bary[1] <= 1.0;
            if inside {
                best = best.min(h * h);
            }
            assert!((r.dist2 - best).abs() <= 1e-12 * (1.0 + best), "{p:?}");
            assert!(((p - r.point).norm_squared() - r.dist2).abs() < 1e-12);
            match r.region {
                Region::Face => assert!(inside),
                Region::Edge(k) => {
                    let (a, b) = (c[k as usize], c[(k as usize + 1) % 3]);
                    // on the segment and the offset is perpendicular to it
                    assert!((r.point - a).cross(&(b - a)).norm() < 1e-12);
                    assert!((p - r.point).dot(&(b - a)).abs() < 1e-12);
                }
                Region::Vertex(k) => assert_eq!(r.point, c[k as usize]),
            }
        }
    }

    #[test]
    fn degenerate_triangle_is_its_segments() {
        let c = [
            V3::new(0.0, 0.0, 0.0),
            V3::new(1.0, 1.0, 0.0),
            V3::new(2.0, 2.0, 0.0),
        ];
        let r = closest_point(&V3::new(1.0, 0.0, 0.5), &c, &V3::zeros());
        assert!(
            matches!(r.region, Region::Edge(0) | Region::Edge(2)),
            "{:?}",
            r.region
        );
        assert!((r.point - V3::new(0.5, 0.5, 0.0)).norm() < 1e-15);
        assert!((r.dist2 - 0.75).abs() < 1e-15);
    }

    #[test]
    fn each_region_is_reached() {
        let (c, n) = tri();
        let centre = (c[0] + c[1] + c[2]) / 3.0;
        assert_eq!(
            closest_point(&(centre + n * 0.5), &c, &n).region,
            Region::Face
        );
        for k in 0..3 {
            let out = c[k] + (c[k] - centre) * 0.5 + n * 0.2;
            assert_eq!(closest_point(&out, &c, &n).region, Region::Vertex(k as u8));
            let mid = (c[k] + c[(k + 1) % 3]) * 0.5;
            let out = mid + (mid - centre) * 0.5 - n * 0.3;
            let r = closest_point(&out, &c, &n);
            assert_eq!(r.region, Region::Edge(k as u8));
            assert!((r.point - mid).norm() < 0.5);
        }
    }

    #[test]
    fn face_distance_equals_the_plane_formula_bit_for_bit() {
        let c = [
            V3::new(0.0, 0.0, 0.0),
            V3::new(1.0, 0.0, 0.0),
            V3::new(0.0, 1.0, 0.0),
        ];
        let n = V3::new(0.0, 0.0, 1.0);
        let p = V3::new(0.3, 0.2, 0.0123456789);
        let r = closest_point(&p, &c, &n);
        assert_eq!(r.height, (p - c[0]).dot(&n));
        assert_eq!(r.region, Region::Face);
    }
}
