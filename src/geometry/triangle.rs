//! The distance from a point to a triangle: the closest point by the
//! triangle's Voronoi regions (Ericson, *Real-Time Collision Detection*,
//! §5.1.5), used by the solids' distance grids and the volume stage's
//! narrow bands.

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn axpy(p: [f64; 3], s: f64, d: [f64; 3]) -> [f64; 3] {
    [p[0] + s * d[0], p[1] + s * d[1], p[2] + s * d[2]]
}

/// The point of triangle `(a, b, c)` closest to `p`.
pub fn closest_point(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return axpy(a, d1 / (d1 - d3), ab);
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return axpy(a, d2 / (d2 - d6), ac);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return axpy(b, (d4 - d3) / ((d4 - d3) + (d5 - d6)), sub(c, b));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    axpy(axpy(a, v, ab), w, ac)
}

/// Squared distance from `p` to triangle `(a, b, c)`.
pub fn point_triangle_d2(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let d = sub(p, closest_point(p, a, b, c));
    dot(d, d)
}

/// Distance from `p` to triangle `(a, b, c)`.
pub fn point_triangle_distance(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    point_triangle_d2(p, a, b, c).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(s: &mut u64) -> f64 {
        *s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*s >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The closest point against a dense sampling of the triangle.
    #[test]
    fn point_triangle_distance_matches_sampling() {
        let mut s = 7u64;
        for _ in 0..200 {
            let mut r = || [lcg(&mut s) * 2.0 - 1.0, lcg(&mut s) * 2.0 - 1.0, lcg(&mut s) * 2.0 - 1.0];
            let (a, b, c, p) = (r(), r(), r(), r());
            let exact = point_triangle_distance(p, a, b, c);
            let mut best = f64::INFINITY;
            let n = 300;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    let q = [0, 1, 2].map(|k| a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]));
                    best = best.min(dot(sub(p, q), sub(p, q)).sqrt());
                }
            }
            assert!(exact <= best + 1e-12, "{exact} above a sample at {best}");
            assert!(best - exact < 0.02, "{exact} against sampled {best}");
        }
    }

    /// Each Voronoi region of the unit right triangle in z = 0.
    #[test]
    fn every_region_of_a_right_triangle() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let at = |p: [f64; 3]| closest_point(p, a, b, c);
        assert_eq!(at([-1.0, -1.0, 0.5]), a);
        assert_eq!(at([2.0, -0.5, 0.0]), b);
        assert_eq!(at([-0.5, 2.0, 0.0]), c);
        assert_eq!(at([0.5, -1.0, 0.0]), [0.5, 0.0, 0.0]);
        assert_eq!(at([-1.0, 0.25, 0.0]), [0.0, 0.25, 0.0]);
        assert_eq!(at([1.0, 1.0, 0.0]), [0.5, 0.5, 0.0]);
        assert_eq!(at([0.25, 0.25, 3.0]), [0.25, 0.25, 0.0]);
        assert_eq!(point_triangle_d2([0.25, 0.25, 3.0], a, b, c), 9.0);
        assert_eq!(point_triangle_distance([0.25, 0.25, -2.0], a, b, c), 2.0);
    }
}
