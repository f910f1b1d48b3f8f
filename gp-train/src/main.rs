//! `gp-train`: the command-line front end. All logic lives in the `gp_train` library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use gp_core::{Interpolation, TableShape, Vec3};
use gp_train::commands;
use gp_train::progress::Progress;

#[derive(Parser)]
#[command(
    name = "gp-train",
    version,
    about = "Build and query gpbrdf material manifolds"
)]
struct Cli {
    /// Silence progress bars.
    #[arg(long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Interp {
    Nearest,
    Trilinear,
}

#[derive(Clone, Copy, ValueEnum)]
enum OptimizerArg {
    Lbfgs,
    HookeJeeves,
    None,
}

#[derive(Clone, Copy, ValueEnum)]
enum PlacementArg {
    None,
    Cosine,
    Log,
}

#[derive(Clone, Copy, ValueEnum)]
enum PrecisionArg {
    F32,
    F16,
}

#[derive(Clone, Copy, ValueEnum)]
enum LayoutArg {
    RowMajor,
    BinMajor,
}

impl From<PrecisionArg> for gp_core::format::Precision {
    fn from(p: PrecisionArg) -> Self {
        match p {
            PrecisionArg::F32 => Self::F32,
            PrecisionArg::F16 => Self::F16,
        }
    }
}

