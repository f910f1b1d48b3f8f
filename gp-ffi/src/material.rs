//! `GpbMaterial`: a material at a latent point, and its options (`GpbMaterialOptions`).

use std::ffi::{c_char, CStr};
use std::io::Write;
use std::sync::atomic::{AtomicU32, AtomicU8};
use std::sync::{Arc, OnceLock};

use gp_core::{lazy_blocks_len, lazy_values_len, LazyBake};
use gp_core::{Brdf, Interpolation, Material, MaterialOptions};
use gp_core::{Sampler, SamplerOptions};

use crate::error::{
    fail, fail_core, GpbStatus, GPB_CAPACITY, GPB_DIMENSION, GPB_INVALID_ARGUMENT, GPB_IO,
    GPB_NULL_POINTER, GPB_NUMERIC, GPB_OK,
};
use crate::model::{model_arc, GpbModel};
use crate::panic_boundary::{ffi_boundary, ffi_status};

/// Most rows a material can keep (gp-core's `EXACT_CAPACITY`: every row of a model of up to 256
/// materials).
pub const GPB_MAX_CAPACITY: u32 = 256;
/// Nearest-bin lookup (the MERL reference).
pub const GPB_INTERP_NEAREST: u32 = 0;
/// Trilinear lookup.
pub const GPB_INTERP_TRILINEAR: u32 = 1;
/// No bake: every lookup blends the kept model rows (the default; no extra memory).
pub const GPB_BAKE_NONE: u32 = 0;
/// Bake the whole table when the material is made, on every core (3 × bins f32; MERL-table
/// lookup speed).
pub const GPB_BAKE_FULL: u32 = 1;
/// Bake block by block on first touch, lock-free from any number of threads (the same memory
/// as FULL, reserved at creation; a scene pays only for the bins it reads).
pub const GPB_BAKE_LAZY: u32 = 2;

/// How a material is made and evaluated. Start from `gpb_material_options_default()`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpbMaterialOptions {
    /// Most model rows to keep, 1..=GPB_MAX_CAPACITY.
    pub capacity: u32,
    /// Rows whose |weight| is at or below this are dropped (≥ 0).
    pub threshold: f64,
    /// GPB_INTERP_NEAREST or GPB_INTERP_TRILINEAR.
    pub interpolation: u32,
    /// Clamp negative values to 0.
    pub clamp_negative: bool,
    /// GPB_BAKE_NONE, GPB_BAKE_FULL or GPB_BAKE_LAZY. A baked table always clamps at 0.
    pub bake: u32,
}

impl From<MaterialOptions> for GpbMaterialOptions {
    fn from(o: MaterialOptions) -> Self {
        GpbMaterialOptions {
            capacity: o.capacity.min(GPB_MAX_CAPACITY as usize) as u32,
            threshold: o.threshold,
            interpolation: match o.interpolation {
                Interpolation::Nearest => GPB_INTERP_NEAREST,
                Interpolation::Trilinear => GPB_INTERP_TRILINEAR,
            },
            clamp_negative: o.clamp_negative,
            bake: GPB_BAKE_NONE,
        }
    }
}

type CoreMaterial = Material<'static, { GPB_MAX_CAPACITY as usize }>;

/// What a material's lookups read. Both bakes are a [`LazyBake`]'s storage (physical f32,
/// bin-interleaved, so a lookup reads one cache line); a full bake fills it at creation.
enum Baked {
    None,
    Full(BakeStorage),
    Lazy(BakeStorage),
}

/// A [`LazyBake`]'s values and block states, all empty.
struct BakeStorage {
    values: Box<[AtomicU32]>,
    blocks: Box<[AtomicU8]>,
}

impl BakeStorage {
    fn new(bins: usize) -> Self {
        BakeStorage {
            values: (0..lazy_values_len(bins))
                .map(|_| AtomicU32::new(0))
                .collect(),
            blocks: (0..lazy_blocks_len(bins))
                .map(|_| AtomicU8::new(0))
                .collect(),
        }
    }
}

/// A material (opaque to C). Holds a reference to its model.
pub struct GpbMaterial {
    material: CoreMaterial,
    baked: Baked,
    /// The importance-sampling table, built on the first sample or pdf call.
    sampler: OnceLock<Box<[f32]>>,
    /// Keeps the bytes `material` reads alive.
    _model: Arc<GpbModel>,
}

