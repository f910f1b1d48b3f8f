//! `GpbMaterialOptions`: how a material is made, and the rule that lets the struct grow.
//!
//! The struct starts with `struct_size`, the size the caller compiled against. The library reads
//! the fields that lie wholly inside that size and takes defaults for the rest, so a program
//! built against an older, shorter header keeps working; a newer, longer struct is accepted when
//! every byte this library does not know is zero (the rule of Linux's `copy_struct_from_user`).
//! No version of the struct has implicit padding: an older library checks that the bytes it does
//! not know are zero, and a struct copy need not preserve padding, so every byte is a field (the
//! `reserved` bytes fill what would be padding and are zero until a later field takes them).

use std::mem::{offset_of, size_of};

use gp_core::{Interpolation, MaterialOptions};

use crate::error::{fail, GpbStatus, GPB_CAPACITY, GPB_INVALID_ARGUMENT, GPB_NULL_POINTER, GPB_OK};
use crate::panic_boundary::ffi_status;
use crate::ptr;

/// Most rows a material can keep: every row of a model of up to 256 materials (an exact
/// material).
pub const GPB_MAX_CAPACITY: usize = 256;
/// Nearest-bin lookup (the MERL reference).
pub const GPB_INTERP_NEAREST: u32 = 0;
/// Trilinear lookup.
pub const GPB_INTERP_TRILINEAR: u32 = 1;
/// No bake: every lookup blends the kept model rows (the default; no extra memory).
pub const GPB_BAKE_NONE: u32 = 0;
/// Bake the whole table when the material is made, on every core (3 floats per bin; MERL-table
/// lookup speed).
pub const GPB_BAKE_FULL: u32 = 1;
/// Bake block by block on first touch, lock-free from any number of threads (the same memory
/// as FULL, reserved at creation; a scene pays only for the bins it reads).
pub const GPB_BAKE_LAZY: u32 = 2;

/// How a material is made and evaluated. Start from `gpb_material_options_default()` (or
/// `gpb_material_options_init`), then change fields.
///
/// ABI-extensible: `struct_size` is the `sizeof(GpbMaterialOptions)` the caller was compiled
/// with. The library reads each field that lies wholly within `struct_size` bytes and uses the
/// default for every field past it, so a program built against an older, shorter version of
/// this struct keeps working. A `struct_size` smaller than `offsetof(capacity) +
/// sizeof(capacity)` (the first field after `struct_size`), or above 4096, is
/// GPB_INVALID_ARGUMENT; so are non-zero `reserved` bytes, and a struct larger than this
/// library's whose bytes past this library's size are not all zero (fields this library does
/// not know). `gpb_material_options_default()` and `gpb_material_options_init` write every
/// byte, so a struct started from either passes. The struct has no padding: every byte is a
/// field. Later fields take the `reserved` bytes or are appended, so that no version has
/// padding, and a later field's zero means its default.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GpbMaterialOptions {
    /// sizeof(GpbMaterialOptions) as the caller compiled it (set by
    /// `gpb_material_options_default()` and `gpb_material_options_init`).
    pub struct_size: usize,
    /// Most model rows to keep, 1 to GPB_MAX_CAPACITY.
    pub capacity: usize,
    /// Rows whose weight's magnitude is at or below this are dropped (finite, 0 or more).
    pub threshold: f64,
    /// GPB_INTERP_NEAREST or GPB_INTERP_TRILINEAR.
    pub interpolation: u32,
    /// GPB_BAKE_NONE, GPB_BAKE_FULL or GPB_BAKE_LAZY. A baked table always clamps at 0 (a lazy
    /// bake's sampling table is built from the unbaked values, where `clamp_negative` applies).
    pub bake: u32,
    /// Clamp negative values to 0 in unbaked lookups (a baked table always clamps).
    pub clamp_negative: bool,
    /// Read a basis model's exact rows instead of its basis (GPB_INVALID_ARGUMENT when the
    /// model was written without them). Zero, the default: a basis model's materials read its
    /// basis, any other model's its rows.
    pub use_rows: bool,
    /// Zero: the bytes a later field will take (they keep the struct free of padding).
    pub reserved: [u8; 6],
}

/// This library's `sizeof(GpbMaterialOptions)`.
const OWN_SIZE: usize = size_of::<GpbMaterialOptions>();
/// The smallest `struct_size` accepted: through `capacity`.
const MIN_SIZE: usize = offset_of!(GpbMaterialOptions, capacity) + size_of::<usize>();
/// The largest `struct_size` accepted (a guard against an uninitialised field).
const MAX_SIZE: usize = 4096;

/// The defaults, at this library's size.
fn defaults() -> GpbMaterialOptions {
    let o = MaterialOptions::default();
    GpbMaterialOptions {
        struct_size: OWN_SIZE,
        capacity: o.capacity.min(GPB_MAX_CAPACITY),
        threshold: o.threshold,
        interpolation: match o.interpolation {
            Interpolation::Nearest => GPB_INTERP_NEAREST,
            Interpolation::Trilinear => GPB_INTERP_TRILINEAR,
        },
        bake: GPB_BAKE_NONE,
        clamp_negative: o.clamp_negative,
        use_rows: o.use_rows,
        reserved: [0; 6],
    }
}

