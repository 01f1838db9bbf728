//! `sweep export`: the ensemble file as CSV (one row per point, observable
//! and time: mean, stderr, n) or JSON (everything, including realizations),
//! for users without an HDF5 reader. Non-finite numbers become `null` in
//! JSON and `nan`/`inf` in CSV.

use crate::store::{Ensemble, PointData};
use serde_json::{json, Value};
use std::collections::BTreeSet;

fn num(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

fn nums(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| num(x)).collect())
}

fn point_json(p: &PointData) -> Value {
    json!({
        "id": p.id,
        "params": p.params,
        "N": p.n_particles,
        "n_realizations": p.n_realizations(),
        "time": nums(&p.time),
        "seeds": p.seeds,
        "engine_seeds": p.engine_seeds,
        "collisions": p.collisions,
        "events": p.events,
        "initial_collision_time": nums(&p.initial_collision_time),
        "wall_seconds": nums(&p.wall_seconds),
        // How far each realization got and why it ended: `time` and the
        // series hold the samples every one of them reached.
        "samples_reached": p.samples_reached,
        "realization_stops": p.stops,
        "notes": p.notes,
        "observables": p.observables.iter().map(|o| (o.name.clone(), json!({
            "mean": nums(&o.mean),
            "stderr": nums(&o.stderr),
            "realizations": o.realizations.iter().map(|r| nums(r)).collect::<Vec<_>>(),
        }))).collect::<serde_json::Map<_, _>>(),
        "histograms": p.histograms.iter().map(|h| (h.name.clone(), json!({
            "edges": nums(&h.edges),
            "mean": h.mean.iter().map(|r| nums(r)).collect::<Vec<_>>(),
            "stderr": h.stderr.iter().map(|r| nums(r)).collect::<Vec<_>>(),
        }))).collect::<serde_json::Map<_, _>>(),
    })
}

/// Selects one point (by id or unique id prefix) or all.
pub fn select<'a>(e: &'a Ensemble, point: Option<&str>) -> Result<Vec<&'a PointData>, String> {
    match point {
        None => Ok(e.points.iter().collect()),
        Some(id) => Ok(vec![by_prefix(&e.points, id)?]),
    }
}

/// The one point of `points` whose id starts with `prefix` (`--point` of
/// `export` and `plot`): none or several are refused, naming the ids. Plot
/// drew every match of an ambiguous prefix where export refused it (found
/// by a user audit).
pub fn by_prefix<'a>(points: &'a [PointData], prefix: &str) -> Result<&'a PointData, String> {
    let m: Vec<&PointData> = points.iter().filter(|p| p.id.starts_with(prefix)).collect();
    let ids = |ps: &mut dyn Iterator<Item = &PointData>| {
        ps.map(|p| p.id.as_str()).collect::<Vec<_>>().join(", ")
    };
    match m.len() {
        1 => Ok(m[0]),
        0 => Err(format!(
            "--point {prefix}: no point {prefix} in the file; points: {}",
            ids(&mut points.iter())
        )),
        n => Err(format!(
            "--point {prefix}: the prefix is ambiguous, {n} points match: {}; give more of the id",
            ids(&mut m.into_iter())
        )),
    }
}

/// The `/provenance` attributes, numbers as JSON numbers (`cpu_seconds`,
/// `resumed_jobs`: the reader holds every attribute as text, and they
/// came out as strings), times and hosts as strings.
fn provenance_json(e: &Ensemble) -> Value {
    e.provenance
        .iter()
        .map(|(k, v)| {
            use crate::store::prov::{CPU_SECONDS, RESUMED_JOBS};
            let numeric = [CPU_SECONDS, RESUMED_JOBS].contains(&k.as_str());
            let n = numeric
                .then(|| v.parse::<f64>().ok())
                .flatten()
                .filter(|x| x.is_finite());
            let value = match n {
                Some(x) if x.fract() == 0.0 && x.abs() < 9.0e15 => json!(x as i64),
                Some(x) => json!(x),
                None => json!(v),
            };
            (k.clone(), value)
        })
        .collect::<serde_json::Map<_, _>>()
        .into()
}

