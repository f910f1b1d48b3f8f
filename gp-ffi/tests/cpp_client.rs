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
        &["-std=c++17", "-O2", "-g"],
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
    // No holes: a NaN or an infinite weight would leave a black pixel among lit ones. Inside
    // each disc (0.8 of the sphere's radius of 0.45 cell), no black pixel has four lit
    // neighbours.
    let lit = |x: usize, y: usize| px(x, y).iter().any(|&v| v > 0);
    let (mut inside, mut holes) = (0, 0);
    for s in 0..5 {
        let (cx, cy) = (s as f64 * 40.0 + 20.0, 20.0);
        for y in 1..h - 1 {
            for x in s * 40 + 1..s * 40 + 39 {
                let (u, v) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                if (u * u + v * v).sqrt() > 0.8 * 0.45 * 40.0 {
                    continue;
                }
                inside += 1;
                let neighbours = [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)];
                if !lit(x, y) && neighbours.iter().all(|&(a, b)| lit(a, b)) {
                    holes += 1;
                }
            }
        }
    }
    assert!(inside > 5 * 600, "{inside} pixels inside the discs");
    assert_eq!(holes, 0, "{holes} isolated black pixels inside the spheres");
    // The sky at equal samples: importance sampling is closer to a 256-sample reference than
    // cosine sampling (8-bit tone-mapped pixels, so a coarse but independent check).
    let run = |name: &str, spp: &str, mode: &str| {
        let path = dir.join(name);
        let out = std::process::Command::new(&exe)
            .arg(&model)
            .arg(&path)
            .args(["100", "2", spp, mode])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        read_ppm(&path).2
    };
    let reference = run("reference.ppm", "256", "importance");
    let rmse = |img: &[u8]| {
        let s: f64 = img
            .iter()
            .zip(&reference)
            .map(|(a, b)| (*a as f64 - *b as f64).powi(2))
            .sum();
        (s / img.len() as f64).sqrt()
    };
    let (importance, cosine) = (
        rmse(&run("importance.ppm", "16", "importance")),
        rmse(&run("cosine.ppm", "16", "cosine")),
    );
    eprintln!("16 spp against 256: importance RMSE {importance:.3}, cosine {cosine:.3}");
    assert!(
        importance < cosine,
        "importance {importance} vs cosine {cosine}"
    );
    // No sky samples: each material's first sample builds a 262,144-lookup table, which
    // memcheck makes minutes long (the C test samples under memcheck).
    let small = dir.join("small.ppm");
    memcheck_if_available(&exe, &[model, small, "50".into(), "2".into(), "0".into()]);
    std::fs::remove_dir_all(&dir).unwrap();
}
