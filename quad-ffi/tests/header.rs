//! The committed C header `quad-ffi/include/quad.h` is exactly what the pinned cbindgen makes
//! from `quad-ffi/cbindgen.toml` (with the C89 fix-up of [`c89`]), and its version macros are
//! Cargo.toml's version. Runs from the unpacked package too (it needs only this crate's files).
//!
//! `QUAD_BLESS=1 cargo test -p quad-ffi --test header` rewrites the header; without it, any
//! difference fails (the drift check of CI).

#![allow(unsafe_code, reason = "the tests call the C ABI")]

use std::path::{Path, PathBuf};

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn header_path() -> PathBuf {
    crate_dir().join("include").join("quad.h")
}

/// cbindgen writes two things C89 rejects under `-Wpedantic`, and has no setting for either:
/// `//` comments after its `extern "C"` guards, and a comma after the last enumerator. Both
/// become C89: the comments `/* */`, the last comma dropped. Nothing else changes.
fn c89(header: &str) -> String {
    let mut out = String::with_capacity(header.len());
    let lines: Vec<&str> = header.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        let mut line = (*line).to_owned();
        if (line.starts_with('}') || line.starts_with("#endif"))
            && let Some(at) = line.find("//")
        {
            let comment = line[at + 2..].trim().to_owned();
            line = format!("{}/* {comment} */", &line[..at]);
        }
        let closes_enum = lines.get(i + 1).is_some_and(|next| next.starts_with("} "));
        if closes_enum && line.starts_with("    QUAD_") && line.ends_with(',') {
            line.pop();
        }
        out.push_str(&line);
        out.push('\n');
    }
    out
}

fn generate() -> String {
    let dir = crate_dir();
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    // Only src/ of this crate: parse_deps is off, so no `cargo metadata` run is needed.
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src").join("lib.rs"))
        .generate()
        .expect("cbindgen generates the header");
    let mut out = Vec::new();
    bindings.write(&mut out);
    c89(&String::from_utf8(out).expect("header is UTF-8"))
}

#[test]
fn committed_header_matches_generated() {
    let generated = generate();
    let path = header_path();
    if std::env::var_os("QUAD_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &generated).expect("write quad-ffi/include/quad.h");
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != generated {
        let first = committed
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(generated.lines().count()));
        panic!(
            "{} differs from what cbindgen generates (first difference at line {}); \
             regenerate with `QUAD_BLESS=1 cargo test -p quad-ffi --test header`",
            path.display(),
            first + 1
        );
    }
}

/// The value of `#define NAME value` in `header`.
fn define<'a>(header: &'a str, name: &str) -> Option<&'a str> {
    header.lines().find_map(|l| {
        let rest = l.strip_prefix("#define ")?.strip_prefix(name)?;
        rest.starts_with([' ', '\t']).then(|| rest.trim())
    })
}

#[test]
fn header_version_macros_match_cargo_version() {
    let header = std::fs::read_to_string(header_path()).expect("quad-ffi/include/quad.h exists");
    assert_eq!(
        define(&header, "QUAD_VERSION_MAJOR"),
        Some(env!("CARGO_PKG_VERSION_MAJOR"))
    );
    assert_eq!(
        define(&header, "QUAD_VERSION_MINOR"),
        Some(env!("CARGO_PKG_VERSION_MINOR"))
    );
    assert_eq!(
        define(&header, "QUAD_VERSION_PATCH"),
        Some(env!("CARGO_PKG_VERSION_PATCH"))
    );
    let quoted = format!("\"{}\"", env!("CARGO_PKG_VERSION"));
    assert_eq!(
        define(&header, "QUAD_VERSION_STRING"),
        Some(quoted.as_str())
    );
    // And the library reports the same version at run time.
    // SAFETY: quad_version returns a static NUL-terminated string.
    let lib = unsafe { core::ffi::CStr::from_ptr(quad_ffi::quad_version()) };
    assert_eq!(lib.to_str(), Ok(env!("CARGO_PKG_VERSION")));
}

#[test]
fn header_has_cpp_guards_and_include_guard() {
    let header = std::fs::read_to_string(header_path()).expect("quad-ffi/include/quad.h exists");
    assert!(header.contains("#ifndef QUAD_H\n#define QUAD_H"));
    assert!(header.contains("#ifdef __cplusplus\nextern \"C\" {"));
    assert!(header.contains("}  /* extern \"C\" */"));
    // C89: no line comment, no comma before an enum's closing brace.
    assert!(
        !header
            .lines()
            .any(|l| l.trim_start().starts_with("//") || l.contains(" // "))
    );
    assert!(!header.contains(",\n} "));
    // Every exported symbol carries the prefix.
    // (declarations start in column 0; comments, macros and continuation lines do not)
    let declarations: Vec<&str> = header
        .lines()
        .filter(|l| l.contains('(') && !l.starts_with([' ', '*', '/', '#', '}']))
        .collect();
    assert!(
        declarations.len() >= 10,
        "found {} declarations",
        declarations.len()
    );
    for line in declarations {
        let name = line
            .split('(')
            .next()
            .unwrap_or("")
            .split_whitespace()
            .last()
            .unwrap_or("");
        let name = name.trim_start_matches('*');
        assert!(
            name.starts_with("quad_"),
            "unprefixed function in header: {line}"
        );
    }
}

#[test]
fn c89_fixup() {
    let h = "typedef enum a {\n    QUAD_A = 0,\n    QUAD_B = 1,\n} a;\n}  // extern \"C\"\n#endif  // X\n";
    assert_eq!(
        c89(h),
        "typedef enum a {\n    QUAD_A = 0,\n    QUAD_B = 1\n} a;\n}  /* extern \"C\" */\n#endif  /* X */\n"
    );
}

/// The stable include path `include/quad.h` of the repository forwards to this header (only
/// in a checkout: the package holds the header itself).
#[test]
fn repository_include_path_forwards_here() {
    let forward = crate_dir().join("..").join("include").join("quad.h");
    if let Ok(text) = std::fs::read_to_string(forward) {
        assert!(text.contains("#include \"../quad-ffi/include/quad.h\""));
    }
}

#[test]
fn define_parser_finds_values() {
    let h = "#define QUAD_VERSION_MAJOR 3\n#define QUAD_VERSION_MAJORX 9\n";
    assert_eq!(define(h, "QUAD_VERSION_MAJOR"), Some("3"));
    assert_eq!(define(h, "QUAD_VERSION_MINOR"), None);
    assert!(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("cbindgen.toml")
            .exists()
    );
}
