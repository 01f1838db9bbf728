//! Captures the git commit and a dirty flag at build time, so every result
//! file can say exactly which code produced it (`SWEEP_GIT_COMMIT`,
//! `SWEEP_GIT_DIRTY`; "unknown" outside a git checkout).

use std::path::Path;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = git(&["rev-parse", "HEAD"]).unwrap_or_else(|| "unknown".into());
    // Only tracked source files count as dirty: results/ and target/ are ignored.
    let dirty = match git(&["status", "--porcelain", "--untracked-files=no"]) {
        Some(s) if s.is_empty() => "false",
        Some(_) => "true",
        None => "unknown",
    };
    println!("cargo:rustc-env=SWEEP_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=SWEEP_GIT_DIRTY={dirty}");
    // Re-run when a commit is made or a source file changes (cargo scans directories).
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        for f in ["HEAD", "index"] {
            let p = Path::new(&dir).join(f);
            if p.exists() {
                println!("cargo:rerun-if-changed={}", p.display());
            }
        }
    }
    if let Some(common) = git(&["rev-parse", "--git-common-dir"]) {
        let refs = Path::new(&common).join("refs/heads");
        if refs.exists() {
            println!("cargo:rerun-if-changed={}", refs.display());
        }
    }
    for p in [
        "src",
        "../engine/src",
        "../Cargo.toml",
        "Cargo.toml",
        "build.rs",
    ] {
        println!("cargo:rerun-if-changed={p}");
    }
}
