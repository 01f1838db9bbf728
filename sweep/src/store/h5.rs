//! Writes and reads the HDF5 ensemble file (layout: see the `store` module).
//!
//! The writer is called by one thread only (hdf5-metno serialises every HDF5
//! call behind a global lock anyway). It writes `.<file>.tmp-<pid>` and
//! renames it, so readers never see a half-written ensemble. [`read_ensemble`] is the
//! reader other modules (status, export, plots, finite-size scaling) use.

use super::{mean_stderr, names, prov, root, JobRecord, LAYOUT, POINTS, PROVENANCE};
use crate::manifest::Scalar;
use crate::plan::Plan;
use crate::provenance;
use h5::types::VarLenUnicode;
use hdf5_metno as h5;
use std::collections::BTreeMap;
use std::path::Path;
use std::str::FromStr;

/// Failure to write or read an ensemble file.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct StoreError {
    pub path: String,
    pub message: String,
}

fn err(path: &Path, e: impl std::fmt::Display) -> StoreError {
    StoreError {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn vlu(s: &str) -> VarLenUnicode {
    // Interior NUL bytes cannot be stored in HDF5 strings.
    VarLenUnicode::from_str(&s.replace('\0', " ")).expect("string without NUL")
}

/// What every object of the ensemble file is created with, made once per
/// file instead of once per object: the property lists (shared by
/// reference; the builders still set on them what they set on fresh ones:
/// no time stamps, contiguous layout, intermediate groups) and the in-file
/// datatypes. Each object is the same as when built from scratch (the file
/// is the same, byte for byte); about 20% fewer HDF5 calls.
struct Kit {
    dcpl: h5::plist::DatasetCreate,
    dapl: h5::plist::DatasetAccess,
    lcpl: h5::plist::LinkCreate,
    gcpl: h5::plist::GroupCreate,
    f64_t: h5::Datatype,
    u64_t: h5::Datatype,
    u8_t: h5::Datatype,
    bool_t: h5::Datatype,
    str_t: h5::Datatype,
}

impl Kit {
    fn new() -> h5::Result<Self> {
        Ok(Kit {
            dcpl: h5::plist::DatasetCreate::build()
                .obj_track_times(false)
                .finish()?,
            dapl: h5::plist::DatasetAccess::try_new()?,
            lcpl: h5::plist::LinkCreate::try_new()?,
            gcpl: h5::plist::GroupCreate::build()
                .obj_track_times(false)
                .finish()?,
            f64_t: h5::Datatype::from_type::<f64>()?,
            u64_t: h5::Datatype::from_type::<u64>()?,
            u8_t: h5::Datatype::from_type::<u8>()?,
            bool_t: h5::Datatype::from_type::<bool>()?,
            str_t: h5::Datatype::from_type::<VarLenUnicode>()?,
        })
    }

    fn attr(&self, loc: &h5::Location, t: &h5::Datatype, name: &str) -> h5::Result<h5::Attribute> {
        loc.new_attr_builder().empty_as(t).shape(()).create(name)
    }

    fn attr_str(&self, loc: &h5::Location, name: &str, value: &str) -> h5::Result<()> {
        self.attr(loc, &self.str_t, name)?.write_scalar(&vlu(value))
    }

    fn attr_f64(&self, loc: &h5::Location, name: &str, value: f64) -> h5::Result<()> {
        self.attr(loc, &self.f64_t, name)?.write_scalar(&value)
    }

    fn attr_u64(&self, loc: &h5::Location, name: &str, value: u64) -> h5::Result<()> {
        self.attr(loc, &self.u64_t, name)?.write_scalar(&value)
    }

    fn attr_bool(&self, loc: &h5::Location, name: &str, value: bool) -> h5::Result<()> {
        self.attr(loc, &self.bool_t, name)?.write_scalar(&value)
    }

    /// A string array attribute.
    fn attr_strs(
        &self,
        loc: &h5::Location,
        name: &str,
        values: &[VarLenUnicode],
    ) -> h5::Result<()> {
        loc.new_attr_builder()
            .empty_as(&self.str_t)
            .shape(values.len())
            .create(name)?
            .write_raw(values)
    }

    fn dataset(
        &self,
        g: &h5::Group,
        t: &h5::Datatype,
        name: &str,
        shape: &[usize],
    ) -> h5::Result<h5::Dataset> {
        g.new_dataset_builder()
            .empty_as(t)
            .set_dcpl(&self.dcpl)
            .set_dapl(&self.dapl)
            .set_lcpl(&self.lcpl)
            .shape(shape.to_vec())
            .create(name)
    }

    fn ds_f64(&self, g: &h5::Group, name: &str, shape: &[usize], data: &[f64]) -> h5::Result<()> {
        self.dataset(g, &self.f64_t, name, shape)?.write_raw(data)
    }

    fn ds_u64(&self, g: &h5::Group, name: &str, data: &[u64]) -> h5::Result<()> {
        self.dataset(g, &self.u64_t, name, &[data.len()])?
            .write_raw(data)
    }

    fn ds_u8(&self, g: &h5::Group, name: &str, data: &[u8]) -> h5::Result<()> {
        self.dataset(g, &self.u8_t, name, &[data.len()])?
            .write_raw(data)
    }

    fn group(&self, parent: &h5::Group, name: &str) -> h5::Result<h5::Group> {
        parent
            .create_group_builder()
            .set_gcpl(&self.gcpl)
            .set_lcpl(&self.lcpl)
            .create(name)
    }
}

/// Writes the ensemble of `plan` from `records[i]` (the realizations of
/// `plan.points[i]`, sorted by seed) to `path`, atomically, through the
/// temporary [`ensemble_temporary`] (removed again if writing fails).
///
/// The caller holds the directory's exclusive lock (`sweep run`,
/// `sweep assemble`), so no other sweep writes this ensemble now.
pub fn write_ensemble(
    path: &Path,
    plan: &Plan,
    manifest_text: &str,
    records: &[Vec<JobRecord>],
) -> Result<(), StoreError> {
    let tmp = ensemble_temporary(path);
    // Removing the files of this pattern loses nothing: it is the
    // sweeps' own pattern for temporaries, hidden and ending in a
    // process id, and under the lock a file of it can only be the
    // temporary of an earlier assembly killed while writing (ours
    // included: in containers, pids repeat). Earlier versions wrote
    // `<file>.tmp` and deleted whatever had that name first, which may be
    // a user's file (a copy of the ensemble kept aside; found by an
    // audit); that name is left alone now. The file is then created with
    // O_EXCL, so nothing that appears at the name meanwhile is truncated.
    remove_stray_temporaries(path);
    let written = write_file(&tmp, plan, manifest_text, records)
        .map_err(|e| err(path, e))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| err(path, e)));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// Removes every temporary of the ensemble file `path`
/// (`.<file>.tmp-<pid>`, any pid): under the directory's exclusive lock
/// they are all left by assemblies that were killed while writing, each
/// as large as the ensemble. A full run's scan removes them too, but the
/// Slurm path (shards, then `sweep assemble`) makes no full run, so
/// without this they stayed, hidden, for good.
fn remove_stray_temporaries(path: &Path) {
    let (Some(dir), Some(name)) = (path.parent(), path.file_name()) else {
        return;
    };
    let name = name.to_string_lossy();
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    for f in super::dir::listing(dir) {
        if super::job::temporary_of(&f) == Some(&*name) {
            let _ = std::fs::remove_file(dir.join(f));
        }
    }
}

/// The temporary an ensemble file `DIR/<file>` is written to:
/// `DIR/.<file>.tmp-<pid>`, the pattern of the sweeps' other temporaries
/// (a full run's scan and `--fresh` remove stray ones in DIR).
pub fn ensemble_temporary(path: &Path) -> std::path::PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "ensemble".into(), |n| n.to_string_lossy());
    path.with_file_name(super::job::temporary_name(&name))
}