/// The sampling table's size: gp-core's defaults.
const SAMPLER: SamplerOptions = SamplerOptions::DEFAULT;

impl GpbMaterial {
    /// The bake lookups read, if any.
    fn bake(&self) -> Option<LazyBake<'_, '_, 'static, { GPB_MAX_CAPACITY as usize }>> {
        match &self.baked {
            Baked::None => None,
            Baked::Full(storage) | Baked::Lazy(storage) => {
                // Cannot fail: the storage was made for this material's shape.
                LazyBake::new(&self.material, &storage.values, &storage.blocks).ok()
            }
        }
    }

    /// Runs `f` on the BRDF the material's lookups read.
    fn with_brdf<T>(&self, f: impl FnOnce(&dyn Brdf) -> T) -> T {
        match self.bake() {
            Some(lazy) => f(&lazy),
            None => f(&self.material),
        }
    }

    fn eval(&self, wi: [f32; 3], wo: [f32; 3]) -> [f32; 3] {
        match self.bake() {
            Some(lazy) => lazy.eval(wi, wo),
            None => self.material.eval(wi, wo),
        }
    }

    /// The sampler, built from the material's lookups on first use (callers arriving while it
    /// is built wait for it, once). None only if the table could not be built.
    fn sampler(&self) -> Option<Sampler<'_>> {
        let table = self.sampler.get_or_init(|| {
            let mut storage = vec![0.0f32; SAMPLER.storage_len()].into_boxed_slice();
            // A lazy material samples from its unbaked values, so that building the table does
            // not fill the whole lazy bake.
            let built = match &self.baked {
                Baked::Lazy(_) => Sampler::build(&self.material, SAMPLER, &mut storage).is_ok(),
                _ => self.with_brdf(|b| Sampler::build(b, SAMPLER, &mut storage).is_ok()),
            };
            if built {
                storage
            } else {
                Box::new([])
            }
        });
        Sampler::from_table(SAMPLER, table).ok()
    }
}

/// A full bake on every core: each thread fills one contiguous range of blocks (a panic in
/// one is resumed here, inside the caller's panic boundary).
fn fill_in_parallel(lazy: LazyBake<'_, '_, 'static, { GPB_MAX_CAPACITY as usize }>, blocks: usize) {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 16);
    std::thread::scope(|scope| {
        let others: Vec<_> = (1..threads)
            .map(|t| {
                scope.spawn(move || {
                    lazy.fill_blocks(t * blocks / threads..(t + 1) * blocks / threads)
                })
            })
            .collect();
        lazy.fill_blocks(0..blocks / threads);
        // Joined one by one (pthread_join), not only at the scope's end (a futex), so that
        // race checkers such as helgrind see the fill happen before every later lookup.
        for handle in others {
            if let Err(panic) = handle.join() {
                std::panic::resume_unwind(panic);
            }
        }
    });
}

/// The default options: capacity GPB_MAX_CAPACITY (every row, so exact, for models of up to 256
/// materials), threshold 1e-6, nearest, clamping on. Lower the capacity for speed where the
/// error is acceptable (README, Performance), or bake.
#[no_mangle]
pub extern "C" fn gpb_material_options_default() -> GpbMaterialOptions {
    MaterialOptions::default().into()
}

fn options_from(o: &GpbMaterialOptions) -> Result<MaterialOptions, GpbStatus> {
    if o.capacity == 0 || o.capacity > GPB_MAX_CAPACITY {
        return Err(fail(
            GPB_CAPACITY,
            format!("capacity {} is not in 1..={GPB_MAX_CAPACITY}", o.capacity),
        ));
    }
    if !(o.threshold.is_finite() && o.threshold >= 0.0) {
        return Err(fail(
            GPB_INVALID_ARGUMENT,
            format!("threshold {} must be finite and >= 0", o.threshold),
        ));
    }
    let interpolation = match o.interpolation {
        GPB_INTERP_NEAREST => Interpolation::Nearest,
        GPB_INTERP_TRILINEAR => Interpolation::Trilinear,
        other => {
            return Err(fail(
                GPB_INVALID_ARGUMENT,
                format!("interpolation {other} is not GPB_INTERP_*"),
            ))
        }
    };
    if o.bake > GPB_BAKE_LAZY {
        return Err(fail(
            GPB_INVALID_ARGUMENT,
            format!("bake {} is not GPB_BAKE_*", o.bake),
        ));
    }
    Ok(MaterialOptions {
        capacity: o.capacity as usize,
        threshold: o.threshold,
        interpolation,
        clamp_negative: o.clamp_negative,
    })
}

