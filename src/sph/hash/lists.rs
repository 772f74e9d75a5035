//! Per-particle neighbour lists, stored by fixed-size chunk so they are
//! built in parallel and each chunk's buffers are reused from step to step.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::{NearBuckets, SpatialHash, CHUNK};

/// Per-particle neighbour lists, stored by chunk.
#[derive(Debug, Default, Clone)]
pub struct NeighborLists {
    chunks: Vec<ChunkList>,
    /// Each list in ascending index (else in the hash's visiting order): a
    /// list then holds the same pairs in the same order whenever it was
    /// made (pairs in the skin add exact zeros), so results do not depend
    /// on which lists a partial refresh remade.
    sorted: bool,
}

#[derive(Debug, Default, Clone)]
struct ChunkList {
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl NeighborLists {
    /// Empty lists, kept in ascending index if `sorted`.
    pub fn new(sorted: bool) -> NeighborLists {
        NeighborLists { sorted, ..Default::default() }
    }

    /// Neighbours (indices into the searched set) of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        let c = &self.chunks[i / CHUNK];
        let k = i % CHUNK;
        &c.items[c.offsets[k] as usize..c.offsets[k + 1] as usize]
    }

    /// Fill the lists: for each query point `q[i]`, the points of `hash`
    /// within its search radius, in a fixed order.
    pub fn build(&mut self, hash: &SpatialHash, q: &[Vector3<f64>]) {
        self.rebuild(hash, q, None);
    }

    /// Fill the lists of the chunks of [`CHUNK`] query points that `redo`
    /// marks (all with `None`); the others keep theirs.
    pub fn rebuild(&mut self, hash: &SpatialHash, q: &[Vector3<f64>], redo: Option<&[bool]>) {
        let nchunks = q.len().div_ceil(CHUNK);
        let sorted = self.sorted;
        self.chunks.resize_with(nchunks, ChunkList::default);
        self.chunks.par_iter_mut().enumerate().for_each(|(ci, chunk)| {
            if redo.is_some_and(|r| !r[ci]) {
                return;
            }
            chunk.offsets.clear();
            chunk.items.clear();
            chunk.offsets.push(0);
            let end = ((ci + 1) * CHUNK).min(q.len());
            let mut near = NearBuckets::default();
            for p in &q[ci * CHUNK..end] {
                let from = chunk.items.len();
                hash.append_near(p, &mut near, &mut chunk.items);
                if sorted {
                    chunk.items[from..].sort_unstable();
                }
                chunk.offsets.push(chunk.items.len() as u32);
            }
        });
    }
}