fn write_file(
    path: &Path,
    plan: &Plan,
    manifest_text: &str,
    records: &[Vec<JobRecord>],
) -> h5::Result<()> {
    let f = h5::File::with_options()
        .with_fcpl(|p| p.obj_track_times(false))
        .create_excl(path)?;
    let kit = Kit::new()?;
    kit.attr_str(&f, root::LAYOUT, LAYOUT)?;
    kit.attr_str(&f, root::NAME, &plan.name)?;
    kit.attr_str(&f, root::SCENE, plan.scene.name())?;
    kit.attr_str(&f, root::MANIFEST, manifest_text)?;
    kit.attr_str(
        &f,
        root::MANIFEST_SHA256,
        &crate::plan::hash_text(manifest_text),
    )?;
    kit.attr_str(&f, root::TOOL, &provenance::tool_description())?;
    kit.attr_str(&f, root::TOOL_VERSION, provenance::TOOL_VERSION)?;
    kit.attr_str(&f, root::GIT_COMMIT, provenance::GIT_COMMIT)?;
    kit.attr_str(&f, root::GIT_DIRTY, provenance::GIT_DIRTY)?;
    kit.attr_str(&f, root::RNG_ALGORITHM, engine::RNG_ALGORITHM)?;
    kit.attr_u64(&f, root::N_POINTS, plan.points.len() as u64)?;
    let ids: Vec<VarLenUnicode> = plan.points.iter().map(|p| vlu(&p.id)).collect();
    kit.attr_strs(&f, root::POINT_IDS, &ids)?;

    let all: Vec<&JobRecord> = records.iter().flatten().collect();
    let pg = kit.group(&f, PROVENANCE)?;
    kit.attr_str(&pg, prov::HOST, &provenance::host())?;
    let mut hosts: Vec<&str> = all.iter().map(|r| r.host.as_str()).collect();
    hosts.sort_unstable();
    hosts.dedup();
    kit.attr_str(&pg, prov::HOSTS, &hosts.join(","))?;
    kit.attr_str(
        &pg,
        prov::ASSEMBLED_AT,
        &provenance::rfc3339(provenance::unix_now()),
    )?;
    let first = all.iter().map(|r| r.started).fold(f64::INFINITY, f64::min);
    let last = all.iter().map(|r| r.finished).fold(0.0, f64::max);
    if first.is_finite() {
        kit.attr_str(&pg, prov::FIRST_JOB_STARTED, &provenance::rfc3339(first))?;
        kit.attr_str(&pg, prov::LAST_JOB_FINISHED, &provenance::rfc3339(last))?;
    }
    kit.attr_f64(
        &pg,
        prov::CPU_SECONDS,
        all.iter().map(|r| r.wall_seconds).sum(),
    )?;
    kit.attr_u64(
        &pg,
        prov::RESUMED_JOBS,
        all.iter().filter(|r| r.segments > 1).count() as u64,
    )?;

    let points = kit.group(&f, POINTS)?;
    for (i, (p, recs)) in plan.points.iter().zip(records).enumerate() {
        let g = kit.group(&points, &p.id)?;
        for (k, v) in &p.params {
            match v {
                // Infinite parameters (sigma = "inf", the cut-off model) are
                // written as in manifests, so the file holds no infinity.
                Scalar::F(x) if x.is_infinite() => {
                    kit.attr_str(&g, k, if *x > 0.0 { "inf" } else { "-inf" })?
                }
                Scalar::F(x) => kit.attr_f64(&g, k, *x)?,
                Scalar::U(x) => kit.attr_u64(&g, k, *x)?,
                Scalar::B(x) => kit.attr_bool(&g, k, *x)?,
                Scalar::S(x) => kit.attr_str(&g, k, x)?,
            }
        }
        kit.attr_u64(&g, names::N_PARTICLES, p.n_particles as u64)?;
        kit.attr_str(&g, names::PARAMS_JSON, &p.params_json)?;
        kit.attr_u64(&g, names::N_REALIZATIONS, recs.len() as u64)?;
        kit.attr_u64(&g, names::INDEX, i as u64)?;
        // Observables every realization has; job files of builds that
        // stored more (E of elastic explosions, K at beta = -1, before
        // session 9) must not block the ensemble: the rest is left out, and
        // said so.
        let common: Vec<&str> = recs.first().map_or(vec![], |r0| {
            r0.series
                .iter()
                .map(|(n, _)| n.as_str())
                .filter(|n| recs.iter().all(|r| r.series.iter().any(|(m, _)| m == n)))
                .collect()
        });
        let mut dropped: Vec<&str> = recs
            .iter()
            .flat_map(|r| r.series.iter().map(|(n, _)| n.as_str()))
            .filter(|n| !common.contains(n))
            .collect();
        dropped.sort_unstable();
        dropped.dedup();
        let dropped_note = (!dropped.is_empty()).then(|| {
            format!(
                "{} stored by only some realizations (job files of different builds?): left out",
                dropped.join(", ")
            )
        });
        // Each note once, with how many realizations gave it when not all
        // did (an audit read "melted" and "not yet an equilibrium fluid" in
        // one point's notes without knowing that 2 of 8 seeds said the first).
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for r in recs {
            let mut own: Vec<&str> = r.notes.iter().map(String::as_str).collect();
            own.sort_unstable();
            own.dedup();
            for n in own {
                *counts.entry(n).or_default() += 1;
            }
        }
        let notes: Vec<String> = counts
            .into_iter()
            .map(|(n, k)| {
                if k == recs.len() {
                    n.to_string()
                } else {
                    format!("{n} [{k} of {} realizations]", recs.len())
                }
            })
            .chain(dropped_note)
            .collect();
        kit.attr_str(&g, names::NOTES, &notes.join("\n"))?;
        let mut stops: BTreeMap<&str, usize> = BTreeMap::new();
        for r in recs {
            *stops.entry(r.stop.as_str()).or_default() += 1;
        }
        let stops: Vec<String> = stops.iter().map(|(k, n)| format!("{k}: {n}")).collect();
        kit.attr_str(&g, names::STOP, &stops.join(", "))?;

        // Every realization's time axis is a prefix of the point's grid. The
        // point keeps the samples that every realization reached (no padding,
        // no survivor bias); `samples_reached` and `realization_stops` say how
        // far each one got and why it ended.
        let Some(first) = recs.iter().max_by_key(|r| r.time.len()) else {
            continue;
        };
        if let Some(bad) = recs
            .iter()
            .find(|r| r.time[..] != first.time[..r.time.len()])
        {
            return Err(h5::Error::from(format!(
                "point {}: realization seed {} has a different time grid",
                p.id, bad.seed
            )));
        }
        let n_t = recs.iter().map(|r| r.time.len()).min().unwrap_or(0);
        kit.ds_f64(&g, names::TIME, &[n_t], &first.time[..n_t])?;
        kit.ds_u64(
            &g,
            names::SAMPLES_REACHED,
            &recs.iter().map(|r| r.time.len() as u64).collect::<Vec<_>>(),
        )?;
        let stops: Vec<VarLenUnicode> = recs.iter().map(|r| vlu(&r.stop)).collect();
        kit.attr_strs(&g, names::REALIZATION_STOPS, &stops)?;
        kit.ds_u64(
            &g,
            names::SEEDS,
            &recs.iter().map(|r| r.seed).collect::<Vec<_>>(),
        )?;
        kit.ds_u64(
            &g,
            names::ENGINE_SEEDS,
            &recs.iter().map(|r| r.engine_seed).collect::<Vec<_>>(),
        )?;
        kit.ds_u64(
            &g,
            names::COLLISIONS,
            &recs.iter().map(|r| r.collisions).collect::<Vec<_>>(),
        )?;
        kit.ds_u64(
            &g,
            names::EVENTS,
            &recs.iter().map(|r| r.events).collect::<Vec<_>>(),
        )?;
        let ict: Vec<f64> = recs.iter().map(|r| r.initial_collision_time).collect();
        kit.ds_f64(&g, names::INITIAL_COLLISION_TIME, &[recs.len()], &ict)?;
        let wall: Vec<f64> = recs.iter().map(|r| r.wall_seconds).collect();
        kit.ds_f64(&g, names::WALL_SECONDS, &[recs.len()], &wall)?;

        for name in &common {
            let rows: Vec<&[f64]> = recs
                .iter()
                .map(|r| {
                    r.series
                        .iter()
                        .find(|(n, _)| n == name)
                        .map(|(_, v)| v.as_slice())
                        .unwrap_or(&[])
                })
                .collect();
            if rows
                .iter()
                .zip(recs.iter())
                .any(|(r, rec)| r.len() != rec.time.len())
            {
                return Err(h5::Error::from(format!(
                    "point {}: observable {name} missing or of the wrong length in some realizations",
                    p.id
                )));
            }
            let rows: Vec<&[f64]> = rows.iter().map(|r| &r[..n_t]).collect();
            let og = kit.group(&g, name)?;
            kit.attr_str(&og, names::KIND, names::KIND_SERIES)?;
            let (mean, se) = mean_stderr(&rows);
            kit.ds_f64(&og, names::MEAN, &[n_t], &mean)?;
            kit.ds_f64(&og, names::STDERR, &[n_t], &se)?;
            let flat: Vec<f64> = rows.concat();
            kit.ds_f64(&og, names::REALIZATIONS, &[recs.len(), n_t], &flat)?;
        }
        for (name, edges, _) in &first.histograms {
            let n_b = edges.len().saturating_sub(1);
            let rows: Vec<Vec<f64>> = recs
                .iter()
                .map(|r| {
                    r.histograms
                        .iter()
                        .find(|(n, _, _)| n == name)
                        .map(|(_, _, v)| v.concat())
                        .unwrap_or_default()
                })
                .collect();
            if rows
                .iter()
                .zip(recs.iter())
                .any(|(r, rec)| r.len() != rec.time.len() * n_b)
            {
                return Err(h5::Error::from(format!(
                    "point {}: histogram {name} inconsistent between realizations",
                    p.id
                )));
            }
            let refs: Vec<&[f64]> = rows.iter().map(|r| &r[..n_t * n_b]).collect();
            let hg = kit.group(&g, name)?;
            kit.attr_str(&hg, names::KIND, names::KIND_HISTOGRAM)?;
            kit.ds_f64(&hg, names::EDGES, &[edges.len()], edges)?;
            let (mean, se) = mean_stderr(&refs);
            kit.ds_f64(&hg, names::MEAN, &[n_t, n_b], &mean)?;
            kit.ds_f64(&hg, names::STDERR, &[n_t, n_b], &se)?;
            let flat: Vec<f64> = refs.concat();
            kit.ds_f64(&hg, names::REALIZATIONS, &[recs.len(), n_t, n_b], &flat)?;
        }
        if recs.iter().any(|r| !r.snapshots.is_empty()) {
            let sg = kit.group(&g, names::SNAPSHOTS)?;
            for r in recs {
                let rg = kit.group(&sg, &format!("seed_{}", r.seed))?;
                kit.attr_u64(&rg, names::SEED, r.seed)?;
                for (k, (t, dim, pos, active)) in r.snapshots.iter().enumerate() {
                    let kg = kit.group(&rg, &format!("{k:04}"))?;
                    kit.attr_f64(&kg, names::SNAPSHOT_TIME, *t)?;
                    let n = active.len();
                    kit.ds_f64(&kg, names::POSITIONS, &[n, *dim as usize], pos)?;
                    kit.ds_u8(&kg, names::ACTIVE, active)?;
                }
            }
        }
    }
    f.close()?;
    Ok(())
}

