//! The manifold commands through the binary: `project` (its report and JSON), `attach` (and each
//! bad `.npy` it must refuse by name), `fit --init` (deterministic, its start and its report)
//! and `render`'s image stack and attachment comparison.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use gp_train::io::npy::{encode_npy_f32, encode_npy_f64};

use common::{gp_train, ok, tempdir};

fn fails(args: &[&str]) -> String {
    let out = gp_train(args);
    assert_eq!(out.status.code(), Some(1), "{args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A database of 6 materials at 8x8x16 and its model (`m.gpb`, 2-d, the paper's construction).
fn model(dir: &Path) -> (PathBuf, PathBuf) {
    let db = dir.join("db");
    ok(&[
        "--quiet",
        "synth",
        "--out",
        s(&db),
        "--count",
        "6",
        "--seed",
        "3",
        "--resolution",
        "8x8x16",
    ]);
    let m = dir.join("m.gpb");
    ok(&[
        "--quiet",
        "fit",
        s(&db),
        "--out",
        s(&m),
        "--dim",
        "2",
        "--max-evals",
        "300",
        "--space",
        "linear",
        "--placement-weight",
        "none",
    ]);
    (db, m)
}

fn first_table(db: &Path) -> PathBuf {
    let mut files: Vec<PathBuf> = std::fs::read_dir(db)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "binary"))
        .collect();
    files.sort();
    files.remove(0)
}

