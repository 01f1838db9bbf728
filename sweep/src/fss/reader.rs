//! Reading [`SizeSeries`] from ensemble HDF5 files, and writing files in the
//! same layout (for tests and for users who convert other codes' data).
//!
//! The layout (every name is a constant in [`layout`]):
//!
//! ```text
//! /points/<point-id>/                 group; attributes hold the parameters:
//!     @params_json                    JSON object string of all parameters
//!     @L, @phi, @r, ...               (also) one attribute per parameter
//!     time                            f64[n_t]
//!     <obs>/mean, <obs>/stderr        f64[n_t]
//!     <obs>/realizations              f64[n_seeds, n_t]
//! ```
//!
//! Only `time`, `<obs>/{mean,stderr,realizations}` and the parameters are
//! read, so files written by other codes work. Parameters come from
//! `params_json`; attributes fill in keys it lacks (or replace it when it
//! is absent). When `mean`/`stderr` are missing they are computed from the
//! realizations; when `realizations` is missing the bootstrap becomes
//! parametric. The system size is the parameter `L`, or any parameter
//! raised to a power ([`read_file_sized`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hdf5::types::{FixedAscii, FixedUnicode, TypeDescriptor, VarLenAscii, VarLenUnicode};
use hdf5_metno as hdf5;

use super::data::{mean_stderr, normalise_value, SizeParam, SizeSeries};
use super::FssError;

/// Every path and attribute name of the layout.
pub mod layout {
    /// Group holding one subgroup per parameter point.
    pub const POINTS: &str = "points";
    /// Sample times of a point, f64[n_t].
    pub const TIME: &str = "time";
    /// `<obs>/mean`, f64[n_t].
    pub const MEAN: &str = "mean";
    /// `<obs>/stderr`, f64[n_t].
    pub const STDERR: &str = "stderr";
    /// `<obs>/realizations`, f64[n_seeds, n_t].
    pub const REALIZATIONS: &str = "realizations";
    /// Attribute with a JSON object of all parameters.
    pub const PARAMS_JSON: &str = "params_json";
    /// The parameter that is the system size.
    pub const SIZE: &str = "L";
}

/// The series of a point group (members with a `mean` and no `edges`),
/// for the histogram hint.
fn series_names(g: &hdf5::Group) -> Vec<String> {
    g.member_names()
        .unwrap_or_default()
        .into_iter()
        .filter(|n| {
            g.group(n).is_ok_and(|m| {
                m.link_exists(layout::MEAN) && !m.link_exists(crate::store::names::EDGES)
            })
        })
        .collect()
}

fn read_err(path: &Path, message: impl Into<String>) -> FssError {
    FssError::Read {
        path: path.display().to_string(),
        message: message.into(),
    }
}

fn attr_string(a: &hdf5::Attribute) -> Option<String> {
    match a.dtype().ok()?.to_descriptor().ok()? {
        TypeDescriptor::VarLenUnicode => a
            .read_scalar::<VarLenUnicode>()
            .ok()
            .map(|s| s.as_str().to_string()),
        TypeDescriptor::VarLenAscii => a
            .read_scalar::<VarLenAscii>()
            .ok()
            .map(|s| s.as_str().to_string()),
        TypeDescriptor::FixedAscii(_) => a
            .read_scalar::<FixedAscii<4096>>()
            .ok()
            .map(|s| s.as_str().to_string()),
        TypeDescriptor::FixedUnicode(_) => a
            .read_scalar::<FixedUnicode<4096>>()
            .ok()
            .map(|s| s.as_str().to_string()),
        TypeDescriptor::Float(_) => a
            .read_scalar::<f64>()
            .ok()
            .map(|v| normalise_value(&v.to_string())),
        TypeDescriptor::Integer(_) => a.read_scalar::<i64>().ok().map(|v| v.to_string()),
        TypeDescriptor::Unsigned(_) => a.read_scalar::<u64>().ok().map(|v| v.to_string()),
        TypeDescriptor::Boolean => a.read_scalar::<bool>().ok().map(|v| v.to_string()),
        _ => None,
    }
}

fn json_value(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => normalise_value(s),
        serde_json::Value::Number(n) => normalise_value(&n.to_string()),
        other => other.to_string(),
    }
}

/// Parameters of one point group.
fn read_params(path: &Path, g: &hdf5::Group) -> Result<BTreeMap<String, String>, FssError> {
    let mut params = BTreeMap::new();
    let names = g
        .attr_names()
        .map_err(|e| read_err(path, format!("{}: {e}", g.name())))?;
    if names.iter().any(|n| n == layout::PARAMS_JSON) {
        let text = g
            .attr(layout::PARAMS_JSON)
            .ok()
            .and_then(|a| attr_string(&a))
            .ok_or_else(|| {
                read_err(
                    path,
                    format!(
                        "{}: attribute {} is not a string",
                        g.name(),
                        layout::PARAMS_JSON
                    ),
                )
            })?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
            read_err(
                path,
                format!(
                    "{}: attribute {} is not valid JSON: {e}",
                    g.name(),
                    layout::PARAMS_JSON
                ),
            )
        })?;
        let obj = v.as_object().ok_or_else(|| {
            read_err(
                path,
                format!(
                    "{}: attribute {} must be a JSON object",
                    g.name(),
                    layout::PARAMS_JSON
                ),
            )
        })?;
        for (k, v) in obj {
            params.insert(k.clone(), json_value(v));
        }
    }
    for n in names.iter().filter(|n| *n != layout::PARAMS_JSON) {
        if params.contains_key(n) {
            continue;
        }
        if let Some(v) = g.attr(n).ok().and_then(|a| attr_string(&a)) {
            params.insert(n.clone(), normalise_value(&v));
        }
    }
    Ok(params)
}

