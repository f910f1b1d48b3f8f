//! `gp-train`: everything that builds a gpbrdf material manifold, as a library; the `gp-train`
//! binary is a thin clap front end over [`commands`].
//!
//! Where to find a concept:
//! - [`merl`]: MERL `.binary` read/write ([`merl::MerlFile`]).
//! - [`npy`], [`nbrdf`]: NBRDF network weights and their tabulation.
//! - [`synth`]: the built-in analytic material database.
//! - [`tabulate`]: evaluating a BRDF at every bin; table resolutions.
//! - [`albedo`]: directional albedo (energy conservation checks).
//! - [`inputs`], [`gram`]: a fit's input files and the one streaming pass over them (μ, G).
//! - [`likelihood`], [`optimize`]: the GP log-likelihood, its gradient, PCA start, optimisers.
//! - [`fit`], [`model_writer`]: the whole fit, and the `.gpb` model writer.
//! - [`evaluate`]: `gp-train evaluate`, exactness, leave-one-out against PCA, plausibility.
//! - [`pareto`]: `gp-train bench`, lookup time against error; [`plot`]: charts as PNG.
//! - [`commands`]: what each CLI command does.
//! - [`render`]: sphere images of any BRDF; [`latent_map`]: the map of a model's latent space;
//!   [`canvas`]: composing images and labels (PNG).
//! - [`atomic`], [`progress`], [`error`]: file writing, progress bars, the error type.

pub mod albedo;
pub mod atomic;
pub mod canvas;
pub mod commands;
pub mod error;
pub mod evaluate;
pub mod fit;
pub mod gram;
pub mod inputs;
pub mod latent_map;
pub mod likelihood;
pub mod merl;
pub mod model_writer;
pub mod nbrdf;
pub mod npy;
pub mod optimize;
pub mod pareto;
pub mod plot;
pub mod progress;
pub mod render;
pub mod synth;
pub mod tabulate;

pub use error::{Error, Result};
