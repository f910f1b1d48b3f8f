//! gpbrdf's end-to-end tests, as one binary: one compile and one link for all of them, instead of
//! one per file (CI time is mostly compiling). Each module is one subject; run one with
//! `cargo test -p gpbrdf-tests --test end_to_end <module>::`.

mod attachments;
mod basis;
mod bench_report;
mod evaluate_report;
mod fit_model;
mod gallery;
mod hostile_input;
mod material;
mod material_dense;
mod merl_files;
mod nbrdf_import;
mod numerical_stress;
mod perceptual;
mod projection;
mod render;
mod sampling;
mod synth_database;