impl From<LayoutArg> for gp_core::format::Layout {
    fn from(l: LayoutArg) -> Self {
        match l {
            LayoutArg::RowMajor => Self::RowMajor,
            LayoutArg::BinMajor => Self::BinMajor,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Write a synthetic database of analytic materials as MERL files plus materials.json.
    Synth {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Number of materials.
        #[arg(long, default_value_t = 24)]
        count: usize,
        /// Seed: the same seed gives the same files.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// full (90x90x180), half, quarter, or THxTDxPD.
        #[arg(long, default_value = "full", value_parser = parse_resolution)]
        resolution: TableShape,
    },
    /// Tabulate NBRDF networks (<name>_fc1.npy … _b3.npy) into MERL files.
    ImportNbrdf {
        /// Folder of .npy weights (e.g. ../shared/data/merl-nbrdf).
        #[arg(long)]
        npy: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// full (90x90x180), half, quarter, or THxTDxPD.
        #[arg(long, default_value = "full", value_parser = parse_resolution)]
        resolution: TableShape,
    },
    /// Print the RGB BRDF value (sr⁻¹) at one direction pair: of a model at a latent point
    /// (`eval MODEL --latent a,b,...`) or of a MERL file (`eval --merl FILE`).
    Eval {
        /// Model file (with --latent).
        #[arg(required_unless_present = "merl", conflicts_with = "merl")]
        model: Option<PathBuf>,
        /// Latent point, comma-separated (with MODEL).
        #[arg(long, allow_hyphen_values = true, requires = "model")]
        latent: Option<String>,
        /// MERL .binary file.
        #[arg(long)]
        merl: Option<PathBuf>,
        /// Direction towards the light, x,y,z in the local frame (z = normal).
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
        wi: Vec3,
        /// Direction towards the viewer, x,y,z.
        #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
        wo: Vec3,
        /// Lookup mode.
        #[arg(long, value_enum, default_value = "nearest")]
        interp: Interp,
    },
    /// Render a sphere of a material (a model at a latent point, or a MERL file) as PNG.
    Render {
        /// Model file (with --latent).
        #[arg(
            long,
            required_unless_present = "merl",
            conflicts_with = "merl",
            requires = "latent"
        )]
        model: Option<PathBuf>,
        /// Latent point, comma-separated (with --model).
        #[arg(long, allow_hyphen_values = true)]
        latent: Option<String>,
        /// MERL .binary file.
        #[arg(long)]
        merl: Option<PathBuf>,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
        /// Image width and height.
        #[arg(long, default_value_t = 256)]
        size: usize,
        /// Lookup mode.
        #[arg(long, value_enum, default_value = "trilinear")]
        interp: Interp,
        /// Environment light: a latitude-longitude PNG (top row = up), added to the studio lights.
        #[arg(long)]
        environment: Option<PathBuf>,
        /// Radiance of a white environment texel.
        #[arg(long, default_value_t = 1.0)]
        environment_scale: f64,
        /// Environment directions per axis per sub-pixel (n x n cosine-weighted strata).
        #[arg(long, default_value_t = 4)]
        environment_samples: usize,
    },
    /// Render spheres along the straight latent path between two materials, as one PNG strip.
    Path {
        /// Model file.
        model: PathBuf,
        /// Name of the first material.
        #[arg(long)]
        from: String,
        /// Name of the last material.
        #[arg(long)]
        to: String,
        /// Number of spheres (2..=64).
        #[arg(long, default_value_t = 8)]
        steps: usize,
        /// Size of each sphere image.
        #[arg(long, default_value_t = 96)]
        size: usize,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
    },
    /// Draw the latent map: training materials at their latent positions over a grid of
    /// interpolated spheres, as PNG.
    Map {
        /// Model file.
        model: PathBuf,
        /// Output PNG.
        #[arg(long)]
        out: PathBuf,
        /// Grid spheres per axis (1..=32).
        #[arg(long, default_value_t = 7)]
        grid: usize,
        /// Pixel size of a grid cell (16..=512).
        #[arg(long, default_value_t = 56)]
        cell: usize,
    },
    /// Bake the material at a latent point into a MERL .binary file.
    Bake {
        /// Model file.
        model: PathBuf,
        /// Latent point, comma-separated.
        #[arg(long, allow_hyphen_values = true)]
        latent: String,
        /// Output .binary file.
        #[arg(long)]
        out: PathBuf,
        /// Most model rows to keep.
        #[arg(long, default_value_t = 256)]
        capacity: usize,
    },
    /// Fit a model: latent points maximising the GP log-likelihood, written as a .gpb file.
    Fit {
        /// MERL .binary files, or folders of them.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Model file to write.
        #[arg(long)]
        out: PathBuf,
        /// Latent dimension (1..=16).
        #[arg(long, default_value_t = 2)]
        dim: usize,
        /// Nugget added to the kernel's diagonal.
        #[arg(long, default_value_t = 1e-4)]
        nugget: f64,
        /// Seed (0: no tie-breaking perturbation of the PCA start).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Optimiser.
        #[arg(long, value_enum, default_value = "lbfgs")]
        optimizer: OptimizerArg,
        /// Likelihood evaluation budget.
        #[arg(long, default_value_t = 20_000)]
        max_evals: usize,
        /// Data transform the latent points are optimised on (the model stays linear in the raw data).
        #[arg(long, value_enum, default_value = "none")]
        placement_weight: PlacementArg,
        /// Payload precision.
        #[arg(long, value_enum, default_value = "f32")]
        precision: PrecisionArg,
        /// Payload layout.
        #[arg(long, value_enum, default_value = "bin-major")]
        layout: LayoutArg,
        /// Stream the input files twice instead of holding the rows in memory.
        #[arg(long)]
        low_memory: bool,
    },
    /// Lookup time against error for every setting (precision, capacity, interpolation, baked).
    Bench {
        /// Model file (an f32 model is also measured as f16).
        model: PathBuf,
        /// Write the report as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Plot time against error as PNG.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Direction pairs per latent point.
        #[arg(long, default_value_t = 4096)]
        pairs: usize,
        /// Random latent points inside the training points' bounding box.
        #[arg(long, default_value_t = 8)]
        latents: usize,
        /// Timing rounds (medians are reported).
        #[arg(long, default_value_t = 9)]
        rounds: usize,
        /// Seed of the pairs and latent points.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Accuracy report: exactness, leave-one-out error against PCA, plausibility, per dimension.
    Evaluate {
        /// MERL .binary files or folders of them.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Latent dimensions, comma-separated.
        #[arg(long, default_value = "1,2,3,5,8", value_delimiter = ',')]
        dims: Vec<usize>,
        /// Likelihood evaluations of each full fit.
        #[arg(long, default_value_t = 5000)]
        max_evals: usize,
        /// L-BFGS evaluations refining each leave-one-out fit.
        #[arg(long, default_value_t = 200)]
        loo_evals: usize,
        /// Random latent points for the plausibility figures.
        #[arg(long, default_value_t = 16)]
        random_points: usize,
        /// Data the latent points are placed on.
        #[arg(long, value_enum, default_value = "none")]
        placement_weight: PlacementArg,
        /// Nugget.
        #[arg(long, default_value_t = 1e-4)]
        nugget: f64,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Write the report as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Plot error against dimension as PNG.
        #[arg(long)]
        png: Option<PathBuf>,
    },
    /// Write the centred Gram matrix of the inputs (N x N, f64) as .npy; prints N and D.
    Gram {
        /// MERL .binary files or folders of them.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output .npy.
        #[arg(long)]
        out: PathBuf,
    },
    /// Write a model again in another precision and/or layout.
    Convert {
        /// Model file.
        model: PathBuf,
        /// Output model.
        #[arg(long)]
        out: PathBuf,
        /// Payload precision.
        #[arg(long, value_enum)]
        precision: PrecisionArg,
        /// Payload layout.
        #[arg(long, value_enum, default_value = "bin-major")]
        layout: LayoutArg,
    },
    /// Print a model's header and materials.
    Inspect {
        /// Model file.
        model: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Also check the payload checksum (reads the whole file).
        #[arg(long)]
        verify: bool,
    },
    /// The main job on the built-in synthetic database: synthesise, fit d = 2, evaluate, bake, draw the map and a path.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "target/gpbrdf-demo")]
        out: PathBuf,
    },
}

