//! The dense lookup kernel: one bin's contiguous block of all N rows against per-row f32
//! coefficients.
//!
//! In a bin-major model (`Layout::BinMajor`, the default) the N rows of a
//! bin are one block, `[row · 3 + channel]`, 12·N bytes in f32 (1.2 KB at N = 100) or 6·N in
//! f16. A [`Material`](crate::Material) that keeps most rows blends such a block with one f32
//! coefficient per value (the row's coefficient repeated for its three channels, 0 for dropped
//! rows) instead of gathering the kept rows one by one. The sum runs in [`LANES`] independent
//! f32 accumulators, a multiple of 3 so that lane k always holds channel k mod 3 and of 8 so
//! that they are three `wide::f32x8` vectors, which map to the compile-time target features'
//! registers (two SSE registers each on any x86-64; one AVX register with `-C
//! target-cpu=native`). The order of the sum is fixed by the block, so every lookup and every
//! bake of a bin gives the same bits whatever the thread.
//!
//! A single lookup waits for its block's misses; a batch need not. [`prefetch`] asks for a
//! block's cache lines without waiting for them, so that [`Material::eval_batch`](
//! crate::Material::eval_batch) requests the blocks of lookups a few ahead while it blends the
//! current one, and a bake the blocks 32 bins ahead of the one it blends. It is this crate's one
//! use of `unsafe` (`core::arch`'s prefetch hint, x86-64 only; elsewhere it does nothing).

use wide::f32x8;

/// Accumulator lanes: a multiple of 3 (channels) and of 8 (f32 in an AVX register).
pub(crate) const LANES: usize = 24;

