//! The result of one finished job, as a small self-verifying binary file
//! `DIR/jobs/<job-id>.job`.
//!
//! Format (all integers little endian): the magic `GSJOB\0\0\x03`, then the
//! fields of [`JobRecord`] in declaration order (`u64`, `f64` as IEEE bits, so
//! every value including NaN round-trips bitwise; strings and vectors are a
//! `u64` length followed by the items), then the SHA-256 of everything before
//! it. A file is *finished* only if the magic, the checksum, the job id and the
//! point's canonical parameters all match: a torn or foreign file is detected,
//! deleted and its job rerun. Version 2 files (before `finished` and
//! `segments`) are still read, with `finished = started + wall_seconds` and
//! one segment.
//!
//! Files are written unnamed and linked in under their name once complete
//! (or to a temporary name, then renamed; see [`write_atomic_parts`]), so a
//! crash (even SIGKILL) never leaves a file that looks finished. Job files are not fsynced one by one (on this machine that cost
//! about 5 ms per job, more than a tiny job itself): durability against a
//! power cut comes from verification instead, since a file damaged by one
//! fails its checksum and its job is simply recomputed.

use sha2::{Digest, Sha256};
use std::fs;
use std::io::Write;
use std::path::Path;

const MAGIC: &[u8; 8] = b"GSJOB\0\0\x03";
/// The previous version, without `finished` and `segments`.
const MAGIC_V2: &[u8; 8] = b"GSJOB\0\0\x02";

/// One realization with the metadata needed to verify and assemble it.
#[derive(Clone, Debug, PartialEq)]
pub struct JobRecord {
    pub job_id: String,
    pub point_id: String,
    /// Canonical parameters of the point (verifies the job's meaning on resume).
    pub params_json: String,
    pub seed: u64,
    pub engine_seed: u64,
    /// Tool description and git commit of the binary that computed it.
    pub tool: String,
    pub git_commit: String,
    pub host: String,
    /// Unix seconds when the job started (its first segment, if it was
    /// resumed from a checkpoint).
    pub started: f64,
    /// Wall time of the realization: the sum over its segments, each
    /// counted up to its last checkpoint (the one that finished: to the end).
    /// Work a kill threw away after a checkpoint is not counted.
    pub wall_seconds: f64,
    pub time: Vec<f64>,
    /// Observables `(name, values)`, in the engine's order.
    pub series: Vec<(String, Vec<f64>)>,
    /// Histograms `(name, edges, values[t][bin])`.
    pub histograms: Vec<(String, Vec<f64>, Vec<Vec<f64>>)>,
    pub n_particles: u64,
    pub collisions: u64,
    pub events: u64,
    pub initial_collision_time: f64,
    /// Why the run ended (`Completed`, `CollisionLimit`, ...).
    pub stop: String,
    pub notes: Vec<String>,
    /// Configurations `(time, dim, positions [n * dim], active [n] as 0/1)`.
    pub snapshots: Vec<(f64, u64, Vec<f64>, Vec<u8>)>,
    /// Unix seconds when the job finished.
    pub finished: f64,
    /// Processes the realization ran in: 1, plus one per resume from a checkpoint.
    pub segments: u64,
}

/// Little-endian encoder shared by the files of this module's siblings.
#[derive(Default)]
pub(super) struct Enc(pub(super) Vec<u8>);