/// One observable of a point: ensemble mean, standard error, every realization.
#[derive(Clone, Debug, PartialEq)]
pub struct Observable {
    pub name: String,
    pub mean: Vec<f64>,
    pub stderr: Vec<f64>,
    /// `realizations[k][t]`, rows in the order of `PointData::seeds`.
    pub realizations: Vec<Vec<f64>>,
}

/// A histogram observable: `mean[t][bin]`, `realizations[k][t][bin]`.
#[derive(Clone, Debug, PartialEq)]
pub struct HistogramData {
    pub name: String,
    pub edges: Vec<f64>,
    pub mean: Vec<Vec<f64>>,
    pub stderr: Vec<Vec<f64>>,
    pub realizations: Vec<Vec<Vec<f64>>>,
}

/// One configuration of one realization (explosion snapshots).
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotData {
    pub seed: u64,
    pub time: f64,
    pub dim: usize,
    /// `dim` coordinates per particle.
    pub positions: Vec<f64>,
    pub active: Vec<bool>,
}

/// One parameter point read back from an ensemble file.
#[derive(Clone, Debug, PartialEq)]
pub struct PointData {
    pub id: String,
    /// Effective parameters by key (numbers as JSON numbers, "inf" as a string).
    pub params: BTreeMap<String, serde_json::Value>,
    pub params_json: String,
    pub n_particles: u64,
    pub time: Vec<f64>,
    pub seeds: Vec<u64>,
    pub engine_seeds: Vec<u64>,
    pub collisions: Vec<u64>,
    pub events: Vec<u64>,
    pub initial_collision_time: Vec<f64>,
    pub wall_seconds: Vec<f64>,
    /// Samples each realization reached (row order of `seeds`); `time` has
    /// the smallest of them.
    pub samples_reached: Vec<u64>,
    /// Why each realization ended (`Completed`, `FrontReachedBoundary`, ...).
    pub stops: Vec<String>,
    pub observables: Vec<Observable>,
    pub histograms: Vec<HistogramData>,
    /// Configuration snapshots, by seed then time (empty unless asked for).
    pub snapshots: Vec<SnapshotData>,
    pub notes: String,
}

