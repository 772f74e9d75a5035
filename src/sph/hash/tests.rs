//! The hash's queries and lists against brute force: open, periodic,
//! sparse, by rows and fine, with far, negative and coincident points.

use super::*;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn periodic_matches_brute_force_minimum_image() {
    let mut seed = 3;
    let dom = Domain::new(Some(&crate::scene::Periodic {
        min: [0.0, 0.0, 0.0],
        max: [0.2, 0.5, 0.17],
        axes: [true, false, true],
    }));
    let x: Vec<Vector3<f64>> =
        (0..1500).map(|_| Vector3::new(lcg(&mut seed) * 0.2, lcg(&mut seed) * 0.5, lcg(&mut seed) * 0.17)).collect();
    let s = 0.05;
    for mut h in [SpatialHash::with_domain(s, dom), SpatialHash::with_domain(s, dom).rows()] {
        h.build(&x);
        let mut nl = NeighborLists::new(true);
        nl.build(&h, &x);
        for i in 0..x.len() {
            let got: Vec<u32> = nl.of(i).to_vec();
            let want: Vec<u32> =
                (0..x.len()).filter(|&j| dom.delta(&x[i], &x[j]).norm_squared() < s * s).map(|j| j as u32).collect();
            assert_eq!(got, want, "particle {i}");
        }
    }
}

#[test]
fn balls_larger_than_the_support_match_brute_force() {
    let mut seed = 5;
    let x: Vec<Vector3<f64>> =
        (0..3000).map(|_| Vector3::new(lcg(&mut seed) - 0.5, lcg(&mut seed) * 0.3, lcg(&mut seed) - 2.0)).collect();
    for mut h in [SpatialHash::sparse(0.02), SpatialHash::new(0.02), SpatialHash::new(0.02).fine()] {
        h.build(&x);
        for (i, p) in x.iter().enumerate().step_by(7) {
            let radius = 0.013 * (1 + i % 6) as f64;
            let mut got = Vec::new();
            h.for_each_in_ball(p, radius, |j, _| got.push(j));
            got.sort();
            let want: Vec<usize> = (0..x.len()).filter(|&j| (p - x[j]).norm_squared() < radius * radius).collect();
            assert_eq!(got, want, "point {i}");
        }
    }
}

#[test]
fn append_near_visits_as_for_each_near() {
    // Same points in the same order, for the dense, sparse and periodic
    // hashes, with the bucket cache carried from point to point.
    let mut seed = 13;
    let x: Vec<Vector3<f64>> =
        (0..4000).map(|_| Vector3::new(lcg(&mut seed) * 0.3, lcg(&mut seed) * 0.2, lcg(&mut seed) * 0.17)).collect();
    let dom = Domain::new(Some(&crate::scene::Periodic {
        min: [0.0, 0.0, 0.0],
        max: [0.3, 0.2, 0.17],
        axes: [true, false, true],
    }));
    let s = 0.03;
    let hashes = [
        SpatialHash::new(s),
        SpatialHash::sparse(s),
        SpatialHash::with_domain(s, dom),
        SpatialHash::new(s).rows(),
        SpatialHash::with_domain(s, dom).rows(),
        SpatialHash::new(s).fine(),
        SpatialHash::with_domain(s, dom).fine(),
    ];
    // One cache carried across all of them too: each hash's own buckets.
    let mut near = NearBuckets::default();
    for mut h in hashes {
        h.build(&x);
        for p in &x {
            let mut want = Vec::new();
            h.for_each_near(p, |j, _| want.push(j as u32));
            let mut got = vec![7];
            h.append_near(p, &mut near, &mut got);
            assert_eq!(got[0], 7);
            assert_eq!(got[1..], want[..]);
        }
    }
}

#[test]
fn marked_reach_keeps_every_pair() {
    // Small clumps of points (so the marks must reach a cell along
    // every axis, across the periodic edges too) queried from a cloud
    // around and far from them: with the reach marked, every query
    // lists what it did without (dense, periodic, by rows), and most of
    // the cloud finds nothing.
    let mut seed = 29;
    let s = 0.01;
    let mut r = |scale: f64| (lcg(&mut seed) - 0.5) * scale;
    let centres: Vec<Vector3<f64>> = (0..12)
        .map(|k| Vector3::new(0.15 + r(0.32), 0.1 + r(0.2), 0.085 + r(0.18)) + Vector3::repeat(k as f64 * 1e-4))
        .collect();
    let wall: Vec<Vector3<f64>> =
        (0..600).map(|k| centres[k % 12] + Vector3::new(r(0.004), r(0.004), r(0.004))).collect();
    let cloud: Vec<Vector3<f64>> = (0..6000)
        .map(|k| {
            if k % 4 == 0 {
                centres[k % 12] + Vector3::new(r(5.0 * s), r(5.0 * s), r(5.0 * s))
            } else {
                Vector3::new(0.15 + r(0.3), 0.1 + r(0.2), 0.085 + r(0.17))
            }
        })
        .collect();
    let dom = Domain::new(Some(&crate::scene::Periodic {
        min: [0.0, 0.0, 0.0],
        max: [0.3, 0.2, 0.17],
        axes: [true, false, true],
    }));
    for h0 in
        [SpatialHash::new(s), SpatialHash::with_domain(s, dom), SpatialHash::new(s).rows(), SpatialHash::new(s).fine()]
    {
        let mut plain = h0.clone();
        plain.build(&wall);
        let mut marked = h0;
        marked.build(&wall);
        marked.mark_reach();
        let (mut a, mut b) = (NeighborLists::new(true), NeighborLists::new(true));
        a.build(&plain, &cloud);
        b.build(&marked, &cloud);
        let empty = (0..cloud.len()).filter(|&i| a.of(i).is_empty()).count();
        let found: usize = (0..cloud.len()).map(|i| a.of(i).len()).sum();
        assert!(empty > cloud.len() / 2 && found > 1000, "the case is exercised: {empty} find nothing, {found} pairs");
        for i in 0..cloud.len() {
            assert_eq!(a.of(i), b.of(i), "query {i}");
        }
        // A rebuild clears the marks.
        marked.build(&cloud);
        let (mut c, mut d) = (NeighborLists::new(true), NeighborLists::new(true));
        plain.build(&cloud);
        c.build(&plain, &wall);
        d.build(&marked, &wall);
        assert!((0..wall.len()).all(|i| c.of(i) == d.of(i)));
    }
}