impl Enc {
    pub(super) fn u(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    pub(super) fn f(&mut self, x: f64) {
        self.u(x.to_bits());
    }
    pub(super) fn s(&mut self, s: &str) {
        self.u(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn fs(&mut self, v: &[f64]) {
        self.u(v.len() as u64);
        for &x in v {
            self.f(x);
        }
    }
}

/// The contents of a sealed file (one of `magics`, the contents, the
/// SHA-256 of both) after checking magic and checksum: which magic, and a
/// decoder. `what` names the kind of file in the error.
pub(super) fn unseal<'a>(
    bytes: &'a [u8],
    magics: &[&[u8; 8]],
    what: &str,
) -> Result<(usize, Dec<'a>), String> {
    let version = magics.iter().position(|m| bytes.starts_with(*m));
    let (Some(version), true) = (version, bytes.len() >= 8 + 32) else {
        return Err(format!("not {what} (bad magic or too short)"));
    };
    let (body, sum) = bytes.split_at(bytes.len() - 32);
    if Sha256::digest(body).as_slice() != sum {
        return Err("checksum mismatch (torn or modified file)".into());
    }
    Ok((version, Dec(&body[8..])))
}

/// The decoder matching [`Enc`].
pub(super) struct Dec<'a>(pub(super) &'a [u8]);

impl Dec<'_> {
    pub(super) fn u(&mut self) -> Result<u64, String> {
        if self.0.len() < 8 {
            return Err("truncated".into());
        }
        let (a, b) = self.0.split_at(8);
        self.0 = b;
        Ok(u64::from_le_bytes(a.try_into().expect("8 bytes")))
    }
    pub(super) fn f(&mut self) -> Result<f64, String> {
        self.u().map(f64::from_bits)
    }
    pub(super) fn len(&mut self, item: usize) -> Result<usize, String> {
        let n = self.u()? as usize;
        if n.saturating_mul(item) > self.0.len() {
            return Err("length exceeds file".into());
        }
        Ok(n)
    }
    pub(super) fn s(&mut self) -> Result<String, String> {
        let n = self.len(1)?;
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        String::from_utf8(a.to_vec()).map_err(|_| "invalid utf-8".to_string())
    }
    fn fs(&mut self) -> Result<Vec<f64>, String> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f()).collect()
    }
}

impl JobRecord {
    pub fn encode(&self) -> Vec<u8> {
        let mut e = Enc::default();
        e.0.extend_from_slice(MAGIC);
        e.s(&self.job_id);
        e.s(&self.point_id);
        e.s(&self.params_json);
        e.u(self.seed);
        e.u(self.engine_seed);
        e.s(&self.tool);
        e.s(&self.git_commit);
        e.s(&self.host);
        e.f(self.started);
        e.f(self.wall_seconds);
        e.fs(&self.time);
        e.u(self.series.len() as u64);
        for (n, v) in &self.series {
            e.s(n);
            e.fs(v);
        }
        e.u(self.histograms.len() as u64);
        for (n, edges, vals) in &self.histograms {
            e.s(n);
            e.fs(edges);
            e.u(vals.len() as u64);
            for row in vals {
                e.fs(row);
            }
        }
        e.u(self.n_particles);
        e.u(self.collisions);
        e.u(self.events);
        e.f(self.initial_collision_time);
        e.s(&self.stop);
        e.u(self.notes.len() as u64);
        for n in &self.notes {
            e.s(n);
        }
        e.u(self.snapshots.len() as u64);
        for (t, dim, pos, active) in &self.snapshots {
            e.f(*t);
            e.u(*dim);
            e.fs(pos);
            e.u(active.len() as u64);
            e.0.extend_from_slice(active);
        }
        e.f(self.finished);
        e.u(self.segments);
        let digest = Sha256::digest(&e.0);
        e.0.extend_from_slice(&digest);
        e.0
    }

