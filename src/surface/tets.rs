//! Multi-material marching: every cube of the grid split into six
//! tetrahedra around its main diagonal (Kuhn's subdivision), each labelled
//! corner set cut by the plane pieces that separate one material from the
//! rest.
//!
//! Why tetrahedra and not the 256-case cube table: a tetrahedron has no
//! ambiguous case, so the surface of a material is closed and manifold for
//! any labelling, and the surface separating materials `a` and `b` in a cube
//! that holds only those two is the same triangles in `a`'s mesh and in
//! `b`'s (reversed). The cube table resolves its ambiguous faces differently
//! for a set of corners and for its complement, which leaves cracks between
//! the two meshes of an interface. This is the "equivalent construction" to
//! multi-material marching cubes: the same grid, the same edge crossings on
//! the cube edges, plus crossings on the face and body diagonals.
//!
//! Every crossing is computed once per grid edge and shared by every mesh
//! that uses it: on an edge from air to liquid where the presence `L`
//! crosses the threshold, on an edge between liquids `a` and `b` where
//! `f_a - f_b` changes sign (linear interpolation of the sampled values).
//! A crossing is kept at least `EPS` of the edge from either end instead of
//! welding close vertices afterwards: welding can pinch a surface into a
//! non-manifold one, a clamp cannot change the topology, and it keeps every
//! triangle far larger than the 1 um of a 6-decimal OBJ.

use rayon::prelude::*;

use super::field::Grid;
use crate::geometry::blocks::{local, Key, B, BV};

/// Nearest a crossing may come to a grid vertex, as a fraction of the edge.
pub const EPS: f64 = 0.05;

/// Edge directions from a vertex: the three axes, the three face diagonals
/// and the body diagonal, as used by Kuhn's tetrahedra.
pub const DIRS: [[i32; 3]; 7] = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, 0, 1], [0, 1, 1], [1, 1, 1]];

/// Direction index of a 0/1 offset (none for 0).
fn dir_of(d: [i32; 3]) -> usize {
    DIRS.iter().position(|x| *x == d).expect("tetrahedron edge is a grid direction")
}

/// Cube corner `c` (bits x, y, z) as an offset.
fn corner(c: usize) -> [i32; 3] {
    [(c & 1) as i32, ((c >> 1) & 1) as i32, ((c >> 2) & 1) as i32]
}

/// The six Kuhn tetrahedra of the unit cube as corner indices, each in
/// positive orientation.
fn kuhn() -> [[usize; 4]; 6] {
    let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    let mut out = [[0; 4]; 6];
    for (n, p) in perms.iter().enumerate() {
        let c1 = 1 << p[0];
        let c2 = c1 | (1 << p[1]);
        let mut t = [0, c1, c2, 7];
        let (a, b, c) = (corner(t[1]), corner(t[2]), corner(t[3]));
        let det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
        if det < 0 {
            t.swap(1, 2);
        }
        out[n] = t;
    }
    out
}

/// The marched surfaces of every material over shared vertices.
pub struct Marched {
    /// Crossing positions (m), one per grid edge that changes label.
    pub pos: Vec<[f64; 3]>,
    /// Labels at the two ends of each crossing's edge (lower label first).
    pub ends: Vec<[u8; 2]>,
    /// Each crossing's grid edge: its lower end and its vector (m).
    pub edge: Vec<([f64; 3], [f64; 3])>,
    /// Per material: outward-oriented triangles over `pos`.
    pub tris: Vec<Vec<[u32; 3]>>,
    /// Per material: whether each triangle lies in a tetrahedron holding only
    /// liquids, of which this material has the lowest label (an interface
    /// triangle, counted once).
    pub liquid: Vec<Vec<bool>>,
}

struct Nb {
    /// Block indices of the eight blocks at offsets {0,1}^3.
    idx: [Option<usize>; 8],
}

impl Nb {
    fn new(g: &Grid, b: Key) -> Nb {
        let mut idx = [None; 8];
        for (c, slot) in idx.iter_mut().enumerate() {
            let o = corner(c);
            *slot = g.block(&[b[0] + o[0], b[1] + o[1], b[2] + o[2]]);
        }
        Nb { idx }
    }
    /// Block index and local index of vertex at local coords that may reach
    /// one past the block.
    #[inline]
    fn at(&self, i: i32, j: i32, k: i32) -> Option<(usize, usize)> {
        let (bi, bj, bk) = ((i >= B) as usize, (j >= B) as usize, (k >= B) as usize);
        let blk = self.idx[bi | (bj << 1) | (bk << 2)]?;
        Some((blk, local(i - B * bi as i32, j - B * bj as i32, k - B * bk as i32)))
    }
}

fn label_at(g: &Grid, nb: &Nb, i: i32, j: i32, k: i32) -> u8 {
    nb.at(i, j, k).map_or(0, |(b, l)| g.label[b][l])
}