pub fn to_json(e: &Ensemble, points: &[&PointData]) -> String {
    let v = json!({
        "name": e.name,
        "scene": e.scene,
        "tool": e.tool,
        "git_commit": e.git_commit,
        "git_dirty": e.git_dirty,
        "rng_algorithm": e.rng_algorithm,
        "manifest": e.manifest,
        "manifest_sha256": e.manifest_sha256,
        "provenance": provenance_json(e),
        "points": points.iter().map(|p| point_json(p)).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&v).expect("json")
}

fn csv_field(v: &Value) -> String {
    match v {
        Value::String(s) if s.contains([',', '"', '\n']) => {
            format!("\"{}\"", s.replace('"', "\"\""))
        }
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

pub fn to_csv(points: &[&PointData]) -> String {
    let keys: BTreeSet<&str> = points
        .iter()
        .flat_map(|p| p.params.keys().map(String::as_str))
        .collect();
    let mut out = String::from("point");
    for k in &keys {
        out.push(',');
        out.push_str(k);
    }
    out.push_str(",N,observable,time,mean,stderr,n_realizations\n");
    for p in points {
        let params: String = keys
            .iter()
            .map(|k| format!(",{}", p.params.get(*k).map(csv_field).unwrap_or_default()))
            .collect();
        for o in &p.observables {
            for (i, t) in p.time.iter().enumerate() {
                out.push_str(&format!(
                    "{}{params},{},{},{t:e},{:e},{:e},{}\n",
                    p.id,
                    p.n_particles,
                    o.name,
                    o.mean[i],
                    o.stderr[i],
                    p.n_realizations()
                ));
            }
        }
    }
    out
}

/// What the chosen format leaves out of `points`, as a note for stderr:
/// CSV holds the time series only (histograms and snapshots are not rows of
/// one time), JSON all but the snapshots. `None` when nothing is left out.
pub fn left_out(points: &[&PointData], csv: bool) -> Option<String> {
    let mut missing: Vec<String> = vec![];
    if csv {
        let names: BTreeSet<&str> = points
            .iter()
            .flat_map(|p| p.histograms.iter().map(|h| h.name.as_str()))
            .collect();
        if !names.is_empty() {
            missing.push(format!(
                "the histograms {} (in the JSON export, --json)",
                names.into_iter().collect::<Vec<_>>().join(", ")
            ));
        }
    }
    let snapshots: usize = points.iter().map(|p| p.snapshots.len()).sum();
    if snapshots > 0 {
        missing.push(format!(
            "{snapshots} configuration snapshots (`sweep plot --snapshots`, or read the HDF5 file)"
        ));
    }
    (!missing.is_empty()).then(|| {
        format!(
            "note: the {} export leaves out {}",
            if csv { "CSV" } else { "JSON" },
            missing.join(" and ")
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::store::HistogramData;

    /// A user audit: an ambiguous prefix names the points it matches.
    #[test]
    fn a_point_prefix_must_match_one_point() {
        let p = |id: &str| {
            PointData::new(
                id.into(),
                Default::default(),
                "{}".into(),
                10,
                String::new(),
            )
        };
        let points = vec![p("5b34"), p("5efb"), p("6f50")];
        assert_eq!(by_prefix(&points, "5e").unwrap().id, "5efb");
        assert_eq!(
            by_prefix(&points, "5").unwrap_err(),
            "--point 5: the prefix is ambiguous, 2 points match: 5b34, 5efb; give more of the id"
        );
        assert_eq!(
            by_prefix(&points, "7").unwrap_err(),
            "--point 7: no point 7 in the file; points: 5b34, 5efb, 6f50"
        );
    }

    /// Found by a review: `export --csv` dropped the velocity and mass
    /// distributions without a word.
    #[test]
    fn exports_name_what_they_leave_out() {
        let mut p = PointData::new(
            "p".into(),
            Default::default(),
            "{}".into(),
            10,
            String::new(),
        );
        assert_eq!(left_out(&[&p], true), None);
        p.histograms.push(HistogramData {
            name: "velocity_distribution".into(),
            edges: vec![0.0, 1.0],
            mean: vec![vec![1.0]],
            stderr: vec![vec![0.0]],
            realizations: vec![],
        });
        let note = left_out(&[&p], true).unwrap();
        assert!(
            note.contains("CSV export leaves out the histograms velocity_distribution"),
            "{note}"
        );
        assert_eq!(left_out(&[&p], false), None);
    }
}
