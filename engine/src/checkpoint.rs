//! Checkpoints: the complete state of a running realization as opaque,
//! self-verifying bytes, so a long run can stop and later continue with
//! results bitwise identical to an uninterrupted run.
//!
//! A scene offers a checkpoint at its *safe points* (every sample time, and
//! every synchronisation of the event loop in between; every 1000 steps of
//! the force-based scene): places where its whole state is a pure function of
//! a few arrays and scalars, so that restoring them and rebuilding the
//! derived structures (cell lists, the event calendar) the way the run
//! itself does reproduces the run exactly. A [`CheckpointSink`] decides
//! (cheaply, e.g. by wall time) whether to take one; only then is the state
//! encoded.
//!
//! ## Format (all integers little endian, `f64` as IEEE bits)
//!
//! ```text
//! magic "GECKPT\0\0"  u32 format version   u64 fingerprint of (spec, seed)
//! f64 simulation time reached   u64 next sample index   u64 collisions so far
//! payload (the scene's state)   u64 checksum of everything before
//! ```
//!
//! Vectors are a `u64` length followed by the items, so an array a scene does
//! not need (no spin for smooth particles) costs eight bytes. The checksum is
//! a 64-bit multiply-xorshift hash: it detects torn and damaged files, it is
//! not a cryptographic seal.

use crate::error::EngineError;
use crate::spec::SceneSpec;

const MAGIC: &[u8; 8] = b"GECKPT\0\0";
/// Version of the payload layout; bump whenever any scene's state changes.
/// 2: the viscoelastic explosion no longer keeps the first interval's
/// contact onsets (its initial collision time is kinetic theory) nor
/// whether it noted the boundary (it stops there). Version 1 is still read
/// (those fields are skipped), so jobs checkpointed by an older build go on.
/// 3: the hard-particle explosion stores its collisions with an active
/// particle (`Edmd::active_collisions`). Versions 1 and 2 are still read:
/// at lambda = 0 that count is every collision; at lambda > 0 it cannot be
/// recovered, and the job starts again, as does a hopping run whose event
/// cells are not the unit squares (the older build's hopping rule counted
/// the cells' particles).
/// 4: the event loop no longer keeps the time by which every particle had
/// collided once (free cooling's initial collision time is now kinetic
/// theory, as the other scenes'). Older versions are still read, that
/// number skipped.
pub const FORMAT_VERSION: u32 = 4;
/// The oldest version this build reads.
const OLDEST_READ_VERSION: u32 = 1;
/// The format version in a checkpoint's header (after the magic).
fn version_of(bytes: &[u8]) -> u32 {
    u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"))
}

/// Bytes before the payload.
const HEADER: usize = 8 + 4 + 8 + 8 + 8 + 8;

/// A validated checkpoint: magic, version and checksum have been checked.
#[derive(Clone, PartialEq, Eq)]
pub struct Checkpoint {
    bytes: Vec<u8>,
}

impl std::fmt::Debug for Checkpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Checkpoint {{ {} bytes, t = {}, next sample {}, {} collisions }}",
            self.bytes.len(),
            self.time(),
            self.next_sample(),
            self.collisions()
        )
    }
}

impl Checkpoint {
    /// Checks bytes read back from storage; refuses a torn, damaged or foreign file.
    pub fn from_bytes(bytes: Vec<u8>) -> Result<Self, EngineError> {
        let bad = |why: &str| Err(EngineError::Checkpoint(why.to_string()));
        if bytes.len() < HEADER + 8 || &bytes[..8] != MAGIC {
            return bad("not an engine checkpoint (bad magic or too short)");
        }
        let version = version_of(&bytes);
        if !(OLDEST_READ_VERSION..=FORMAT_VERSION).contains(&version) {
            return Err(EngineError::Checkpoint(format!(
                "format version {version}, this build reads versions {OLDEST_READ_VERSION} to {FORMAT_VERSION}"
            )));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if hash64(body).to_le_bytes() != sum {
            return bad("checksum mismatch (torn or modified checkpoint)");
        }
        Ok(Self { bytes })
    }

    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes
    }

