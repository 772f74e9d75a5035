//! The kernel gradients of every pair within the support, worked out once
//! a step by a scheme that needs them (DFSPH's factors pass) and read by
//! its solves and by the force pass of the same step
//! (docs/design/dfsph.md).
//!
//! Positions do not change between the factors and the force pass, so
//! every solve iteration reads a gradient instead of a square root and the
//! kernel, and skips the Verlet skin's pairs (a third of the lists): the
//! solve takes half the time. A pair keeps the scalar factor `F_ij` of its
//! gradient, `grad W_ij = (x_i - x_j) F_ij`, and the reader takes the
//! direction from the positions again, which it reads from cache
//! (neighbours lie close in memory): 12 bytes a pair instead of 28, for a
//! solve bound by memory traffic, with the same gradient bit for bit.
//! Single precision was measured too: no faster, and the still column's
//! pressure error rose from 1.5% to 3.2%.

/// Particles per block of the cache.
pub const BLOCK: usize = 1024;

/// One block of particles' pairs.
#[derive(Debug, Clone, Default)]
pub struct Block {
    /// Per particle of the block, where its fluid and wall pairs start
    /// (one more entry than particles).
    start: Vec<u32>,
    bstart: Vec<u32>,
    /// Fluid partner and the gradient's factor `F_ij`.
    j: Vec<u32>,
    g: Vec<f64>,
    /// Wall partner and its factor (`V_b grad W_ib = (x_i - x_b) F_ib V_b`).
    b: Vec<u32>,
    bg: Vec<f64>,
}

impl Block {
    /// Empty the block for a new pass.
    pub fn clear(&mut self) {
        self.start.clear();
        self.bstart.clear();
        self.j.clear();
        self.g.clear();
        self.b.clear();
        self.bg.clear();
    }

    /// The next particle's pairs start here (and, once more after the last
    /// particle, the block ends).
    pub fn next_particle(&mut self) {
        self.start.push(self.j.len() as u32);
        self.bstart.push(self.b.len() as u32);
    }

    #[inline(always)]
    pub fn push_fluid(&mut self, j: u32, f: f64) {
        self.j.push(j);
        self.g.push(f);
    }

    #[inline(always)]
    pub fn push_wall(&mut self, b: u32, f: f64) {
        self.b.push(b);
        self.bg.push(f);
    }
}

/// The pair cache, by blocks of `BLOCK` (1024) particles.
#[derive(Debug, Clone, Default)]
pub struct PairCache {
    blocks: Vec<Block>,
}

/// A particle's fluid partners and gradient factors, then its walls'.
pub type PairsOf<'a> = (&'a [u32], &'a [f64], &'a [u32], &'a [f64]);

impl PairCache {
    /// Particle `i`'s fluid pairs and wall pairs, in list order.
    #[inline(always)]
    pub fn of(&self, i: usize) -> PairsOf<'_> {
        let (blk, k) = (&self.blocks[i / BLOCK], i % BLOCK);
        let (a, b) = (blk.start[k] as usize, blk.start[k + 1] as usize);
        let (c, d) = (blk.bstart[k] as usize, blk.bstart[k + 1] as usize);
        (&blk.j[a..b], &blk.g[a..b], &blk.b[c..d], &blk.bg[c..d])
    }

    /// The blocks for `n` particles, to be filled.
    pub fn blocks_for(&mut self, n: usize) -> &mut [Block] {
        self.blocks.resize_with(n.div_ceil(BLOCK), Block::default);
        &mut self.blocks
    }
}