/// Makes the material at `latent[0..dim]` (`dim` = the model's latent dimension; finite values).
/// `opts` NULL means the defaults. On success `*out` receives it; free it with
/// `gpb_material_free`. The model may be freed before the material.
///
/// # Safety
/// `model` is NULL or live; `latent` is NULL or readable for `dim` floats; `opts` is NULL or
/// readable; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_new(
    model: *const GpbModel,
    latent: *const f32,
    dim: u32,
    opts: *const GpbMaterialOptions,
    out: *mut *mut GpbMaterial,
) -> GpbStatus {
    ffi_status(|| {
        if model.is_null() || latent.is_null() || out.is_null() {
            return fail(
                GPB_NULL_POINTER,
                "gpb_material_new: model, latent and out must not be NULL",
            );
        }
        // SAFETY: non-null; a live model by the contract.
        let model = unsafe { model_arc(model) };
        let m = &model.model;
        if dim as usize != m.latent_dim() {
            return fail(
                GPB_DIMENSION,
                format!("gpb_material_new: latent has {dim} coordinates but the model's dimension is {}", m.latent_dim()),
            );
        }
        // SAFETY: non-null and readable for `dim` floats by the contract.
        let latent: Vec<f64> = unsafe { std::slice::from_raw_parts(latent, dim as usize) }
            .iter()
            .map(|v| *v as f64)
            .collect();
        if latent.iter().any(|v| !v.is_finite()) {
            return fail(
                GPB_NUMERIC,
                "gpb_material_new: latent point has a NaN or infinite coordinate",
            );
        }
        // SAFETY: NULL or readable by the contract.
        let (options, bake) = match unsafe { opts.as_ref() } {
            None => (MaterialOptions::default(), GPB_BAKE_NONE),
            Some(o) => match options_from(o) {
                Ok(parsed) => (parsed, o.bake),
                Err(status) => return status,
            },
        };
        let mut scratch = vec![0.0f64; m.material_count()];
        let material = match Material::new_with_scratch(m, &latent, options, &mut scratch) {
            Ok(mat) => mat,
            Err(e) => return fail_core("gpb_material_new", &e),
        };
        let bins = material.model().table_shape().bins();
        let baked = match bake {
            GPB_BAKE_FULL => {
                let storage = BakeStorage::new(bins);
                match LazyBake::new(&material, &storage.values, &storage.blocks) {
                    Ok(lazy) => fill_in_parallel(lazy, storage.blocks.len()),
                    Err(e) => return fail_core("gpb_material_new", &e),
                }
                Baked::Full(storage)
            }
            GPB_BAKE_LAZY => Baked::Lazy(BakeStorage::new(bins)),
            _ => Baked::None,
        };
        let boxed = Box::new(GpbMaterial {
            material,
            baked,
            sampler: OnceLock::new(),
            _model: model,
        });
        // SAFETY: `out` is non-null and writable by the contract.
        unsafe { *out = Box::into_raw(boxed) };
        GPB_OK
    })
}

/// Frees a material (NULL is ignored).
///
/// # Safety
/// `material` is NULL or from `gpb_material_new`, freed only once.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_free(material: *mut GpbMaterial) {
    ffi_boundary((), || {
        if !material.is_null() {
            // SAFETY: from Box::into_raw in gpb_material_new, released once by the contract.
            drop(unsafe { Box::from_raw(material) });
        }
    })
}

/// Reads 3 floats.
///
/// # Safety
/// `p` is non-null and readable for 3 floats.
unsafe fn read3(p: *const f32) -> [f32; 3] {
    // SAFETY: by this function's contract.
    unsafe { [*p, *p.add(1), *p.add(2)] }
}