    /// Decodes and checks magic and checksum (not the identity: see [`read_verified`]).
    pub fn decode(bytes: &[u8]) -> Result<JobRecord, String> {
        let (version, mut d) = unseal(bytes, &[MAGIC, MAGIC_V2], "a sweep job file")?;
        let v2 = version == 1;
        let job_id = d.s()?;
        let point_id = d.s()?;
        let params_json = d.s()?;
        let seed = d.u()?;
        let engine_seed = d.u()?;
        let tool = d.s()?;
        let git_commit = d.s()?;
        let host = d.s()?;
        let started = d.f()?;
        let wall_seconds = d.f()?;
        let time = d.fs()?;
        let ns = d.len(16)?;
        let mut series = Vec::with_capacity(ns);
        for _ in 0..ns {
            series.push((d.s()?, d.fs()?));
        }
        let nh = d.len(24)?;
        let mut histograms = Vec::with_capacity(nh);
        for _ in 0..nh {
            let n = d.s()?;
            let edges = d.fs()?;
            let rows = d.len(8)?;
            let vals = (0..rows).map(|_| d.fs()).collect::<Result<Vec<_>, _>>()?;
            histograms.push((n, edges, vals));
        }
        let n_particles = d.u()?;
        let collisions = d.u()?;
        let events = d.u()?;
        let initial_collision_time = d.f()?;
        let stop = d.s()?;
        let nn = d.len(8)?;
        let notes = (0..nn).map(|_| d.s()).collect::<Result<Vec<_>, _>>()?;
        let nsnap = d.len(32)?;
        let mut snapshots = Vec::with_capacity(nsnap);
        for _ in 0..nsnap {
            let t = d.f()?;
            let dim = d.u()?;
            let pos = d.fs()?;
            let na = d.len(1)?;
            let (a, b) = d.0.split_at(na);
            d.0 = b;
            snapshots.push((t, dim, pos, a.to_vec()));
        }
        let (finished, segments) = if v2 {
            (started + wall_seconds, 1)
        } else {
            (d.f()?, d.u()?)
        };
        if !d.0.is_empty() {
            return Err("trailing bytes".into());
        }
        Ok(JobRecord {
            job_id,
            point_id,
            params_json,
            seed,
            engine_seed,
            tool,
            git_commit,
            host,
            started,
            wall_seconds,
            time,
            series,
            histograms,
            n_particles,
            collisions,
            events,
            initial_collision_time,
            stop,
            notes,
            snapshots,
            finished,
            segments,
        })
    }

    /// Bytes held by the numeric data (series, histograms, snapshots).
    pub fn data_bytes(&self) -> usize {
        let series: usize = self.series.iter().map(|(_, v)| v.len()).sum();
        let hist: usize = self
            .histograms
            .iter()
            .map(|(_, e, v)| e.len() + v.iter().map(Vec::len).sum::<usize>())
            .sum();
        let snaps: usize = self
            .snapshots
            .iter()
            .map(|(_, _, p, a)| 8 * p.len() + a.len())
            .sum();
        8 * (self.time.len() + series + hist) + snaps
    }

    /// Checks internal consistency: every series and histogram has one
    /// value per sample time, and every number is finite (the ensemble file
    /// never holds NaN or infinity; see the `store` module).
    pub fn check_shapes(&self) -> Result<(), String> {
        let n = self.time.len();
        let finite = |what: &str, v: &[f64]| match v.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(k) => Err(format!(
                "{what} holds {} at position {k}, which the ensemble cannot store; this is a bug \
                 in the engine, please report it with the manifest and seed",
                v[k]
            )),
        };
        finite("time", &self.time)?;
        finite("initial_collision_time", &[self.initial_collision_time])?;
        for (name, v) in &self.series {
            if v.len() != n {
                return Err(format!(
                    "series {name} has {} values for {n} times",
                    v.len()
                ));
            }
            finite(&format!("series {name}"), v)?;
        }
        for (name, edges, vals) in &self.histograms {
            if vals.len() != n || vals.iter().any(|r| r.len() + 1 != edges.len()) {
                return Err(format!(
                    "histogram {name} does not match {n} times x {} bins",
                    edges.len().saturating_sub(1)
                ));
            }
            finite(&format!("histogram {name} edges"), edges)?;
            for row in vals {
                finite(&format!("histogram {name}"), row)?;
            }
        }
        for (t, dim, pos, active) in &self.snapshots {
            if *dim == 0 || pos.len() != active.len() * *dim as usize {
                return Err(format!(
                    "snapshot at t = {t}: {} coordinates for {} particles in {dim}D",
                    pos.len(),
                    active.len()
                ));
            }
        }
        Ok(())
    }
}

/// Writes `bytes` to `path` atomically (see [`write_atomic_parts`]); with
/// `durable`, also fsync of the file and the directory.
pub fn write_atomic(path: &Path, bytes: &[u8], durable: bool) -> std::io::Result<()> {
    write_atomic_parts(path, &[bytes], durable)
}