    pub fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }

    fn word(&self, at: usize) -> u64 {
        u64::from_le_bytes(self.bytes[at..at + 8].try_into().expect("8 bytes"))
    }

    /// The payload layout's version (see [`FORMAT_VERSION`]).
    pub fn version(&self) -> u32 {
        version_of(&self.bytes)
    }

    fn fingerprint(&self) -> u64 {
        self.word(12)
    }

    /// Simulation time the run had reached.
    pub fn time(&self) -> f64 {
        f64::from_bits(self.word(20))
    }

    /// Index (into the sample grid) of the next sample the run will take.
    pub fn next_sample(&self) -> usize {
        self.word(28) as usize
    }

    /// Collisions (contact onsets for the force-based scene) so far.
    pub fn collisions(&self) -> u64 {
        self.word(36)
    }

    /// Whether this checkpoint was taken by a run of `spec` with `seed`.
    pub fn belongs_to(&self, spec: &SceneSpec, seed: u64) -> bool {
        self.fingerprint() == fingerprint(spec, seed)
    }

    /// The scene state, after checking it belongs to (spec, seed).
    pub(crate) fn payload(&self, spec: &SceneSpec, seed: u64) -> Result<Reader<'_>, EngineError> {
        if !self.belongs_to(spec, seed) {
            return Err(EngineError::Checkpoint(
                "taken by a run of other parameters or another seed".into(),
            ));
        }
        Ok(Reader {
            rest: &self.bytes[HEADER..self.bytes.len() - 8],
            version: self.version(),
        })
    }
}

/// Decides when a run takes a checkpoint and receives it.
pub trait CheckpointSink {
    /// Called at every safe point; return true to have a checkpoint made now.
    /// Must be cheap (it is called every few events per particle).
    fn due(&mut self) -> bool;
    /// Receives the checkpoint requested by the last `due`. Storing it is the
    /// sink's business (the run goes on whatever happens to it).
    fn save(&mut self, checkpoint: Checkpoint);
}

/// A sink that never takes a checkpoint.
pub struct NoCheckpoints;

impl CheckpointSink for NoCheckpoints {
    fn due(&mut self) -> bool {
        false
    }
    fn save(&mut self, _: Checkpoint) {}
}

/// Takes a checkpoint from `make` if the sink wants one now.
pub(crate) fn offer(sink: &mut dyn CheckpointSink, make: impl FnOnce() -> Checkpoint) {
    if sink.due() {
        sink.save(make());
    }
}

/// Identifies (spec, seed): a hash of the spec's exact `Debug` text (every
/// f64 printed so that it round-trips) and the seed.
fn fingerprint(spec: &SceneSpec, seed: u64) -> u64 {
    let mut text = format!("{spec:?}").into_bytes();
    text.extend_from_slice(&seed.to_le_bytes());
    hash64(&text)
}

/// 64-bit hash of `bytes`: eight bytes per round, multiply then xorshift
/// (each round is a bijection of the state), a final avalanche.
fn hash64(bytes: &[u8]) -> u64 {
    const K: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut h = 0x243F_6A88_85A3_08D3 ^ bytes.len() as u64;
    let mut words = bytes.chunks_exact(8);
    for w in &mut words {
        h = (h ^ u64::from_le_bytes(w.try_into().expect("8 bytes"))).wrapping_mul(K);
        h ^= h >> 29;
    }
    let mut last = [0u8; 8];
    last[..words.remainder().len()].copy_from_slice(words.remainder());
    h = (h ^ u64::from_le_bytes(last)).wrapping_mul(K);
    // SplitMix64 finaliser.
    h ^= h >> 30;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 27;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^ (h >> 31)
}

/// Encodes a scene's state; [`Writer::finish`] adds header and checksum.
pub(crate) struct Writer(Vec<u8>);

impl Writer {
    /// A checkpoint of a run of (spec, seed) at simulation time `time`,
    /// about to advance towards sample `next_sample`.
    pub fn new(
        spec: &SceneSpec,
        seed: u64,
        time: f64,
        next_sample: usize,
        collisions: u64,
    ) -> Self {
        let mut w = Writer(Vec::with_capacity(1 << 16));
        w.0.extend_from_slice(MAGIC);
        w.0.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        w.u64(fingerprint(spec, seed));
        w.f64(time);
        w.u64(next_sample as u64);
        w.u64(collisions);
        debug_assert_eq!(w.0.len(), HEADER);
        w
    }

    pub fn finish(mut self) -> Checkpoint {
        let sum = hash64(&self.0);
        self.0.extend_from_slice(&sum.to_le_bytes());
        Checkpoint { bytes: self.0 }
    }