#[test]
fn sparse_matches_brute_force() {
    let mut seed = 11;
    let mut x: Vec<Vector3<f64>> =
        (0..3000).map(|_| Vector3::new(lcg(&mut seed) - 0.5, lcg(&mut seed) * 0.3, lcg(&mut seed) - 2.0)).collect();
    x.push(Vector3::new(-1e6, 3e7, 42.0));
    let s = 0.04;
    let mut h = SpatialHash::sparse(s);
    h.build(&x);
    for (i, p) in x.iter().enumerate() {
        let mut got = Vec::new();
        h.for_each_near(p, |j, _| got.push(j));
        got.sort();
        let want: Vec<usize> = (0..x.len()).filter(|&j| (p - x[j]).norm_squared() < s * s).collect();
        assert_eq!(got, want, "point {i}");
    }
}

#[test]
fn matches_brute_force_including_far_and_negative() {
    let mut seed = 7;
    let mut x: Vec<Vector3<f64>> =
        (0..2000).map(|_| Vector3::new(lcg(&mut seed) - 0.5, lcg(&mut seed) * 0.3, lcg(&mut seed) - 2.0)).collect();
    x.push(Vector3::new(1e6, -3e7, 42.0));
    x.push(Vector3::new(1e6, -3e7, 42.0)); // coincident
    x.push(Vector3::new(1e300, 0.0, 0.0)); // saturating cell
    let s = 0.05;
    for mut h in [SpatialHash::new(s), SpatialHash::new(s).rows(), SpatialHash::new(s).fine()] {
        h.build(&x);
        let mut nl = NeighborLists::new(true);
        nl.build(&h, &x);
        for i in 0..x.len() {
            let got: Vec<u32> = nl.of(i).to_vec();
            let want: Vec<u32> =
                (0..x.len()).filter(|&j| (x[i] - x[j]).norm_squared() < s * s).map(|j| j as u32).collect();
            assert_eq!(got, want, "particle {i}");
        }
    }
}

#[test]
fn fine_rows_are_apart_at_usual_sizes() {
    assert!((9..=26).all(|e| fine_rows_apart(1 << e)));
    assert!(!fine_rows_apart(1 << 8), "the small sizes exercise the deduplicating path");
}

#[test]
fn fine_hashes_match_brute_force_with_and_without_apart_rows() {
    // Clustered points (many to a cell) at sizes whose rows share
    // buckets (64 to 256 buckets) and whose rows do not: every query,
    // of the support and of smaller balls, finds each point within
    // reach once.
    let mut seed = 3;
    let s = 0.02;
    for count in [12, 60, 120, 400, 3000] {
        let x: Vec<Vector3<f64>> = (0..count)
            .map(|_| Vector3::new(lcg(&mut seed) * 0.08, lcg(&mut seed) * 0.05 - 1.0, lcg(&mut seed) * 0.06))
            .collect();
        let mut h = SpatialHash::new(s).fine();
        h.build(&x);
        assert_eq!(h.rows_apart, count >= 256, "{count} points");
        let mut nl = NeighborLists::new(true);
        nl.build(&h, &x);
        for (i, p) in x.iter().enumerate() {
            let within = |r: f64| -> Vec<usize> { (0..count).filter(|&j| (p - x[j]).norm_squared() < r * r).collect() };
            let listed: Vec<usize> = nl.of(i).iter().map(|&j| j as usize).collect();
            assert_eq!(listed, within(s), "{count} points, point {i}");
            let mut near = Vec::new();
            h.for_each_near(p, |j, _| near.push(j));
            near.sort_unstable();
            assert_eq!(near, within(s), "{count} points, point {i}");
            let r = s * (0.3 + 0.7 * lcg(&mut seed));
            let mut ball = Vec::new();
            h.for_each_in_ball(p, r, |j, _| ball.push(j));
            ball.sort_unstable();
            assert_eq!(ball, within(r), "{count} points, point {i}, radius {r}");
        }
    }
}

#[test]
fn floor_is_the_saturating_cast_of_floor() {
    let mut seed = 17;
    let mut cases = vec![0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 1e300, -1e300, f64::NAN, f64::INFINITY, -f64::INFINITY];
    cases.extend([9.3e18, -9.3e18, 2f64.powi(53) + 2.0, -(2f64.powi(53)) - 2.0, -1e-300, 4503599627370495.5]);
    cases.extend((0..1000).map(|_| (lcg(&mut seed) - 0.5) * 1e4));
    for v in cases {
        assert_eq!(floor(v), v.floor() as i64, "{v}");
    }
}
