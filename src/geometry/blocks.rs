//! Sparse block keys: an infinite lattice of vertices anchored at the
//! origin, cut into blocks of `B^3` vertices keyed by their block index, so
//! a sparse field over an unbounded scene stores only the blocks it
//! touches. A vertex is owned by exactly one block.

use std::collections::HashMap;

/// Vertices per block side.
pub const B: i32 = 8;
/// Vertices per block.
pub const BV: usize = (B * B * B) as usize;

pub type Key = [i32; 3];

/// A multiply-shift hash for block keys: lookups are on the hot path of
/// every field read, where SipHash's DoS resistance buys nothing (keys come
/// from our own particles and no iteration order is ever used).
#[derive(Default, Clone, Copy)]
pub struct KeyHasher(u64);

impl std::hash::Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        // A key's integers arrive as one byte slice: take them 4 at a time.
        let mut words = bytes.chunks_exact(4);
        for w in &mut words {
            self.write_i32(i32::from_le_bytes([w[0], w[1], w[2], w[3]]));
        }
        for &b in words.remainder() {
            self.0 = (self.0.rotate_left(5) ^ b as u64).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
    }
    fn write_i32(&mut self, v: i32) {
        self.0 = (self.0.rotate_left(21) ^ (v as u32 as u64)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
    fn write_usize(&mut self, v: usize) {
        self.0 = (self.0.rotate_left(21) ^ v as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// Block key to a dense index, hashed with [`KeyHasher`].
pub type KeyMap = HashMap<Key, u32, std::hash::BuildHasherDefault<KeyHasher>>;

/// Local index of a vertex inside its block.
#[inline]
pub fn local(i: i32, j: i32, k: i32) -> usize {
    (i + B * (j + B * k)) as usize
}

/// Global vertex of block `b`'s local vertex `l` (the inverse of [`split`]).
#[inline]
pub fn vertex(b: &Key, l: usize) -> Key {
    let l = l as i32;
    [b[0] * B + l % B, b[1] * B + (l / B) % B, b[2] * B + l / (B * B)]
}

/// Block key and local index of global vertex `v`.
#[inline]
pub fn split(v: Key) -> (Key, usize) {
    let b = [v[0].div_euclid(B), v[1].div_euclid(B), v[2].div_euclid(B)];
    (b, local(v[0].rem_euclid(B), v[1].rem_euclid(B), v[2].rem_euclid(B)))
}
