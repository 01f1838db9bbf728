//! Captures the git commit and a dirty flag at build time, so every result
//! file can say exactly which code produced it (`SWEEP_GIT_COMMIT`,
//! `SWEEP_GIT_DIRTY`; "unknown" outside a git checkout).
//!
//! Also links HDF5 statically where the system ships the static library
//! (Debian's `libhdf5-dev` does): see [`link_hdf5_statically`].

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Makes the final link take the system's `libhdf5.a` instead of
/// `libhdf5.so`, when there is one next to the shared library.
///
/// Why: Debian's `libhdf5.so` pulls in 33 further shared libraries (libcurl
/// for the read-only S3 driver, and through it gnutls, krb5, ldap, ...), all
/// mapped, relocated and initialised at every start of `sweep`: `sweep
/// --version` took 4.1 ms of CPU (`perf stat`) against 0.75 ms statically
/// linked. Linked statically, only the archive members `sweep` uses come in
/// (not the S3 driver), so the binary needs just libsz, libaec, libz and the
/// C runtime at run time. Same library, same version, same configuration: the
/// files written are the same.
///
/// How: `hdf5-metno-sys` asks for `-lhdf5` with its library directory on
/// the search path; this adds, ahead of it, a directory of our own holding
/// only a link to `libhdf5.a`, so the linker finds the archive first, and
/// the libraries the archive needs (the "Extra libraries" of the
/// `libhdf5.settings` installed with it; the linker's `--as-needed` keeps
/// only those really used). `SWEEP_HDF5_LINK=dynamic` keeps the shared
/// library; without a `libhdf5.a` the link stays dynamic.
fn link_hdf5_statically() {
    println!("cargo:rerun-if-env-changed=SWEEP_HDF5_LINK");
    println!("cargo:rerun-if-env-changed=HDF5_DIR");
    if std::env::var("SWEEP_HDF5_LINK").is_ok_and(|v| v == "dynamic") {
        return;
    }
    // Where hdf5-metno-sys looks: HDF5_DIR, pkg-config, Debian's directory.
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(d) = std::env::var_os("HDF5_DIR") {
        dirs.push(Path::new(&d).join("lib"));
    }
    if let Ok(out) = Command::new("pkg-config")
        .args(["--libs-only-L", "hdf5"])
        .output()
    {
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        dirs.extend(
            text.split_whitespace()
                .filter_map(|a| a.strip_prefix("-L"))
                .map(PathBuf::from),
        );
    }
    dirs.push("/usr/lib/x86_64-linux-gnu/hdf5/serial".into());
    dirs.push("/usr/lib/aarch64-linux-gnu/hdf5/serial".into());
    let Some(dir) = dirs
        .into_iter()
        .find(|d| d.join("libhdf5.a").is_file() && d.join("libhdf5.so").exists())
    else {
        return;
    };
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR"));
    let ours = out.join("hdf5-static");
    let link = ours.join("libhdf5.a");
    let _ = std::fs::create_dir_all(&ours);
    let _ = std::fs::remove_file(&link);
    if std::os::unix::fs::symlink(dir.join("libhdf5.a"), &link).is_err() {
        return;
    }
    println!("cargo:rustc-link-search=native={}", ours.display());
    println!("cargo:rustc-link-lib=hdf5");
    let settings = std::fs::read_to_string(dir.join("libhdf5.settings")).unwrap_or_default();
    let extra = settings
        .lines()
        .find_map(|l| l.trim().strip_prefix("Extra libraries:"))
        .unwrap_or("-lsz -lz -lm");
    for lib in extra
        .split_whitespace()
        .filter_map(|a| a.strip_prefix("-l"))
    {
        println!("cargo:rustc-link-lib={lib}");
    }
    println!("cargo:rerun-if-changed={}", dir.join("libhdf5.a").display());
}

fn main() {
    link_hdf5_statically();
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
