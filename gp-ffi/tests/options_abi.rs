//! `GpbMaterialOptions` grows without breaking callers: a C program (tests/c/old_options.c)
//! compiled against a header whose struct lacks its last members (`clamp_negative`, `use_rows`
//! and `reserved`, 32 bytes, no padding) runs against this
//! library, natively and under valgrind memcheck, which would report any read past its shorter
//! struct. tests/c/api_test.c checks the other sizes (zero, too small, larger).

mod common;

use common::*;
use gpbrdf::material::GpbMaterialOptions;

/// include/gpbrdf.h as it would read without the struct's last three members.
fn shorter_header() -> String {
    let header = std::fs::read_to_string(root().join("include/gpbrdf.h")).unwrap();
    let start = header
        .find("  // Clamp negative values to 0")
        .expect("the header's options have `clamp_negative` after `bake`: update this test");
    let end = header[start..]
        .find("} GpbMaterialOptions;")
        .map(|k| start + k)
        .unwrap();
    let dropped = &header[start..end];
    assert!(
        dropped.contains("bool clamp_negative;")
            && dropped.contains("bool use_rows;")
            && dropped.contains("uint8_t reserved[6];")
            && dropped.matches(';').count() == 3,
        "the options' last members are not clamp_negative, use_rows and reserved: update this test"
    );
    format!("{}{}", &header[..start], &header[end..])
}

#[test]
fn a_caller_compiled_against_a_shorter_struct_works() {
    let lib_dir = build_library();
    let dir = scratch("options-abi");
    let (model, _) = small_model(&dir, 4, 2);
    let old = dir.join("old");
    std::fs::create_dir_all(&old).unwrap();
    std::fs::write(old.join("gpbrdf.h"), shorter_header()).unwrap();
    let exe = dir.join("old_options");
    compile(
        "cc",
        &[
            "-std=c11",
            "-O1",
            "-g",
            "-pedantic",
            "-I",
            old.to_str().unwrap(),
        ],
        &[root().join("gp-ffi/tests/c/old_options.c")],
        &lib_dir,
        &exe,
    );
    let output = std::process::Command::new(&exe)
        .arg(&model)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    eprintln!("{stdout}{}", String::from_utf8_lossy(&output.stderr));
    assert!(output.status.success() && stdout.contains(" passed, 0 failed"));
    let size: usize = stdout
        .lines()
        .find_map(|l| l.strip_prefix("struct_size "))
        .and_then(|v| v.parse().ok())
        .expect("the program prints its struct_size");
    assert!(
        size < std::mem::size_of::<GpbMaterialOptions>(),
        "the old struct ({size} bytes) is not shorter than the library's"
    );
    memcheck_if_available(&exe, &[model]);
    std::fs::remove_dir_all(&dir).unwrap();
}
