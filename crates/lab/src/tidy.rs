//! Tidy tests of the architecture invariants (ARCHITECTURE.md): which help crates each crate may
//! depend on, and that every Rust file opens with a `//!` comment saying what it is.

use std::path::{Path, PathBuf};

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The `help-*` crates a crate's `[dependencies]` name.
fn help_dependencies(krate: &str) -> Vec<String> {
    let manifest = std::fs::read_to_string(workspace_root().join("crates").join(krate).join("Cargo.toml")).unwrap();
    let table: toml::Table = toml::from_str(&manifest).unwrap();
    let mut names: Vec<String> = table
        .get("dependencies")
        .and_then(|d| d.as_table())
        .map(|d| d.keys().filter(|k| k.starts_with("help-")).cloned().collect())
        .unwrap_or_default();
    names.sort();
    names
}

#[test]
fn library_crates_depend_only_on_what_the_architecture_allows() {
    assert!(help_dependencies("lfd").is_empty(), "help-lfd must depend on no other help crate");
    for krate in ["domains", "rl", "teach"] {
        assert_eq!(help_dependencies(krate), vec!["help-mdp".to_string()], "{krate} may depend on help-mdp only");
    }
    assert!(help_dependencies("mdp").is_empty(), "help-mdp is the root of the graph");
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n != "target") {
                rust_files(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn every_rust_file_opens_with_a_module_comment() {
    let mut files = Vec::new();
    rust_files(&workspace_root().join("crates"), &mut files);
    assert!(files.len() > 20, "found only {} files", files.len());
    let missing: Vec<_> = files
        .iter()
        .filter(|f| !std::fs::read_to_string(f).unwrap().starts_with("//!"))
        .map(|f| f.display().to_string())
        .collect();
    assert!(missing.is_empty(), "files without a //! opening comment: {missing:?}");
}