impl PointData {
    /// A point with its parameters and no data yet.
    pub fn new(
        id: String,
        params: BTreeMap<String, serde_json::Value>,
        params_json: String,
        n_particles: u64,
        notes: String,
    ) -> Self {
        PointData {
            id,
            params,
            params_json,
            n_particles,
            time: vec![],
            seeds: vec![],
            engine_seeds: vec![],
            collisions: vec![],
            events: vec![],
            initial_collision_time: vec![],
            wall_seconds: vec![],
            samples_reached: vec![],
            stops: vec![],
            observables: vec![],
            histograms: vec![],
            snapshots: vec![],
            notes,
        }
    }

    /// A numeric parameter (`"inf"` reads as infinity; `N` is the number
    /// of particles when no parameter of that name is stored).
    pub fn param_f64(&self, key: &str) -> Option<f64> {
        // N is derived (an attribute, not a manifest parameter), yet a size
        // as good as L: `plot --scale-x N^-1` said "N = absent".
        if key == "N" && !self.params.contains_key(key) {
            return Some(self.n_particles as f64);
        }
        match self.params.get(key)? {
            serde_json::Value::Number(n) => n.as_f64(),
            serde_json::Value::String(s) if s == "inf" => Some(f64::INFINITY),
            _ => None,
        }
    }

