//! Files in and out: MERL `.binary` tables ([`merl`]), a fit's input set read by chunks of bins
//! ([`inputs`]), NumPy `.npy` arrays ([`npy`]) and atomic file writes ([`atomic`]).
//!
//! Everything here names the file, and for malformed contents the byte offset, in its errors.

pub mod atomic;
pub mod inputs;
pub mod merl;
pub mod npy;
