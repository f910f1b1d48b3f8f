//! The C API through a C program (tests/c/api_test.c) that calls every entry point: exact
//! reproduction of every training table, NULL everywhere, corrupt and wrong-version models, bad
//! latent points and options, lifetimes, bake. Run natively, then under valgrind memcheck.

mod common;

use std::path::PathBuf;

use common::*;
use gp_core::{BinIndex, DataSpace, Model, ScaleScope};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::merl::MerlFile;
use gp_train::progress::Progress;

/// Per material: the centre of every bin the model has data for, and the table's value there.
fn write_vectors(model_path: &std::path::Path, tables: &[PathBuf], out: &std::path::Path) {
    let bytes = std::fs::read(model_path).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let shape = model.table_shape();
    let mut file = (tables.len() as u32).to_le_bytes().to_vec();
    for path in tables {
        let table = MerlFile::read(path).unwrap();
        let t = table.table();
        let mut records = Vec::new();
        for b in 0..shape.bins() {
            if !model.is_valid_bin(b) {
                continue;
            }
            let bin = shape.bin_at(b);
            let Some((wi, wo)) = bin_pair(shape, bin) else {
                continue;
            };
            let value = t.bin_value(BinIndex { ..bin });
            // (ωo, ωi, rgb): the order `gpb_material_eval` takes them.
            records.extend(
                wo.iter()
                    .chain(&wi)
                    .copied()
                    .chain(value.iter().map(|v| *v as f32)),
            );
        }
        let valid = (0..shape.bins()).filter(|&b| model.is_valid_bin(b)).count();
        eprintln!(
            "{}: comparing {} of the model's {valid} bins",
            path.display(),
            records.len() / 9
        );
        assert!(
            records.len() / 9 >= valid * 99 / 100,
            "fewer than 99 % of the bins are usable"
        );
        file.extend(((records.len() / 9) as u32).to_le_bytes());
        for v in records {
            file.extend(v.to_le_bytes());
        }
    }
    std::fs::write(out, file).unwrap();
}

#[test]
fn c_program_exercises_every_entry_point() {
    let lib_dir = build_library();
    let dir = scratch("c-api");
    let (model, tables) = small_model(&dir, 6, 2);
    let good = std::fs::read(&model).unwrap();
    let truncated = dir.join("truncated.gpb");
    std::fs::write(&truncated, &good[..good.len() - 100]).unwrap();
    let wrong_version = dir.join("version.gpb");
    let mut v = good.clone();
    v[8..12].copy_from_slice(&(gp_core::host::format::FORMAT_VERSION + 1).to_le_bytes());
    std::fs::write(&wrong_version, v).unwrap();
    let vectors = dir.join("vectors.bin");
    write_vectors(&model, &tables, &vectors);
    let exe = dir.join("api_test");
    compile(
        "cc",
        &["-std=c11", "-O1", "-g", "-pedantic"],
        &[root().join("gp-ffi/tests/c/api_test.c")],
        &lib_dir,
        &exe,
    );
    let args = [
        model,
        truncated,
        wrong_version,
        vectors.clone(),
        dir.join("baked.binary"),
    ];
    let output = std::process::Command::new(&exe)
        .args(&args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    eprintln!("{stdout}{}", String::from_utf8_lossy(&output.stderr));
    assert!(output.status.success(), "C API test failed");
    assert!(stdout.contains(" passed, 0 failed"), "{stdout}");
    // The baked file reads back as a MERL table.
    assert!(MerlFile::read(&dir.join("baked.binary")).is_ok());
    // "quick": fewer pairs and sampling tables under memcheck (each is 262,144 lookups).
    let mut quick: Vec<PathBuf> = args.to_vec();
    quick.push("quick".into());
    memcheck_if_available(&exe, &quick);
    // Every data space reproduces every training table through the C API, within 1e-6
    // relative (the C program's tolerance).
    for space in [
        DataSpace::Log {
            fraction: 0.01,
            scope: ScaleScope::Value,
        },
        DataSpace::Log {
            fraction: 1.0,
            scope: ScaleScope::Bin,
        },
        DataSpace::Softplus {
            fraction: 0.1,
            scope: ScaleScope::Value,
        },
        DataSpace::Softplus {
            fraction: 1.0,
            scope: ScaleScope::Bin,
        },
        DataSpace::Power { exponent: 0.25 },
    ] {
        let spaced = dir.join("spaced.gpb");
        let opts = FitOptions {
            dim: 2,
            max_evals: 300,
            space,
            ..FitOptions::paper()
        };
        fit_to_file(&[dir.join("db")], &spaced, &opts, &Progress::hidden()).unwrap();
        write_vectors(&spaced, &tables, &vectors);
        let mut args = args.clone();
        args[0] = spaced;
        let output = std::process::Command::new(&exe)
            .args(&args)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert!(
            output.status.success() && stdout.contains(" passed, 0 failed"),
            "{space:?}: {stdout}{}",
            String::from_utf8_lossy(&output.stderr)
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