    pub fn observable(&self, name: &str) -> Option<&Observable> {
        self.observables.iter().find(|o| o.name == name)
    }

    pub fn n_realizations(&self) -> usize {
        self.seeds.len()
    }
}

/// The names of the observables any of `points` holds, sorted (for
/// messages that say what a file has instead of what was asked for).
pub fn observable_names<'a>(
    points: impl IntoIterator<Item = &'a PointData>,
) -> std::collections::BTreeSet<&'a str> {
    points
        .into_iter()
        .flat_map(|p| p.observables.iter().map(|o| o.name.as_str()))
        .collect()
}

/// When some but not all of `points` lack `observable`: which, and why
/// (their notes), for commands that then skip them (plot, fit). A scene
/// stores only what varies: a rough gas with beta = -1 keeps K = K0 and
/// has no K.
pub fn missing_at_some(points: &[&PointData], observable: &str) -> Option<String> {
    let missing: Vec<&PointData> = points
        .iter()
        .copied()
        .filter(|p| p.observable(observable).is_none())
        .collect();
    if missing.is_empty() || missing.len() == points.len() {
        return None;
    }
    let which: Vec<String> = missing
        .iter()
        .map(|p| {
            if p.notes.is_empty() {
                p.id.clone()
            } else {
                // The notes are one per line: on one line inside the brackets.
                let notes: Vec<&str> = p.notes.lines().filter(|l| !l.trim().is_empty()).collect();
                format!("{} ({})", p.id, notes.join("; "))
            }
        })
        .collect();
    Some(format!(
        "{observable} is not stored at {} of {} points, left out: {}",
        missing.len(),
        points.len(),
        which.join("; ")
    ))
}