/// Evaluates the BRDF (linear RGB, sr⁻¹) for `wi` (towards the light) and `wo` (towards the
/// viewer), 3 floats each, in the local shading frame (z = normal), into `rgb` (3 floats).
/// Directions below the horizon, of zero length or with NaN give 0; NULL `material`, `wi` or
/// `wo` give 0; NULL `rgb` does nothing. Never allocates, never locks: call it from any thread.
///
/// # Safety
/// Each pointer is NULL or valid for 3 floats (`rgb` writable); `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_eval(
    material: *const GpbMaterial,
    wi: *const f32,
    wo: *const f32,
    rgb: *mut f32,
) {
    ffi_boundary((), || {
        if rgb.is_null() {
            return;
        }
        let value = if material.is_null() || wi.is_null() || wo.is_null() {
            [0.0; 3]
        } else {
            // SAFETY: non-null and valid by the contract.
            let (m, a, b) = unsafe { (&*material, read3(wi), read3(wo)) };
            m.eval(a, b)
        };
        // SAFETY: non-null and writable for 3 floats by the contract.
        unsafe {
            for (k, v) in value.iter().enumerate() {
                *rgb.add(k) = *v;
            }
        }
    })
}

/// Evaluates `n` direction pairs: `wi`, `wo` and `rgb` each hold `n` × 3 floats.
///
/// # Safety
/// `material` is NULL or live; each array is NULL or valid for `n` × 3 floats (`rgb` writable).
#[no_mangle]
pub unsafe extern "C" fn gpb_material_eval_batch(
    material: *const GpbMaterial,
    n: usize,
    wi: *const f32,
    wo: *const f32,
    rgb: *mut f32,
) -> GpbStatus {
    ffi_status(|| {
        if material.is_null() || wi.is_null() || wo.is_null() || rgb.is_null() {
            return fail(
                GPB_NULL_POINTER,
                "gpb_material_eval_batch: pointers must not be NULL",
            );
        }
        // A slice may span at most isize::MAX bytes.
        if n.checked_mul(12)
            .is_none_or(|bytes| bytes > isize::MAX as usize)
        {
            return fail(
                GPB_INVALID_ARGUMENT,
                format!("gpb_material_eval_batch: n = {n} is too large"),
            );
        }
        // SAFETY: non-null, valid for 3·n floats (at most isize::MAX bytes, checked above)
        // by the contract, so for n `[f32; 3]` (same alignment as f32, no padding); `rgb` does
        // not alias the inputs (they are const).
        let (m, wi, wo, rgb) = unsafe {
            (
                &*material,
                std::slice::from_raw_parts(wi.cast::<[f32; 3]>(), n),
                std::slice::from_raw_parts(wo.cast::<[f32; 3]>(), n),
                std::slice::from_raw_parts_mut(rgb.cast::<[f32; 3]>(), n),
            )
        };
        match m.bake() {
            Some(lazy) => {
                for ((a, b), out) in wi.iter().zip(wo).zip(rgb.iter_mut()) {
                    *out = lazy.eval(*a, *b);
                }
            }
            // The lengths are equal by construction, so this cannot fail.
            None => {
                if let Err(e) = m.material.eval_batch(wi, wo, rgb) {
                    return fail_core("gpb_material_eval_batch", &e);
                }
            }
        }
        GPB_OK
    })
}

/// Draws ωi for `wo` (3 floats, towards the viewer, local frame) from `u` (2 floats in [0, 1);
/// others are clamped, NaN read as 0), in proportion to the luminance of f·cos θi
/// (docs/DESIGN.md, "Importance sampling"). Writes ωi (3 floats, unit), its pdf over solid angle
/// and `weight` = f(ωi, ωo)·cos θi / pdf per channel (3 floats), what a path tracer multiplies
/// its throughput by. `wo` below the horizon, zero or non-finite gives GPB_OK with `*pdf` = 0,
/// zero `wi` and `weight`. The sampling table (270 KB) is built from the material's own
/// lookups on the first sample or pdf call; other calls never allocate or lock.
///
/// # Safety
/// `material` is NULL or live; `wo`, `wi`, `weight` are NULL or valid for 3 floats, `u` for 2,
/// `pdf` for 1 (outputs writable).
#[no_mangle]
pub unsafe extern "C" fn gpb_material_sample(
    material: *const GpbMaterial,
    wo: *const f32,
    u: *const f32,
    wi: *mut f32,
    pdf: *mut f32,
    weight: *mut f32,
) -> GpbStatus {
    ffi_status(|| {
        if material.is_null()
            || wo.is_null()
            || u.is_null()
            || wi.is_null()
            || pdf.is_null()
            || weight.is_null()
        {
            return fail(
                GPB_NULL_POINTER,
                "gpb_material_sample: pointers must not be NULL",
            );
        }
        // SAFETY: non-null and valid by the contract.
        let (m, wo, u) = unsafe { (&*material, read3(wo), [*u, *u.add(1)]) };
        let s = match m.sampler() {
            Some(sampler) => m.with_brdf(|b| sampler.sample(b, wo, u)),
            None => return fail(GPB_NUMERIC, "gpb_material_sample: no sampling table"),
        };
        // SAFETY: non-null and writable by the contract.
        unsafe {
            for k in 0..3 {
                *wi.add(k) = s.wi[k];
                *weight.add(k) = s.weight[k];
            }
            *pdf = s.pdf;
        }
        GPB_OK
    })
}

