//! Plans: validated points x seeds -> jobs with canonical, content-derived ids.
//!
//! * A point's **canonical parameters** are its effective parameters (after
//!   defaults) as a JSON object with sorted keys; numbers are stored as f64 and
//!   printed in shortest round-trip form, so `0.9`, `0.90` and `9e-1` give the
//!   same text; infinity is the string `"inf"`; integer-valued keys (`dim`,
//!   `samples`, ...) are integers.
//! * **Point id** = the first 16 hex digits of SHA-256(canonical parameters).
//! * **Job id** = `<point id>-<seed>` (seed in decimal).
//! * **Engine seed** = the first 8 bytes (little endian) of
//!   SHA-256(`"granular-sweep/engine-seed/v1:" + job id`): a realization is
//!   reproducible from its job id and parameters alone, and neighbouring
//!   seeds give unrelated random streams.
//!
//! Job order is deterministic: points in manifest order, seeds ascending
//! within a point. Everything downstream (sharding, assembly) uses it.

use crate::manifest::{Manifest, Scalar, Scene};
use engine::SceneSpec;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

/// Length of a point id in hex digits (64 bits).
pub const POINT_ID_LEN: usize = 16;

/// One parameter point of a plan.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub id: String,
    /// Effective parameters in table order (includes `scene`).
    pub params: Vec<(&'static str, Scalar)>,
    /// Canonical JSON of `params` (what `id` hashes).
    pub params_json: String,
    pub spec: SceneSpec,
    /// Number of particles, N = round(phi L^D / v_D).
    pub n_particles: usize,
    /// Seeds, ascending.
    pub seeds: Vec<u64>,
}

/// One realization to compute.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Job {
    /// Index into `Plan::points`.
    pub point: usize,
    pub seed: u64,
    pub id: String,
    pub engine_seed: u64,
}

/// A manifest turned into jobs.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub name: String,
    pub scene: Scene,
    pub points: Vec<Point>,
    pub jobs: Vec<Job>,
    pub warnings: Vec<String>,
}

