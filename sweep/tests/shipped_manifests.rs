//! Every manifest shipped in `manifests/` passes `sweep check`: a renamed
//! key or a tightened range must not leave a campaign that no longer runs.

use assert_cmd::Command;
use std::path::Path;

#[test]
fn every_shipped_manifest_passes_check() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../manifests");
    let mut manifests: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    manifests.sort();
    assert!(manifests.len() >= 10, "found only {manifests:?}");
    let mut refused = vec![];
    for m in &manifests {
        // Without the benchmark (it is not what is checked here), and with
        // the machine's own memory, not a limit set for another purpose.
        let out = Command::cargo_bin("sweep")
            .unwrap()
            .arg("check")
            .arg(m)
            .arg("--no-measure")
            .env_remove("SWEEP_MEMORY")
            .output()
            .unwrap();
        if !out.status.success() {
            refused.push(format!(
                "{}: {}",
                m.display(),
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    assert!(refused.is_empty(), "refused:\n{}", refused.join("\n"));
}