/// The value whose sign change marks the edge between labels `a` and `b` at
/// this vertex: `L - threshold` if either is air, `f_a - f_b` otherwise.
fn edge_value(g: &Grid, at: Option<(usize, usize)>, a: u8, b: u8) -> f64 {
    let Some((blk, l)) = at else { return -(g.threshold as f64) };
    if a == 0 || b == 0 {
        return (g.total[blk][l] - g.threshold) as f64;
    }
    let f = &g.f[blk][l * g.materials..(l + 1) * g.materials];
    (f[a as usize - 1] - f[b as usize - 1]) as f64
}

/// Per block: bit `d` of `mask[v]` says edge `d` from vertex `v` has a
/// crossing; `prefix[v]` counts crossings of vertices before `v`.
struct Crossings {
    mask: Vec<u8>,
    prefix: Vec<u32>,
    pos: Vec<[f64; 3]>,
    ends: Vec<[u8; 2]>,
    edge: Vec<([f64; 3], [f64; 3])>,
}

fn crossings(g: &Grid, bi: usize) -> Crossings {
    let b = g.blocks[bi];
    let nb = Nb::new(g, b);
    let c = g.cube;
    let mut out =
        Crossings { mask: vec![0; BV], prefix: vec![0; BV], pos: Vec::new(), ends: Vec::new(), edge: Vec::new() };
    for k in 0..B {
        for j in 0..B {
            for i in 0..B {
                let v = local(i, j, k);
                out.prefix[v] = out.pos.len() as u32;
                let la = g.label[bi][v];
                for (d, dir) in DIRS.iter().enumerate() {
                    let (i2, j2, k2) = (i + dir[0], j + dir[1], k + dir[2]);
                    let lb = label_at(g, &nb, i2, j2, k2);
                    if la == lb {
                        continue;
                    }
                    // Sign convention: the value is >= 0 at the end whose
                    // label is `la` when compared as (la, lb).
                    let sa = edge_value(g, Some((bi, v)), la, lb);
                    let sb = edge_value(g, nb.at(i2, j2, k2), la, lb);
                    let (sa, sb) = if la == 0 { (-sa, -sb) } else { (sa, sb) };
                    let t = if sa - sb > 0.0 { (sa / (sa - sb)).clamp(EPS, 1.0 - EPS) } else { 0.5 };
                    let p0 = [(b[0] * B + i) as f64, (b[1] * B + j) as f64, (b[2] * B + k) as f64];
                    out.pos.push([0, 1, 2].map(|a| (p0[a] + t * dir[a] as f64) * c));
                    out.ends.push([la.min(lb), la.max(lb)]);
                    out.edge.push((p0.map(|x| x * c), dir.map(|x| x as f64 * c)));
                    out.mask[v] |= 1 << d;
                }
            }
        }
    }
    out
}

/// Triangles of every material in block `bi`'s cubes.
fn triangles(
    g: &Grid,
    bi: usize,
    cross: &[Crossings],
    base: &[u32],
    tets: &[[usize; 4]; 6],
) -> (Vec<Vec<[u32; 3]>>, Vec<Vec<bool>>) {
    let nm = g.materials;
    let b = g.blocks[bi];
    let nb = Nb::new(g, b);
    let mut tris = vec![Vec::new(); nm];
    let mut liquid = vec![Vec::new(); nm];
    // Global id and position of the crossing on the edge from cube corner
    // `p` to `q`.
    let edge_id = |i: i32, j: i32, k: i32, p: usize, q: usize| -> (u32, [f64; 3]) {
        let (op, oq) = (corner(p), corner(q));
        let d = dir_of([oq[0] - op[0], oq[1] - op[1], oq[2] - op[2]]);
        let (blk, l) = nb.at(i + op[0], j + op[1], k + op[2]).expect("a crossing's lower end is active");
        let cr = &cross[blk];
        let n = cr.prefix[l] + (cr.mask[l] & ((1u8 << d) - 1)).count_ones();
        (base[blk] + n, cr.pos[n as usize])
    };
    for k in 0..B {
        for j in 0..B {
            for i in 0..B {
                let mut lab = [0u8; 8];
                for (c, l) in lab.iter_mut().enumerate() {
                    let o = corner(c);
                    *l = label_at(g, &nb, i + o[0], j + o[1], k + o[2]);
                }
                if lab.iter().all(|&l| l == lab[0]) {
                    continue;
                }
                for t in tets {
                    let tl = t.map(|c| lab[c]);
                    let no_air = tl.iter().all(|&l| l != 0);
                    let lowest = *tl.iter().min().expect("four corners");
                    for m in 1..=nm as u8 {
                        let inside = tl.iter().filter(|&&l| l == m).count();
                        if inside == 0 || inside == 4 {
                            continue;
                        }
                        let e = |p: usize, q: usize| {
                            let (p, q) = (t[p], t[q]);
                            let (lo, hi) = if p & !q == 0 { (p, q) } else { (q, p) };
                            edge_id(i, j, k, lo, hi)
                        };
                        let flag = no_air && lowest == m;
                        let (out, fl) = (&mut tris[m as usize - 1], &mut liquid[m as usize - 1]);
                        tet_triangles(tl, m, inside, e, out, fl, flag);
                    }
                }
            }
        }
    }
    (tris, liquid)
}

