//! The two value types a grid holds (`f32`, `[f32; 3]`) and their encoding
//! in value arrays: full 32-bit floats or IEEE binary16 halves.

mod sealed {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for [f32; 3] {}
}

/// A value type a grid holds: `f32` (a `float` grid, `Tree_float_5_4_3`) or
/// `[f32; 3]` (a `vec3s` grid, `Tree_vec3s_5_4_3`, stored as x, y, z).
/// Sealed: these are the two tree types the writer and reader know.
pub trait Value: Copy + PartialEq + Send + Sync + std::fmt::Debug + sealed::Sealed + 'static {
    /// OpenVDB tree type name, without the `_HalfFloat` suffix.
    #[doc(hidden)]
    const TREE_TYPE: &'static str;
    #[doc(hidden)]
    const COMPONENTS: usize;
    #[doc(hidden)]
    const ZERO: Self;
    #[doc(hidden)]
    fn comps(&self) -> &[f32];
    #[doc(hidden)]
    fn from_comps(f: impl FnMut(usize) -> f32) -> Self;
}

impl Value for f32 {
    const TREE_TYPE: &'static str = "Tree_float_5_4_3";
    const COMPONENTS: usize = 1;
    const ZERO: Self = 0.0;
    fn comps(&self) -> &[f32] {
        std::slice::from_ref(self)
    }
    fn from_comps(mut f: impl FnMut(usize) -> f32) -> Self {
        f(0)
    }
}

impl Value for [f32; 3] {
    const TREE_TYPE: &'static str = "Tree_vec3s_5_4_3";
    const COMPONENTS: usize = 3;
    const ZERO: Self = [0.0; 3];
    fn comps(&self) -> &[f32] {
        &self[..]
    }
    fn from_comps(f: impl FnMut(usize) -> f32) -> Self {
        std::array::from_fn(f)
    }
}

pub(crate) fn neg<T: Value>(v: T) -> T {
    T::from_comps(|i| -v.comps()[i])
}

pub(crate) fn to_half_precision<T: Value>(v: T) -> T {
    T::from_comps(|i| f16_to_f32(f32_to_f16(v.comps()[i])))
}

pub(crate) fn all_finite<T: Value>(v: T) -> bool {
    v.comps().iter().all(|c| c.is_finite())
}

/// OpenVDB's `value < 0` of the sign fill; only scalar grids are level sets.
pub(crate) fn is_negative<T: Value>(v: T) -> bool {
    T::COMPONENTS == 1 && v.comps()[0] < 0.0
}

pub(crate) fn put_value<T: Value>(v: T, half: bool, out: &mut Vec<u8>) {
    for &c in v.comps() {
        if half {
            out.extend_from_slice(&f32_to_f16(c).to_le_bytes());
        } else {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
}

/// `bytes` holds exactly one value: COMPONENTS × 4 bytes, or × 2 when half.
pub(crate) fn get_value<T: Value>(bytes: &[u8], half: bool) -> T {
    if half {
        T::from_comps(|i| f16_to_f32(u16::from_le_bytes([bytes[2 * i], bytes[2 * i + 1]])))
    } else {
        T::from_comps(|i| f32::from_le_bytes([bytes[4 * i], bytes[4 * i + 1], bytes[4 * i + 2], bytes[4 * i + 3]]))
    }
}

/// IEEE binary16 bits of `x`, rounded to nearest, ties to even (what
/// OpenVDB's `half` does). Overflow gives ±infinity, NaN stays NaN.
pub fn f32_to_f16(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let man = b & 0x7f_ffff;
    if exp == 0xff {
        let nan = if man != 0 { 0x200 | (man >> 13) as u16 } else { 0 };
        return sign | 0x7c00 | nan;
    }
    // Biased half exponent.
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    if e <= 0 {
        // Half subnormal: m × 2^-24 with m = (1.man) × 2^(e + 9), below 1024.
        if e < -10 {
            return sign;
        }
        let m = man | 0x80_0000;
        let shift = (14 - e) as u32;
        let q = m >> shift;
        let rem = m & ((1 << shift) - 1);
        let halfway = 1 << (shift - 1);
        let q = if rem > halfway || (rem == halfway && q & 1 == 1) { q + 1 } else { q };
        // A carry into bit 10 is the smallest normal half: still correct.
        return sign | q as u16;
    }
    let mut h = ((e as u32) << 10) | (man >> 13);
    let rem = man & 0x1fff;
    if rem > 0x1000 || (rem == 0x1000 && h & 1 == 1) {
        // A carry into the exponent is correct too, up to infinity.
        h += 1;
    }
    sign | h as u16
}

/// The f32 value of binary16 bits (exact: every half is an f32).
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = ((h & 0x8000) as u32) << 16;
    let exp = ((h >> 10) & 0x1f) as u32;
    let man = (h & 0x3ff) as u32;
    match exp {
        0 => {
            // Zero or subnormal: man × 2^-24, exact in f32.
            let v = man as f32 * f32::from_bits(0x3380_0000);
            if sign != 0 {
                -v
            } else {
                v
            }
        }
        0x1f => f32::from_bits(sign | 0x7f80_0000 | (man << 13)),
        _ => f32::from_bits(sign | ((exp + 112) << 23) | (man << 13)),
    }
}

// ---------------------------------------------------------------- grids
