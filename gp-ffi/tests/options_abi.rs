//! `GpbMaterialOptions` grows without breaking callers: a C program (tests/c/old_options.c)
//! compiled against a header whose struct lacks its last field (`bake`) runs against this
//! library, natively and under valgrind memcheck, which would report any read past its shorter
//! struct. tests/c/api_test.c checks the other sizes (zero, too small, larger).

mod common;

use common::*;
use gpbrdf::material::GpbMaterialOptions;

/// include/gpbrdf.h as it would read without the struct's last field.
fn shorter_header() -> String {
    let header = std::fs::read_to_string(root().join("include/gpbrdf.h")).unwrap();
    let field = "  // GPB_BAKE_NONE, GPB_BAKE_FULL or GPB_BAKE_LAZY. A baked table always clamps at 0.\n  uint32_t bake;\n} GpbMaterialOptions;";
    assert!(
        header.contains(field),
        "the header's last options field is not `bake`: update this test"
    );
    header.replace(field, "} GpbMaterialOptions;")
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
    if valgrind_available() {
        let out = run_under_valgrind(&exe, &[model]);
        assert!(
            out.status.success(),
            "under valgrind: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    } else {
        eprintln!("SKIPPED: valgrind not installed; memcheck not run");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
