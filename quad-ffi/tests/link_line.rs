//! The link line written in the README ("Linking") and in examples/c/Makefile is what rustc
//! says a static library needs (`--print native-static-libs`).
//!
//! quad-ffi and its dependencies are pure Rust (no `#[link]`, no native build scripts), so the
//! native libraries are the standard library's for the target: this test asks rustc for those
//! with a one-line static library (fast). .ci/ffi.sh asks for quad-ffi itself with
//! `cargo rustc -p quad-ffi --crate-type staticlib -- --print native-static-libs`.

use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// The `-l` flags of the first line of `text` that mentions `libquad_ffi.a`.
fn libs_of_link_line(text: &str) -> Vec<String> {
    let line = text
        .lines()
        .find(|l| l.contains("libquad_ffi.a") && l.contains(" -l"))
        .expect("a link line");
    line.split_whitespace()
        .filter(|w| w.starts_with("-l"))
        .map(str::to_owned)
        .collect()
}

/// What rustc prints after `native-static-libs:` for a static library on this host.
fn rustc_native_static_libs() -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("quad-ffi-link-line-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let src = dir.join("probe.rs");
    std::fs::write(
        &src,
        "#[unsafe(no_mangle)] pub extern \"C\" fn probe() {}\n",
    )
    .expect("write probe");
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".to_owned());
    let out = Command::new(rustc)
        .args([
            "--edition",
            "2024",
            "--crate-type",
            "staticlib",
            "--print",
            "native-static-libs",
            "-o",
        ])
        .arg(dir.join("libprobe.a"))
        .arg(&src)
        .output()
        .expect("run rustc");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    let line = stderr
        .lines()
        .find_map(|l| l.split("native-static-libs:").nth(1))
        .expect("rustc printed the libs");
    line.split_whitespace().map(str::to_owned).collect()
}

#[test]
fn readme_link_line_matches_rustc() {
    let readme = std::fs::read_to_string(root().join("quad-ffi/README.md")).expect("README");
    assert_eq!(libs_of_link_line(&readme), rustc_native_static_libs());
}

#[test]
fn makefile_link_line_matches_readme() {
    let readme = std::fs::read_to_string(root().join("quad-ffi/README.md")).expect("README");
    let makefile = std::fs::read_to_string(root().join("examples/c/Makefile")).expect("Makefile");
    let line = makefile
        .lines()
        .find(|l| l.starts_with("QUAD_LDLIBS"))
        .expect("QUAD_LDLIBS");
    let libs: Vec<String> = line
        .split_whitespace()
        .filter(|w| w.starts_with("-l"))
        .map(str::to_owned)
        .collect();
    assert_eq!(libs, libs_of_link_line(&readme));
}

#[test]
fn link_line_parser() {
    let t = "x\n    cc main.c target/release/libquad_ffi.a -lgcc_s -lm\n";
    assert_eq!(libs_of_link_line(t), ["-lgcc_s", "-lm"]);
}
