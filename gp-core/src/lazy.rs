//! A bake filled on first touch: a scene pays only for the bins it looks at, lock-free.
//!
//! [`LazyBake`]'s documentation has the details and the examples.

use core::sync::atomic::{AtomicU32, AtomicU8, Ordering};

use crate::brdf::Brdf;
use crate::error::Error;
use crate::geometry::HalfDiff;
use crate::material::{Material, BAKE_BLOCK};
use crate::table::{trilinear_blend, Interpolation};

const EMPTY: u8 = 0;
const FILLING: u8 = 1;
const READY: u8 = 2;

/// A lazily baked view of a material over caller-provided atomics.
///
/// A bake filled on first touch: a scene pays only for the bins it looks at, lock-free.
///
/// When to use what: [`Material::bake`] when the whole table will be read (a render of many
/// views) or must be written out; [`LazyBake`] when a scene reads a material from few directions
/// or it is not known which; the unbaked [`Material`] when memory matters more than speed.
///
/// The table is bin-interleaved f32 (`3 × bins` [`AtomicU32`] holding f32 bits), in blocks of
/// 256 bins with one [`AtomicU8`] state each: empty, being filled, ready. The first
/// thread to touch an empty block claims it with a compare-and-swap, fills it with the same code
/// as [`Material::bake`] and publishes it (release); a thread that meets a block being filled does
/// not wait but computes its one bin the same way, which gives the same bits. So a lookup
/// never blocks and always returns what the full bake holds. The caller provides both arrays
/// (zeroed: [`lazy_values_len`] and [`lazy_blocks_len`] elements).
///
/// ```
/// # use gp_core::{lazy_blocks_len, lazy_values_len, LazyBake};
/// # use core::sync::atomic::{AtomicU32, AtomicU8};
/// # fn demo<const M: usize>(material: &gp_core::Material<'_, M>) {
/// let bins = material.model().table_shape().bins();
/// let values: Vec<AtomicU32> = (0..lazy_values_len(bins)).map(|_| AtomicU32::new(0)).collect();
/// let blocks: Vec<AtomicU8> = (0..lazy_blocks_len(bins)).map(|_| AtomicU8::new(0)).collect();
/// let lazy = LazyBake::new(material, &values, &blocks).unwrap();
/// let rgb = lazy.eval([0.0, -0.6, 0.8], [0.0, 0.6, 0.8]); // (ωo, ωi)
/// # let _ = rgb;
/// # }
/// ```
#[derive(Clone, Copy)]
pub struct LazyBake<'s, 'm, 'a, const M: usize> {
    material: &'m Material<'a, M>,
    values: &'s [AtomicU32],
    blocks: &'s [AtomicU8],
}

/// `AtomicU32`s the lazy table of a model with `bins` bins needs: 3 per bin.
pub const fn lazy_values_len(bins: usize) -> usize {
    3 * bins
}

/// `AtomicU8` block states it needs: one per block of 256 bins.
pub const fn lazy_blocks_len(bins: usize) -> usize {
    bins.div_ceil(BAKE_BLOCK)
}

impl<'s, 'm, 'a, const M: usize> LazyBake<'s, 'm, 'a, M> {
    /// A lazy bake of `material` over `values` and `blocks` (zeroed, or filled by an earlier lazy
    /// bake of the same material; exactly the lengths above).
    pub fn new(
        material: &'m Material<'a, M>,
        values: &'s [AtomicU32],
        blocks: &'s [AtomicU8],
    ) -> Result<Self, Error> {
        let bins = material.model().table_shape().bins();
        for (needed, actual) in [
            (lazy_values_len(bins), values.len()),
            (lazy_blocks_len(bins), blocks.len()),
        ] {
            if needed != actual {
                return Err(Error::LengthMismatch {
                    expected: needed,
                    actual,
                });
            }
        }
        Ok(LazyBake {
            material,
            values,
            blocks,
        })
    }

    /// Fills every block not yet filled, in order: a full bake into this storage, after which
    /// every lookup reads a ready block.
    pub fn fill(&self) {
        self.fill_blocks(0..self.blocks.len());
    }