/// Writes the concatenation of `parts` to `path` so that the name only ever
/// refers to the complete file. A new file is written unnamed (`O_TMPFILE`)
/// and linked in under its name once complete: no temporary name, and about
/// half the cost of a temporary file plus rename (measured: 28 against 57
/// microseconds per job file on this machine's ext4). Replacing an existing
/// file, or where the file system has no `O_TMPFILE` (NFS, or no /proc):
/// temporary file in the same directory, then rename.
pub fn write_atomic_parts(path: &Path, parts: &[&[u8]], durable: bool) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    // linkat does not replace: an existing file (a rewritten checkpoint,
    // `sweep.json`) goes the rename way at once, not written twice.
    if !path.exists() {
        match write_unnamed_then_link(rustix::fs::CWD, dir, path, parts, durable) {
            Err(e) if falls_back(&e) => {}
            Ok(()) => {
                sync_dir(dir, durable);
                return Ok(());
            }
            Err(e) => return Err(e),
        }
    }
    write_renamed(dir, path, parts, durable)
}

/// The name of this process's temporary of the file `of`:
/// `.<of>.tmp-<pid>`, the one pattern of every temporary a sweep writes
/// (atomic writes, the ensemble, probes), which [`temporary_of`] reads back.
pub(crate) fn temporary_name(of: &str) -> String {
    format!(".{of}.tmp-{}", std::process::id())
}

/// The file a temporary (`.<name>.tmp-<pid>`, see [`temporary_name`])
/// stands for, if `name` is one.
pub(crate) fn temporary_of(name: &str) -> Option<&str> {
    let (of, pid) = name.strip_prefix('.')?.rsplit_once(".tmp-")?;
    (!pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())).then_some(of)
}

/// A temporary file in `dir`, then renamed to `path`.
fn write_renamed(dir: &Path, path: &Path, parts: &[&[u8]], durable: bool) -> std::io::Result<()> {
    let tmp = dir.join(temporary_name(
        path.file_name().and_then(|s| s.to_str()).unwrap_or("file"),
    ));
    {
        let mut f = fs::File::create(&tmp)?;
        for bytes in parts {
            f.write_all(bytes)?;
        }
        if durable {
            f.sync_all()?;
        }
    }
    fs::rename(&tmp, path)?;
    sync_dir(dir, durable);
    Ok(())
}

/// A directory that many new files are written into, atomically as by
/// [`write_atomic_parts`] (not durably), through one open handle: each file
/// costs `openat(dir, O_TMPFILE)`, `write`, `linkat(fd, "", dir, name,
/// AT_EMPTY_PATH)` and `close`, with no lookup of the directory's path and
/// no probe for an existing file (a file that exists after all goes the
/// rename way). About 14 instead of 16 microseconds per 1 KB file on this
/// machine's ext4 (medians of 10 x 200 files).
#[derive(Debug)]
pub struct NewFiles {
    fd: std::os::fd::OwnedFd,
    path: std::path::PathBuf,
}

impl NewFiles {
    /// Opens the existing directory `path`.
    pub fn open(path: &Path) -> std::io::Result<Self> {
        use rustix::fs::{openat, Mode, OFlags, CWD};
        let fd = openat(
            CWD,
            path,
            OFlags::PATH | OFlags::DIRECTORY | OFlags::CLOEXEC,
            Mode::empty(),
        )?;
        Ok(Self {
            fd,
            path: path.to_path_buf(),
        })
    }

    /// Writes the concatenation of `parts` as `name` in the directory.
    pub fn write(&self, name: &str, parts: &[&[u8]]) -> std::io::Result<()> {
        use std::os::fd::AsFd;
        match write_unnamed_then_link(
            self.fd.as_fd(),
            Path::new("."),
            Path::new(name),
            parts,
            false,
        ) {
            Err(e) if falls_back(&e) => {
                let path = self.path.join(name);
                write_renamed(&self.path, &path, parts, false)
            }
            r => r,
        }
    }
}

/// Errors of the unnamed-file way after which the rename way is taken.
fn falls_back(e: &std::io::Error) -> bool {
    e.kind() == std::io::ErrorKind::AlreadyExists || e.raw_os_error().is_some_and(unsupported)
}