/// The default options at this library's size: capacity GPB_MAX_CAPACITY (every row, so exact,
/// for models of up to 256 materials), threshold 1e-6, nearest, clamping on, no bake. In C the
/// header's inline `gpb_material_options_default()` is the same, at the caller's size.
pub fn gpb_material_options_default() -> GpbMaterialOptions {
    defaults()
}

/// Fills `*opts` with the defaults (capacity GPB_MAX_CAPACITY: every row, so exact, for
/// models of up to 256 materials; threshold 1e-6; nearest; clamping on; no bake) and sets
/// `opts->struct_size` to `struct_size`, which must be `sizeof(GpbMaterialOptions)` as the
/// caller compiled it: only the fields within it are written, and bytes past this library's
/// own size are set to zero. Most callers use the header's inline
/// `gpb_material_options_default()`, which calls this with `sizeof`. GPB_NULL_POINTER for
/// NULL `opts`; GPB_INVALID_ARGUMENT for a `struct_size` outside the accepted range (see
/// GpbMaterialOptions).
///
/// # Safety
/// `opts` is NULL or writable for `struct_size` bytes.
#[no_mangle]
pub unsafe extern "C" fn gpb_material_options_init(
    opts: *mut GpbMaterialOptions,
    struct_size: usize,
) -> GpbStatus {
    ffi_status(|| {
        if opts.is_null() {
            return fail(GPB_NULL_POINTER, "gpb_material_options_init: opts is NULL");
        }
        if let Err(message) = check_size(struct_size) {
            return fail(
                GPB_INVALID_ARGUMENT,
                format!("gpb_material_options_init: {message}"),
            );
        }
        let mut own = defaults();
        own.struct_size = struct_size;
        // The defaults as bytes: every byte is a field.
        let mut bytes = [0u8; OWN_SIZE];
        for field in FIELDS {
            field.store(&own, &mut bytes);
        }
        let known = struct_size.min(OWN_SIZE);
        // SAFETY: non-null and writable for `struct_size` bytes by the contract, so for the
        // `known` bytes copied and the zeroed tail past them.
        unsafe {
            let out = ptr::bytes_of_mut(opts, struct_size);
            out[..known].copy_from_slice(&bytes[..known]);
            out[known..].fill(0);
        }
        GPB_OK
    })
}

/// Why `size` is not an accepted `struct_size`, if it is not.
fn check_size(size: usize) -> Result<(), String> {
    if size < MIN_SIZE {
        return Err(format!(
            "options struct_size {size} is smaller than {MIN_SIZE} (the struct through its \
             capacity field); start from gpb_material_options_default()"
        ));
    }
    if size > MAX_SIZE {
        return Err(format!(
            "options struct_size {size} is larger than {MAX_SIZE}; start from \
             gpb_material_options_default()"
        ));
    }
    Ok(())
}

/// One field of the struct: where it lies, and how to move it between the struct and bytes.
struct Field {
    offset: usize,
    size: usize,
    load: fn(&mut GpbMaterialOptions, &[u8]),
    store: fn(&GpbMaterialOptions, &mut [u8]),
}

impl Field {
    fn store(&self, from: &GpbMaterialOptions, bytes: &mut [u8]) {
        (self.store)(from, &mut bytes[self.offset..self.offset + self.size]);
    }
}

/// `$name: $ty` as a [`Field`] (`$ty` a number type, `bool` stored as one byte, or a byte array).
macro_rules! field {
    ($name:ident: [u8; $n:expr]) => {
        Field {
            offset: offset_of!(GpbMaterialOptions, $name),
            size: $n,
            load: |o, b| o.$name.copy_from_slice(b),
            store: |o, b| b.copy_from_slice(&o.$name),
        }
    };
    ($name:ident: bool) => {
        Field {
            offset: offset_of!(GpbMaterialOptions, $name),
            size: 1,
            // C's bool: any non-zero byte is true.
            load: |o, b| o.$name = b[0] != 0,
            store: |o, b| b[0] = o.$name as u8,
        }
    };
    ($name:ident: $ty:ty) => {
        Field {
            offset: offset_of!(GpbMaterialOptions, $name),
            size: size_of::<$ty>(),
            load: |o, b| o.$name = <$ty>::from_ne_bytes(b.try_into().unwrap_or_default()),
            store: |o, b| b.copy_from_slice(&o.$name.to_ne_bytes()),
        }
    };
}

/// Every field, in order.
const FIELDS: [Field; 8] = [
    field!(struct_size: usize),
    field!(capacity: usize),
    field!(threshold: f64),
    field!(interpolation: u32),
    field!(bake: u32),
    field!(clamp_negative: bool),
    field!(use_rows: bool),
    field!(reserved: [u8; 6]),
];

