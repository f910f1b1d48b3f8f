//! The `gp-train` binary as a user runs it: outputs, exit codes, and error messages.

mod common;

use std::path::PathBuf;
use std::process::Output;

use gp_core::{TableShape, MERL_SCALES};
use gp_train::io::merl::MerlFile;

use common::{gp_train, tempdir};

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
        text.contains("bit-identical")
            && text.contains("Trilinear lookup")
            && text.contains("halfway"),
        "{text}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fit_inspect_eval_and_bake_through_the_binary() {
    let dir = tempdir("model");
    let db = dir.join("db");
    let d = db.to_str().unwrap();
    assert!(gp_train(&[
        "--quiet",
        "synth",
        "--out",
        d,
        "--count",
        "5",
        "--resolution",
        "8x8x16"
    ])
    .status
    .success());
    let model = dir.join("m.gpb");
    let m = model.to_str().unwrap();
    let out = gp_train(&[
        "--quiet",
        "fit",
        d,
        "--out",
        m,
        "--dim",
        "2",
        "--max-evals",
        "300",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&gp_train(&["inspect", m, "--json", "--verify"]).stdout).unwrap();
    for key in [
        "format_version",
        "latent_dim",
        "nugget",
        "log_likelihood",
        "table",
        "materials",
        "space",
    ] {
        assert!(json.get(key).is_some(), "inspect --json lacks {key}");
    }
    // The default construction is recorded: the softplus space, cosine placement.
    assert!(
        json["space"].as_str().unwrap().starts_with("Softplus"),
        "{}",
        json["space"]
    );
    assert_eq!(json["placement_weight"], "Cosine");
    assert_eq!(json["table"]["theta_h"], 8);
    let first = &json["materials"][0];
    let latent: Vec<String> = first["latent"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.to_string())
        .collect();
    let latent = latent.join(",");
    let name = first["name"].as_str().unwrap();
    let table = db.join(format!("{name}.binary"));
    let (wi, wo) = ("0.3,0.1,0.9", "-0.2,0.05,0.95");
    let parse = |o: Output| -> Vec<f64> {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout)
            .unwrap()
            .split_whitespace()
            .map(|s| s.parse().unwrap())
            .collect()
    };
    let via_model = parse(gp_train(&[
        "eval",
        m,
        &format!("--latent={latent}"),
        "--wi",
        wi,
        "--wo",
        wo,
    ]));
    let via_file = parse(gp_train(&[
        "eval",
        "--merl",
        table.to_str().unwrap(),
        "--wi",
        wi,
        "--wo",
        wo,
    ]));
    for c in 0..3 {
        assert!(
            (via_model[c] - via_file[c]).abs() <= 1e-6 * via_file[c].abs(),
            "{via_model:?} vs {via_file:?}"
        );
    }
    let baked = dir.join("baked.binary");
    let out = gp_train(&[
        "bake",
        m,
        &format!("--latent={latent}"),
        "--out",
        baked.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (a, b) = (
        MerlFile::read(&baked).unwrap(),
        MerlFile::read(&table).unwrap(),
    );
    for (x, y) in a.values.iter().zip(&b.values) {
        assert!(
            (x - y).abs() <= 1e-6 * y.abs() + 1e-30 || (*x < 0.0 && *y < 0.0),
            "{x} vs {y}"
        );
    }
    for (args, png) in [
        (
            vec!["render", "--model", m, "--latent", &latent],
            dir.join("model.png"),
        ),
        (
            vec!["render", "--merl", table.to_str().unwrap()],
            dir.join("merl.png"),
        ),
    ] {
        let mut args: Vec<&str> = args;
        args.extend(["--size", "40", "--out", png.to_str().unwrap()]);
        let out = gp_train(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(
            u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
            40,
            "width"
        );
    }
    let out = gp_train(&["eval", m, "--latent", "0", "--wi", wi, "--wo", wo]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("latent dimension is 2"));
    let out = gp_train(&[
        "inspect",
        dir.join("db").join("materials.json").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad magic"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `fit`'s error paths: each exits with code 1 and a message that names what is wrong.
#[test]
fn fit_errors_exit_1_and_say_what_is_wrong() {
    let dir = tempdir("fit-errors");
    let synth = |name: &str, count: &str, resolution: &str| {
        let folder = dir.join(name);
        let args = [
            "synth",
            "--out",
            folder.to_str().unwrap(),
            "--count",
            count,
            "--resolution",
            resolution,
        ];
        let status = gp_train(&args);
        assert!(
            status.status.success(),
            "{}",
            String::from_utf8_lossy(&status.stderr)
        );
        folder
    };
    let (db, other) = (synth("db", "3", "4x4x8"), synth("other", "2", "4x4x4"));
    let file = |dir: &PathBuf, k: usize| {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "binary"))
            .collect();
        files.sort();
        files[k].to_str().unwrap().to_string()
    };
    let (a, b, c) = (file(&db, 0), file(&db, 1), file(&db, 2));
    let small = file(&other, 0);
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    // Two tables of the same shape with no bin valid in both.
    let holes = dir.join("holes");
    std::fs::create_dir_all(&holes).unwrap();
    let shape = TableShape::new(4, 4, 8, 3).unwrap();
    let bins = shape.bins();
    for k in 0..2 {
        let values: Vec<f64> = (0..3 * bins)
            .map(|v| if (v % bins) % 2 == k { -1.0 } else { 0.01 })
            .collect();
        MerlFile::new(shape, values)
            .unwrap()
            .write(&holes.join(format!("h{k}.binary")))
            .unwrap();
    }
    let out = dir.join("m.gpb");
    let out = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![&a, &b, &c, "--dim", "0"], "--dim 0 is not in 1..=16"),
        (vec![&a, &b, &c, "--dim", "17"], "--dim 17 is not in 1..=16"),
        (vec![&a, &b, &c, "--nugget=-1"], "nugget"),
        (vec![&a, &b, &c, "--nugget", "NaN"], "nugget"),
        (vec![&a, &b, &c, "--nugget", "0"], "nugget"),
        (vec![&a, &b, &c, "--max-evals", "0"], "max-evals"),
        (vec![&a, &small], "table is 4x4x4 but"),
        (vec![&a], "at least 2"),
        (vec![empty.to_str().unwrap()], "holds no .binary files"),
        (
            vec![holes.to_str().unwrap()],
            "no bin is measured in every input",
        ),
        (vec![&a, &b, "--out", db.to_str().unwrap()], "db"),
        (vec![&a, "/nonexistent/x.binary"], "/nonexistent/x.binary"),
    ];
    for (args, needle) in cases {
        let mut full = vec!["fit"];
        full.extend(args.iter().copied());
        if !args.contains(&"--out") {
            full.extend(["--out", out]);
        }
        let result = gp_train(&full);
        let err = String::from_utf8_lossy(&result.stderr);
        eprintln!("{args:?}: {err}");
        assert_eq!(result.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err} (wanted {needle:?})");
        assert!(
            !std::path::Path::new(out).exists(),
            "{args:?} wrote a model"
        );
    }
    // A folder where a file is expected: a MERL table to evaluate, a model to inspect.
    let folder = db.to_str().unwrap();
    for args in [
        vec!["eval", "--merl", folder, "--wi", "0,0,1", "--wo", "0,0,1"],
        vec!["inspect", folder],
    ] {
        let result = gp_train(&args);
        let err = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains(&format!("{folder}: Is a directory")),
            "{args:?}: {err}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
