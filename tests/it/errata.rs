//! `docs/errata.md` names, for each mistake of the thesis, the test that shows it. This test
//! keeps those names true: every test named there exists in the workspace's sources (as a
//! `fn`, or as the first argument of a test-generating macro).

use std::fs;
use std::path::Path;

/// Every `.rs` file under `dir`, skipping build output.
fn rust_sources(dir: &Path, out: &mut Vec<String>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        if path.is_dir() {
            if name != "target" && name != ".git" {
                rust_sources(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(fs::read_to_string(&path).unwrap_or_default());
        }
    }
}

/// The test names of the errata's `- Test:` items (including their continuation lines):
/// identifiers written `package::name`, and those in `(and name)` asides.
fn named_tests(errata: &str) -> Vec<String> {
    let mut names = Vec::new();
    let mut in_test = false;
    for line in errata.lines() {
        if line.starts_with("- Test:") {
            in_test = true;
        } else if line.starts_with("- ") || line.starts_with('#') || line.trim().is_empty() {
            in_test = false;
        }
        if !in_test {
            continue;
        }
        let words: Vec<&str> = line
            .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':' || c == '-'))
            .filter(|w| !w.is_empty())
            .collect();
        for (i, w) in words.iter().enumerate() {
            if let Some((_, name)) = w.split_once("::") {
                names.push(name.to_owned());
            } else if i > 0 && words[i - 1] == "and" && w.contains('_') {
                names.push((*w).to_owned());
            }
        }
    }
    names
}

#[test]
fn every_test_named_in_the_errata_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let errata = fs::read_to_string(root.join("docs/errata.md")).expect("docs/errata.md");
    let names = named_tests(&errata);
    assert!(
        names.len() >= 40,
        "only {} test names found in the errata: is the format still `- Test: package::name`?",
        names.len()
    );
    let mut sources = Vec::new();
    rust_sources(root, &mut sources);
    let missing: Vec<&String> = names
        .iter()
        .filter(|name| {
            let as_fn = format!("fn {name}(");
            let as_macro_arg = format!("({name},");
            !sources
                .iter()
                .any(|s| s.contains(&as_fn) || s.contains(&as_macro_arg))
        })
        .collect();
    assert!(
        missing.is_empty(),
        "errata name tests that do not exist: {missing:?}"
    );
}

#[test]
fn the_parser_finds_names_in_both_forms() {
    let text = "### x\n- Test: quad_sim::alpha_beta (tests/a.rs), quad-x::gamma_delta\n  (and epsilon_zeta)\n- Other: no::thing\n";
    assert_eq!(
        named_tests(text),
        ["alpha_beta", "gamma_delta", "epsilon_zeta"]
    );
}