/// An ensemble file read back.
#[derive(Clone, Debug, PartialEq)]
pub struct Ensemble {
    pub name: String,
    pub scene: String,
    pub manifest: String,
    pub manifest_sha256: String,
    pub tool: String,
    pub git_commit: String,
    pub git_dirty: String,
    pub rng_algorithm: String,
    /// Volatile provenance (`/provenance` attributes), as text.
    pub provenance: BTreeMap<String, String>,
    /// Points in manifest order.
    pub points: Vec<PointData>,
}

impl Ensemble {
    pub fn point(&self, id: &str) -> Option<&PointData> {
        self.points.iter().find(|p| p.id == id)
    }
}

fn read_str(loc: &h5::Location, name: &str) -> h5::Result<String> {
    Ok(loc
        .attr(name)?
        .read_scalar::<VarLenUnicode>()?
        .as_str()
        .to_string())
}

fn split(flat: Vec<f64>, row: usize) -> Vec<Vec<f64>> {
    if row == 0 {
        return vec![];
    }
    flat.chunks(row).map(<[f64]>::to_vec).collect()
}

/// The seeds each point of an ensemble file holds (`/points/<id>/seeds`,
/// ascending), read without the data: cheap enough to compare a file with
/// the job files of its directory.
pub fn ensemble_seeds(path: &Path) -> Result<BTreeMap<String, Vec<u64>>, StoreError> {
    require_ensemble_file(path)?;
    let read = || -> h5::Result<BTreeMap<String, Vec<u64>>> {
        let f = h5::File::open(path)?;
        let pts = f.group(POINTS)?;
        let mut out = BTreeMap::new();
        for id in pts.member_names()? {
            let g = pts.group(&id)?;
            let seeds = if g.link_exists(names::SEEDS) {
                g.dataset(names::SEEDS)?.read_raw()?
            } else {
                vec![]
            };
            out.insert(id, seeds);
        }
        Ok(out)
    };
    read().map_err(|e| err(path, e))
}

