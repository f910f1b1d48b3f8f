//! `GpbMaterial`: a material at a latent point. This file is the object and its lifecycle
//! (made, freed, its rows and error bounds); the calls on it are by topic, in private modules
//! re-exported here: `options` (how it is made, `GpbMaterialOptions`), `eval`, `sampling`,
//! `bake` (tables and MERL files) and `attachment`.

mod attachment;
mod bake;
mod eval;
mod options;
mod sampling;

pub use attachment::*;
pub use bake::*;
pub use eval::*;
pub use options::*;
pub use sampling::*;

use std::sync::atomic::{AtomicU32, AtomicU8};
use std::sync::{Arc, OnceLock};

use gp_core::{lazy_blocks_len, lazy_values_len, LazyBake};
use gp_core::{Brdf, Material};

use crate::error::{
    fail, fail_core, GpbStatus, GPB_DIMENSION, GPB_INVALID_ARGUMENT, GPB_NULL_POINTER, GPB_NUMERIC,
    GPB_OK,
};
use crate::model::GpbModel;
use crate::panic_boundary::{ffi_boundary, ffi_query, ffi_status};
use crate::ptr;
use options::read_options;

/// gp-core's material at the C API's capacity.
type CoreMaterial = Material<'static, GPB_MAX_CAPACITY>;

/// A material's lazy bake, as its lookups read it.
type Lazy<'m> = LazyBake<'m, 'm, 'static, GPB_MAX_CAPACITY>;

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

impl GpbMaterial {
    /// The bake lookups read, if any.
    fn lazy(&self) -> Option<Lazy<'_>> {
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
        match self.lazy() {
            Some(lazy) => f(&lazy),
            None => f(&self.material),
        }
    }
}

/// A full bake on every core: each thread fills one contiguous range of blocks (a panic in
/// one is resumed here, inside the caller's panic boundary).
fn fill_in_parallel(lazy: Lazy<'_>, blocks: usize) {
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

/// Makes the material at the latent point `latent[0]` to `latent[dim - 1]` (`dim` = the
/// model's latent dimension; finite values). `opts` NULL means the defaults. On success `*out`
/// receives it; free it with `gpb_material_free`. The model may be freed before the material.
///
/// Precision: the latent point and the kriging weights it gives are double; the weights blend
/// the model's float rows, and every lookup (eval, sample, pdf, bake) returns float.
///
/// # Safety
/// `model` is NULL or live; `latent` is NULL or readable for `dim` doubles; `opts` is NULL or
/// readable for `opts->struct_size` initialised bytes (every field set, as
/// `gpb_material_options_default()` does); `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_new(
    model: *const GpbModel,
    latent: *const f64,
    dim: usize,
    opts: *const GpbMaterialOptions,
    out: *mut *mut GpbMaterial,
) -> GpbStatus {
    ffi_status(|| {
        let call = "gpb_material_new";
        if model.is_null() || latent.is_null() || out.is_null() {
            return fail(
                GPB_NULL_POINTER,
                format!("{call}: model, latent and out must not be NULL"),
            );
        }
        // SAFETY: non-null; a live model by the contract.
        let model = unsafe { ptr::clone_arc(model) };
        let m = &model.model;
        if dim != m.latent_dim() {
            return fail(
                GPB_DIMENSION,
                format!(
                    "{call}: latent has {dim} coordinates but the model's dimension is {}",
                    m.latent_dim()
                ),
            );
        }
        // SAFETY: non-null and readable for `dim` doubles by the contract; `dim` is the
        // model's dimension, so the slice is small.
        let latent = unsafe { ptr::slice(latent, dim) };
        if latent.iter().any(|v| !v.is_finite()) {
            return fail(
                GPB_NUMERIC,
                format!("{call}: latent point has a NaN or infinite coordinate"),
            );
        }
        // SAFETY: NULL or readable and initialised for its struct_size by the contract.
        let (options, bake) = match unsafe { read_options(call, opts) } {
            Ok(parsed) => parsed,
            Err(status) => return status,
        };
        let mut scratch = vec![0.0f64; m.material_count()];
        let material = match Material::new_with_scratch(m, latent, options, &mut scratch) {
            Ok(mat) => mat,
            Err(e) => return fail_core(call, &e),
        };
        let bins = material.model().table_shape().bins();
        let baked = match bake {
            GPB_BAKE_FULL => {
                let storage = BakeStorage::new(bins);
                match LazyBake::new(&material, &storage.values, &storage.blocks) {
                    Ok(lazy) => fill_in_parallel(lazy, storage.blocks.len()),
                    Err(e) => return fail_core(call, &e),
                }
                Baked::Full(storage)
            }
            GPB_BAKE_LAZY => Baked::Lazy(BakeStorage::new(bins)),
            _ => Baked::None,
        };
        let material = ptr::publish_box(GpbMaterial {
            material,
            baked,
            sampler: OnceLock::new(),
            _model: model,
        });
        // SAFETY: `out` is non-null and writable by the contract.
        unsafe { ptr::write(out, material) };
        GPB_OK
    })
}

