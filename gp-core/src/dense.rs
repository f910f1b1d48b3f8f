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
//! f16 blocks are decoded to f32 one chunk of [`LANES`] values at a time, by one of two
//! decoders chosen when the crate is compiled (it is `no_std`: there is no run-time detection).
//! An x86-64 build with the `f16c` target feature (`RUSTFLAGS="-C target-feature=+f16c"`, or
//! `-C target-cpu=native` on a CPU that has it) uses the F16C conversion instructions, eight
//! values each; any other build uses the portable, branch-free [`f16_to_f32`], which LLVM
//! vectorises. [`HARDWARE_F16`] says which. Both give the same bits for every binary16 value,
//! NaNs included, and the multiply-adds after them are the same, so a blend has the same bits
//! with either.
//!
//! A single lookup waits for its block's misses; a batch need not. [`prefetch`] asks for a
//! block's cache lines without waiting for them, so that [`Material::eval_batch`](
//! crate::Material::eval_batch) requests the blocks of lookups a few ahead while it blends the
//! current one, and a bake the blocks 32 bins ahead of the one it blends. This module holds the
//! crate's only `unsafe` code: `core::arch`'s prefetch hint (x86-64 only; elsewhere it does
//! nothing) and, with F16C, the conversion instructions and their 16-byte loads.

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
        Block::F32(bytes) => blend_with::<4, { 4 * LANES }>(
            bytes,
            coefficients,
            |v| lanes::<4, { 4 * LANES }>(v, f32_le),
            f32_le,
        ),
        Block::F16(bytes) => blend_f16(bytes, coefficients),
    }
}

/// Whether [`blend`] decodes binary16 with the F16C conversion instructions (x86-64 builds with
/// the `f16c` target feature) rather than with the portable [`f16_to_f32`]; the bits are the
/// same either way.
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) const HARDWARE_F16: bool = cfg!(all(target_arch = "x86_64", target_feature = "f16c"));

/// The binary16 blend with the F16C decoder.
#[cfg(all(target_arch = "x86_64", target_feature = "f16c"))]
#[inline(always)]
fn blend_f16(bytes: &[u8], coefficients: &[f32]) -> [f32; 3] {
    blend_with::<2, { 2 * LANES }>(bytes, coefficients, f16_lanes_hardware, |v| {
        f16_to_f32_hardware(u16::from_le_bytes([v[0], v[1]]))
    })
}

/// The binary16 blend with the portable decoder, this build having no F16C.
#[cfg(not(all(target_arch = "x86_64", target_feature = "f16c")))]
#[inline(always)]
fn blend_f16(bytes: &[u8], coefficients: &[f32]) -> [f32; 3] {
    blend_f16_portable(bytes, coefficients)
}

