//! Shared by the tests that run the `gp-train` binary: running it, and a fresh scratch folder.

#![allow(dead_code)]

pub mod http;
pub mod png;
pub mod server;
pub mod webdriver;

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs `gp-train` with `args`.
pub fn gp_train(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gp-train"))
        .args(args)
        .output()
        .expect("gp-train runs")
}

/// Runs `gp-train` with `args`, which must succeed; returns its standard output.
pub fn ok(args: &[&str]) -> String {
    let out = gp_train(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// An empty folder for the test `tag` of this process.
pub fn tempdir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gpbrdf-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
