//! Every manifest shipped in `manifests/` passes `sweep check`: a renamed
//! key or a tightened range must not leave a campaign that no longer runs.

mod common;

use common::{files_with_ext, sweep};
use std::path::Path;

#[test]
fn every_shipped_manifest_passes_check() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../manifests");
    let manifests = files_with_ext(&dir, "json");
    assert!(manifests.len() >= 10, "found only {manifests:?}");
    let mut refused = vec![];
    for m in &manifests {
        // Without the benchmark (it is not what is checked here), and with
        // the machine's own memory, not a limit set for another purpose.
        let out = sweep()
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