fn parse_resolution(s: &str) -> Result<TableShape, String> {
    gp_train::tabulate::parse_resolution(s).map_err(|e| e.to_string())
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    commands::parse_vec3(s).map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let progress = Progress::new(cli.quiet);
    let mut stdout = std::io::stdout().lock();
    let result = match cli.command {
        Command::Synth {
            out,
            count,
            seed,
            resolution,
        } => commands::synth(&out, count, seed, resolution, &progress, &mut stdout).map(drop),
        Command::ImportNbrdf {
            npy,
            out,
            resolution,
        } => commands::import_nbrdf(&npy, &out, resolution, &progress, &mut stdout).map(drop),
        Command::Eval {
            model,
            latent,
            merl,
            wi,
            wo,
            interp,
        } => {
            let interp = match interp {
                Interp::Nearest => Interpolation::Nearest,
                Interp::Trilinear => Interpolation::Trilinear,
            };
            match (merl, model) {
                (Some(merl), _) => {
                    commands::eval_merl(&merl, wi, wo, interp, &mut stdout).map(drop)
                }
                (None, Some(model)) => commands::eval_model(
                    &model,
                    latent.as_deref().unwrap_or(""),
                    wi,
                    wo,
                    interp,
                    &mut stdout,
                )
                .map(drop),
                (None, None) => unreachable!("clap requires MODEL or --merl"),
            }
        }
        Command::Render {
            model,
            latent,
            merl,
            out,
            size,
            interp,
            environment,
            environment_scale,
            environment_samples,
        } => {
            let interp = match interp {
                Interp::Nearest => Interpolation::Nearest,
                Interp::Trilinear => Interpolation::Trilinear,
            };
            let source = match (&merl, &model) {
                (Some(merl), _) => commands::RenderSource::Merl(merl),
                (None, Some(model)) => {
                    commands::RenderSource::Model(model, latent.as_deref().unwrap_or(""))
                }
                (None, None) => unreachable!("clap requires --model or --merl"),
            };
            let environment = environment.map(|path| commands::EnvironmentLight {
                path,
                scale: environment_scale,
                samples: environment_samples,
            });
            commands::render(
                source,
                &out,
                size,
                interp,
                environment.as_ref(),
                &mut stdout,
            )
        }
        Command::Path {
            model,
            from,
            to,
            steps,
            size,
            out,
        } => commands::path(&model, &from, &to, steps, size, &out, &mut stdout).map(drop),
        Command::Map {
            model,
            out,
            grid,
            cell,
        } => commands::map(
            &model,
            gp_train::latent_map::MapOptions { grid, cell },
            &out,
            &mut stdout,
        )
        .map(drop),
        Command::Bake {
            model,
            latent,
            out,
            capacity,
        } => commands::bake(&model, &latent, &out, capacity, &mut stdout),
        Command::Fit {
            inputs,
            out,
            dim,
            nugget,
            seed,
            optimizer,
            max_evals,
            placement_weight,
            precision,
            layout,
            low_memory,
        } => {
            use gp_core::format::{Optimizer, PlacementWeight};
            let opts = gp_train::fit::FitOptions {
                dim,
                nugget,
                seed,
                optimizer: match optimizer {
                    OptimizerArg::Lbfgs => Optimizer::Lbfgs,
                    OptimizerArg::HookeJeeves => Optimizer::HookeJeeves,
                    OptimizerArg::None => Optimizer::None,
                },
                max_evals,
                placement: match placement_weight {
                    PlacementArg::None => PlacementWeight::None,
                    PlacementArg::Cosine => PlacementWeight::Cosine,
                    PlacementArg::Log => PlacementWeight::Log,
                },
                precision: precision.into(),
                layout: layout.into(),
                low_memory,
            };
            commands::fit(&inputs, &out, &opts, &progress, &mut stdout).map(drop)
        }
        Command::Inspect {
            model,
            json,
            verify,
        } => commands::inspect(&model, json, verify, &mut stdout),
        Command::Bench {
            model,
            json,
            png,
            pairs,
            latents,
            rounds,
            seed,
        } => commands::bench(
            &model,
            gp_train::pareto::BenchOptions {
                pairs,
                latents,
                rounds,
                seed,
            },
            &commands::BenchOutputs { json, png },
            &progress,
            &mut stdout,
        )
        .map(drop),
        Command::Evaluate {
            inputs,
            dims,
            max_evals,
            loo_evals,
            random_points,
            placement_weight,
            nugget,
            seed,
            json,
            png,
        } => {
            let options = gp_train::evaluate::EvaluateOptions {
                dims,
                max_evals,
                loo_evals,
                random_points,
                nugget,
                seed,
                placement: match placement_weight {
                    PlacementArg::None => gp_core::format::PlacementWeight::None,
                    PlacementArg::Cosine => gp_core::format::PlacementWeight::Cosine,
                    PlacementArg::Log => gp_core::format::PlacementWeight::Log,
                },
                ..Default::default()
            };
            commands::evaluate(
                &inputs,
                &options,
                &commands::BenchOutputs { json, png },
                &progress,
                &mut stdout,
            )
            .map(drop)
        }
        Command::Gram { inputs, out } => {
            commands::gram(&inputs, &out, &progress, &mut stdout).map(drop)
        }
        Command::Convert {
            model,
            out,
            precision,
            layout,
        } => {
            commands::convert(&model, &out, precision.into(), layout.into(), &mut stdout).map(drop)
        }
        Command::Demo { out } => commands::demo(&out, &progress, &mut stdout),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gp-train: error: {e}");
            let mut source = std::error::Error::source(&e);
            while let Some(s) = source {
                eprintln!("  caused by: {s}");
                source = s.source();
            }
            ExitCode::FAILURE
        }
    }
}