    /// Fills the blocks in `blocks` (indices of 256-bin blocks, clipped to
    /// [`lazy_blocks_len`]) not yet filled: threads given disjoint ranges bake in parallel, and the
    /// result is the same bits whoever fills a block.
    pub fn fill_blocks(&self, blocks: core::ops::Range<usize>) {
        for k in blocks.start..blocks.end.min(self.blocks.len()) {
            let _ = self.bin(k * BAKE_BLOCK);
        }
    }

    /// Blocks filled so far.
    pub fn ready_blocks(&self) -> usize {
        self.blocks
            .iter()
            .filter(|s| s.load(Ordering::Relaxed) == READY)
            .count()
    }

    /// The baked RGB of bin `b` (−1 where the model has no data), filling its block if need be.
    pub fn bin(&self, b: usize) -> [f32; 3] {
        let k = b / BAKE_BLOCK;
        let Some(state) = self.blocks.get(k) else {
            return [-1.0; 3];
        };
        let read = |b: usize| {
            let at = |c: usize| f32::from_bits(self.values[3 * b + c].load(Ordering::Relaxed));
            [at(0), at(1), at(2)]
        };
        match state.load(Ordering::Acquire) {
            READY => return read(b),
            EMPTY
                if state
                    .compare_exchange(EMPTY, FILLING, Ordering::Acquire, Ordering::Relaxed)
                    .is_ok() =>
            {
                let bins = self.material.model().table_shape().bins();
                let start = k * BAKE_BLOCK;
                let len = BAKE_BLOCK.min(bins - start);
                let mut acc = [0.0f64; 3 * BAKE_BLOCK];
                self.material.bake_block(start, &mut acc[..3 * len]);
                for (i, v) in acc[..3 * len].iter().enumerate() {
                    self.values[3 * start + i].store((*v as f32).to_bits(), Ordering::Relaxed);
                }
                state.store(READY, Ordering::Release);
                return read(b);
            }
            _ => {}
        }
        // Another thread is filling this block: compute the one bin as it will.
        let mut acc = [0.0f64; 3];
        self.material.bake_block(b, &mut acc);
        acc.map(|v| v as f32)
    }

    /// The lookup at angles `hd`, as the full bake's [`BakedMaterial`](crate::BakedMaterial)
    /// gives it.
    fn lookup(&self, hd: &HalfDiff) -> [f32; 3] {
        let shape = self.material.model().table_shape();
        match self.material.options().interpolation {
            Interpolation::Nearest => {
                let v = self.bin(shape.bin_offset(shape.bin_of(hd)));
                v.map(|x| if x > 0.0 { x } else { 0.0 })
            }
            Interpolation::Trilinear => {
                let rgb = trilinear_blend(shape, hd, |b| {
                    self.bin(b)
                        .map(|x| if x >= 0.0 { Some(x as f64) } else { None })
                });
                rgb.map(|v| v as f32)
            }
        }
    }

    /// The BRDF for ωo towards the viewer and ωi towards the light, in that order (local frame,
    /// z = normal); below the horizon, zero-length or non-finite directions give 0.
    pub fn eval(&self, wo: [f32; 3], wi: [f32; 3]) -> [f32; 3] {
        if self.material.options().interpolation == Interpolation::Nearest {
            let shape = self.material.model().table_shape();
            return match shape.nearest_offset(wi, wo) {
                Some(b) => self.bin(b).map(|x| if x > 0.0 { x } else { 0.0 }),
                None => [0.0; 3],
            };
        }
        match HalfDiff::from_directions(wi.map(f64::from), wo.map(f64::from)) {
            Ok(hd) => self.lookup(&hd),
            Err(_) => [0.0; 3],
        }
    }
}

impl<const M: usize> Brdf for LazyBake<'_, '_, '_, M> {
    fn eval(&self, wo: [f32; 3], wi: [f32; 3]) -> [f32; 3] {
        LazyBake::eval(self, wo, wi)
    }
}
