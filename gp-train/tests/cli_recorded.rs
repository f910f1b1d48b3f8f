//! The `gp-train` binary's outputs against the fingerprints recorded for them: the same
//! command line writes the same bytes.

mod common;

use std::path::PathBuf;

use common::{gp_train, tempdir};

/// FNV-1a, 64 bits: a fingerprint of a file's bytes.
fn fingerprint(path: &std::path::Path) -> String {
    let bytes = std::fs::read(path).unwrap();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// What `synth`, `fit` (every precision, layout, placement, data space and `--low-memory`),
/// `convert` (also to a basis model), `bake` and `gram` write, as fingerprints. The `.gpb` ones
/// were recorded again with each format version (the version field is in every file); the
/// baked tables, synth tables and Gram matrix, which read the same values, kept theirs. A change
/// to any byte of any output fails here; when a change is meant to alter the files, the
/// fingerprints are updated in the same commit and the commit says why.
#[test]
fn outputs_are_byte_identical_to_the_recorded_ones() {
    let dir = tempdir("identity");
    let db = dir.join("db");
    let d = db.to_str().unwrap();
    let run = |args: &[&str]| {
        let out = gp_train(args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&[
        "--quiet",
        "synth",
        "--out",
        d,
        "--count",
        "6",
        "--seed",
        "3",
        "--resolution",
        "8x8x16",
    ]);
    let p = |name: &str| dir.join(name).to_str().unwrap().to_string();
    // The paper's construction unless `extra` says otherwise; `d.gpb` takes every default.
    let fit = |out: &str, extra: &[&str]| {
        let mut args = vec![
            "--quiet",
            "fit",
            d,
            "--out",
            out,
            "--dim",
            "2",
            "--max-evals",
            "300",
        ];
        for (flag, value) in [
            ("--space", "linear"),
            ("--placement-weight", "none"),
            ("--space-fraction", "0.1"),
        ] {
            if !extra.contains(&flag) {
                args.extend([flag, value]);
            }
        }
        args.extend_from_slice(extra);
        run(&args);
    };
    run(&[
        "--quiet",
        "fit",
        d,
        "--out",
        &p("d.gpb"),
        "--max-evals",
        "300",
    ]);
    fit(&p("a.gpb"), &[]);
    fit(&p("a-low.gpb"), &["--low-memory"]);
    fit(
        &p("b.gpb"),
        &[
            "--precision",
            "f16",
            "--layout",
            "row-major",
            "--placement-weight",
            "cosine",
        ],
    );
    fit(
        &p("c.gpb"),
        &[
            "--layout",
            "row-major",
            "--low-memory",
            "--placement-weight",
            "log",
            "--optimizer",
            "hooke-jeeves",
        ],
    );
    fit(&p("s.gpb"), &["--space", "softplus"]);
    fit(
        &p("s-low.gpb"),
        &[
            "--space",
            "softplus",
            "--low-memory",
            "--layout",
            "row-major",
        ],
    );
    fit(
        &p("s-bin.gpb"),
        &[
            "--space",
            "softplus",
            "--space-scope",
            "bin",
            "--space-fraction",
            "0.5",
        ],
    );
    fit(&p("p.gpb"), &["--space", "power", "--precision", "f16"]);
    run(&[
        "convert",
        &p("s-low.gpb"),
        "--out",
        &p("s-low-bin.gpb"),
        "--precision",
        "f32",
    ]);
    run(&[
        "bake",
        &p("s.gpb"),
        "--latent=0.1,-0.2",
        "--out",
        &p("baked-softplus.binary"),
    ]);
    run(&[
        "convert",
        &p("a.gpb"),
        "--out",
        &p("a-f16-row.gpb"),
        "--precision",
        "f16",
        "--layout",
        "row-major",
    ]);
    run(&[
        "convert",
        &p("b.gpb"),
        "--out",
        &p("b-f32-bin.gpb"),
        "--precision",
        "f32",
    ]);
    run(&[
        "bake",
        &p("a.gpb"),
        "--latent=0.1,-0.2",
        "--out",
        &p("baked.binary"),
    ]);
    run(&[
        "bake",
        &p("b.gpb"),
        "--latent=0.3,0.05",
        "--capacity",
        "3",
        "--out",
        &p("baked-f16.binary"),
    ]);
    run(&[
        "convert",
        &p("s.gpb"),
        "--out",
        &p("s-basis.gpb"),
        "--basis",
        "3",
    ]);
    run(&["--quiet", "gram", d, "--out", &p("gram.npy")]);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&db)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "binary"))
        .collect();
    files.sort();
    files.extend(
        [
            "a.gpb",
            "a-low.gpb",
            "b.gpb",
            "c.gpb",
            "a-f16-row.gpb",
            "b-f32-bin.gpb",
            "baked.binary",
            "baked-f16.binary",
            "gram.npy",
            "d.gpb",
            "s.gpb",
            "s-low-bin.gpb",
            "s-bin.gpb",
            "p.gpb",
            "baked-softplus.binary",
            "s-basis.gpb",
        ]
        .map(|n| dir.join(n)),
    );
    let got: Vec<String> = files
        .iter()
        .map(|f| {
            format!(
                "{} {}",
                f.file_name().unwrap().to_string_lossy(),
                fingerprint(f)
            )
        })
        .collect();
    let want = RECORDED_FINGERPRINTS.trim().lines().map(str::trim);
    assert!(
        got.iter().map(String::as_str).eq(want),
        "outputs changed:\n{}",
        got.join("\n")
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Recorded by `outputs_are_byte_identical_to_the_recorded_ones`: see there for when.
const RECORDED_FINGERPRINTS: &str = "
synth-000-plastic-beckmann.binary 0a12f02f44ec7fa6
synth-001-metal-gold-ggx.binary fe9b36b02c538ffa
synth-002-matte-beckmann.binary b5df50d89e785349
synth-003-coated-gold-ggx.binary 6d21f882d4e8974e
synth-004-fabric-ggx.binary cec28be89d9548fe
synth-005-retro-beckmann.binary 48c1d48a876d47a1
a.gpb 94678a346bede4ae
a-low.gpb 94678a346bede4ae
b.gpb bbf6f57dec61b12e
c.gpb 6bc9e43097bbadec
a-f16-row.gpb 42d5bd4449e0df93
b-f32-bin.gpb 402f7541e0e3721b
baked.binary 6cc4facf9d5bdd67
baked-f16.binary b32086395df1a639
gram.npy 80ffb722f99bd3dd
d.gpb 466b867c9ade9d78
s.gpb 2d193e9f74dab836
s-low-bin.gpb 2d193e9f74dab836
s-bin.gpb 8e1d2c98294a6d3a
p.gpb a16cd114c61e229d
baked-softplus.binary 78d6e1c3fbb9a3d3
s-basis.gpb 3b0da9e29eced8f7
";
