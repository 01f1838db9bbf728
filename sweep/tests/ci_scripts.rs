//! The scripts of `ci/` and the README's build line find the binary where
//! cargo put it. Found by a review: with CARGO_TARGET_DIR set,
//! `bash ci/quickstart.sh` built into that directory and then ran
//! `./target/release/sweep`, which was missing (exit 127) or, worse, an
//! older build (so `ci/bench.sh` would time the wrong binary).

use std::path::Path;

/// Lines of `text` (comments left out) that name a release binary under
/// `target/` without CARGO_TARGET_DIR.
fn fixed_target_paths(text: &str) -> Vec<String> {
    text.lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .filter(|l| l.contains("target/release") && !l.contains("CARGO_TARGET_DIR"))
        .map(str::to_string)
        .collect()
}

#[test]
fn scripts_and_readme_follow_cargo_target_dir() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut checked = 0;
    for entry in std::fs::read_dir(root.join("ci")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "sh") {
            let text = std::fs::read_to_string(&path).unwrap();
            let bad = fixed_target_paths(&text);
            assert!(bad.is_empty(), "{}: {bad:?}", path.display());
            checked += 1;
        }
    }
    assert!(checked >= 3, "found {checked} scripts in ci/");
    for doc in ["README.md", "sweep/README.md", "results/README.md"] {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        let bad = fixed_target_paths(&text);
        assert!(bad.is_empty(), "{doc}: {bad:?}");
    }
}