/// Reads an ensemble file written by [`write_ensemble`].
pub fn read_ensemble(path: &Path) -> Result<Ensemble, StoreError> {
    require_ensemble_file(path)?;
    read_file(path).map_err(|e| err(path, e))
}

/// What is wrong with `path` as an ensemble file before HDF5 opens it:
/// [`not_an_ensemble_file`], as a [`StoreError`].
pub fn require_ensemble_file(path: &Path) -> Result<(), StoreError> {
    match not_an_ensemble_file(path) {
        Some(message) => Err(err(path, message)),
        None => Ok(()),
    }
}

/// Why `path` cannot be an ensemble file (missing, a directory), or None
/// when it is a file. `fit`, `plot`, `bck` and `collapse` printed HDF5's
/// own message for a missing file ("H5Fopen(): unable to open file: unable
/// to open file: name = ..., errno = 2, ...") where `export` said "no such
/// file" (found by a user audit): every reader says this now.
pub fn not_an_ensemble_file(path: &Path) -> Option<String> {
    const GIVE: &str = "give an ensemble file DIR/<name>.h5";
    if path.is_dir() {
        Some(format!("is a directory ({GIVE})"))
    } else if !path.exists() {
        Some(format!("no such file ({GIVE})"))
    } else {
        None
    }
}

