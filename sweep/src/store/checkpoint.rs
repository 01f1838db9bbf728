//! The checkpoint of a running job, `DIR/checkpoints/<job-id>.ckpt`: the
//! engine's checkpoint of the realization (opaque bytes with their own
//! version and checksum) wrapped with what identifies the job and the
//! provenance of the segments so far.
//!
//! Format (as job files: integers little endian, `f64` as IEEE bits, strings
//! as a `u64` length then UTF-8): the magic `GSCKPT\0\x01`, job id, the
//! point's canonical parameters, engine seed, tool description, git commit,
//! `started` (Unix seconds, first segment), `wall_seconds` (the segments so
//! far, up to this checkpoint), `segment` (1 for the first process), the
//! engine bytes (`u64` length then the bytes), then the SHA-256 of everything
//! before it. A checkpoint is used only if all of that verifies and the
//! engine accepts its bytes for this job's spec and seed.
//!
//! Checkpoints are written like job files (temporary file, then rename) and
//! fsynced: they are rare (minutes apart) and worth hours of work.

use super::job::{unseal, write_atomic_parts, Enc};
use sha2::{Digest, Sha256};
use std::path::Path;

const MAGIC: &[u8; 8] = b"GSCKPT\0\x01";

/// What a job's checkpoint file holds.
#[derive(Clone, Debug, PartialEq)]
pub struct JobCheckpoint {
    pub job_id: String,
    pub params_json: String,
    pub engine_seed: u64,
    /// Tool description and git commit of the binary that wrote it.
    pub tool: String,
    pub git_commit: String,
    /// Unix seconds when the job's first segment started.
    pub started: f64,
    /// Wall time of the segments so far, up to this checkpoint.
    pub wall_seconds: f64,
    /// Which segment wrote it (1 for the process that started the job).
    pub segment: u64,
    /// [`engine::Checkpoint`] bytes.
    pub engine: Vec<u8>,
}

impl JobCheckpoint {
    /// Everything before the engine bytes (their length included).
    fn header(&self) -> Vec<u8> {
        let mut e = Enc::default();
        e.0.extend_from_slice(MAGIC);
        e.s(&self.job_id);
        e.s(&self.params_json);
        e.u(self.engine_seed);
        e.s(&self.tool);
        e.s(&self.git_commit);
        e.f(self.started);
        e.f(self.wall_seconds);
        e.u(self.segment);
        e.u(self.engine.len() as u64);
        e.0
    }

    /// Writes the file atomically and durably, without copying the engine bytes.
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let header = self.header();
        let mut h = Sha256::new();
        h.update(&header);
        h.update(&self.engine);
        let digest = h.finalize();
        write_atomic_parts(path, &[&header, &self.engine, &digest], true)
    }

    /// Decodes and checks magic and checksum (not the identity: see
    /// [`read_verified`]). The engine bytes stay in `bytes`' allocation.
    pub fn decode(mut bytes: Vec<u8>) -> Result<Self, String> {
        let (_, mut d) = unseal(&bytes, &[MAGIC], "a sweep checkpoint")?;
        let job_id = d.s()?;
        let params_json = d.s()?;
        let engine_seed = d.u()?;
        let tool = d.s()?;
        let git_commit = d.s()?;
        let started = d.f()?;
        let wall_seconds = d.f()?;
        let segment = d.u()?;
        let n = d.len(1)?;
        if d.0.len() != n {
            return Err("engine state length does not match the file".into());
        }
        // Keep only the engine bytes: drop the checksum, shift out the header.
        let header = bytes.len() - 32 - n;
        bytes.truncate(bytes.len() - 32);
        bytes.drain(..header);
        Ok(Self {
            job_id,
            params_json,
            engine_seed,
            tool,
            git_commit,
            started,
            wall_seconds,
            segment,
            engine: bytes,
        })
    }
}

/// Reads a checkpoint file and verifies it belongs to `job_id` with
/// parameters `params_json`.
pub fn read_verified(
    path: &Path,
    job_id: &str,
    params_json: &str,
) -> Result<JobCheckpoint, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let c = JobCheckpoint::decode(bytes)?;
    if c.job_id != job_id {
        return Err(format!("file holds job {} instead", c.job_id));
    }
    if c.params_json != params_json {
        return Err(format!("parameters differ: file has {}", c.params_json));
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> JobCheckpoint {
        JobCheckpoint {
            job_id: "abc-1".into(),
            params_json: "{\"L\":10.0}".into(),
            engine_seed: 77,
            tool: "sweep".into(),
            git_commit: "deadbeef".into(),
            started: 1.5,
            wall_seconds: 30.25,
            segment: 2,
            engine: (0..=255).collect(),
        }
    }

    #[test]
    fn round_trip_verification_and_damage() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("abc-1.ckpt");
        sample().write(&p).unwrap();
        assert_eq!(
            read_verified(&p, "abc-1", "{\"L\":10.0}").unwrap(),
            sample()
        );
        assert!(read_verified(&p, "abc-2", "{\"L\":10.0}")
            .unwrap_err()
            .contains("holds job abc-1"));
        assert!(read_verified(&p, "abc-1", "{\"L\":11.0}")
            .unwrap_err()
            .contains("parameters differ"));
        let mut b = std::fs::read(&p).unwrap();
        let k = b.len() / 2;
        b[k] ^= 1;
        assert!(JobCheckpoint::decode(b[..20].to_vec()).is_err());
        assert!(JobCheckpoint::decode(b).unwrap_err().contains("checksum"));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
