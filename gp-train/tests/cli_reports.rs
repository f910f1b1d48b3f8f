//! The report and picture commands through the `gp-train` binary: what they print and write.

mod common;

use common::{gp_train, ok, tempdir};

/// The commands the other tests here do not run through the binary: `import-nbrdf`, `map`,
/// `path`, `bench`, `evaluate` and `perceptual`, each with what it prints, what it writes and its exit code,
/// and one bad argument each (exit code 1, the argument named).
#[test]
fn report_and_picture_commands_through_the_binary() {
    let dir = tempdir("reports");
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    let fails = |args: &[&str], names: &str| {
        let out = gp_train(args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(names), "{args:?}: {err}");
    };
    // Two NBRDF networks with small weights: y = exp(b3) - 1 nearly, a near-constant BRDF.
    let npy = dir.join("npy");
    std::fs::create_dir_all(&npy).unwrap();
    for (k, name) in ["a", "b"].iter().enumerate() {
        for (part, shape) in [
            ("fc1", &[6usize, 21][..]),
            ("b1", &[21]),
            ("fc2", &[21, 21]),
            ("b2", &[21]),
            ("fc3", &[21, 3]),
            ("b3", &[3]),
        ] {
            let n: usize = shape.iter().product();
            let data: Vec<f32> = (0..n)
                .map(|i| ((i * 7 + k * 3) % 11) as f32 * 1e-2)
                .collect();
            std::fs::write(
                npy.join(format!("{name}_{part}.npy")),
                gp_train::io::npy::encode_npy_f32(shape, &data),
            )
            .unwrap();
        }
    }
    let text = ok(&[
        "--quiet",
        "import-nbrdf",
        "--npy",
        &p("npy"),
        "--out",
        &p("nb"),
        "--resolution",
        "8x8x16",
    ]);
    assert!(
        text.starts_with("wrote 2 tabulated NBRDF networks (8x8x16)"),
        "{text}"
    );
    assert!(dir.join("nb").join("a.binary").is_file());
    fails(
        &["import-nbrdf", "--npy", &p("nowhere"), "--out", &p("nb2")],
        "nowhere",
    );

    let db = p("db");
    ok(&[
        "--quiet",
        "synth",
        "--out",
        &db,
        "--count",
        "5",
        "--resolution",
        "8x8x16",
    ]);
    ok(&[
        "--quiet",
        "fit",
        &db,
        "--out",
        &p("m.gpb"),
        "--max-evals",
        "200",
    ]);
    let text = ok(&[
        "map",
        &p("m.gpb"),
        "--out",
        &p("map.png"),
        "--grid",
        "3",
        "--cell",
        "16",
    ]);
    assert!(
        text.starts_with("drew the latent map (5 materials, 3x3 grid"),
        "{text}"
    );
    fails(
        &["map", &p("m.gpb"), "--out", &p("map.png"), "--grid", "0"],
        "--grid 0",
    );
    let names: Vec<String> = std::fs::read_dir(dir.join("db"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "binary"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    let text = ok(&[
        "path",
        &p("m.gpb"),
        "--from",
        &names[0],
        "--to",
        &names[1],
        "--steps",
        "3",
        "--size",
        "16",
        "--out",
        &p("path.png"),
    ]);
    assert!(
        text.contains("rendered 3 steps") && text.contains("between neighbours:"),
        "{text}"
    );
    fails(
        &[
            "path",
            &p("m.gpb"),
            "--from",
            "nope",
            "--to",
            &names[1],
            "--out",
            &p("x.png"),
        ],
        "no material \"nope\"",
    );
    for png in ["map.png", "path.png"] {
        assert_eq!(&std::fs::read(dir.join(png)).unwrap()[..4], b"\x89PNG");
    }
    let text = ok(&[
        "--quiet",
        "bench",
        &p("m.gpb"),
        "--pairs",
        "32",
        "--latents",
        "1",
        "--rounds",
        "1",
        "--json",
        &p("bench.json"),
    ]);
    assert!(
        text.contains("f16 baked trilinear") && text.contains("* on the Pareto front"),
        "{text}"
    );
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("bench.json")).unwrap()).unwrap();
    assert_eq!(json["materials"], 5);
    fails(&["bench", &p("m.gpb"), "--pairs", "0"], "--pairs 0");
    let text = ok(&[
        "--quiet",
        "evaluate",
        &db,
        "--dims",
        "1",
        "--max-evals",
        "50",
        "--loo-evals",
        "5",
        "--random-points",
        "2",
        "--json",
        &p("eval.json"),
    ]);
    assert!(text.starts_with("5 materials, table 8x8x16"), "{text}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("eval.json")).unwrap()).unwrap();
    assert_eq!(json["dims"][0]["dim"], 1);
    fails(&["evaluate", &db, "--dims", "0"], "--dims [0]");
    // perceptual: one row per model, the JSON and the chart; the samples whatever the threads.
    let perceptual = |threads: &str, json: &str| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_gp-train"))
            .env("RAYON_NUM_THREADS", threads)
            .args([
                "--quiet",
                "perceptual",
                &p("m.gpb"),
                "--pairs",
                "3",
                "--steps",
                "2",
            ])
            .args(["--json", &p(json), "--png", &p("perceptual.png")])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        assert_eq!(
            text.lines().filter(|l| l.starts_with(&p("m.gpb"))).count(),
            1,
            "{text}"
        );
        let json: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join(json)).unwrap()).unwrap();
        json[0]["report"]["samples"].clone()
    };
    let one = perceptual("1", "perceptual-1.json");
    assert_eq!(one.as_array().unwrap().len(), 3 * 3);
    assert_eq!(one, perceptual("2", "perceptual-2.json"));
    assert_eq!(
        &std::fs::read(dir.join("perceptual.png")).unwrap()[..4],
        b"\x89PNG"
    );
    fails(&["perceptual", &p("m.gpb"), "--pairs", "0"], "--pairs 0");
    fails(
        &[
            "perceptual",
            &p("m.gpb"),
            "--pairs",
            "4096",
            "--steps",
            "100",
        ],
        "more than 16384",
    );
    fails(&["perceptual", &p("missing.gpb")], "missing.gpb");
    std::fs::remove_dir_all(&dir).unwrap();
}