/// The density over solid angle with which `gpb_material_sample` draws `wi` for `wo` (3 floats
/// each, local frame). 0 for NULL pointers and for directions below the horizon, zero or
/// non-finite.
///
/// # Safety
/// `material` is NULL or live; `wo` and `wi` are NULL or valid for 3 floats.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_pdf(
    material: *const GpbMaterial,
    wo: *const f32,
    wi: *const f32,
) -> f32 {
    ffi_boundary(0.0, || {
        if material.is_null() || wo.is_null() || wi.is_null() {
            return 0.0;
        }
        // SAFETY: non-null and valid by the contract.
        let (m, wo, wi) = unsafe { (&*material, read3(wo), read3(wi)) };
        m.sampler().map_or(0.0, |s| s.pdf(wo, wi))
    })
}

/// Bakes the material to a MERL `.binary` file at `merl_path` (written atomically: a temporary
/// file in the same folder, then renamed). Bins without data are written as missing (-1).
///
/// # Safety
/// `material` is NULL or live; `merl_path` is NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_bake(
    material: *const GpbMaterial,
    merl_path: *const c_char,
) -> GpbStatus {
    ffi_status(|| {
        if material.is_null() || merl_path.is_null() {
            return fail(
                GPB_NULL_POINTER,
                "gpb_material_bake: material and merl_path must not be NULL",
            );
        }
        // SAFETY: non-null, live / NUL-terminated by the contract.
        let (m, path) = unsafe { (&*material, CStr::from_ptr(merl_path)) };
        let Ok(path) = path.to_str() else {
            return fail(GPB_INVALID_ARGUMENT, "gpb_material_bake: path is not UTF-8");
        };
        let mut values = vec![0.0f32; m.material.baked_len()];
        if let Err(e) = m.material.bake(&mut values) {
            return fail_core("gpb_material_bake", &e);
        }
        match write_merl(
            std::path::Path::new(path),
            m.material.model().table_shape(),
            &values,
        ) {
            Ok(()) => GPB_OK,
            Err(e) => fail(GPB_IO, format!("{path}: {e}")),
        }
    })
}

/// Writes physical values as a MERL `.binary` (stored = physical / channel scale, missing bins
/// as −1), atomically, through the codec and writer gp-train uses.
fn write_merl(
    path: &std::path::Path,
    shape: gp_core::TableShape,
    values: &[f32],
) -> std::io::Result<()> {
    gp_core::host::write_atomically(path, |out| {
        gp_core::merl::encode(
            shape,
            gp_core::merl::stored_from_physical(shape, values),
            |chunk| out.write_all(chunk),
        )
    })
}

/// Rows the material kept (0 for NULL).
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_row_count(material: *const GpbMaterial) -> u32 {
    ffi_boundary(0, || {
        // SAFETY: NULL or live by the contract.
        unsafe { material.as_ref() }.map_or(0, |m| m.material.rows().len() as u32)
    })
}

/// Bound on the error the dropped rows cause at any bin, in sr⁻¹ (0 for NULL).
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_error_bound(material: *const GpbMaterial) -> f64 {
    ffi_boundary(0.0, || {
        // SAFETY: NULL or live by the contract.
        unsafe { material.as_ref() }.map_or(0.0, |m| m.material.error_bound_max())
    })
}