fn read_vec(path: &Path, g: &hdf5::Group, name: &str) -> Result<Option<Vec<f64>>, FssError> {
    if !g.link_exists(name) {
        return Ok(None);
    }
    let d = g
        .dataset(name)
        .map_err(|e| read_err(path, format!("{}/{name}: {e}", g.name())))?;
    d.read_raw::<f64>()
        .map(Some)
        .map_err(|e| read_err(path, format!("{}/{name}: {e}", g.name())))
}

/// Read every point of `path` that has `observable`; points without it
/// are listed in the second return value (so a caller can say so).
pub fn read_file(
    path: &Path,
    observable: &str,
) -> Result<(Vec<SizeSeries>, Vec<String>), FssError> {
    read_file_sized(path, observable, &SizeParam::default())
}

/// [`read_file`] with another parameter as the size (`size`); points whose
/// value cannot be a size (<= 0, e.g. lambda = 0 for `lambda^-1`) are
/// skipped and listed.
pub fn read_file_sized(
    path: &Path,
    observable: &str,
    size: &SizeParam,
) -> Result<(Vec<SizeSeries>, Vec<String>), FssError> {
    if let Some(message) = crate::store::not_an_ensemble_file(path) {
        return Err(read_err(path, message));
    }
    let file =
        hdf5::File::open(path).map_err(|e| read_err(path, format!("cannot open as HDF5: {e}")))?;
    let points = file.group(layout::POINTS).map_err(|_| {
        read_err(
            path,
            format!(
                "no group /{} (expected /{}/<point-id>/...)",
                layout::POINTS,
                layout::POINTS
            ),
        )
    })?;
    let mut ids = points
        .member_names()
        .map_err(|e| read_err(path, e.to_string()))?;
    ids.sort();
    let mut out = Vec::new();
    let mut skipped = Vec::new();
    for id in ids {
        let g = match points.group(&id) {
            Ok(g) => g,
            Err(_) => continue,
        };
        let source = format!("{}:/{}/{id}", path.display(), layout::POINTS);
        if !g.link_exists(observable) {
            skipped.push(format!("{source} (no {observable})"));
            continue;
        }
        let og = g
            .group(observable)
            .map_err(|e| read_err(path, format!("/{}/{id}/{observable}: {e}", layout::POINTS)))?;
        // A histogram (`edges`, realizations [n_seeds, n_t, n_bins]) is not
        // a curve to collapse; without this its shape was reported as if
        // the file were malformed (found by a review).
        if og.link_exists(crate::store::names::EDGES) {
            return Err(read_err(
                path,
                format!(
                    "/{}/{id}/{observable} {}",
                    layout::POINTS,
                    crate::store::histogram_is_not_a_series_in(
                        "collapse",
                        observable,
                        series_names(&g).iter().map(String::as_str)
                    )
                ),
            ));
        }
        let time = read_vec(path, &g, layout::TIME)?.ok_or_else(|| {
            read_err(
                path,
                format!("/{}/{id}: no dataset {}", layout::POINTS, layout::TIME),
            )
        })?;
        let n_t = time.len();
        let realizations = if og.link_exists(layout::REALIZATIONS) {
            let d = og.dataset(layout::REALIZATIONS).map_err(|e| {
                read_err(
                    path,
                    format!("{source}/{observable}/{}: {e}", layout::REALIZATIONS),
                )
            })?;
            let shape = d.shape();
            let flat = d.read_raw::<f64>().map_err(|e| {
                read_err(
                    path,
                    format!("{source}/{observable}/{}: {e}", layout::REALIZATIONS),
                )
            })?;
            let ok = match shape.as_slice() {
                [_, nt] => *nt == n_t,
                [nt] => *nt == n_t,
                _ => false,
            };
            if !ok {
                return Err(read_err(
                    path,
                    format!(
                        "/{}/{id}/{observable}/{} has shape {shape:?}, expected [n_seeds, {n_t}]",
                        layout::POINTS,
                        layout::REALIZATIONS
                    ),
                ));
            }
            if n_t == 0 {
                Vec::new()
            } else {
                flat.chunks(n_t).map(|c| c.to_vec()).collect()
            }
        } else {
            Vec::new()
        };
        let mean = read_vec(path, &og, layout::MEAN)?;
        let stderr = read_vec(path, &og, layout::STDERR)?;
        let (mean, stderr) = match (mean, stderr) {
            (Some(m), Some(s)) => (m, s),
            _ if !realizations.is_empty() => mean_stderr(&realizations, n_t),
            _ => {
                return Err(read_err(
                    path,
                    format!(
                        "/{}/{id}/{observable}: needs {} and {} (or {})",
                        layout::POINTS,
                        layout::MEAN,
                        layout::STDERR,
                        layout::REALIZATIONS
                    ),
                ))
            }
        };
        let params = read_params(path, &g)?;
        let value = params
            .get(&size.key)
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| {
                read_err(
                    path,
                    format!(
                        "/{}/{id}: no numeric parameter {} (system size) in {} or the attributes",
                        layout::POINTS,
                        size.key,
                        layout::PARAMS_JSON
                    ),
                )
            })?;
        let Some(l) = size.size_of(value) else {
            skipped.push(format!(
                "{source} ({} = {value} cannot be a size)",
                size.key
            ));
            continue;
        };
        let s = SizeSeries {
            l,
            time,
            mean,
            stderr,
            realizations,
            params,
            source,
        };
        s.validate()?;
        out.push(s);
    }
    Ok((out, skipped))
}

