//! Taubin's lambda|mu smoothing (Taubin 1995, "A signal processing approach
//! to fair surface design"): a shrinking umbrella step `lambda` followed by
//! an inflating one `mu < -lambda`, a low-pass filter that removes the
//! particle-scale bumps of a colour-field surface without the shrinkage of
//! plain Laplacian smoothing.
//!
//! It runs once on the shared vertices of all materials (the union of their
//! edges), so a vertex on an interface moves once and both meshes that use it
//! keep meeting exactly. Each iteration gathers from the previous positions,
//! so the result does not depend on the thread count.

use rayon::prelude::*;

/// Pass band `k_pb = 1/lambda + 1/mu = 0.1`, Taubin's suggested range.
pub const LAMBDA: f64 = 0.5;
pub const MU: f64 = -0.5263157894736842;

/// Neighbours of every vertex (CSR), from all triangle lists.
pub fn adjacency(n: usize, lists: &[&[[u32; 3]]]) -> (Vec<u32>, Vec<u32>) {
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for tris in lists {
        for t in *tris {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                edges.push((a, b));
                edges.push((b, a));
            }
        }
    }
    edges.par_sort_unstable();
    edges.dedup();
    let mut start = vec![0u32; n + 1];
    for &(a, _) in &edges {
        start[a as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    (start, edges.into_iter().map(|(_, b)| b).collect())
}

/// `iterations` lambda|mu pairs on `pos`.
pub fn taubin(pos: &mut Vec<[f64; 3]>, start: &[u32], nb: &[u32], iterations: u32) {
    for _ in 0..iterations {
        for f in [LAMBDA, MU] {
            let next: Vec<[f64; 3]> = (0..pos.len())
                .into_par_iter()
                .map(|v| {
                    let (s, e) = (start[v] as usize, start[v + 1] as usize);
                    let p = pos[v];
                    if s == e {
                        return p;
                    }
                    let mut m = [0.0; 3];
                    for &u in &nb[s..e] {
                        for k in 0..3 {
                            m[k] += pos[u as usize][k];
                        }
                    }
                    let inv = 1.0 / (e - s) as f64;
                    [0, 1, 2].map(|k| p[k] + f * (m[k] * inv - p[k]))
                })
                .collect();
            *pos = next;
        }
    }
}