/// errno values meaning "this file system or kernel cannot do O_TMPFILE or
/// the /proc link trick": fall back to a named temporary file.
fn unsupported(errno: i32) -> bool {
    use rustix::io::Errno;
    let e = Errno::from_raw_os_error(errno);
    [
        Errno::OPNOTSUPP,
        Errno::ISDIR,
        Errno::NOENT,
        Errno::INVAL,
        Errno::PERM,
        Errno::ACCESS,
        Errno::XDEV,
    ]
    .contains(&e)
}

/// Set once `linkat(fd, "", ..., AT_EMPTY_PATH)` was refused (kernels before
/// 6.10 allow it only with CAP_DAC_READ_SEARCH): the /proc link is used.
static EMPTY_PATH_REFUSED: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Writes `parts` to a new unnamed file in `dir` and links it in as `name`
/// (both relative to `at`).
fn write_unnamed_then_link(
    at: std::os::fd::BorrowedFd,
    dir: &Path,
    name: &Path,
    parts: &[&[u8]],
    durable: bool,
) -> std::io::Result<()> {
    use rustix::fs::{linkat, openat, AtFlags, Mode, OFlags, CWD};
    use rustix::io::Errno;
    use std::os::fd::{AsFd, AsRawFd};
    use std::sync::atomic::Ordering;
    let fd = openat(
        at,
        dir,
        OFlags::TMPFILE | OFlags::WRONLY | OFlags::CLOEXEC,
        Mode::from_bits_truncate(0o666),
    )?;
    let mut f = fs::File::from(fd);
    for bytes in parts {
        f.write_all(bytes)?;
    }
    if durable {
        f.sync_all()?;
    }
    if !EMPTY_PATH_REFUSED.load(Ordering::Relaxed) {
        match linkat(f.as_fd(), "", at, name, AtFlags::EMPTY_PATH) {
            Ok(()) => return Ok(()),
            Err(Errno::NOENT | Errno::PERM | Errno::ACCESS | Errno::INVAL) => {
                EMPTY_PATH_REFUSED.store(true, Ordering::Relaxed);
            }
            Err(e) => return Err(e.into()),
        }
    }
    let proc = format!("/proc/self/fd/{}", f.as_raw_fd());
    linkat(CWD, proc.as_str(), at, name, AtFlags::SYMLINK_FOLLOW)?;
    Ok(())
}