/// The binary16 blend with the portable decoder, whatever the build (the tests compare it
/// with [`blend`]'s).
#[cfg_attr(
    all(target_arch = "x86_64", target_feature = "f16c", not(test)),
    allow(dead_code)
)]
#[inline(always)]
fn blend_f16_portable(bytes: &[u8], coefficients: &[f32]) -> [f32; 3] {
    let decode = |v: &[u8]| f16_to_f32(u16::from_le_bytes([v[0], v[1]]));
    blend_with::<2, { 2 * LANES }>(
        bytes,
        coefficients,
        |v| lanes::<2, { 2 * LANES }>(v, decode),
        decode,
    )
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

#[inline(always)]
fn f32_le(v: &[u8]) -> f32 {
    f32::from_le_bytes([v[0], v[1], v[2], v[3]])
}

/// A chunk's [`LANES`] values, decoded one by one, as the accumulators' vectors.
#[inline(always)]
fn lanes<const BYTES: usize, const CHUNK: usize>(
    v: &[u8; CHUNK],
    decode: impl Fn(&[u8]) -> f32,
) -> [f32x8; LANES / 8] {
    core::array::from_fn(|g| {
        f32x8::from(core::array::from_fn::<f32, 8, _>(|l| {
            let k = 8 * g + l;
            decode(&v[k * BYTES..(k + 1) * BYTES])
        }))
    })
}

/// IEEE binary16 to f32 without branches, so that the blend loop vectorises, and with the bits
/// of the F16C instructions (VCVTPH2PS) for every input: a NaN first gets binary16's quiet bit
/// (a signalling NaN comes out quiet, with its sign and payload, as from the instructions); the
/// exponent and mantissa then move into f32's positions and a multiplication by 2¹¹² rebiases
/// them (subnormals included, since f32 keeps them); infinities and NaNs are selected apart. The
/// one difference: a host that sets the denormals-are-zero mode (MXCSR.DAZ, which the
/// instructions ignore) makes this read subnormal halves as zeros.
#[inline(always)]
fn f16_to_f32(h: u16) -> f32 {
    let h = h | (u16::from(h & 0x7fff > 0x7c00) << 9);
    let h = h as u32;
    let magnitude = h & 0x7fff;
    let scaled = f32::from_bits(magnitude << 13) * f32::from_bits(0x7780_0000);
    let special = f32::from_bits((magnitude << 13) | 0x7f80_0000);
    let v = if magnitude >= 0x7c00 { special } else { scaled };
    f32::from_bits(v.to_bits() | ((h & 0x8000) << 16))
}

/// A chunk's [`LANES`] binary16 values as the accumulators' vectors, eight at a time with
/// VCVTPH2PS.
#[cfg(all(target_arch = "x86_64", target_feature = "f16c"))]
#[inline(always)]
fn f16_lanes_hardware(v: &[u8; 2 * LANES]) -> [f32x8; LANES / 8] {
    use core::arch::x86_64::{__m128i, __m256, _mm256_cvtph_ps, _mm_loadu_si128};
    core::array::from_fn(|g| {
        let eight = &v[16 * g..16 * g + 16];
        // SAFETY: both intrinsics are unsafe only for their target features, F16C and SSE2,
        // which the cfg above proves enabled for this build (F16C implies AVX, hence SSE2, and
        // every x86-64 has SSE2). `_mm_loadu_si128` reads 16 bytes from `eight`, which is exactly
        // 16 bytes long (g < 3, so 16·g + 16 ≤ 48 = the chunk's length; the slicing would
        // panic otherwise) and needs no alignment: the read is inside the chunk slice and of
        // initialised bytes; the eight little-endian u16 are the eight values, lowest first.
        // The transmute turns the 32-byte `__m256` into `[f32; 8]`, of the same size, by value,
        // and any bits are a valid f32.
        #[allow(unsafe_code)]
        let x = unsafe {
            let h = _mm_loadu_si128(eight.as_ptr().cast::<__m128i>());
            core::mem::transmute::<__m256, [f32; 8]>(_mm256_cvtph_ps(h))
        };
        f32x8::from(x)
    })
}

/// One binary16 value to f32 with VCVTPH2PS (for the values after the last full chunk).
#[cfg(all(target_arch = "x86_64", target_feature = "f16c"))]
#[inline(always)]
fn f16_to_f32_hardware(h: u16) -> f32 {
    use core::arch::x86_64::{_mm_cvtph_ps, _mm_cvtsi32_si128, _mm_cvtss_f32};
    // SAFETY: the three intrinsics are unsafe only for their target features, F16C, SSE2 and
    // SSE, which the cfg above proves enabled for this build (F16C implies AVX, hence SSE2 and
    // SSE, and every x86-64 has both); none of them touches memory. The value is the lowest of
    // the vector's eight u16 (the others 0) and its f32 the lowest lane of the result.
    #[allow(unsafe_code)]
    unsafe {
        _mm_cvtss_f32(_mm_cvtph_ps(_mm_cvtsi32_si128(i32::from(h))))
    }
}

#[inline(always)]
fn blend_with<const BYTES: usize, const CHUNK: usize>(
    bytes: &[u8],
    coefficients: &[f32],
    decode_chunk: impl Fn(&[u8; CHUNK]) -> [f32x8; LANES / 8],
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
        let x = decode_chunk(v);
        for (g, group) in groups.iter_mut().enumerate() {
            let c: [f32; 8] = core::array::from_fn(|l| w[8 * g + l]);
            *group += f32x8::from(c) * x[g];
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

    /// Every binary16 value, against the `half` crate's conversion (its own code without F16C,
    /// independent of this module's; the instructions with it), bit for bit, NaNs included: a
    /// NaN keeps its sign and its payload (shifted up by 13) and has the quiet bit set, which
    /// is what VCVTPH2PS does, `half` does, and [`f16_to_f32`] does.
    #[test]
    fn f16_decoding_matches_the_half_crate() {
        for bits in 0..=u16::MAX {
            let want = half::f16::from_bits(bits).to_f32();
            let got = f16_to_f32(bits);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "{bits:#06x}: {got} against {want}"
            );
            if bits & 0x7c00 == 0x7c00 && bits & 0x03ff != 0 {
                let rule = (u32::from(bits & 0x8000) << 16)
                    | 0x7fc0_0000
                    | (u32::from(bits & 0x03ff) << 13);
                assert_eq!(got.to_bits(), rule, "{bits:#06x}");
            }
        }
    }

    /// Every binary16 value through the decoders [`blend`] uses in this build (the chunk one
    /// and the one-value one, for the values after the last chunk: F16C's with the feature,
    /// [`f16_to_f32`] without), against [`f16_to_f32`] and against the `half` crate, bit for
    /// bit; NaNs by the rule above (sign and payload kept, quiet bit set), which both follow.
    #[test]
    fn hardware_f16_decoding_matches_the_portable_decoder() {
        #[cfg(all(target_arch = "x86_64", target_feature = "f16c"))]
        let (chunk_decoder, one_decoder) = (f16_lanes_hardware, f16_to_f32_hardware);
        #[cfg(not(all(target_arch = "x86_64", target_feature = "f16c")))]
        let (chunk_decoder, one_decoder) = (
            |v: &[u8; 2 * LANES]| {
                lanes::<2, { 2 * LANES }>(v, |b| f16_to_f32(u16::from_le_bytes([b[0], b[1]])))
            },
            f16_to_f32,
        );
        let mut chunk = [0u8; 2 * LANES];
        for first in (0..=u16::MAX as usize).step_by(LANES) {
            let value = |k: usize| ((first + k) % (1 << 16)) as u16;
            for k in 0..LANES {
                chunk[2 * k..2 * k + 2].copy_from_slice(&value(k).to_le_bytes());
            }
            let decoded = chunk_decoder(&chunk);
            for k in 0..LANES {
                let h = value(k);
                let want = half::f16::from_bits(h).to_f32().to_bits();
                assert_eq!(f16_to_f32(h).to_bits(), want, "{h:#06x}");
                assert_eq!(decoded[k / 8].to_array()[k % 8].to_bits(), want, "{h:#06x}");
                assert_eq!(one_decoder(h).to_bits(), want, "{h:#06x}");
            }
        }
        assert_eq!(
            HARDWARE_F16,
            cfg!(all(target_arch = "x86_64", target_feature = "f16c"))
        );
    }

    /// CI's F16C step sets GPBRDF_EXPECT_F16C (read when the tests are compiled) as it builds
    /// with the feature: the hardware decoder must then be the one compiled in.
    #[test]
    fn hardware_f16_is_compiled_in_when_expected() {
        let expected = option_env!("GPBRDF_EXPECT_F16C").is_some();
        assert!(
            !expected || HARDWARE_F16,
            "GPBRDF_EXPECT_F16C is set but the F16C decoder is not compiled in"
        );
    }

    /// [`blend`] (with whichever decoder the build has) against the portable decoder's blend,
    /// bit for bit, on pseudo-random blocks of every length up to 4 chunks and a half: half of
    /// them finite (zeros, subnormals, the largest values), half of any bits (infinities and
    /// NaNs too). A NaN sum is compared as NaN or not: which NaN an f32 operation with NaN
    /// operands returns is not something Rust specifies.
    #[test]
    fn blend_is_the_same_with_either_decoder() {
        let mut state = 0x9e37_79b9u32;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            state
        };
        let mut bytes = [0u8; 2 * (4 * LANES + 12)];
        let mut coefficients = [0f32; 4 * LANES + 12];
        for round in 0..400 {
            let n = round % (coefficients.len() + 1);
            for k in 0..coefficients.len() {
                let mut h = next() as u16;
                if round % 2 == 0 {
                    // no NaNs nor infinities: exponent 31 becomes 15
                    h &= if h & 0x7c00 == 0x7c00 { 0xbfff } else { 0xffff };
                }
                bytes[2 * k..2 * k + 2].copy_from_slice(&h.to_le_bytes());
                coefficients[k] = (next() % 2001) as f32 / 1000.0 - 1.0;
            }
            let (block, coefficients) = (&bytes[..2 * n], &coefficients[..n]);
            let got = blend(Block::F16(block), coefficients);
            let want = blend_f16_portable(block, coefficients);
            for c in 0..3 {
                if want[c].is_nan() {
                    assert!(
                        got[c].is_nan(),
                        "round {round} channel {c}: {} against NaN",
                        got[c]
                    );
                } else {
                    assert_eq!(
                        got[c].to_bits(),
                        want[c].to_bits(),
                        "round {round} channel {c}"
                    );
                }
            }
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