/// Frees a material (NULL is ignored).
///
/// # Safety
/// `material` is NULL or from `gpb_material_new`, freed only once.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_free(material: *mut GpbMaterial) {
    // SAFETY: NULL or from gpb_material_new (publish_box), freed once, by the contract.
    ffi_boundary((), || unsafe { ptr::free_box(material) })
}

/// Rows of `n` directions (3 floats each) or random pairs (2 floats each), `n` checked to fit.
pub(super) fn check_len(call: &str, n: usize) -> Result<(), GpbStatus> {
    if ptr::fits(n, 12) {
        Ok(())
    } else {
        Err(fail(
            GPB_INVALID_ARGUMENT,
            format!("{call}: n = {n} is too large"),
        ))
    }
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
    // SAFETY: NULL or live by the contract.
    let Some(m) = (unsafe { ptr::try_ref(material) }).filter(|_| !out.is_null()) else {
        return Err(fail(
            GPB_NULL_POINTER,
            format!("{call}: material and out must not be NULL"),
        ));
    };
    let (want, what) = expected(m)?;
    if len != want {
        return Err(fail(
            GPB_INVALID_ARGUMENT,
            format!("{call}: len {len}, but {what} holds {want} values"),
        ));
    }
    // SAFETY: non-null and writable for `len` floats by the contract; `len` is a length the
    // library itself computed (a table or attachment it holds), so it fits a slice.
    Ok((m, unsafe { ptr::slice_mut(out, len) }))
}

/// Rows of the model the material kept (0 for NULL).
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_row_count(material: *const GpbMaterial) -> usize {
    // SAFETY: NULL or live by the contract.
    unsafe { ffi_query(material, 0, |m| m.material.rows().len()) }
}

/// Basis components the material's lookups read (0 for NULL, and for a material that reads
/// the model's rows).
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_component_count(material: *const GpbMaterial) -> usize {
    // SAFETY: NULL or live by the contract.
    unsafe { ffi_query(material, 0, |m| m.material.components().len()) }
}

/// Bound on the error the dropped rows (or, for a material reading a basis, the components it
/// does not read) cause at any bin, in the model's data space: sr⁻¹ in the linear and the
/// softplus space, whose map back shrinks differences (0 for NULL, or for a material that
/// kept every row it needs).
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_error_bound_max(material: *const GpbMaterial) -> f64 {
    // SAFETY: NULL or live by the contract.
    unsafe { ffi_query(material, 0.0, |m| m.material.error_bound_max()) }
}

/// Bound on the root-mean-square error the dropped rows (or components) cause over all bins
/// with data, in the data space as `gpb_material_error_bound_max` (0 for NULL, or for a
/// material that kept every row it needs); for a basis material the RMS itself.
///
/// # Safety
/// `material` is NULL or live.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_error_bound_rms(material: *const GpbMaterial) -> f64 {
    // SAFETY: NULL or live by the contract.
    unsafe { ffi_query(material, 0.0, |m| m.material.error_bound_rms()) }
}
