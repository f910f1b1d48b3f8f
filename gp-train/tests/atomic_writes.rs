//! Atomic writes under failure: a writer that fails and a `fit` killed with SIGKILL while it
//! writes leave the old model byte-identical, and no temporary survives the next write.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn temporaries(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().ends_with(".tmp"))
        })
        .collect()
}

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gpbrdf-atomic-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_failing_writer_leaves_the_target_and_nothing_else() {
    let dir = scratch("failing");
    let target = dir.join("m.gpb");
    std::fs::write(&target, b"old contents").unwrap();
    let err = gp_core::host::write_atomically(&target, |out| {
        use std::io::Write;
        out.write_all(&[7u8; 3 << 20])?;
        Err(std::io::Error::other("the writer gives up"))
    })
    .unwrap_err();
    assert_eq!(err.to_string(), "the writer gives up");
    assert_eq!(std::fs::read(&target).unwrap(), b"old contents");
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fit_killed_while_writing_keeps_the_old_model_and_its_litter_is_removed() {
    let dir = scratch("kill");
    let exe = env!("CARGO_BIN_EXE_gp-train");
    let db = dir.join("db");
    let ok = Command::new(exe)
        .args([
            "--quiet",
            "synth",
            "--count",
            "16",
            "--resolution",
            "half",
            "--out",
        ])
        .arg(&db)
        .status()
        .unwrap();
    assert!(ok.success());
    let target = dir.join("m.gpb");
    let fit = |evals: &str| {
        let mut c = Command::new(exe);
        c.args(["--quiet", "fit"])
            .arg(&db)
            .arg("--out")
            .arg(&target)
            .args(["--dim", "2", "--max-evals", evals]);
        c
    };
    assert!(fit("50").status().unwrap().success());
    let old = std::fs::read(&target).unwrap();
    // Runs that would write a different model (more evaluations), each killed once its
    // temporary exists: at once, or a little later into the write. Watching for the temporary
    // (rather than killing at a guessed time) lands the kill in the write however loaded the
    // machine is.
    let mut left = 0;
    for k in 0..12 {
        let mut child = fit("60").spawn().unwrap();
        // This run's temporary (`.m.gpb.<pid>.<n>.tmp`), not one an earlier kill left.
        let own = format!(".m.gpb.{}.", child.id());
        let own_temporary = || {
            temporaries(&dir)
                .iter()
                .any(|p| p.file_name().unwrap().to_string_lossy().starts_with(&own))
        };
        let landed = loop {
            if own_temporary() {
                std::thread::sleep(Duration::from_millis([0, 3, 10][k % 3]));
                break true;
            }
            if child.try_wait().unwrap().is_some() {
                break false;
            }
            std::thread::sleep(Duration::from_micros(500));
        };
        // SIGKILL: no destructor, no cleanup.
        let _ = child.kill();
        if child.wait().unwrap().success() {
            // The run finished before the kill (a fast machine): its model is whole and new.
            // Put the old one back for the next run.
            assert!(
                temporaries(&dir).is_empty(),
                "a finished run left a temporary"
            );
            assert_ne!(
                std::fs::read(&target).unwrap(),
                old,
                "run {k} wrote nothing"
            );
            std::fs::write(&target, &old).unwrap();
            continue;
        }
        assert_eq!(
            std::fs::read(&target).unwrap(),
            old,
            "kill {k} changed the model"
        );
        if landed && own_temporary() {
            left += 1;
            if left >= 2 {
                break;
            }
        }
    }
    assert!(left > 0, "no kill landed during a write in 12 runs");
    // The next write of the same target removes what the killed processes left.
    assert!(fit("50").status().unwrap().success());
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    assert_eq!(
        std::fs::read(&target).unwrap(),
        old,
        "same inputs, same model"
    );
    std::thread::sleep(Duration::from_millis(1));
    std::fs::remove_dir_all(&dir).unwrap();
}