fn sync_dir(dir: &Path, durable: bool) {
    if durable {
        if let Ok(d) = fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
}

/// Reads a job file and verifies it belongs to `job_id` with parameters `params_json`.
pub fn read_verified(path: &Path, job_id: &str, params_json: &str) -> Result<JobRecord, String> {
    let bytes = fs::read(path).map_err(|e| e.to_string())?;
    let rec = JobRecord::decode(&bytes)?;
    if rec.job_id != job_id {
        return Err(format!("file holds job {} instead", rec.job_id));
    }
    if rec.params_json != params_json {
        return Err(format!("parameters differ: file has {}", rec.params_json));
    }
    rec.check_shapes()?;
    Ok(rec)
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn sample() -> JobRecord {
        JobRecord {
            job_id: "abc-1".into(),
            point_id: "abc".into(),
            params_json: "{\"L\":10.0}".into(),
            seed: 1,
            engine_seed: u64::MAX - 3,
            tool: "sweep".into(),
            git_commit: "deadbeef".into(),
            host: "h".into(),
            started: 1.5,
            wall_seconds: 0.25,
            time: vec![0.0, 0.1, 1.0],
            series: vec![
                ("T".into(), vec![1.0, f64::NAN, -0.0]),
                ("K".into(), vec![1.0, 0.5, f64::INFINITY]),
            ],
            histograms: vec![("P_v".into(), vec![0.0, 1.0, 2.0], vec![vec![0.5, 0.5]; 3])],
            n_particles: 100,
            collisions: 12345,
            events: 99999,
            initial_collision_time: 0.3,
            stop: "Completed".into(),
            notes: vec!["note".into()],
            snapshots: vec![(0.5, 2, vec![0.0, 1.0, 2.0, 3.0], vec![1, 0])],
            finished: 2.0,
            segments: 2,
        }
    }

    #[test]
    fn round_trip_is_bitwise() {
        let r = sample();
        let d = JobRecord::decode(&r.encode()).unwrap();
        assert_eq!(d.series[0].1[1].to_bits(), f64::NAN.to_bits());
        assert_eq!(d.series[0].1[2].to_bits(), (-0.0f64).to_bits());
        assert_eq!(d.encode(), r.encode());
    }

    #[test]
    fn version_2_files_are_read() {
        let mut r = sample();
        let mut b = r.encode();
        // A v2 file: no `finished` and `segments`, its own checksum.
        b.truncate(b.len() - 32 - 16);
        b[..8].copy_from_slice(MAGIC_V2);
        let digest = Sha256::digest(&b);
        b.extend_from_slice(&digest);
        let d = JobRecord::decode(&b).unwrap();
        (r.finished, r.segments) = (r.started + r.wall_seconds, 1);
        assert_eq!(d.encode(), r.encode());
    }

    #[test]
    fn corruption_detected() {
        let mut b = sample().encode();
        let k = b.len() / 2;
        b[k] ^= 1;
        assert!(JobRecord::decode(&b).unwrap_err().contains("checksum"));
        let b = sample().encode();
        assert!(JobRecord::decode(&b[..b.len() - 5]).is_err());
    }

    /// [`sample`] without its non-finite values.
    fn finite_sample() -> JobRecord {
        let mut r = sample();
        for (_, v) in &mut r.series {
            v.retain(|x| x.is_finite());
            v.resize(3, 0.0);
        }
        r
    }

    #[test]
    fn non_finite_values_are_refused_by_name() {
        assert!(finite_sample().check_shapes().is_ok());
        let e = sample().check_shapes().unwrap_err();
        assert!(e.contains("series T holds NaN at position 1"), "{e}");
        let mut r = finite_sample();
        r.histograms[0].2[2][1] = f64::INFINITY;
        let e = r.check_shapes().unwrap_err();
        assert!(e.contains("histogram P_v holds inf"), "{e}");
    }

    #[test]
    fn atomic_write_creates_and_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x");
        for (text, durable) in [("first", false), ("second, longer", true), ("3", false)] {
            write_atomic_parts(&p, &[text.as_bytes(), b"!"], durable).unwrap();
            assert_eq!(fs::read_to_string(&p).unwrap(), format!("{text}!"));
        }
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn new_files_are_written_by_handle_and_replaced_if_present() {
        use std::sync::atomic::Ordering;
        let dir = tempfile::tempdir().unwrap();
        let files = NewFiles::open(dir.path()).unwrap();
        files.write("a.job", &[b"first", b"!"]).unwrap();
        assert_eq!(
            fs::read_to_string(dir.path().join("a.job")).unwrap(),
            "first!"
        );
        // Present already: replaced (the rename way).
        files.write("a.job", &[b"second"]).unwrap();
        assert_eq!(
            fs::read_to_string(dir.path().join("a.job")).unwrap(),
            "second"
        );
        // The /proc link, as where AT_EMPTY_PATH is refused (either way is
        // valid, so other tests running meanwhile are not disturbed).
        let before = EMPTY_PATH_REFUSED.swap(true, Ordering::Relaxed);
        files.write("b.job", &[b"third"]).unwrap();
        EMPTY_PATH_REFUSED.store(before, Ordering::Relaxed);
        assert_eq!(
            fs::read_to_string(dir.path().join("b.job")).unwrap(),
            "third"
        );
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            2,
            "no temporaries"
        );
    }

    #[test]
    fn atomic_write_and_verify() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("abc-1.job");
        write_atomic(&p, &finite_sample().encode(), false).unwrap();
        assert!(read_verified(&p, "abc-1", "{\"L\":10.0}").is_ok());
        assert!(read_verified(&p, "abc-2", "{\"L\":10.0}").is_err());
        assert!(read_verified(&p, "abc-1", "{\"L\":11.0}")
            .unwrap_err()
            .contains("parameters differ"));
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left behind"
        );
    }
}