#[test]
fn project_reports_and_writes_the_json_keys() {
    let dir = tempdir("project");
    let (db, m) = model(&dir);
    let table = first_table(&db);
    let json = dir.join("p.json");
    let text = ok(&["--quiet", "project", s(&m), s(&table), "--json", s(&json)]);
    assert!(
        text.contains("error") && text.contains("nearest") && text.contains("wrote"),
        "{text}"
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 1);
    let keys: Vec<&str> = list[0]
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    for key in [
        "input",
        "latent",
        "error",
        "data_space_latent",
        "data_space_error",
        "nearest_material",
        "nearest_error",
        "neighbours",
        "outside_valid",
        "unmeasured",
    ] {
        assert!(keys.contains(&key), "{key} missing from {keys:?}");
    }
    assert_eq!(list[0]["neighbours"].as_array().unwrap().len(), 3);
    assert_eq!(list[0]["input"], s(&table));
    // A file that is not a MERL table is named.
    let bad = dir.join("bad.binary");
    std::fs::write(&bad, b"not a table").unwrap();
    let err = fails(&["--quiet", "project", s(&m), s(&bad)]);
    assert!(err.contains(s(&bad)), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn attach_refuses_bad_npy_files_by_name() {
    let dir = tempdir("attach");
    let (_, m) = model(&dir);
    let out = dir.join("out.gpb");
    let npy = |name: &str, shape: &[usize], data: &[f64]| -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, encode_npy_f64(shape, data)).unwrap();
        p
    };
    let attach = |name: &str, values: &Path, to: &Path| -> Vec<String> {
        [
            "--quiet",
            "attach",
            s(&m),
            "--name",
            name,
            "--values",
            s(values),
            "--out",
            s(to),
        ]
        .map(String::from)
        .to_vec()
    };
    let run = |args: Vec<String>| fails(&args.iter().map(String::as_str).collect::<Vec<_>>());
    // Wrong N.
    let five = npy("five.npy", &[5, 2], &[1.0; 10]);
    let err = run(attach("x", &five, &out));
    assert!(
        err.contains(s(&five)) && err.contains("5 rows") && err.contains("6 materials"),
        "{err}"
    );
    // A NaN, with its place.
    let mut data = vec![0.5; 12];
    data[7] = f64::NAN;
    let nan = npy("nan.npy", &[6, 2], &data);
    let err = run(attach("x", &nan, &out));
    assert!(
        err.contains(s(&nan)) && err.contains("row 3, column 1"),
        "{err}"
    );
    // A duplicate name: fit's own albedo, then one added twice.
    let good = npy("good.npy", &[6, 2], &[0.25; 12]);
    let err = run(attach("albedo", &good, &out));
    assert!(
        err.contains("albedo") && err.contains("unique") && err.contains(s(&good)),
        "{err}"
    );
    let f32_file = dir.join("good32.npy");
    std::fs::write(&f32_file, encode_npy_f32(&[6, 2], &[0.25; 12])).unwrap();
    ok(&attach("coefficients", &f32_file, &out)
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>());
    let again = [
        "--quiet",
        "attach",
        s(&out),
        "--name",
        "coefficients",
        "--values",
        s(&good),
        "--out",
        s(&out),
    ];
    let err = fails(&again);
    assert!(
        err.contains("coefficients") && err.contains("unique"),
        "{err}"
    );
    // A model that cannot be written: the output's folder does not exist.
    let nowhere = dir.join("missing-folder").join("m.gpb");
    let err = run(attach("y", &good, &nowhere));
    assert!(err.contains(s(&nowhere)), "{err}");
    assert!(!nowhere.exists());
    // What was attached is listed.
    let text = ok(&["inspect", s(&out)]);
    assert!(
        text.contains("coefficients") && text.contains("2 values per material"),
        "{text}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn fit_init_is_deterministic_and_reports_the_move() {
    let dir = tempdir("fit-init");
    let (db, m) = model(&dir);
    let new = dir.join("new");
    ok(&[
        "--quiet",
        "synth",
        "--out",
        s(&new),
        "--count",
        "9",
        "--seed",
        "11",
        "--resolution",
        "8x8x16",
    ]);
    // Keep only names the old database does not have.
    for e in std::fs::read_dir(&new).unwrap() {
        let p = e.unwrap().path();
        if db.join(p.file_name().unwrap()).exists() || p.extension().is_none_or(|x| x != "binary") {
            std::fs::remove_file(p).unwrap();
        }
    }
    let fit = |out: &Path, threads: &str| {
        let out_s = s(out).to_string();
        let o = Command::new(env!("CARGO_BIN_EXE_gp-train"))
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "--quiet",
                "fit",
                s(&db),
                s(&new),
                "--init",
                s(&m),
                "--out",
                &out_s,
                "--dim",
                "2",
                "--max-evals",
                "300",
                "--space",
                "linear",
                "--placement-weight",
                "none",
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let (a, b) = (dir.join("a.gpb"), dir.join("b.gpb"));
    let text = fit(&a, "1");
    fit(&b, "2");
    assert_eq!(
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        "1 and 2 threads differ"
    );
    assert!(
        text.contains("warm start: 6 materials at their old points"),
        "{text}"
    );
    assert!(text.contains("moved"), "{text}");
    // The start itself, kept as it is (`--optimizer none`): the model's materials at their old
    // points, to the bit, and each new one where `project` puts it (the fit's cosine-weighted
    // placement data in the linear space is the norm `project` measures in).
    let kept = dir.join("kept.gpb");
    ok(&[
        "--quiet",
        "fit",
        s(&db),
        s(&new),
        "--init",
        s(&m),
        "--out",
        s(&kept),
        "--dim",
        "2",
        "--optimizer",
        "none",
        "--space",
        "linear",
        "--placement-weight",
        "cosine",
    ]);
    let latent_of = |model: &Path| -> std::collections::BTreeMap<String, Vec<f64>> {
        let v: serde_json::Value =
            serde_json::from_str(&ok(&["inspect", s(model), "--json"])).unwrap();
        v["materials"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| {
                let x = m["latent"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c.as_f64().unwrap())
                    .collect();
                (m["name"].as_str().unwrap().to_string(), x)
            })
            .collect()
    };
    let (old, start) = (latent_of(&m), latent_of(&kept));
    for (name, x) in &old {
        assert_eq!(&start[name], x, "{name} did not start at its old point");
    }
    let json = dir.join("projected.json");
    ok(&["--quiet", "project", s(&m), s(&new), "--json", s(&json)]);
    let projected: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let projected = projected.as_array().unwrap();
    assert!(!projected.is_empty());
    for p in projected {
        let name = Path::new(p["input"].as_str().unwrap())
            .file_stem()
            .unwrap()
            .to_str()
            .unwrap();
        let want: Vec<f64> = p["latent"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_f64().unwrap())
            .collect();
        for (a, b) in start[name].iter().zip(&want) {
            assert!(
                (a - b).abs() <= 1e-3,
                "{name}: started at {:?}, projected to {want:?}",
                start[name]
            );
        }
    }
    // Two inputs of one name cannot be matched to the model's materials.
    let twin = dir.join("twin");
    std::fs::create_dir_all(&twin).unwrap();
    let table = first_table(&db);
    std::fs::copy(&table, twin.join(table.file_name().unwrap())).unwrap();
    let err = fails(&[
        "--quiet",
        "fit",
        s(&db),
        s(&twin),
        "--init",
        s(&m),
        "--out",
        s(&dir.join("t.gpb")),
        "--dim",
        "2",
    ]);
    assert!(err.contains("two inputs are called"), "{err}");
    // A latent dimension other than the model's is refused.
    let err = fails(&[
        "--quiet",
        "fit",
        s(&db),
        "--init",
        s(&m),
        "--out",
        s(&dir.join("c.gpb")),
        "--dim",
        "3",
    ]);
    assert!(
        err.contains("--init") && err.contains("--dim is 3"),
        "{err}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn render_stacks_training_images_and_compares_an_attachment() {
    let dir = tempdir("render-stack");
    let (_, m) = model(&dir);
    let stack = dir.join("stack.npy");
    let text = ok(&[
        "render",
        "--model",
        s(&m),
        "--all-materials",
        "--npy",
        s(&stack),
        "--size",
        "16",
        "--no-clamp",
    ]);
    assert!(text.contains("6 training materials"), "{text}");
    let with = dir.join("with.gpb");
    ok(&[
        "--quiet",
        "attach",
        s(&m),
        "--name",
        "sphere",
        "--values",
        s(&stack),
        "--out",
        s(&with),
    ]);
    let png = dir.join("pair.png");
    let text = ok(&[
        "render",
        "--model",
        s(&with),
        "--latent",
        "0.1,-0.2",
        "--compare-attachment",
        "sphere",
        "--size",
        "16",
        "--no-clamp",
        "--out",
        s(&png),
    ]);
    let rmse: f64 = text
        .split("relative RMSE ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(rmse <= 1e-4, "{text}");
    assert!(png.is_file());
    // An attachment of the wrong size for the image is refused.
    let err = fails(&[
        "render",
        "--model",
        s(&with),
        "--latent",
        "0,0",
        "--compare-attachment",
        "albedo",
        "--size",
        "16",
        "--out",
        s(&png),
    ]);
    assert!(err.contains("albedo") && err.contains("16x16"), "{err}");
    std::fs::remove_dir_all(dir).unwrap();
}