/// Read `observable` from every file; see [`read_file`].
pub fn read_files(
    paths: &[PathBuf],
    observable: &str,
) -> Result<(Vec<SizeSeries>, Vec<String>), FssError> {
    read_files_sized(paths, observable, &SizeParam::default())
}

/// [`read_files`] with another parameter as the size; see [`read_file_sized`].
pub fn read_files_sized(
    paths: &[PathBuf],
    observable: &str,
    size: &SizeParam,
) -> Result<(Vec<SizeSeries>, Vec<String>), FssError> {
    let mut all = Vec::new();
    let mut skipped = Vec::new();
    for p in paths {
        let (s, k) = read_file_sized(p, observable, size)?;
        all.extend(s);
        skipped.extend(k);
    }
    Ok((all, skipped))
}

fn write_err(path: &Path, e: impl std::fmt::Display) -> FssError {
    read_err(path, format!("writing: {e}"))
}

/// Write `points` (point id, series) as `observable` into a new file at
/// `path` in the documented layout; parameters go both into `params_json`
/// and into one attribute each (numeric when they parse as numbers).
pub fn write_file(
    path: &Path,
    observable: &str,
    points: &[(String, SizeSeries)],
) -> Result<(), FssError> {
    let file = hdf5::File::create(path).map_err(|e| write_err(path, e))?;
    let root = file
        .create_group(layout::POINTS)
        .map_err(|e| write_err(path, e))?;
    for (id, s) in points {
        let g = root.create_group(id).map_err(|e| write_err(path, e))?;
        let mut params = s.params.clone();
        params
            .entry(layout::SIZE.to_string())
            .or_insert_with(|| normalise_value(&s.l.to_string()));
        let json: serde_json::Map<String, serde_json::Value> = params
            .iter()
            .map(|(k, v)| {
                let val = match v.parse::<f64>() {
                    Ok(x) if x.is_finite() => serde_json::Number::from_f64(x)
                        .map(serde_json::Value::Number)
                        .unwrap_or_else(|| serde_json::Value::String(v.clone())),
                    _ => serde_json::Value::String(v.clone()),
                };
                (k.clone(), val)
            })
            .collect();
        let text = serde_json::Value::Object(json).to_string();
        let vs: VarLenUnicode = text
            .parse()
            .map_err(|e| write_err(path, format!("{e:?}")))?;
        g.new_attr::<VarLenUnicode>()
            .create(layout::PARAMS_JSON)
            .and_then(|a| a.write_scalar(&vs))
            .map_err(|e| write_err(path, e))?;
        for (k, v) in &params {
            match v.parse::<f64>() {
                Ok(x) => g
                    .new_attr::<f64>()
                    .create(k.as_str())
                    .and_then(|a| a.write_scalar(&x))
                    .map_err(|e| write_err(path, e))?,
                Err(_) => {
                    let vs: VarLenUnicode =
                        v.parse().map_err(|e| write_err(path, format!("{e:?}")))?;
                    g.new_attr::<VarLenUnicode>()
                        .create(k.as_str())
                        .and_then(|a| a.write_scalar(&vs))
                        .map_err(|e| write_err(path, e))?
                }
            }
        }
        g.new_dataset_builder()
            .with_data(&s.time)
            .create(layout::TIME)
            .map_err(|e| write_err(path, e))?;
        let og = g.create_group(observable).map_err(|e| write_err(path, e))?;
        og.new_dataset_builder()
            .with_data(&s.mean)
            .create(layout::MEAN)
            .map_err(|e| write_err(path, e))?;
        og.new_dataset_builder()
            .with_data(&s.stderr)
            .create(layout::STDERR)
            .map_err(|e| write_err(path, e))?;
        if !s.realizations.is_empty() {
            let flat: Vec<f64> = s.realizations.iter().flatten().copied().collect();
            og.new_dataset::<f64>()
                .shape((s.realizations.len(), s.time.len()))
                .create(layout::REALIZATIONS)
                .and_then(|d| d.write_raw(&flat))
                .map_err(|e| write_err(path, e))?;
        }
    }
    Ok(())
}