/// Material `m`'s triangles in one tetrahedron whose corner labels are
/// `tl`, `inside` (1 to 3) of them `m`, oriented outward, each pushed to
/// `out` and its `flag` to `fl`; `e(p, q)` is the crossing on the edge
/// from the tetrahedron's corner `p` to `q`.
fn tet_triangles(
    tl: [u8; 4],
    m: u8,
    inside: usize,
    e: impl Fn(usize, usize) -> (u32, [f64; 3]),
    out: &mut Vec<[u32; 3]>,
    fl: &mut Vec<bool>,
    flag: bool,
) {
    let ins: Vec<usize> = (0..4).filter(|&c| tl[c] == m).collect();
    match inside {
        1 | 3 => {
            // The lone corner, first in an even permutation.
            let lone = if inside == 1 { ins[0] } else { (0..4).find(|c| !ins.contains(c)).expect("one outside") };
            let [a, b2, c2, d2] = EVEN_FIRST[lone];
            let (x, y, z) = (e(a, b2).0, e(a, c2).0, e(a, d2).0);
            out.push(if inside == 1 { [x, y, z] } else { [x, z, y] });
            fl.push(flag);
        }
        _ => {
            let (a, b2) = (ins[0], ins[1]);
            let mut o: Vec<usize> = (0..4).filter(|c| !ins.contains(c)).collect();
            if !is_even([a, b2, o[0], o[1]]) {
                o.swap(0, 1);
            }
            let (c2, d2) = (o[0], o[1]);
            // Outward cycle ac, ad, bd, bc; split along the shorter
            // diagonal (ties: lower id), a rule both materials' meshes
            // agree on.
            let q = [e(a, c2), e(a, d2), e(b2, d2), e(b2, c2)];
            let split02 = diag_first(q);
            let q = q.map(|v| v.0);
            let (t1, t2) = if split02 {
                ([q[0], q[1], q[2]], [q[0], q[2], q[3]])
            } else {
                ([q[0], q[1], q[3]], [q[1], q[2], q[3]])
            };
            out.push(t1);
            out.push(t2);
            fl.push(flag);
            fl.push(flag);
        }
    }
}

/// For each corner, an even permutation of (0, 1, 2, 3) that starts with it.
const EVEN_FIRST: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 0, 3, 2], [2, 0, 1, 3], [3, 0, 2, 1]];

fn is_even(p: [usize; 4]) -> bool {
    let mut inv = 0;
    for a in 0..4 {
        for b in a + 1..4 {
            if p[a] > p[b] {
                inv += 1;
            }
        }
    }
    inv % 2 == 0
}

/// Split the quad `q` along its diagonal 0-2 (true) or 1-3: the shorter one,
/// on a tie the one holding the lowest id. Depends only on the four
/// crossings, so both meshes of an interface split it alike.
fn diag_first(q: [(u32, [f64; 3]); 4]) -> bool {
    let d2 = |a: [f64; 3], b: [f64; 3]| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
    let (l02, l13) = (d2(q[0].1, q[2].1), d2(q[1].1, q[3].1));
    if l02 != l13 {
        return l02 < l13;
    }
    q[0].0.min(q[2].0) < q[1].0.min(q[3].0)
}

/// March every material of `g`.
pub fn march(g: &Grid) -> Marched {
    let cross: Vec<Crossings> = (0..g.blocks.len()).into_par_iter().map(|bi| crossings(g, bi)).collect();
    let mut base = Vec::with_capacity(cross.len());
    let mut n = 0u32;
    for c in &cross {
        base.push(n);
        n += c.pos.len() as u32;
    }
    let tets = kuhn();
    let parts: Vec<_> = (0..g.blocks.len()).into_par_iter().map(|bi| triangles(g, bi, &cross, &base, &tets)).collect();
    let nm = g.materials;
    let mut m = Marched {
        pos: Vec::with_capacity(n as usize),
        ends: Vec::with_capacity(n as usize),
        edge: Vec::with_capacity(n as usize),
        tris: vec![Vec::new(); nm],
        liquid: vec![Vec::new(); nm],
    };
    for c in cross {
        m.pos.extend(c.pos);
        m.ends.extend(c.ends);
        m.edge.extend(c.edge);
    }
    for (t, l) in parts {
        for k in 0..nm {
            m.tris[k].extend_from_slice(&t[k]);
            m.liquid[k].extend_from_slice(&l[k]);
        }
    }
    m
}
