//! Commands map their model and read only what they touch: `eval` of one pair and `inspect` on
//! a model of over 100 MB stay far below the model's size in peak resident memory, measured for
//! that one child process by `wait4`. A command that read the file whole would hold all of it.
//! A pipe, which cannot be mapped, is read whole.

#![allow(unsafe_code)]

mod common;

use std::path::Path;
use std::process::{Command, Stdio};

use common::{ok, tempdir};

/// Runs gp-train with `args` and returns its peak resident memory in bytes.
// The child is reaped by `wait4`, which clippy cannot see.
#[allow(clippy::zombie_processes)]
fn peak_resident_bytes(args: &[&str]) -> u64 {
    let child = Command::new(env!("CARGO_BIN_EXE_gp-train"))
        .arg("--quiet")
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value of that plain C struct.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our own child, not yet waited for (the `Child` is never waited on or
    // dropped with a wait, and std does not reap children itself); both pointers are to live
    // locals of the right types.
    let reaped = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(reaped, pid, "wait4: {}", std::io::Error::last_os_error());
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "gp-train {args:?} exited with {status}"
    );
    // Linux reports ru_maxrss in KiB.
    u64::try_from(usage.ru_maxrss).unwrap() * 1024
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn eval_and_inspect_read_only_what_they_touch() {
    let dir = tempdir("mapped");
    let db = dir.join("db");
    let model = dir.join("m.gpb");
    ok(&[
        "--quiet",
        "synth",
        "--out",
        path_str(&db),
        "--count",
        "6",
        "--resolution",
        "full",
    ]);
    ok(&[
        "--quiet",
        "fit",
        path_str(&db),
        "--out",
        path_str(&model),
        "--dim",
        "2",
        "--max-evals",
        "50",
    ]);
    let size = std::fs::metadata(&model).unwrap().len();
    assert!(size > 100 << 20, "the model is only {size} bytes");
    let m = path_str(&model);
    let eval = peak_resident_bytes(&[
        "eval",
        m,
        "--latent",
        "0.1,0.2",
        "--wi",
        "0,0.3,0.95",
        "--wo",
        "0.2,-0.1,0.97",
    ]);
    let inspect = peak_resident_bytes(&["inspect", m]);
    // With `--verify` the whole payload is read (its checksum), so the pages are touched: the
    // measurement sees a mapped file that is read.
    let verify = peak_resident_bytes(&["inspect", m, "--verify"]);
    println!("model {size} B; peak resident: eval {eval} B, inspect {inspect} B, inspect --verify {verify} B");
    assert!(eval < size / 4, "eval held {eval} of a {size}-byte model");
    assert!(
        inspect < size / 4,
        "inspect held {inspect} of a {size}-byte model"
    );
    assert!(
        verify > size / 2,
        "inspect --verify held only {verify} of {size}: is the measurement blind?"
    );

    // A file that cannot be mapped (a pipe) is read whole instead.
    let mut child = Command::new(env!("CARGO_BIN_EXE_gp-train"))
        .args(["--quiet", "inspect", "/dev/stdin"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let bytes = std::fs::read(&model).unwrap();
    let writer = std::thread::spawn(move || std::io::Write::write_all(&mut stdin, &bytes));
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("6 materials"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