    pub fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    pub fn f64(&mut self, x: f64) {
        self.u64(x.to_bits());
    }
    pub fn bool(&mut self, x: bool) {
        self.0.push(u8::from(x));
    }
    pub fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.len(v.len());
        self.0.reserve(8 * v.len());
        for &x in v {
            self.f64(x);
        }
    }
    pub fn u32s(&mut self, v: &[u32]) {
        self.len(v.len());
        self.0.reserve(4 * v.len());
        for &x in v {
            self.0.extend_from_slice(&x.to_le_bytes());
        }
    }
    pub fn u64s(&mut self, v: &[u64]) {
        self.len(v.len());
        for &x in v {
            self.u64(x);
        }
    }
    pub fn u8s(&mut self, v: &[u8]) {
        self.len(v.len());
        self.0.extend_from_slice(v);
    }
    pub fn bools(&mut self, v: &[bool]) {
        self.len(v.len());
        self.0.extend(v.iter().map(|&b| u8::from(b)));
    }
    /// Fixed-size vectors, `D` components each.
    pub fn vectors<const D: usize>(&mut self, v: &[[f64; D]]) {
        self.len(v.len());
        self.0.reserve(8 * D * v.len());
        for x in v.iter().flatten() {
            self.f64(*x);
        }
    }
    /// A table of rows (histograms: one row per sample).
    pub fn rows(&mut self, v: &[Vec<f64>]) {
        self.len(v.len());
        for r in v {
            self.f64s(r);
        }
    }
    pub fn str(&mut self, s: &str) {
        self.u8s(s.as_bytes());
    }
    pub fn strs(&mut self, v: &[String]) {
        self.len(v.len());
        for s in v {
            self.str(s);
        }
    }
}

/// Decodes what a [`Writer`] wrote, in the same order.
pub(crate) struct Reader<'a> {
    rest: &'a [u8],
    /// The checkpoint's format version, for layouts that changed.
    pub version: u32,
}

/// The error for a checkpoint whose state does not decode.
pub(crate) fn malformed(what: &str) -> EngineError {
    EngineError::Checkpoint(format!("malformed state ({what})"))
}

fn flag(b: u8) -> Result<bool, EngineError> {
    match b {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(malformed("flag not 0 or 1")),
    }
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], EngineError> {
        if self.rest.len() < n {
            return Err(malformed("truncated"));
        }
        let (a, b) = self.rest.split_at(n);
        self.rest = b;
        Ok(a)
    }

    pub fn u64(&mut self) -> Result<u64, EngineError> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    pub fn f64(&mut self) -> Result<f64, EngineError> {
        self.u64().map(f64::from_bits)
    }
    pub fn bool(&mut self) -> Result<bool, EngineError> {
        flag(self.take(1)?[0])
    }
    /// A length whose items take at least `item` bytes each.
    pub fn len(&mut self, item: usize) -> Result<usize, EngineError> {
        let n = self.u64()?;
        if n.saturating_mul(item as u64) > self.rest.len() as u64 {
            return Err(malformed("length beyond the end"));
        }
        Ok(n as usize)
    }
    pub fn f64s(&mut self) -> Result<Vec<f64>, EngineError> {
        let n = self.len(8)?;
        let b = self.take(8 * n)?;
        Ok(b.chunks_exact(8)
            .map(|c| f64::from_bits(u64::from_le_bytes(c.try_into().expect("8 bytes"))))
            .collect())
    }
    pub fn u32s(&mut self) -> Result<Vec<u32>, EngineError> {
        let n = self.len(4)?;
        let b = self.take(4 * n)?;
        Ok(b.chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes")))
            .collect())
    }
    pub fn u64s(&mut self) -> Result<Vec<u64>, EngineError> {
        let n = self.len(8)?;
        (0..n).map(|_| self.u64()).collect()
    }
    pub fn u8s(&mut self) -> Result<Vec<u8>, EngineError> {
        let n = self.len(1)?;
        Ok(self.take(n)?.to_vec())
    }
    pub fn bools(&mut self) -> Result<Vec<bool>, EngineError> {
        self.u8s()?.into_iter().map(flag).collect()
    }
    pub fn vectors<const D: usize>(&mut self) -> Result<Vec<[f64; D]>, EngineError> {
        let n = self.len(8 * D)?;
        let b = self.take(8 * D * n)?;
        Ok(b.chunks_exact(8 * D)
            .map(|c| {
                let mut v = [0.0; D];
                for (k, x) in v.iter_mut().enumerate() {
                    let w = &c[8 * k..8 * k + 8];
                    *x = f64::from_bits(u64::from_le_bytes(w.try_into().expect("8 bytes")));
                }
                v
            })
            .collect())
    }
    pub fn rows(&mut self) -> Result<Vec<Vec<f64>>, EngineError> {
        let n = self.len(8)?;
        (0..n).map(|_| self.f64s()).collect()
    }
    pub fn str(&mut self) -> Result<String, EngineError> {
        String::from_utf8(self.u8s()?).map_err(|_| malformed("invalid UTF-8"))
    }
    pub fn strs(&mut self) -> Result<Vec<String>, EngineError> {
        let n = self.len(8)?;
        (0..n).map(|_| self.str()).collect()
    }

    /// Every byte was consumed.
    pub fn finish(self) -> Result<(), EngineError> {
        if self.rest.is_empty() {
            Ok(())
        } else {
            Err(malformed("trailing bytes"))
        }
    }
}