fn read_file(path: &Path) -> h5::Result<Ensemble> {
    let f = h5::File::open(path)?;
    let layout = read_str(&f, root::LAYOUT)?;
    if layout != LAYOUT {
        return Err(h5::Error::from(format!(
            "layout {layout:?} is not {LAYOUT:?} (written by another version of sweep)"
        )));
    }
    let mut provenance = BTreeMap::new();
    if let Ok(pg) = f.group(PROVENANCE) {
        for a in pg.attr_names()? {
            let at = pg.attr(&a)?;
            let v = match at.read_scalar::<VarLenUnicode>() {
                Ok(s) => s.as_str().to_string(),
                Err(_) => at
                    .read_scalar::<f64>()
                    .map(|x| x.to_string())
                    .unwrap_or_default(),
            };
            provenance.insert(a, v);
        }
    }
    let pts = f.group(POINTS)?;
    let mut points = vec![];
    for id in pts.member_names()? {
        let g = pts.group(&id)?;
        let params_json = read_str(&g, names::PARAMS_JSON)?;
        let params: BTreeMap<String, serde_json::Value> = serde_json::from_str(&params_json)
            .map_err(|e| h5::Error::from(format!("params_json of {id}: {e}")))?;
        let index = g.attr(names::INDEX)?.read_scalar::<u64>()?;
        let n_particles = g.attr(names::N_PARTICLES)?.read_scalar::<u64>()?;
        let notes = read_str(&g, names::NOTES).unwrap_or_default();
        let mut pd = PointData::new(id.clone(), params, params_json, n_particles, notes);
        if g.link_exists(names::TIME) {
            pd.time = g.dataset(names::TIME)?.read_raw()?;
            pd.seeds = g.dataset(names::SEEDS)?.read_raw()?;
            pd.engine_seeds = g.dataset(names::ENGINE_SEEDS)?.read_raw()?;
            pd.collisions = g.dataset(names::COLLISIONS)?.read_raw()?;
            pd.events = g.dataset(names::EVENTS)?.read_raw()?;
            pd.initial_collision_time = g.dataset(names::INITIAL_COLLISION_TIME)?.read_raw()?;
            pd.wall_seconds = g.dataset(names::WALL_SECONDS)?.read_raw()?;
            // Files written before issue 10 have neither (and NaN-padded rows).
            pd.samples_reached = match g.dataset(names::SAMPLES_REACHED) {
                Ok(d) => d.read_raw()?,
                Err(_) => vec![pd.time.len() as u64; pd.seeds.len()],
            };
            pd.stops = match g.attr(names::REALIZATION_STOPS) {
                Ok(a) => a
                    .read_raw::<VarLenUnicode>()?
                    .iter()
                    .map(|s| s.as_str().to_string())
                    .collect(),
                Err(_) => vec![String::new(); pd.seeds.len()],
            };
        }
        let n_t = pd.time.len();
        if let Ok(sg) = g.group(names::SNAPSHOTS) {
            let mut seeds = vec![];
            for rn in sg.member_names()? {
                let rg = sg.group(&rn)?;
                seeds.push((rg.attr(names::SEED)?.read_scalar::<u64>()?, rg));
            }
            seeds.sort_by_key(|(s, _)| *s);
            for (seed, rg) in seeds {
                for kn in rg.member_names()? {
                    let kg = rg.group(&kn)?;
                    let ds = kg.dataset(names::POSITIONS)?;
                    let dim = ds.shape().get(1).copied().unwrap_or(0);
                    let active: Vec<u8> = kg.dataset(names::ACTIVE)?.read_raw()?;
                    pd.snapshots.push(SnapshotData {
                        seed,
                        time: kg.attr(names::SNAPSHOT_TIME)?.read_scalar()?,
                        dim,
                        positions: ds.read_raw()?,
                        active: active.into_iter().map(|a| a != 0).collect(),
                    });
                }
            }
        }
        for m in g.member_names()? {
            if m == names::SNAPSHOTS {
                continue;
            }
            let Ok(og) = g.group(&m) else { continue };
            let kind = read_str(&og, names::KIND).unwrap_or_default();
            let mean: Vec<f64> = og.dataset(names::MEAN)?.read_raw()?;
            let stderr: Vec<f64> = og.dataset(names::STDERR)?.read_raw()?;
            let real: Vec<f64> = og.dataset(names::REALIZATIONS)?.read_raw()?;
            if kind == names::KIND_HISTOGRAM {
                let edges: Vec<f64> = og.dataset(names::EDGES)?.read_raw()?;
                let n_b = edges.len().saturating_sub(1);
                pd.histograms.push(HistogramData {
                    name: m,
                    edges,
                    mean: split(mean, n_b),
                    stderr: split(stderr, n_b),
                    realizations: split(real, n_t * n_b)
                        .into_iter()
                        .map(|r| split(r, n_b))
                        .collect(),
                });
            } else {
                pd.observables.push(Observable {
                    name: m,
                    mean,
                    stderr,
                    realizations: split(real, n_t),
                });
            }
        }
        points.push((index, pd));
    }
    points.sort_by_key(|(i, _)| *i);
    Ok(Ensemble {
        name: read_str(&f, root::NAME)?,
        scene: read_str(&f, root::SCENE)?,
        manifest: read_str(&f, root::MANIFEST)?,
        manifest_sha256: read_str(&f, root::MANIFEST_SHA256)?,
        tool: read_str(&f, root::TOOL)?,
        git_commit: read_str(&f, root::GIT_COMMIT)?,
        git_dirty: read_str(&f, root::GIT_DIRTY)?,
        rng_algorithm: read_str(&f, root::RNG_ALGORITHM)?,
        provenance,
        points: points.into_iter().map(|(_, p)| p).collect(),
    })
}