/// Writes attachment `index` at the material's point into `out[0..len]`; `len` must equal
/// `gpb_model_attachment_len`. The material's kept rows and weights apply, as for its BRDF, so
/// a training material's own attachment comes back (to f32 rounding) and a truncated material's
/// stays consistent with its lookups; `gpb_material_attachment_error_bound` bounds the
/// truncation's effect.
///
/// # Safety
/// `material` is NULL or live; `out` is NULL or writable for `len` floats.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_attachment(
    material: *const GpbMaterial,
    index: u32,
    out: *mut f32,
    len: usize,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_material_attachment";
        // SAFETY: the contract above is the helper's.
        let found = unsafe {
            material_and_buffer(call, material, out, len, |m| {
                let model = m.material.model();
                let count = model.attachment_count();
                if index as usize >= count {
                    return Err(fail(
                        GPB_INVALID_ARGUMENT,
                        format!("{call}: index {index}, but the model has {count} attachments"),
                    ));
                }
                Ok((
                    model.attachment_len(index as usize),
                    format!("attachment {index}"),
                ))
            })
        };
        match found {
            Ok((m, out)) => match m.material.attachment(index as usize, out) {
                Ok(()) => GPB_OK,
                Err(e) => fail_core(call, &e),
            },
            Err(status) => status,
        }
    })
}

/// The live `material` and `len` floats at `out`, once `expected` (the length the call needs,
/// and what holds it) agrees with `len`; else the failure, recorded under `call`.
///
/// # Safety
/// `material` is NULL or live; `out` is NULL or writable for `len` floats.
unsafe fn material_and_buffer<'a>(
    call: &str,
    material: *const GpbMaterial,
    out: *mut f32,
    len: usize,
    expected: impl FnOnce(&GpbMaterial) -> Result<(usize, String), GpbStatus>,
) -> Result<(&'a GpbMaterial, &'a mut [f32]), GpbStatus> {
    if material.is_null() || out.is_null() {
        return Err(fail(
            GPB_NULL_POINTER,
            format!("{call}: material and out must not be NULL"),
        ));
    }
    // SAFETY: non-null and live by the contract.
    let m = unsafe { &*material };
    let (want, what) = expected(m)?;
    if len != want {
        return Err(fail(
            GPB_INVALID_ARGUMENT,
            format!("{call}: len {len}, but {what} holds {want} values"),
        ));
    }
    // SAFETY: non-null and writable for `len` floats by the contract.
    Ok((m, unsafe { std::slice::from_raw_parts_mut(out, len) }))
}

/// Bound on the error the dropped rows cause at any value of attachment `index` (0 for NULL,
/// an index out of range, or a material that kept every row).
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_attachment_error_bound(
    material: *const GpbMaterial,
    index: u32,
) -> f64 {
    ffi_boundary(0.0, || {
        // SAFETY: NULL or live by the contract.
        unsafe { material.as_ref() }
            .map_or(0.0, |m| m.material.attachment_error_bound(index as usize))
    })
}

/// Values `gpb_material_bake_values` writes: 3 × bins (0 for NULL).
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_baked_len(material: *const GpbMaterial) -> u64 {
    ffi_boundary(0, || {
        // SAFETY: NULL or live by the contract.
        unsafe { material.as_ref() }.map_or(0, |m| m.material.baked_len() as u64)
    })
}

/// Tabulates the material into `out[0..len]` (`len` = `gpb_material_baked_len`): physical values
/// in the MERL file's layout (channel-planar, φd fastest), −1 at bins without data, negative
/// values clamped to 0: the table `gpb_material_bake` writes, in memory the caller owns.
///
/// # Safety
/// `material` is NULL or live; `out` is NULL or writable for `len` floats.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_bake_values(
    material: *const GpbMaterial,
    out: *mut f32,
    len: usize,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_material_bake_values";
        // SAFETY: the contract above is the helper's.
        let found = unsafe {
            material_and_buffer(call, material, out, len, |m| {
                Ok((m.material.baked_len(), "the table".to_string()))
            })
        };
        match found {
            Ok((m, out)) => match m.material.bake(out) {
                Ok(_) => GPB_OK,
                Err(e) => fail_core(call, &e),
            },
            Err(status) => status,
        }
    })
}
