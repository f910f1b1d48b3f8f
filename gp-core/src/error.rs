//! The one error type of `gp-core`.
//!
//! Every fallible function in this crate returns [`Error`]. It is small (`Copy`), carries the
//! numbers needed to say what was wrong, and implements [`core::error::Error`].

use core::fmt;

/// The MERL header's three dimensions, in order (what [`Error::MerlDimension`]'s `axis` names).
const AXES: [&str; 3] = ["theta_h", "theta_d", "phi_d"];

/// Everything that can go wrong in `gp-core`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// A direction has a NaN or infinite component.
    NonFiniteDirection,
    /// A direction has zero (or subnormal) length and cannot be normalised.
    ZeroDirection,
    /// ωi or ωo lies on or below the surface (z ≤ 0): the BRDF is zero there.
    BelowHorizon,
    /// A table dimension is zero, or the number of values overflows `usize`.
    InvalidShape {
        /// Bins along θh.
        theta_h: u32,
        /// Bins along θd.
        theta_d: u32,
        /// Bins along φd.
        phi_d: u32,
    },
    /// A table has a channel count other than 1 (grey) or 3 (RGB).
    UnsupportedChannels {
        /// The channel count that was given.
        channels: u32,
    },
    /// A data slice does not hold exactly the number of values its table shape needs.
    LengthMismatch {
        /// Values the shape needs.
        expected: usize,
        /// Values that were given.
        actual: usize,
    },
    /// A channel scale is not finite and positive.
    InvalidScale {
        /// Index of the channel (0 = red).
        channel: usize,
    },
    /// A model file is shorter than its structure needs.
    Truncated {
        /// Bytes needed.
        needed: u64,
        /// Bytes present.
        len: u64,
    },
    /// A model file does not start with the `GPBMODEL` magic.
    BadMagic,
    /// A model file has a format version this build does not read.
    UnsupportedVersion {
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// A model header is longer than the format allows.
    HeaderTooLarge {
        /// Declared header length.
        len: u32,
    },
    /// A model header's bytes do not match its checksum (corrupt file).
    HeaderChecksum,
    /// A model header does not decode.
    HeaderDecode,
    /// A model header field is out of range.
    InvalidHeader {
        /// The field.
        field: &'static str,
    },
    /// A model array has the wrong type, length or alignment, or lies outside the file.
    BadArray {
        /// The array.
        array: &'static str,
    },
    /// A value in a model array is invalid (non-finite, unsorted, not UTF-8, …).
    InvalidValue {
        /// The array.
        array: &'static str,
        /// Element index.
        index: u64,
    },
    /// The model payload does not match its checksum (corrupt file).
    PayloadChecksum,
    /// A latent point has the wrong number of coordinates.
    DimensionMismatch {
        /// The model's latent dimension.
        expected: u32,
        /// Coordinates given.
        actual: u32,
    },
    /// A latent point has a NaN or infinite coordinate.
    NonFiniteLatent,
    /// A caller-provided buffer is too small.
    BufferTooSmall {
        /// Elements needed.
        needed: usize,
        /// Elements given.
        actual: usize,
    },
    /// A MERL header dimension is zero or negative.
    MerlDimension {
        /// 0 = θh, 1 = θd, 2 = φd (its byte offset is 4 · axis).
        axis: u8,
        /// The value in the header.
        value: i32,
    },
    /// A MERL file's length is not what its header's dimensions need.
    MerlFileSize {
        /// The header's dimensions (θh, θd, φd).
        dims: [u32; 3],
        /// The file's length.
        file_len: u64,
        /// The length the dimensions need (None: more than 2⁶⁴ bytes).
        expected: Option<u64>,
    },
    /// A stored table value is NaN or infinite.
    NonFiniteValue {
        /// Its index in the channel-planar table.
        index: u64,
        /// Its bits (`f64::from_bits`).
        bits: u64,
    },
    /// A material option is out of range.
    InvalidOption {
        /// The option.
        option: &'static str,
    },
    /// An attachment index is not below the model's attachment count.
    NoSuchAttachment {
        /// The index asked for.
        index: u32,
        /// Attachments in the model.
        count: u32,
    },
    /// The material options ask for the model's exact rows ([`MaterialOptions::use_rows`]) and
    /// the model stores only its basis.
    ///
    /// [`MaterialOptions::use_rows`]: crate::MaterialOptions::use_rows
    NoRows,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFiniteDirection => f.write_str("direction has a NaN or infinite component"),
            Error::ZeroDirection => f.write_str("direction has zero length"),
            Error::BelowHorizon => f.write_str("direction is on or below the horizon (z <= 0)"),
            Error::InvalidShape {
                theta_h,
                theta_d,
                phi_d,
            } => write!(
                f,
                "invalid table shape {theta_h}x{theta_d}x{phi_d}: every dimension must be \
                 positive and the value count must fit in memory"
            ),
            Error::UnsupportedChannels { channels } => {
                write!(
                    f,
                    "table has {channels} channels; only 1 or 3 are supported"
                )
            }
            Error::LengthMismatch { expected, actual } => write!(
                f,
                "table data holds {actual} values but its shape needs {expected}"
            ),
            Error::InvalidScale { channel } => {
                write!(f, "scale of channel {channel} is not finite and positive")
            }
            Error::Truncated { needed, len } => {
                write!(f, "model is {len} bytes but needs at least {needed} (truncated)")
            }
            Error::BadMagic => f.write_str("not a gpbrdf model (bad magic; expected \"GPBMODEL\")"),
            Error::UnsupportedVersion { found, supported } => write!(
                f,
                "model format version {found} is not supported (this build reads version {supported})"
            ),
            Error::HeaderTooLarge { len } => write!(f, "model header length {len} is too large"),
            Error::HeaderChecksum => f.write_str("model header checksum mismatch (corrupt file)"),
            Error::HeaderDecode => f.write_str("model header does not decode (corrupt file)"),
            Error::InvalidHeader { field } => {
                write!(f, "model header field `{field}` is out of range")
            }
            Error::BadArray { array } => write!(
                f,
                "model array `{array}` has the wrong type, length or alignment, or lies outside the file"
            ),
            Error::InvalidValue { array, index } => {
                write!(f, "model array `{array}` has an invalid value at element {index}")
            }
            Error::PayloadChecksum => f.write_str("model payload checksum mismatch (corrupt file)"),
            Error::DimensionMismatch { expected, actual } => write!(
                f,
                "latent point has {actual} coordinates but the model's latent dimension is {expected}"
            ),
            Error::NonFiniteLatent => f.write_str("latent point has a NaN or infinite coordinate"),
            Error::BufferTooSmall { needed, actual } => {
                write!(f, "buffer holds {actual} elements but {needed} are needed")
            }
            Error::MerlDimension { axis, value } => write!(
                f,
                "header dimension {} = {value} is not positive",
                AXES[(axis as usize).min(2)]
            ),
            Error::MerlFileSize {
                dims,
                file_len,
                expected,
            } => {
                write!(f, "file is {file_len} bytes but its header {}x{}x{} needs ", dims[0], dims[1], dims[2])?;
                match expected {
                    Some(e) => write!(f, "{e}")?,
                    None => f.write_str("more than 2^64")?,
                }
                f.write_str(" (truncated, padded or not a MERL file)")
            }
            Error::NonFiniteValue { index, bits } => write!(
                f,
                "value {} at index {index} is not finite",
                f64::from_bits(bits)
            ),
            Error::InvalidOption { option } => write!(f, "material option `{option}` is out of range"),
            Error::NoSuchAttachment { index, count } => write!(
                f,
                "attachment {index} does not exist (the model has {count})"
            ),
            Error::NoRows => f.write_str(
                "the model stores a basis and not its rows; make the material from the basis \
                 (use_rows off) or write the model with its rows kept",
            ),
        }
    }
}

impl core::error::Error for Error {}