/// Canonical JSON of a parameter list: sorted keys, normalised numbers.
pub fn canonical_json(params: &[(&'static str, Scalar)]) -> String {
    let mut m = BTreeMap::new();
    for (k, v) in params {
        let j = match v {
            Scalar::F(x) if x.is_infinite() && *x > 0.0 => serde_json::Value::from("inf"),
            Scalar::F(x) if x.is_infinite() => serde_json::Value::from("-inf"),
            // -0.0 and 0.0 mean the same parameter.
            Scalar::F(x) => serde_json::Value::from(if *x == 0.0 { 0.0 } else { *x }),
            Scalar::U(x) => serde_json::Value::from(*x),
            Scalar::B(x) => serde_json::Value::from(*x),
            Scalar::S(x) => serde_json::Value::from(x.clone()),
        };
        m.insert(*k, j);
    }
    serde_json::to_string(&m).expect("canonical params serialise")
}

fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// SHA-256 in hex of arbitrary text (manifest hashes).
pub fn hash_text(text: &str) -> String {
    sha256_hex(text.as_bytes())
}

/// Point id of canonical parameters.
pub fn point_id(params_json: &str) -> String {
    sha256_hex(params_json.as_bytes())[..POINT_ID_LEN].to_string()
}

pub fn job_id(point_id: &str, seed: u64) -> String {
    format!("{point_id}-{seed}")
}

/// The engine's u64 seed of a job, derived from its id alone.
pub fn engine_seed(job_id: &str) -> u64 {
    let d = Sha256::digest(format!("granular-sweep/engine-seed/v1:{job_id}").as_bytes());
    u64::from_le_bytes(d[..8].try_into().expect("8 bytes"))
}

/// Problems found when turning points into jobs.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct PlanError(pub String);

impl Plan {
    /// Assigns ids and lists jobs. Two manifest entries that describe the same
    /// point are refused (their seeds would be ambiguous).
    pub fn new(m: &Manifest) -> Result<Plan, PlanError> {
        let mut points: Vec<Point> = vec![];
        let mut where_from: BTreeMap<String, String> = BTreeMap::new();
        for ps in &m.points {
            let params_json = canonical_json(&ps.params);
            let id = point_id(&params_json);
            if let Some(prev) = where_from.get(&id) {
                return Err(PlanError(format!(
                    "{} and {} describe the same parameter point {params_json} (id {id}); list it once",
                    prev, ps.location
                )));
            }
            where_from.insert(id.clone(), ps.location.clone());
            let n_particles = match &ps.spec {
                SceneSpec::FreeCooling(fc) => fc.gas.n_particles(),
                _ => 0,
            };
            let mut seeds = ps.seeds.clone();
            seeds.sort_unstable();
            points.push(Point {
                id,
                params: ps.params.clone(),
                params_json,
                spec: ps.spec,
                n_particles,
                seeds,
            });
        }
        let mut jobs = vec![];
        for (i, p) in points.iter().enumerate() {
            for &seed in &p.seeds {
                let id = job_id(&p.id, seed);
                jobs.push(Job {
                    point: i,
                    seed,
                    engine_seed: engine_seed(&id),
                    id,
                });
            }
        }
        Ok(Plan {
            name: m.name.clone(),
            scene: m.scene,
            points,
            jobs,
            warnings: m.warnings.clone(),
        })
    }

    pub fn point_by_id(&self, id: &str) -> Option<&Point> {
        self.points.iter().find(|p| p.id == id)
    }

    /// Keys whose value differs between points (what labels a point), in table order.
    pub fn varying_keys(&self) -> Vec<&'static str> {
        let Some(first) = self.points.first() else {
            return vec![];
        };
        first
            .params
            .iter()
            .map(|(k, _)| *k)
            .filter(|k| {
                let v0 = first.param(k);
                self.points.iter().any(|p| p.param(k) != v0)
            })
            .collect()
    }
}

impl Point {
    /// An effective parameter by key.
    pub fn param(&self, key: &str) -> Option<&Scalar> {
        self.params.iter().find(|(k, _)| *k == key).map(|(_, v)| v)
    }

    /// `k=v` for the given keys.
    pub fn label(&self, keys: &[&str]) -> String {
        keys.iter()
            .filter_map(|k| self.param(k).map(|v| format!("{k}={v}")))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// Which of `n` shards a job at position `index` of the full job list belongs
/// to (0-based). Assignment by position in the full, deterministic job list
/// (not in the list of unfinished jobs) means shards started at different
/// times never overlap and never miss a job.
pub fn shard_of(index: usize, n: usize) -> usize {
    index % n
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(text: &str) -> Plan {
        Plan::new(&Manifest::from_json(text).unwrap()).unwrap()
    }

    #[test]
    fn numbers_normalised_in_ids() {
        let a = plan(
            r#"{"name":"a","scene":"free_cooling","dim":2,"L":20,"phi":0.1,"r":0.9,"delta":1e-4,"t_max":10,"seeds":1}"#,
        );
        let b = plan(
            r#"{"name":"b","seeds":[0],"scene":"free_cooling","dim":2.0,"L":20.0,"phi":1e-1,"r":9e-1,"delta":0.00010,"sigma":"inf","t_max":1e1,"samples":60}"#,
        );
        assert_eq!(a.points[0].id, b.points[0].id);
        assert_eq!(a.points[0].params_json, b.points[0].params_json);
        assert_eq!(a.jobs[0].engine_seed, b.jobs[0].engine_seed);
        assert_eq!(a.points[0].id.len(), POINT_ID_LEN);
        let c = plan(
            r#"{"name":"a","scene":"free_cooling","dim":2,"L":20,"phi":0.1,"r":0.91,"delta":1e-4,"t_max":10,"seeds":1}"#,
        );
        assert_ne!(a.points[0].id, c.points[0].id);
    }

    #[test]
    fn jobs_ordered_and_seeds_distinct() {
        let p = plan(
            r#"{"name":"a","scene":"free_cooling","dim":2,"L":[20,30],"phi":0.1,"r":0.9,"delta":1e-4,"t_max":10,"seeds":[3,1,2]}"#,
        );
        assert_eq!(p.jobs.len(), 6);
        assert_eq!(
            p.jobs.iter().map(|j| j.seed).collect::<Vec<_>>(),
            vec![1, 2, 3, 1, 2, 3]
        );
        let mut s: Vec<u64> = p.jobs.iter().map(|j| j.engine_seed).collect();
        s.sort_unstable();
        s.dedup();
        assert_eq!(s.len(), 6);
        assert!(p.jobs[0].id.ends_with("-1"));
    }

    #[test]
    fn duplicate_points_refused() {
        let m = Manifest::from_json(r#"{"name":"a","scene":"free_cooling","dim":2,"phi":0.1,"r":0.9,"delta":1e-4,"t_max":10,"seeds":1,"points":[{"L":20},{"L":20.0}]}"#).unwrap();
        let e = Plan::new(&m).unwrap_err().to_string();
        assert!(e.contains("points[0] and points[1]"), "{e}");
    }

    #[test]
    fn shards_partition() {
        let n = 3;
        let mut seen = [0; 10];
        for i in 0..n {
            for (k, s) in seen.iter_mut().enumerate() {
                if shard_of(k, n) == i {
                    *s += 1;
                }
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
    }
}