/// `v` if it has `n` items, else an error naming `what`.
pub(crate) fn exactly<T>(v: Vec<T>, n: usize, what: &str) -> Result<Vec<T>, EngineError> {
    if v.len() == n {
        Ok(v)
    } else {
        Err(malformed(&format!(
            "{what} has {} entries for {n}",
            v.len()
        )))
    }
}

/// `v` if it is empty (an optional array a scene does not use) or has `n` items.
pub(crate) fn empty_or<T>(v: Vec<T>, n: usize, what: &str) -> Result<Vec<T>, EngineError> {
    if v.is_empty() {
        Ok(v)
    } else {
        exactly(v, n, what)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::*;

    fn spec(side: f64) -> SceneSpec {
        SceneSpec::FreeCooling(FreeCoolingSpec {
            gas: GasSpec {
                dim: 2,
                side,
                phi: 0.1,
            },
            law: LawSpec::Smooth(Restitution::constant(0.9)),
            k0: None,
            grid: SampleGrid {
                t_max: 1.0,
                t_first: 0.1,
                samples: 3,
            },
            max_collisions: None,
            extras: Extras::default(),
        })
    }

    fn sample() -> Checkpoint {
        let mut w = Writer::new(&spec(20.0), 7, 1.5, 3, 99);
        w.f64s(&[1.0, f64::NAN, -0.0]);
        w.u32s(&[1, u32::MAX]);
        w.bools(&[true, false]);
        w.vectors(&[[1.0, 2.0], [3.0, 4.0]]);
        w.rows(&[vec![], vec![5.0]]);
        w.strs(&["note".into()]);
        w.bool(true);
        w.finish()
    }

    #[test]
    fn round_trip_is_bitwise() {
        let c = Checkpoint::from_bytes(sample().into_bytes()).unwrap();
        assert_eq!((c.time(), c.next_sample(), c.collisions()), (1.5, 3, 99));
        let mut r = c.payload(&spec(20.0), 7).unwrap();
        let f = r.f64s().unwrap();
        assert_eq!(f[1].to_bits(), f64::NAN.to_bits());
        assert_eq!(f[2].to_bits(), (-0.0f64).to_bits());
        assert_eq!(r.u32s().unwrap(), vec![1, u32::MAX]);
        assert_eq!(r.bools().unwrap(), vec![true, false]);
        assert_eq!(r.vectors::<2>().unwrap(), vec![[1.0, 2.0], [3.0, 4.0]]);
        assert_eq!(r.rows().unwrap(), vec![vec![], vec![5.0]]);
        assert_eq!(r.strs().unwrap(), vec!["note".to_string()]);
        assert!(r.bool().unwrap());
        r.finish().unwrap();
    }

    #[test]
    fn damage_and_foreign_runs_are_refused() {
        let good = sample().into_bytes();
        for k in [0, 9, 13, 40, good.len() / 2, good.len() - 1] {
            let mut b = good.clone();
            b[k] ^= 0x10;
            assert!(Checkpoint::from_bytes(b).is_err(), "flip at {k} accepted");
        }
        assert!(Checkpoint::from_bytes(good[..good.len() - 3].to_vec()).is_err());
        let c = Checkpoint::from_bytes(good).unwrap();
        assert!(c.payload(&spec(20.0), 8).is_err(), "another seed");
        assert!(c.payload(&spec(21.0), 7).is_err(), "another spec");
    }
}
