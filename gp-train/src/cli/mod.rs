//! The `gp-train` commands: one module per command, holding its arguments (a `clap::Args`
//! struct), what it runs and what it prints. [`Cli`] is the whole command line and [`run`]
//! dispatches it; `main.rs` only calls [`run`].
//!
//! Each command module also has a plain function named after the command, taking typed
//! arguments and a writer for its report, so that tests and other programs run commands without
//! a command line. Every error names the file or argument at fault.

use std::io::Write;

use clap::{Parser, Subcommand};

use crate::error::Result;

pub mod args;
pub mod attach;
pub mod bake;
pub mod bench;
pub mod convert;
pub mod demo;
pub mod eval;
pub mod evaluate;
pub mod fit;
pub mod gallery;
pub mod gram;
pub mod import_nbrdf;
pub mod inspect;
pub mod map;
pub mod output;
pub mod path;
pub mod perceptual;
pub mod progress;
pub mod project;
pub mod render;
#[cfg(feature = "serve")]
pub mod serve;
pub mod synth;

/// The `gp-train` command line.
#[derive(Parser)]
#[command(
    name = "gp-train",
    version,
    about = "Build and query gpbrdf material manifolds"
)]
pub struct Cli {
    /// Silence progress bars.
    #[arg(long, global = true)]
    pub quiet: bool,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// Every command.
#[derive(Subcommand)]
pub enum Command {
    /// Write a synthetic database of analytic materials as MERL files plus materials.json.
    Synth(synth::Args),
    /// Tabulate NBRDF networks (<name>_fc1.npy … _b3.npy) into MERL files.
    // The help text shows `<name>` literally; rustdoc would read it as an HTML tag.
    #[allow(rustdoc::invalid_html_tags)]
    ImportNbrdf(import_nbrdf::Args),
    /// Print the RGB BRDF value (sr⁻¹) at one direction pair: of a model at a latent point
    /// (`eval MODEL --latent a,b,...`) or of a MERL file (`eval --merl FILE`).
    Eval(eval::Args),
    /// Render a sphere of a material (a model at a latent point, or a MERL file) as PNG.
    Render(render::Args),
    /// Render spheres along the straight latent path between two materials, as one PNG strip.
    Path(path::Args),
    /// Draw the latent map: training materials at their latent positions over a grid of
    /// interpolated spheres, as PNG.
    Map(map::Args),
    /// Bake the material at a latent point into a MERL .binary file.
    Bake(bake::Args),
    /// Fit a model: latent points maximising the GP log-likelihood, written as a .gpb file.
    Fit(fit::Args),
    /// Lookup time against error for every setting (precision, capacity, interpolation, baked).
    Bench(bench::Args),
    /// Accuracy report: exactness, leave-one-out error against PCA, plausibility, per dimension.
    Evaluate(evaluate::Args),
    /// Fifteen spheres, eleven plausible manifold materials and four measured ones (with the
    /// answer key), and a classifier's accuracy at telling manifold materials from measured ones.
    Gallery(gallery::Args),
    /// Perceptual distance (ΔE of renders, cube-root BRDF metric) against latent distance along
    /// straight lines between training materials, for one or more models.
    Perceptual(perceptual::Args),
    /// Write the centred Gram matrix of the inputs (N x N, f64) as .npy; prints N and D.
    Gram(gram::Args),
    /// Write a model again in another precision and/or layout.
    Convert(convert::Args),
    /// Attach per-material vectors (an N x K .npy) to a model, interpolated with each
    /// material's weights.
    Attach(attach::Args),
    /// Print a model's header and materials.
    Inspect(inspect::Args),
    /// Place measured materials in a model's manifold: for each file, the latent point that
    /// reproduces it best, its error, the nearest training material and its neighbours.
    Project(project::Args),
    /// The main job on the built-in synthetic database: synthesise, fit d = 2, evaluate, bake, draw
    /// the map and a path, in the default space and in the paper's linear space.
    Demo(demo::Args),
    /// Serve the material explorer: a web page for browsing a model's material space
    /// (loopback only unless --host says otherwise).
    #[cfg(feature = "serve")]
    Serve(serve::Args),
}

/// Runs a parsed command line, writing its report to `out`.
pub fn run(cli: Cli, out: &mut dyn Write) -> Result<()> {
    let progress = progress::terminal(cli.quiet);
    match cli.command {
        Command::Synth(a) => synth::run(a, &progress, out),
        Command::ImportNbrdf(a) => import_nbrdf::run(a, &progress, out),
        Command::Eval(a) => eval::run(a, out),
        Command::Render(a) => render::run(a, out),
        Command::Path(a) => path::run(a, out),
        Command::Map(a) => map::run(a, out),
        Command::Bake(a) => bake::run(a, out),
        Command::Fit(a) => fit::run(a, &progress, out),
        Command::Bench(a) => bench::run(a, &progress, out),
        Command::Evaluate(a) => evaluate::run(a, &progress, out),
        Command::Gallery(a) => gallery::run(a, &progress, out),
        Command::Perceptual(a) => perceptual::run(a, &progress, out),
        Command::Gram(a) => gram::run(a, &progress, out),
        Command::Convert(a) => convert::run(a, out),
        Command::Attach(a) => attach::run(a, out),
        Command::Inspect(a) => inspect::run(a, out),
        Command::Project(a) => project::run(a, &progress, out),
        Command::Demo(a) => demo::run(a, &progress, out),
        #[cfg(feature = "serve")]
        Command::Serve(a) => serve::run(a, out),
    }
}
