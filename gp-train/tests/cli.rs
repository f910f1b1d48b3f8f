//! The `gp-train` binary as a user runs it: outputs, exit codes, and error messages.

use std::path::PathBuf;
use std::process::{Command, Output};

use gp_core::{TableShape, MERL_SCALES};
use gp_train::merl::MerlFile;

fn gp_train(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gp-train"))
        .args(args)
        .output()
        .expect("gp-train runs")
}

fn tempdir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gpbrdf-cli-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn eval_prints_the_scaled_bin_value() {
    let dir = tempdir("eval");
    let shape = TableShape::new(4, 4, 8, 3).unwrap();
    // Stored value = 100 · (channel + 1) everywhere.
    let bins = shape.bins();
    let values = (0..3 * bins)
        .map(|i| 100.0 * ((i / bins) + 1) as f64)
        .collect();
    let path = dir.join("const.binary");
    MerlFile::new(shape, values).unwrap().write(&path).unwrap();
    let p = path.to_str().unwrap();
    for interp in ["nearest", "trilinear"] {
        let out = gp_train(&[
            "eval",
            "--merl",
            p,
            "--wi",
            "0.3,-0.2,0.9",
            "--wo",
            "-0.1,0.1,1",
            "--interp",
            interp,
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rgb: Vec<f64> = String::from_utf8(out.stdout)
            .unwrap()
            .split_whitespace()
            .map(|s| s.parse().unwrap())
            .collect();
        for c in 0..3 {
            let want = 100.0 * (c + 1) as f64 * MERL_SCALES[c];
            assert!(
                (rgb[c] - want).abs() < 1e-8 * want,
                "{interp} {c}: {} vs {want}",
                rgb[c]
            );
        }
        assert!(String::from_utf8_lossy(&out.stderr).contains("reduced-resolution"));
    }
    // Below the horizon: zero.
    let out = gp_train(&["eval", "--merl", p, "--wi", "0,0,-1", "--wo", "0,0,1"]);
    assert_eq!(
        String::from_utf8(out.stdout).unwrap().trim(),
        "0.000000000e0 0.000000000e0 0.000000000e0"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_name_the_file_and_fail_the_process() {
    let dir = tempdir("errors");
    let path = dir.join("short.binary");
    std::fs::write(&path, [90u8, 0, 0, 0, 90, 0, 0, 0, 180, 0, 0, 0, 1, 2, 3]).unwrap();
    let out = gp_train(&[
        "eval",
        "--merl",
        path.to_str().unwrap(),
        "--wi",
        "0,0,1",
        "--wo",
        "0,0,1",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("short.binary") && err.contains("needs 34992012"),
        "{err}"
    );
    let out = gp_train(&["eval", "--merl", "x", "--wi", "0,1", "--wo", "0,0,1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("three numbers"));
    let out = gp_train(&[
        "synth",
        "--out",
        dir.to_str().unwrap(),
        "--resolution",
        "0x1x1",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("1..=1024"));
    let out = gp_train(&[
        "import-nbrdf",
        "--npy",
        dir.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no NBRDF networks"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn synth_and_demo_write_what_they_say() {
    let dir = tempdir("synth");
    let out = gp_train(&[
        "--quiet",
        "synth",
        "--out",
        dir.to_str().unwrap(),
        "--count",
        "6",
        "--resolution",
        "6x6x12",
        "--seed",
        "9",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tables: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().is_some_and(|x| x == "binary"))
        .collect();
    assert_eq!(tables.len(), 6);
    for t in &tables {
        assert_eq!(
            MerlFile::read(&t.path()).unwrap().shape,
            TableShape::new(6, 6, 12, 3).unwrap()
        );
    }
    assert!(dir.join("materials.json").is_file());
    let demo = dir.join("demo");
    let out = gp_train(&["--quiet", "demo", "--out", demo.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("bit-identical") && text.contains("Trilinear lookup"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
