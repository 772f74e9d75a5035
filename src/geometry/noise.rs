//! A deterministic hash noise: a uniform number from a counter, so random
//! choices (bubble events, sampled test points) are the same whatever the
//! thread count and whatever else ran.

/// A uniform number in [0, 1) from a counter (SplitMix64 finaliser).
pub fn uniform(seed: u64, id: u32, step: u64, purpose: u64) -> f64 {
    let mut z = seed
        ^ (id as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ step.wrapping_mul(0xD1B5_4A32_D192_ED03)
        ^ purpose.wrapping_mul(0x94D0_49BB_1331_11EB);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}
