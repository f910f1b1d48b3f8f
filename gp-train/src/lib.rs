//! `gp-train`: everything that builds a gpbrdf material manifold, as a library; the `gp-train`
//! binary is a thin front end over `cli` (the default `cli` feature: without it the library
//! links neither argument parsing nor terminal progress bars, and long calls report progress
//! through [`progress::Reporter`]).
//!
//! The folders follow the data flow (`docs/DESIGN.md` §8): MERL/NBRDF files → Gram → optimiser →
//! model file → `Model` → `Material` → lookup. A stage uses only the stages listed before it and
//! the shared [`error`], [`progress`] and [`random`]; `model_file` comes before `fit` because it
//! describes a model without knowing how it was fitted, and `fit_to_file` hands its result to it
//! (the workspace's `tests/tests/layout.rs` checks the order):
//! - [`io`]: MERL `.binary` read/write, a fit's inputs, `.npy` arrays, atomic writes.
//! - [`brdf`]: BRDFs as functions (NBRDF networks) and tables of them, albedo;
//!   [`synth`]: the built-in analytic material database.
//! - [`model_file`]: what a model holds, where its rows come from, the writer, convert, a model
//!   file opened (mapped) for reading.
//! - [`fit`]: the Gram pass, the likelihood, the optimisers, placement, the latent search from
//!   Gram quantities, the whole fit.
//! - [`project`]: new measurements placed in a model's manifold.
//! - [`report`]: `bench` and `evaluate`, with their shared probe points and statistics;
//!   what a renderer pays beyond lookups.
//! - [`picture`]: sphere renders, the latent map, charts, PNG canvases.
//! - `serve` (feature `serve`): the material explorer's HTTP server and its embedded page.
//! - `cli` (feature `cli`): one module per command: its arguments, what it runs, what it prints;
//!   the terminal progress bars.

pub mod brdf;
#[cfg(feature = "cli")]
pub mod cli;
pub mod error;
pub mod fit;
pub mod io;
pub mod model_file;
pub mod picture;
pub mod progress;
pub mod project;
pub mod random;
pub mod report;
#[cfg(feature = "serve")]
pub mod serve;
pub mod synth;

pub use error::{Error, Result};
