//! The level-set sign fill, as OpenVDB's `tools::signedFloodFill` does it:
//! the inactive values of leaves, the tiles of internal nodes and the
//! interior tiles of the root.

use crate::tree::{bit, node4_slot, node5_slot, set_bit, Leaf};
use crate::value::{is_negative, Value};
use crate::writer::Layout;
use crate::{LEAF_SLOTS, NODE5_DIM};

/// Level-set sign fill of one leaf (OpenVDB's SignedFloodFillOp on a leaf):
/// `out` gets the active values and ±bg in the inactive slots.
pub(crate) fn fill_leaf<T: Value>(leaf: &Leaf<T>, inside: T, outside: T, out: &mut [T; LEAF_SLOTS]) {
    let active = |s: usize| bit(&leaf.mask, s);
    let v = &leaf.values;
    let Some(first) = (0..LEAF_SLOTS).find(|&s| active(s)) else {
        out.fill(if is_negative(v[0]) { inside } else { outside });
        return;
    };
    let mut x_in = is_negative(v[first]);
    for x in 0..8 {
        let x00 = x << 6;
        if active(x00) {
            x_in = is_negative(v[x00]);
        }
        let mut y_in = x_in;
        for y in 0..8 {
            let xy0 = x00 + (y << 3);
            if active(xy0) {
                y_in = is_negative(v[xy0]);
            }
            let mut z_in = y_in;
            for s in xy0..xy0 + 8 {
                if active(s) {
                    z_in = is_negative(v[s]);
                    out[s] = v[s];
                } else {
                    out[s] = if z_in { inside } else { outside };
                }
            }
        }
    }
}

/// Sign fill of an internal node of side 2^`log2` slots (OpenVDB's
/// SignedFloodFillOp on an internal node). `children` are (slot, first
/// value negative, last value negative), ascending by slot. Returns the
/// tile slots that get −bg (bit set) and the node's own first/last signs.
pub(crate) fn fill_internal(log2: u32, children: &[(usize, bool, bool)]) -> (Vec<u64>, bool, bool) {
    let dim = 1usize << log2;
    let n = dim * dim * dim;
    let mut neg = vec![0u64; n.div_ceil(64)];
    let Some(&(_, first_child_first, _)) = children.first() else {
        // Never happens in our trees (a node exists because of its leaves);
        // OpenVDB would spread tile 0's sign, which is +bg here.
        return (neg, false, false);
    };
    let mut next = 0;
    let child_at = |next: usize, slot: usize| children.get(next).filter(|c| c.0 == slot).map(|c| c.2);
    let mut x_in = first_child_first;
    for x in 0..dim {
        let x00 = x << (2 * log2);
        if let Some(last) = child_at(next, x00) {
            x_in = last;
        }
        let mut y_in = x_in;
        for y in 0..dim {
            let xy0 = x00 + (y << log2);
            if let Some(last) = child_at(next, xy0) {
                y_in = last;
            }
            let mut z_in = y_in;
            for s in xy0..xy0 + dim {
                if let Some(last) = child_at(next, s) {
                    z_in = last;
                    next += 1;
                } else if z_in {
                    set_bit(&mut neg, s);
                }
            }
        }
    }
    let first = if children[0].0 == 0 { children[0].1 } else { bit(&neg, 0) };
    let last = match children.last() {
        Some(&(s, _, last)) if s == n - 1 => last,
        _ => bit(&neg, n - 1),
    };
    (neg, first, last)
}

/// The sign fill of a whole level set, bottom up: which tile slots of each
/// node4 and node5 are inside, and the node5s' first/last signs.
pub(crate) struct SignFill {
    pub(crate) node4_neg: Vec<Vec<u64>>,
    pub(crate) node5_neg: Vec<Vec<u64>>,
    pub(crate) node5_ends: Vec<(bool, bool)>,
}

impl SignFill {
    pub(crate) fn new<T: Value>(layout: &Layout<T>, inside: T, outside: T) -> Self {
        let mut buf = [outside; LEAF_SLOTS];
        let leaf_ends: Vec<(bool, bool)> = layout
            .leaves
            .iter()
            .map(|(_, leaf)| {
                fill_leaf(leaf, inside, outside, &mut buf);
                (is_negative(buf[0]), is_negative(buf[LEAF_SLOTS - 1]))
            })
            .collect();
        let mut node4_neg = Vec::with_capacity(layout.node4s.len());
        let mut node4_ends = Vec::with_capacity(layout.node4s.len());
        for n4 in &layout.node4s {
            let children: Vec<(usize, bool, bool)> =
                n4.leaves.clone().map(|i| (node4_slot(layout.leaves[i].0), leaf_ends[i].0, leaf_ends[i].1)).collect();
            let (neg, first, last) = fill_internal(4, &children);
            node4_neg.push(neg);
            node4_ends.push((first, last));
        }
        let mut node5_neg = Vec::with_capacity(layout.node5s.len());
        let mut node5_ends = Vec::with_capacity(layout.node5s.len());
        for n5 in &layout.node5s {
            let children: Vec<(usize, bool, bool)> = n5
                .node4s
                .clone()
                .map(|i| (node5_slot(layout.node4s[i].origin), node4_ends[i].0, node4_ends[i].1))
                .collect();
            let (neg, first, last) = fill_internal(5, &children);
            node5_neg.push(neg);
            node5_ends.push((first, last));
        }
        SignFill { node4_neg, node5_neg, node5_ends }
    }

    /// Root tiles (OpenVDB's root scan line): for consecutive node5s `a`, `b`
    /// on one z line with a gap between them, `a` ending inside and `b`
    /// starting inside, the node5-sized gaps are inside. Calls `f` with each
    /// tile origin in ascending order; returns the count.
    pub(crate) fn root_tiles<T: Value>(&self, layout: &Layout<T>, mut f: impl FnMut([i32; 3])) -> u64 {
        let mut count = 0;
        for (i, pair) in layout.node5s.windows(2).enumerate() {
            let (a, b) = (pair[0].origin, pair[1].origin);
            if a[0] != b[0] || a[1] != b[1] || !self.node5_ends[i].1 || !self.node5_ends[i + 1].0 {
                continue;
            }
            let mut z = a[2] as i64 + NODE5_DIM;
            while z < b[2] as i64 {
                f([a[0], a[1], z as i32]);
                count += 1;
                z += NODE5_DIM;
            }
        }
        count
    }
}
