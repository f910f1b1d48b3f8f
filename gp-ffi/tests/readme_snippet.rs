//! The README's C quick start, as written: compiled into a program (inside `main`, after the
//! includes it needs) with every warning an error, and run on a small model, under valgrind
//! where it is installed (under `CI=true` it must be).

mod common;

use common::{
    build_library, compile, root, run_under_valgrind, scratch, small_model, valgrind_available,
};

/// The first ```c block of README.md.
fn readme_c_block() -> String {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let start = readme.find("```c\n").expect("README has a ```c block") + "```c\n".len();
    let len = readme[start..].find("```").expect("the ```c block ends");
    readme[start..start + len].to_string()
}

#[test]
fn the_readme_c_quick_start_compiles_and_runs() {
    let dir = scratch("readme");
    let (model, _) = small_model(&dir, 6, 2);
    let merl = dir.join("halfway.binary");
    // The snippet's own file names, pointed at this test's folder.
    let block = readme_c_block()
        .replace(
            "\"model.gpb\"",
            &format!("{:?}", model.display().to_string()),
        )
        .replace(
            "\"halfway.binary\"",
            &format!("{:?}", merl.display().to_string()),
        );
    let source = dir.join("quick_start.c");
    let program = format!(
        "#include <stdio.h>\n#include \"gpbrdf.h\"\nint main(void) {{\n{block}return 0;\n}}\n"
    );
    std::fs::write(&source, program).unwrap();
    let lib = build_library();
    let exe = dir.join("quick_start");
    compile("cc", &["-std=c11"], &[source], &lib, &exe);

    let out = if valgrind_available() {
        run_under_valgrind(&exe, &[])
    } else {
        std::process::Command::new(&exe).output().unwrap()
    };
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the quick start failed: {stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.starts_with("f "), "{stdout}");
    let shape = gp_train::brdf::tabulate::parse_resolution("10x10x20").unwrap();
    let written = std::fs::metadata(&merl).unwrap().len();
    assert_eq!(written, gp_core::merl::file_size(shape));
}