/// One bin's stored values of every row, `[row · 3 + channel]`, as little-endian bytes.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Block<'a> {
    /// 4 bytes a value.
    F32(&'a [u8]),
    /// 2 bytes a value (IEEE binary16).
    F16(&'a [u8]),
}

/// Σ over the block's values of `coefficients[k] · value[k]`, per channel (k mod 3). Values
/// beyond the shorter of the two are ignored.
#[inline]
pub(crate) fn blend(block: Block<'_>, coefficients: &[f32]) -> [f32; 3] {
    match block {
        Block::F32(bytes) => blend_with::<4, { 4 * LANES }>(bytes, coefficients, |v| {
            f32::from_le_bytes([v[0], v[1], v[2], v[3]])
        }),
        Block::F16(bytes) => blend_with::<2, { 2 * LANES }>(bytes, coefficients, |v| {
            f16_to_f32(u16::from_le_bytes([v[0], v[1]]))
        }),
    }
}

/// Asks the memory system for every cache line of `bytes` without waiting for them: a hint,
/// which changes no value and no bit of any result, only when the lines arrive.
#[inline(always)]
pub(crate) fn prefetch(bytes: &[u8]) {
    #[cfg(all(target_arch = "x86_64", target_feature = "sse"))]
    for line in bytes.chunks(64) {
        // SAFETY: `_mm_prefetch` is unsafe only because it needs the SSE target feature, which
        // the cfg above proves is enabled for this build. PREFETCHT0 is a hint: it never faults,
        // whatever the address, and writes nothing; the address is also in bounds (a slice's).
        #[allow(unsafe_code)]
        unsafe {
            core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(
                line.as_ptr().cast::<i8>(),
            );
        }
    }
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse")))]
    let _ = bytes;
}

/// IEEE binary16 to f32 without branches, so that the blend loop vectorises: the exponent and
/// mantissa move into f32's positions and a multiplication by 2¹¹² rebiases them (subnormals
/// included, since f32 keeps them); infinities and NaNs are selected apart.
#[inline(always)]
fn f16_to_f32(h: u16) -> f32 {
    let h = h as u32;
    let magnitude = h & 0x7fff;
    let scaled = f32::from_bits(magnitude << 13) * f32::from_bits(0x7780_0000);
    let special = f32::from_bits((magnitude << 13) | 0x7f80_0000);
    let v = if magnitude >= 0x7c00 { special } else { scaled };
    f32::from_bits(v.to_bits() | ((h & 0x8000) << 16))
}

#[inline(always)]
fn blend_with<const BYTES: usize, const CHUNK: usize>(
    bytes: &[u8],
    coefficients: &[f32],
    decode: impl Fn(&[u8]) -> f32,
) -> [f32; 3] {
    const { assert!(CHUNK == BYTES * LANES) };
    // One read per cache line first: all of the block's misses are then in flight at once,
    // instead of as many as the out-of-order window reaches into the blend loop.
    let mut touched = 0u8;
    for line in bytes.chunks(64) {
        touched ^= line[0];
    }
    core::hint::black_box(touched);
    // The lanes as SIMD vectors (`wide`, over core::arch for the build's target features) in
    // fixed-size chunks: as plain arrays, LLVM's SLP vectoriser grouped them by channel, two at
    // a time, with scalar gathers.
    let mut groups = [f32x8::ZERO; LANES / 8];
    for (v, w) in bytes
        .chunks_exact(CHUNK)
        .zip(coefficients.chunks_exact(LANES))
    {
        let (Ok(v), Ok(w)) = (<&[u8; CHUNK]>::try_from(v), <&[f32; LANES]>::try_from(w)) else {
            continue; // chunks_exact's chunks have exactly these lengths
        };
        for (g, group) in groups.iter_mut().enumerate() {
            let x: [f32; 8] = core::array::from_fn(|l| {
                let k = 8 * g + l;
                decode(&v[k * BYTES..(k + 1) * BYTES])
            });
            let c: [f32; 8] = core::array::from_fn(|l| w[8 * g + l]);
            *group += f32x8::from(c) * f32x8::from(x);
        }
    }
    let mut rgb = [0.0f32; 3];
    for (g, group) in groups.iter().enumerate() {
        for (l, lane) in group.to_array().iter().enumerate() {
            rgb[(8 * g + l) % 3] += lane;
        }
    }
    // The remainders start at a multiple of LANES, so value k is channel k mod 3 again.
    let full = bytes.len().min(coefficients.len() * BYTES) / CHUNK;
    let values_rest = bytes.get(full * CHUNK..).unwrap_or(&[]);
    let weights_rest = coefficients.get(full * LANES..).unwrap_or(&[]);
    for (k, (v, w)) in values_rest
        .chunks_exact(BYTES)
        .zip(weights_rest)
        .enumerate()
    {
        rgb[k % 3] += w * decode(v);
    }
    rgb
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two rows, (1, 2, 3) and (10, 20, 30) sr⁻¹, with coefficients 0.5 and 0.25.
    #[test]
    fn blend_of_two_rows() {
        let mut values = [0u8; 24];
        for (k, v) in [1.0f32, 2.0, 3.0, 10.0, 20.0, 30.0].iter().enumerate() {
            values[4 * k..4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
        let coefficients = [0.5f32, 0.5, 0.5, 0.25, 0.25, 0.25];
        assert_eq!(blend(Block::F32(&values), &coefficients), [3.0, 6.0, 9.0]);
    }

    /// Every binary16 value, against the `half` crate's conversion.
    #[test]
    fn f16_decoding_matches_the_half_crate() {
        for bits in 0..=u16::MAX {
            let want = half::f16::from_bits(bits).to_f32();
            let got = f16_to_f32(bits);
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "{bits:#06x}: {got} against {want}"
            );
        }
    }

    /// Against an f64 sum, for lengths around the lane count and both precisions.
    #[test]
    fn blend_matches_a_plain_sum() {
        for rows in [1usize, 7, 8, 9, 16, 100, 101] {
            let n = 3 * rows;
            let values: [f32; 3 * 101] = core::array::from_fn(|k| ((k * 37 % 101) as f32) / 7.0);
            let coefficients: [f32; 3 * 101] =
                core::array::from_fn(|k| ((k / 3 * 13 % 29) as f32 - 14.0) / 9.0);
            let mut f32_bytes = [0u8; 4 * 3 * 101];
            let mut f16_bytes = [0u8; 2 * 3 * 101];
            for k in 0..n {
                f32_bytes[4 * k..4 * k + 4].copy_from_slice(&values[k].to_le_bytes());
                let h = half::f16::from_f32(values[k]);
                f16_bytes[2 * k..2 * k + 2].copy_from_slice(&h.to_bits().to_le_bytes());
            }
            for (block, exact) in [
                (Block::F32(&f32_bytes[..4 * n]), false),
                (Block::F16(&f16_bytes[..2 * n]), true),
            ] {
                let mut want = [0.0f64; 3];
                for k in 0..n {
                    let v = if exact {
                        half::f16::from_f32(values[k]).to_f64()
                    } else {
                        values[k] as f64
                    };
                    want[k % 3] += coefficients[k] as f64 * v;
                }
                let got = blend(block, &coefficients[..n]);
                for c in 0..3 {
                    let scale: f64 = (0..n)
                        .filter(|k| k % 3 == c)
                        .map(|k| (coefficients[k] * values[k]).abs() as f64)
                        .sum();
                    assert!(
                        (got[c] as f64 - want[c]).abs() <= 1e-6 * scale.max(1.0),
                        "rows {rows} channel {c}: {} against {}",
                        got[c],
                        want[c]
                    );
                }
            }
        }
    }
}