/// The caller's options at `opts` (NULL: the defaults) under the struct_size rule, each field
/// checked: gp-core's options and the bake mode, or the failure recorded under `call`.
///
/// # Safety
/// `opts` is NULL or readable for `opts->struct_size` bytes (at least its first field), each of
/// them initialised: the struct has no padding, so a caller that set every field (as the two
/// functions above do) has.
pub(crate) unsafe fn read_options(
    call: &str,
    opts: *const GpbMaterialOptions,
) -> Result<(MaterialOptions, u32), GpbStatus> {
    if opts.is_null() {
        // The same defaults a struct starts from: one source of them.
        return checked(call, &defaults()).map(|parsed| (parsed, GPB_BAKE_NONE));
    }
    // SAFETY: non-null, and its first field readable and initialised, by the contract.
    let size = unsafe { ptr::bytes_of(opts, size_of::<usize>()) };
    let size = usize::from_ne_bytes(size.try_into().unwrap_or_default());
    if let Err(message) = check_size(size) {
        return Err(fail(GPB_INVALID_ARGUMENT, format!("{call}: {message}")));
    }
    // SAFETY: readable and initialised for `size` bytes (at most MAX_SIZE) by the contract.
    let bytes = unsafe { ptr::bytes_of(opts, size) };
    if let Some(at) = bytes.iter().skip(OWN_SIZE).position(|b| *b != 0) {
        return Err(fail(
            GPB_INVALID_ARGUMENT,
            format!(
                "{call}: options struct_size {size} is larger than this library's {OWN_SIZE} and \
                 byte {} past it is not zero (a field this library does not know)",
                OWN_SIZE + at
            ),
        ));
    }
    let mut o = defaults();
    for field in FIELDS.iter().skip(1) {
        if field.offset + field.size <= size {
            (field.load)(&mut o, &bytes[field.offset..field.offset + field.size]);
        }
    }
    o.struct_size = size;
    if let Some(at) = o.reserved.iter().position(|b| *b != 0) {
        return Err(fail(
            GPB_INVALID_ARGUMENT,
            format!(
                "{call}: options byte {} (reserved) is not zero (a field this library does not \
                 know); start from gpb_material_options_default()",
                offset_of!(GpbMaterialOptions, reserved) + at
            ),
        ));
    }
    checked(call, &o).map(|parsed| (parsed, o.bake))
}

/// gp-core's options for `o`, every field checked.
fn checked(call: &str, o: &GpbMaterialOptions) -> Result<MaterialOptions, GpbStatus> {
    if o.capacity == 0 || o.capacity > GPB_MAX_CAPACITY {
        return Err(fail(
            GPB_CAPACITY,
            format!(
                "{call}: capacity {} is not from 1 to GPB_MAX_CAPACITY ({GPB_MAX_CAPACITY})",
                o.capacity
            ),
        ));
    }
    if !(o.threshold.is_finite() && o.threshold >= 0.0) {
        return Err(fail(
            GPB_INVALID_ARGUMENT,
            format!("{call}: threshold {} must be finite and >= 0", o.threshold),
        ));
    }
    let interpolation = match o.interpolation {
        GPB_INTERP_NEAREST => Interpolation::Nearest,
        GPB_INTERP_TRILINEAR => Interpolation::Trilinear,
        other => {
            return Err(fail(
                GPB_INVALID_ARGUMENT,
                format!("{call}: interpolation {other} is not a GPB_INTERP_* value"),
            ))
        }
    };
    if o.bake > GPB_BAKE_LAZY {
        return Err(fail(
            GPB_INVALID_ARGUMENT,
            format!("{call}: bake {} is not a GPB_BAKE_* value", o.bake),
        ));
    }
    Ok(MaterialOptions {
        capacity: o.capacity,
        threshold: o.threshold,
        interpolation,
        clamp_negative: o.clamp_negative,
        use_rows: o.use_rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every byte of the struct is a field (no padding: each field starts where the one before
    /// ends, and the last ends at the struct's size), so the field table covers the struct.
    #[test]
    fn the_field_table_covers_the_struct_without_padding() {
        let mut end = 0;
        for field in &FIELDS {
            assert_eq!(
                field.offset, end,
                "padding or overlap before byte {}",
                field.offset
            );
            end = field.offset + field.size;
        }
        assert_eq!(end, OWN_SIZE, "padding at the end of the struct");
        assert_eq!(FIELDS[0].offset, 0);
        assert_eq!(MIN_SIZE, FIELDS[1].offset + FIELDS[1].size);
    }

    /// init then read gives the defaults back, at every accepted size.
    #[test]
    fn init_then_read_is_the_defaults() {
        for size in [MIN_SIZE, OWN_SIZE - 4, OWN_SIZE, OWN_SIZE + 24] {
            // u64s, so the bytes are aligned as the struct is.
            let mut buffer = [0xa5a5_a5a5_a5a5_a5a5u64; 16];
            let opts = buffer.as_mut_ptr().cast::<GpbMaterialOptions>();
            // SAFETY: the buffer holds 128 writable, 8-aligned bytes, more than `size`.
            unsafe {
                assert_eq!(gpb_material_options_init(opts, size), GPB_OK);
                let (o, bake) = read_options("t", opts).unwrap();
                assert_eq!((o.capacity, bake), (GPB_MAX_CAPACITY, GPB_BAKE_NONE));
            }
        }
    }
}
