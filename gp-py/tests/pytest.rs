//! The Python package's tests, run from `cargo test --workspace` like every other test: a
//! virtual environment in `target/gp-py-venv` (made once, or beforehand by `.ci/run`, with
//! `gp-py/tests/requirements.txt` from PyPI), `pip install ./gp-py` into it (every run, so it tests this tree),
//! gp-train and libgpbrdf built for the fixtures, then pytest on `gp-py/tests`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run(cmd: &mut Command, what: &str) {
    let out = cmd.output().unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        out.status.success(),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn python_package_tests_pass_in_a_fresh_virtual_environment() {
    let root = root();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let venv = target.join("gp-py-venv");
    let python = venv.join("bin/python");
    // The environment's own tools (maturin) first, as an activated environment would have them.
    let path = std::env::join_paths(std::iter::once(venv.join("bin")).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .expect("PATH joins");
    if !python.exists() {
        run(
            Command::new("python3").args(["-m", "venv"]).arg(&venv),
            "python3 -m venv",
        );
        run(
            Command::new(&python)
                .args(["-m", "pip", "install", "-q", "-r"])
                .arg(root.join("gp-py/tests/requirements.txt")),
            "pip install -r gp-py/tests/requirements.txt",
        );
    }
    run(
        Command::new(&python)
            .env("PATH", &path)
            .args([
                "-m",
                "pip",
                "install",
                "-q",
                "--force-reinstall",
                "--no-deps",
                "--no-build-isolation",
            ])
            .arg(root.join("gp-py")),
        "pip install ./gp-py",
    );
    run(
        Command::new(env!("CARGO"))
            .args([
                "build",
                "-q",
                "--release",
                "-p",
                "gp-train",
                "-p",
                "gp-ffi",
                "--target-dir",
            ])
            .arg(&target),
        "cargo build gp-train and libgpbrdf",
    );
    let release = target.join("release");
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider"])
        .arg(root.join("gp-py/tests"))
        .env("GPBRDF_GP_TRAIN", release.join("gp-train"))
        .env("GPBRDF_LIB", release.join("libgpbrdf.so"))
        .output()
        .expect("pytest runs");
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}");
    assert!(
        out.status.success(),
        "pytest failed:\n{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
