//! Where the examples write their output: Cargo's target directory.

use std::path::PathBuf;

/// Cargo's target directory, for a program Cargo built as an example: the folder above
/// `<target>/<profile>/examples/`, where the running binary lies, so that `CARGO_TARGET_DIR`
/// and `build.target-dir` are honoured however they were set; else `$CARGO_TARGET_DIR`; else
/// `target/` of this package's source tree. The examples write into a folder of it
/// (`thesis/`, `replay/`, `custom_scenario/`).
pub fn example_target_dir() -> PathBuf {
    let from_exe = std::env::current_exe().ok().and_then(|exe| {
        let examples = exe.parent()?;
        (examples.file_name()? == "examples")
            .then(|| examples.parent()?.parent().map(PathBuf::from))
            .flatten()
    });
    from_exe
        .or_else(|| std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"))
}
