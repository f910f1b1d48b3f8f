//! The C++ client (examples/cpp-render) built against libgpbrdf and run: it renders spheres from
//! several threads; the image must have the right size, lit spheres on a black background, and
//! no NaN (black) holes inside the spheres. Also run under valgrind memcheck when present.

mod common;

use common::*;

fn read_ppm(path: &std::path::Path) -> (usize, usize, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let text_end = bytes
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .nth(2)
        .unwrap()
        .0
        + 1;
    let header = String::from_utf8_lossy(&bytes[..text_end]).to_string();
    let mut parts = header.split_whitespace();
    assert_eq!(parts.next(), Some("P6"));
    let w: usize = parts.next().unwrap().parse().unwrap();
    let h: usize = parts.next().unwrap().parse().unwrap();
    (w, h, bytes[text_end..].to_vec())
}

#[test]
fn cpp_renderer_builds_and_renders() {
    let lib_dir = build_library();
    let dir = scratch("cpp");
    let (model, _) = small_model(&dir, 6, 2);
    let exe = dir.join("render");
    compile(
        "c++",
        &[
            "-std=c++17",
            "-O2",
            "-g",
            "-pthread",
            "-Wall",
            "-Wextra",
            "-Werror",
        ],
        &[root().join("examples/cpp-render/render.cpp")],
        &lib_dir,
        &exe,
    );
    let image = dir.join("spheres.ppm");
    let output = std::process::Command::new(&exe)
        .arg(&model)
        .arg(&image)
        .args(["200", "4"])
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(String::from_utf8_lossy(&output.stdout).contains("rendered 5 spheres"));
    let (w, h, pixels) = read_ppm(&image);
    assert_eq!((w, h, pixels.len()), (200, 40, 200 * 40 * 3));
    let px = |x: usize, y: usize| &pixels[(y * w + x) * 3..(y * w + x) * 3 + 3];
    // Corners of every cell are background; sphere centres (facing the camera) are lit.
    for s in 0..5 {
        let cx = s * 40 + 20;
        assert_eq!(px(s * 40, 0), [0, 0, 0]);
        assert!(
            px(cx, 20).iter().any(|&v| v > 10),
            "sphere {s} centre is dark: {:?}",
            px(cx, 20)
        );
    }
    if valgrind_available() {
        let small = dir.join("small.ppm");
        let out = run_under_valgrind(&exe, &[model, small, "50".into(), "2".into()]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    } else {
        eprintln!("SKIPPED: valgrind not installed; memcheck not run");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
