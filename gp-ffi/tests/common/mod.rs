//! Shared by the C and C++ tests: build libgpbrdf, make a model, compile and run programs.

#![allow(dead_code)]

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use gp_core::host::format::Optimizer;
use gp_core::{BinIndex, HalfDiff, TableShape};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::progress::Progress;

/// The repository root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh scratch folder.
pub fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gpbrdf-ffi-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Builds libgpbrdf (static and shared) for this test profile; returns the folder holding it.
pub fn build_library() -> PathBuf {
    // The test binary lives in <target>/<profile>/deps.
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().unwrap().parent().unwrap().to_path_buf();
    let target_dir = profile_dir.parent().unwrap();
    let mut cmd = Command::new(env!("CARGO"));
    cmd.args(["build", "-q", "-p", "gp-ffi", "--lib", "--target-dir"])
        .arg(target_dir);
    if profile_dir.file_name().is_some_and(|n| n == "release") {
        cmd.arg("--release");
    }
    let status = cmd.status().expect("cargo runs");
    assert!(status.success(), "building libgpbrdf failed");
    assert!(profile_dir.join("libgpbrdf.a").is_file());
    profile_dir
}

/// A small fitted model (synthetic materials at 10×10×20) in `dir`; returns (model, tables).
pub fn small_model(dir: &Path, count: usize, dim: usize) -> (PathBuf, Vec<PathBuf>) {
    let shape = gp_train::brdf::tabulate::parse_resolution("10x10x20").unwrap();
    let tables =
        gp_train::synth::write_database(&dir.join("db"), count, 3, shape, &Progress::hidden())
            .unwrap();
    let model = dir.join("model.gpb");
    let opts = FitOptions {
        dim,
        optimizer: Optimizer::Lbfgs,
        max_evals: 500,
        ..FitOptions::paper()
    };
    fit_to_file(&[dir.join("db")], &model, &opts, &Progress::hidden()).unwrap();
    (model, tables)
}

/// Compiles `sources` with `compiler` (cc or c++) and `flags` against the static library, as
/// every program here is built: threads on, and every warning an error.
pub fn compile(compiler: &str, flags: &[&str], sources: &[PathBuf], lib_dir: &Path, out: &Path) {
    let output = Command::new(compiler)
        .args(["-pthread", "-Wall", "-Wextra", "-Werror"])
        .args(flags)
        .arg("-I")
        .arg(root().join("include"))
        .args(sources)
        .arg(lib_dir.join("libgpbrdf.a"))
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(out)
        .output()
        .unwrap_or_else(|e| panic!("{compiler} runs: {e}"));
    assert!(
        output.status.success(),
        "{compiler} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Whether valgrind can run here. Under CI (`CI=true`, where `.ci/run` installs it) it must.
pub fn valgrind_available() -> bool {
    let here = Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        here || std::env::var("CI").as_deref() != Ok("true"),
        "valgrind is required under CI=true (.ci/run installs it)"
    );
    here
}

/// Runs `program` under valgrind memcheck; fails the test on any memcheck error.
pub fn run_under_valgrind(program: &Path, args: &[PathBuf]) -> Output {
    run_under(
        &["--leak-check=full", "--errors-for-leak-kinds=definite"],
        program,
        args,
    )
}

/// Runs `program` under valgrind memcheck and fails the test unless it succeeds; where valgrind
/// is not installed (allowed only outside CI), says that memcheck was skipped.
pub fn memcheck_if_available(program: &Path, args: &[PathBuf]) {
    if valgrind_available() {
        let out = run_under_valgrind(program, args);
        assert!(
            out.status.success(),
            "under valgrind: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    } else {
        eprintln!("SKIPPED: valgrind not installed; memcheck not run");
    }
}

/// Runs `program` under valgrind helgrind; fails the test on any error it reports.
pub fn run_under_helgrind(program: &Path, args: &[PathBuf]) -> Output {
    run_under(&["--tool=helgrind"], program, args)
}

/// Runs `program` under valgrind with `tool` options; any error fails the test.
fn run_under(tool: &[&str], program: &Path, args: &[PathBuf]) -> Output {
    let output = Command::new("valgrind")
        .args(tool)
        .args(["--error-exitcode=97", "-q"])
        .arg(program)
        .args(args)
        .output()
        .unwrap();
    assert_ne!(
        output.status.code(),
        Some(97),
        "valgrind {tool:?} found errors:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

/// A direction pair (ωi, ωo) in f32 inside `bin`: the bin's centre, or for bins at the horizon
/// (whose centre lies below it) a point just above the lower edge. It lands in its own bin
/// after rounding to f32; `None` where no such point does.
pub fn bin_pair(shape: TableShape, bin: BinIndex) -> Option<([f32; 3], [f32; 3])> {
    [0.5, 0.1, 0.02].into_iter().find_map(|f| {
        let hd = HalfDiff {
            theta_h: ((bin.theta_h as f64 + f) / shape.theta_h as f64).powi(2) * FRAC_PI_2,
            phi_h: 0.3,
            theta_d: (bin.theta_d as f64 + f) / shape.theta_d as f64 * FRAC_PI_2,
            phi_d: (bin.phi_d as f64 + f) / shape.phi_d as f64 * PI,
        };
        let (wi, wo) = hd.to_directions();
        let (wi, wo) = (wi.map(|v| v as f32), wo.map(|v| v as f32));
        let back = HalfDiff::from_directions(wi.map(|v| v as f64), wo.map(|v| v as f64));
        (back.map(|h| shape.bin_of(&h)) == Ok(bin)).then_some((wi, wo))
    })
}

/// The thread's last libgpbrdf error message.
pub fn last_error() -> String {
    // SAFETY: the message is a live, NUL-terminated thread-local string.
    unsafe { std::ffi::CStr::from_ptr(gpbrdf::error::gpb_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

/// A material made through the C API with `options`: the pointer, or the failing status.
pub fn material_with(
    model: *const gpbrdf::model::GpbModel,
    latent: &[f64],
    options: &gpbrdf::material::GpbMaterialOptions,
) -> Result<*mut gpbrdf::material::GpbMaterial, gpbrdf::error::GpbStatus> {
    let mut m: *mut gpbrdf::material::GpbMaterial = std::ptr::null_mut();
    // SAFETY: `model` is live (the callers' contract), `latent` holds `len` doubles, and the
    // options and out-pointer are valid.
    let status = unsafe {
        gpbrdf::material::gpb_material_new(model, latent.as_ptr(), latent.len(), options, &mut m)
    };
    if status == gpbrdf::error::GPB_OK {
        Ok(m)
    } else {
        Err(status)
    }
}
