//! Manifests: raw JSON text -> validated parameter points, in two phases.
//!
//! **Phase 1, [`RawManifest::parse`]**: syntax (with line and column), the
//! shape of the document, unknown keys (with the nearest known key as a
//! suggestion), value types, and keys that belong to another scene. Nothing
//! here knows physical ranges.
//!
//! **Phase 2, [`RawManifest::expand`]**: every grid (cartesian product of the
//! list-valued keys) and every explicit `points` entry becomes one
//! [`PointSpec`]: defaults applied, an `engine::SceneSpec` built, and
//! `SceneSpec::validate` asked for ranges. The engine is the single source of
//! truth for allowed ranges; this module only adds what the engine cannot
//! know (keys, types, scenes, seeds, missing keys).
//!
//! Both phases collect *every* problem before failing, one [`Problem`] per
//! cause; identical problems arising in many grid points are reported once.
//!
//! ## Keys
//! [`KEYS`] is the table of every scene parameter: name, type, the scenes it
//! belongs to, unit and meaning. Adding a scene is a table entry per new key
//! plus one `build_*` function mapping keys onto the engine's spec. The
//! structural keys are `name` (string, used as the output file name),
//! `scene`, `seeds` (a count `n`, meaning seeds 0..n, or a list of distinct
//! non-negative integers), `points` (a list of objects, each overriding the
//! top-level keys and expanded as its own grid) and `description` (free text).
//!
//! ## Defaults (free cooling)
//! * `delta` = 0 (constant restitution); when `r < 1` this warns that
//!   inelastic collapse is possible.
//! * `sigma` = "inf" (the cut-off model).
//! * `samples` = 60 log-spaced times after t = 0.
//! * `t_first` = min(0.1 tau_E, t_max / 1000), with tau_E = 1/omega_E the
//!   Enskog mean free time at T(0) = 1: omega_E = 2 n g2 sqrt(pi) (2D),
//!   4 n g2 sqrt(pi) (3D), g2 the Enskog contact value (physics.md section 8).
//! * rough particles (`beta` given): `q` = 1/2 (2D, disk) or 2/5 (3D, sphere),
//!   `K0` = 1.
//! * `clusters`, `velocity_distribution` = false; `max_collisions` = no limit.
//!
//! ## Defaults (explosion)
//! * `dim` = 2, `phi` = 0.2, `v0` = 1, `delta` = 1e-4, `sigma` = "inf",
//!   `samples` = 60, `t_first` = t_max / 1000. `L`, `r` and `t_max` are required.
//! * `lambda` = 0 (gas at rest), `kappa` absent (no hopping), `n_check` = 100
//!   (recorded only with `kappa`), `snapshots` = 0.
//!
//! ## Defaults (aggregation)
//! * `rotation` = false, `q` = 1/2 (2D) or 2/5 (3D), `K0` absent (no initial
//!   spin; only with rotation), `samples` = 60, `t_first` = t_max / 1000.
//!   `dim`, `L`, `phi`, `t_max` are required.
//!
//! ## Defaults (viscoelastic explosion; lengths in particle radii)
//! * `dim` = 2, `phi` = 0.2, `v0` = 1, `rho` = 1e4, `A` = 0.028, `h` = 0.005,
//!   `integrator` = "rk4", `samples` = 60, `t_first` = t_max / 1000,
//!   `snapshots` = 0.
//!   `L`, `t_max` are required.

use engine::soft::{Integrator, ViscoelasticSpec};
use engine::spec::{
    AggregationSpec, ExplosionSpec, Extras, FreeCoolingSpec, GasSpec, LawSpec, Restitution,
    SampleGrid, SceneSpec,
};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;

/// Every scene a manifest can name. Scenes the engine does not run yet are
/// known here so that their keys are recognised and refused with a clear message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Scene {
    FreeCooling,
    Aggregation,
    Explosion,
    ViscoelasticExplosion,
}

impl Scene {
    pub const ALL: &'static [Scene] = &[
        Scene::FreeCooling,
        Scene::Aggregation,
        Scene::Explosion,
        Scene::ViscoelasticExplosion,
    ];

    /// The manifest spelling, e.g. `free_cooling`.
    pub fn name(self) -> &'static str {
        match self {
            Scene::FreeCooling => "free_cooling",
            Scene::Aggregation => "aggregation",
            Scene::Explosion => "explosion",
            Scene::ViscoelasticExplosion => "viscoelastic_explosion",
        }
    }

    pub fn from_name(s: &str) -> Option<Scene> {
        Scene::ALL.iter().copied().find(|sc| sc.name() == s)
    }

    /// Whether the engine can run this scene yet.
    pub fn implemented(self) -> bool {
        true
    }
}

impl fmt::Display for Scene {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The JSON type a key accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A finite JSON number.
    Float,
    /// A JSON number, or the string "inf" for infinity.
    FloatOrInf,
    /// A non-negative integer (JSON numbers like `2` or `2.0`).
    Count,
    Bool,
    /// One of a fixed set of strings.
    Choice(&'static [&'static str]),
}

impl Kind {
    fn describe(self) -> String {
        match self {
            Kind::Float => "a number".into(),
            Kind::FloatOrInf => "a number, \"inf\" or \"infinity\"".into(),
            Kind::Count => "a non-negative integer".into(),
            Kind::Bool => "true or false".into(),
            Kind::Choice(c) => format!(
                "one of {}",
                c.iter()
                    .map(|s| format!("\"{s}\""))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// One scene parameter a manifest may give.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    pub name: &'static str,
    pub kind: Kind,
    /// The scenes this key is a parameter of.
    pub scenes: &'static [Scene],
    /// Unit and meaning, for `sweep check` and error messages.
    pub doc: &'static str,
}

use Scene::{Aggregation as AG, Explosion as EX, FreeCooling as FC, ViscoelasticExplosion as VE};

/// Every scene parameter. Order matters: grids expand in this order (the
/// last listed key varies fastest) and `sweep check` prints in this order.
pub const KEYS: &[Key] = &[
    Key {
        name: "dim",
        kind: Kind::Count,
        scenes: &[FC, AG, EX, VE],
        doc: "dimension: 2 (disks) or 3 (spheres); required in free cooling and aggregation, default 2 in explosions",
    },
    Key {
        name: "L",
        kind: Kind::Float,
        scenes: &[FC, AG, EX, VE],
        doc: "box side in particle diameters (viscoelastic_explosion: in radii)",
    },
    Key {
        name: "phi",
        kind: Kind::Float,
        scenes: &[FC, AG, EX, VE],
        doc: "volume fraction N v_D / L^D; required in free cooling and aggregation, default 0.2 in explosions",
    },
    Key {
        name: "r",
        kind: Kind::Float,
        scenes: &[FC, EX],
        doc: "normal restitution of fast collisions, 0..=1",
    },
    Key {
        name: "delta",
        kind: Kind::Float,
        scenes: &[FC, EX],
        doc: "restitution cross-over normal speed, >= 0 (free_cooling: initial thermal speed units, default 0, warns when r < 1; explosion: default 1e-4, speed units with v0 = 1 by default)",
    },
    Key {
        name: "sigma",
        kind: Kind::FloatOrInf,
        scenes: &[FC, EX],
        doc: "sharpness of the cross-over, > 0; \"inf\" = cut-off model (default)",
    },
    Key {
        name: "beta",
        kind: Kind::Float,
        scenes: &[FC],
        doc: "tangential restitution -1..=1; giving it makes particles rough (-1: spins never change, run as smooth, no K stored)",
    },
    Key {
        name: "q",
        kind: Kind::Float,
        scenes: &[FC, AG],
        doc: "reduced moment of inertia I/(m d^2/4), 0 < q <= 2/3; default 1/2 (2D), 2/5 (3D)",
    },
    Key {
        name: "K0",
        kind: Kind::Float,
        scenes: &[FC, AG],
        doc: "initial rotational temperature, >= 0; free cooling (rough only): default 1; aggregation (rotation only): default 0",
    },
    Key {
        name: "rotation",
        kind: Kind::Bool,
        scenes: &[AG],
        doc: "aggregates carry angular momentum; default false",
    },
    Key {
        name: "v0",
        kind: Kind::Float,
        scenes: &[EX, VE],
        doc: "speed of the impulse particles; default 1",
    },
    Key {
        name: "lambda",
        kind: Kind::Float,
        scenes: &[EX],
        doc: "ambient thermal speed / v0; default 0 (gas at rest)",
    },
    Key {
        name: "kappa",
        kind: Kind::Float,
        scenes: &[EX],
        doc: "hopping threshold, >= 0 (2D): a crowded moving particle leaves once it moves ahead of its \
              neighbourhood's mean velocity v_cm, along v_cm, by more than kappa |v_cm| (absent = no hopping)",
    },
    Key {
        name: "n_check",
        kind: Kind::Count,
        scenes: &[EX],
        doc: "collisions between hopping checks (only with kappa); default 100",
    },
    Key {
        name: "rho",
        kind: Kind::Float,
        scenes: &[VE],
        doc: "elastic constant of the Hertz force; default 1e4",
    },
    Key {
        name: "A",
        kind: Kind::Float,
        scenes: &[VE],
        doc: "dissipative constant (time); default 0.028",
    },
    Key {
        name: "h",
        kind: Kind::Float,
        scenes: &[VE],
        doc: "integration time step; default 0.005",
    },
    Key {
        name: "integrator",
        kind: Kind::Choice(&["rk4", "verlet"]),
        scenes: &[VE],
        doc: "integration scheme; default \"rk4\"",
    },
    Key {
        name: "snapshots",
        kind: Kind::Count,
        scenes: &[EX, VE],
        doc: "configurations (positions, activity) kept per realization at log-spaced sample times; default 0",
    },
    Key {
        name: "t_max",
        kind: Kind::Float,
        scenes: &[FC, AG, EX, VE],
        doc: "last sample time (natural units, T(0) = 1), > 0",
    },
    Key {
        name: "t_first",
        kind: Kind::Float,
        scenes: &[FC, AG, EX, VE],
        doc: "first non-zero sample time, 0 < t_first <= t_max; default min(0.1 Enskog mean free time, t_max/1000) in free cooling, t_max/1000 in the other scenes",
    },
    Key {
        name: "samples",
        kind: Kind::Count,
        scenes: &[FC, AG, EX, VE],
        doc: "number of log-spaced samples after t = 0, >= 1; default 60",
    },
    Key {
        name: "max_collisions",
        kind: Kind::Count,
        scenes: &[FC, AG, EX],
        doc: "stop a realization after this many collisions; default: no limit",
    },
    Key {
        name: "clusters",
        kind: Kind::Bool,
        scenes: &[FC, AG],
        doc: "record cluster statistics (free cooling; an aggregating gas always stores its aggregates' mass distribution instead); default false",
    },
    Key {
        name: "velocity_distribution",
        kind: Kind::Bool,
        scenes: &[FC, AG],
        doc: "record P(v) and the kurtosis; default false",
    },
];

/// Keys that structure the manifest rather than parameterise a scene.
pub const STRUCTURAL: &[&str] = &["name", "scene", "seeds", "points", "description"];

/// The key table as text (for `sweep keys`).
pub fn describe_keys() -> String {
    let mut s = String::from(
        "structural keys (every scene):\n  name         string: the sweep's name, output file <name>.h5\n  \
         scene        one of: free_cooling, aggregation, explosion, viscoelastic_explosion\n  \
         seeds        count n (seeds 0..n) or list of distinct non-negative integers\n  \
         points       list of objects, each overriding the top-level keys, expanded as its own grid\n  \
         description  free text\n\nscene parameters (a value, or a list: the grid is the cartesian product; \
         ranges are checked by the engine):\n",
    );
    for k in KEYS {
        let scenes: Vec<&str> = k.scenes.iter().map(|s| s.name()).collect();
        s.push_str(&format!(
            "  {:<22} {:<28} {}  [{}]\n",
            k.name,
            k.kind.describe(),
            k.doc,
            scenes.join(", ")
        ));
    }
    s
}

/// Looks up a parameter key.
pub fn key(name: &str) -> Option<&'static Key> {
    KEYS.iter().find(|k| k.name == name)
}

/// A type-checked scalar from the manifest.
#[derive(Clone, Debug, PartialEq)]
pub enum Scalar {
    F(f64),
    U(u64),
    B(bool),
    S(String),
}

impl fmt::Display for Scalar {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Scalar::F(x) if x.is_infinite() => write!(f, "\"inf\""),
            // Shortest round-trip form; exponent notation where the plain
            // one would run to dozens of digits (1e-320, 1e300).
            Scalar::F(x) if *x != 0.0 && !(1e-6..1e16).contains(&x.abs()) => write!(f, "{x:e}"),
            Scalar::F(x) => write!(f, "{x}"),
            Scalar::U(x) => write!(f, "{x}"),
            Scalar::B(x) => write!(f, "{x}"),
            Scalar::S(x) => write!(f, "\"{x}\""),
        }
    }
}

/// One problem with a manifest. `Display` gives the one-line message.
#[derive(Clone, Debug, PartialEq)]
pub enum Problem {
    /// The text is not JSON.
    Syntax {
        line: usize,
        column: usize,
        message: String,
    },
    /// A key no scene knows.
    UnknownKey {
        key: String,
        location: String,
        suggestion: Option<String>,
    },
    /// A known key used in a scene it does not belong to.
    WrongScene {
        key: String,
        scene: Scene,
        belongs_to: Vec<Scene>,
    },
    /// A required key is absent.
    Missing {
        field: String,
        location: String,
        allowed: String,
    },
    /// A value of the wrong type or outside its range. `points` counts the
    /// grid points where the same problem occurred.
    Value {
        field: String,
        value: String,
        allowed: String,
        location: String,
        points: usize,
    },
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Problem::Syntax {
                line,
                column,
                message,
            } => {
                write!(
                    f,
                    "JSON syntax error at line {line}, column {column}: {message}"
                )
            }
            Problem::UnknownKey {
                key,
                location,
                suggestion,
            } => {
                write!(f, "{location}unknown key `{key}`")?;
                match suggestion {
                    Some(s) => write!(f, "; did you mean `{s}`?"),
                    None => write!(f, "; known keys: {}", known_keys().join(", ")),
                }
            }
            Problem::WrongScene {
                key,
                scene,
                belongs_to,
            } => {
                let b: Vec<_> = belongs_to.iter().map(|s| s.name()).collect();
                write!(
                    f,
                    "key `{key}` is not a parameter of scene {scene} (it belongs to: {})",
                    b.join(", ")
                )
            }
            Problem::Missing {
                field,
                location,
                allowed,
            } => {
                write!(f, "{location}missing key `{field}`: {allowed}")
            }
            Problem::Value {
                field,
                value,
                allowed,
                location,
                points,
            } => {
                write!(f, "{location}{field} = {value} is not allowed: {allowed}")?;
                if *points > 1 {
                    write!(f, " (in {points} points)")?;
                }
                Ok(())
            }
        }
    }
}

impl Problem {
    /// Where in the manifest ("points[1]: ", or "" at the top level and
    /// for problems of the whole manifest).
    fn location(&self) -> &str {
        match self {
            Problem::UnknownKey { location, .. }
            | Problem::Missing { location, .. }
            | Problem::Value { location, .. } => location,
            Problem::Syntax { .. } | Problem::WrongScene { .. } => "",
        }
    }

    /// The refused value, for a value problem.
    fn value(&self) -> Option<&str> {
        match self {
            Problem::Value { value, .. } => Some(value),
            _ => None,
        }
    }

    /// The keys this problem is about (an unknown key's suggestion too).
    fn keys(&self) -> Vec<String> {
        match self {
            Problem::Syntax { .. } => vec![],
            Problem::UnknownKey {
                key, suggestion, ..
            } => std::iter::once(key).chain(suggestion).cloned().collect(),
            Problem::WrongScene { key, .. } => vec![key.clone()],
            Problem::Missing { field, .. } | Problem::Value { field, .. } => vec![field.clone()],
        }
    }
}

fn known_keys() -> Vec<&'static str> {
    STRUCTURAL
        .iter()
        .copied()
        .chain(KEYS.iter().map(|k| k.name))
        .collect()
}

/// A refused manifest: every problem found, in document order.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct ManifestError {
    pub problems: Vec<Problem>,
}

impl fmt::Display for ManifestError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.problems.len();
        write!(
            f,
            "the manifest has {n} problem{}; nothing was run",
            if n == 1 { "" } else { "s" }
        )?;
        for p in &self.problems {
            write!(f, "\n  - {p}")?;
        }
        Ok(())
    }
}

/// Seeds of the realizations of every point.
#[derive(Clone, Debug, PartialEq)]
pub enum Seeds {
    /// Seeds 0, 1, ..., n-1.
    Count(u64),
    /// Exactly these seeds (distinct).
    List(Vec<u64>),
}

impl Seeds {
    pub fn to_vec(&self) -> Vec<u64> {
        match self {
            Seeds::Count(n) => (0..*n).collect(),
            Seeds::List(v) => v.clone(),
        }
    }
}

/// Maximum seed count accepted (a typo guard, not a physical limit).
pub const MAX_SEEDS: u64 = 1_000_000;

/// Values of the parameter keys of one grid source: each key has one or more values.
pub type Axes = Vec<(&'static Key, Vec<Scalar>)>;

/// One grid source: the top-level keys, or one `points` entry merged over them.
#[derive(Clone, Debug, PartialEq)]
pub struct Source {
    /// `"manifest"` or `"points[i]"`, for messages.
    pub location: String,
    pub axes: Axes,
    pub seeds: Option<Seeds>,
}

/// Phase 1 result: syntactically and structurally valid, types checked.
#[derive(Clone, Debug, PartialEq)]
pub struct RawManifest {
    pub name: String,
    pub scene: Scene,
    pub sources: Vec<Source>,
}

/// Phase 2 result: one validated parameter point.
#[derive(Clone, Debug, PartialEq)]
pub struct PointSpec {
    /// Every effective parameter (defaults applied), in [`KEYS`] order, plus `scene`.
    pub params: Vec<(&'static str, Scalar)>,
    pub spec: SceneSpec,
    pub seeds: Vec<u64>,
    /// Where it came from (`manifest` or `points[i]`).
    pub location: String,
}

/// Phase 2 result for the whole manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    pub name: String,
    pub scene: Scene,
    pub points: Vec<PointSpec>,
    /// Advice that does not stop the run (e.g. collapse possible), deduplicated.
    pub warnings: Vec<String>,
}

impl Manifest {
    /// Both phases at once. When the first phase refuses the manifest, the
    /// second still checks what the first left standing, and its problems
    /// are added, except those the first phase's dropped keys cause: a key
    /// it named reported missing where it named it (a key of the wrong type
    /// is not also reported missing there) or anywhere when it named it at
    /// the top level (dropped from every point), and the same value of that
    /// key refused again where it was. A misspelt `betta` in one point no
    /// longer hides `beta = 7` in another, `"L": "ten"` in one point a
    /// missing L in another, `"r": [0.5, "x", 3]` its r = 3, nor `"LL"`
    /// beside it an `"L": -5` (until session 13 they did, found by reviews).
    pub fn from_json(text: &str) -> Result<Manifest, ManifestError> {
        match RawManifest::parse_provisional(text) {
            Ok(raw) => raw.expand(),
            Err((mut refused, Some(raw))) => {
                if let Err(more) = raw.expand() {
                    // (key, location, refused value) of every first-phase problem.
                    let named: Vec<(String, &str, Option<&str>)> = refused
                        .problems
                        .iter()
                        .flat_map(|p| {
                            p.keys()
                                .into_iter()
                                .map(move |k| (k, p.location(), p.value()))
                        })
                        .collect();
                    let caused = |p: &Problem| {
                        let missing = matches!(p, Problem::Missing { .. });
                        p.keys().iter().any(|k| {
                            named.iter().any(|(n, at, v)| {
                                n == k
                                    && ((*at == p.location()
                                        && (missing || (v.is_some() && *v == p.value())))
                                        || (at.is_empty() && missing))
                            })
                        })
                    };
                    let more: Vec<Problem> =
                        more.problems.into_iter().filter(|p| !caused(p)).collect();
                    refused.problems.extend(more);
                }
                Err(refused)
            }
            Err((refused, None)) => Err(refused),
        }
    }
}

fn levenshtein(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Names a user may write for a key that no edit distance finds: `D` is
/// one letter from `L` but means the dimension (found by a user audit).
const KEY_ALIASES: &[(&str, &str)] = &[("d", "dim"), ("dimension", "dim"), ("dims", "dim")];

/// The nearest known key, if close enough to be a plausible typo.
pub fn suggest(unknown: &str) -> Option<String> {
    let lower = unknown.to_lowercase();
    if let Some((_, k)) = KEY_ALIASES.iter().find(|(a, _)| *a == lower) {
        return Some(k.to_string());
    }
    let mut best: Option<(usize, &str)> = None;
    for k in known_keys() {
        let d = if k.to_lowercase() == lower {
            0
        } else {
            levenshtein(&lower, &k.to_lowercase())
        };
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, k));
        }
    }
    let (d, k) = best?;
    let limit = if unknown.len() <= 3 { 1 } else { 2 };
    (d <= limit).then(|| k.to_string())
}

/// Prefix of the strings [`mark_non_finite_literals`] puts in place of
/// literals that are not finite JSON numbers (a control character no
/// manifest string holds).
const OVERFLOW_MARK: char = '\u{1}';

/// A JSON document walked only to refuse an object holding one key twice
/// (`"L": 20, ..., "L": 30` would otherwise silently mean 30).
struct NoDuplicateKeys;

impl<'de> serde::Deserialize<'de> for NoDuplicateKeys {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(NoDuplicateKeysVisitor)
    }
}

struct NoDuplicateKeysVisitor;

impl<'de> serde::de::Visitor<'de> for NoDuplicateKeysVisitor {
    type Value = NoDuplicateKeys;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, _: bool) -> Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_i64<E>(self, _: i64) -> Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_u64<E>(self, _: u64) -> Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_f64<E>(self, _: f64) -> Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_str<E>(self, _: &str) -> Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_unit<E>(self) -> Result<Self::Value, E> {
        Ok(NoDuplicateKeys)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
        while a.next_element::<NoDuplicateKeys>()?.is_some() {}
        Ok(NoDuplicateKeys)
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
        let mut seen = std::collections::BTreeSet::new();
        while let Some(k) = a.next_key::<String>()? {
            if !seen.insert(k.clone()) {
                return Err(serde::de::Error::custom(format!(
                    "key `{k}` appears twice in one object; give it once (a list makes a grid)"
                )));
            }
            a.next_value::<NoDuplicateKeys>()?;
        }
        Ok(NoDuplicateKeys)
    }
}

/// A JSON error as a problem at its line and column; `marked` is the text it
/// was found in when that is `mark_non_finite_literals`' rewrite, whose
/// columns are shifted by the marks (the message names the text as given).
fn syntax_problem(e: &serde_json::Error, marked: Option<&str>) -> Problem {
    let column = match marked {
        Some(m) => unmarked_column(m, e.line(), e.column()),
        None => e.column(),
    };
    Problem::Syntax {
        line: e.line(),
        column,
        message: strip_position(&e.to_string()),
    }
}

/// What `mark_non_finite_literals` adds around a literal: `"\u0001` before
/// it and `"` after.
const MARK_OPEN: &str = "\"\\u0001";
const MARK_EXTRA: usize = MARK_OPEN.len() + 1;

/// The column in the text as given of `column` (1-based, as serde_json
/// counts) on `line` of the marked text: less the marks before it.
fn unmarked_column(marked: &str, line: usize, column: usize) -> usize {
    let Some(text) = marked.lines().nth(line.saturating_sub(1)) else {
        return column;
    };
    // serde_json counts bytes; a byte slice cannot split a character.
    let before = &text.as_bytes()[..column.saturating_sub(1).min(text.len())];
    let marks = before
        .windows(MARK_OPEN.len())
        .filter(|w| *w == MARK_OPEN.as_bytes())
        .count();
    column.saturating_sub(marks * MARK_EXTRA)
}

/// serde_json refuses a literal like `1e999` (beyond the largest f64,
/// 1.8e308), `NaN` or `Infinity` as a syntax error that names no key. After
/// such an error the text is retried with those literals rewritten as marked
/// strings, so phase 1 reports them against their field like any other bad
/// value. Returns None if the text holds none.
fn mark_non_finite_literals(text: &str) -> Option<String> {
    let mut out = String::with_capacity(text.len() + 16);
    let mut changed = false;
    let (mut in_string, mut escaped) = (false, false);
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if in_string {
            out.push(c);
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
            continue;
        }
        if c == '"' {
            in_string = true;
            out.push(c);
            continue;
        }
        if c == '-' || c.is_ascii_alphanumeric() {
            let mut end = i + c.len_utf8();
            while let Some(&(j, d)) = chars.peek() {
                if d.is_ascii_alphanumeric() || matches!(d, '.' | '+' | '-') {
                    end = j + d.len_utf8();
                    chars.next();
                } else {
                    break;
                }
            }
            let token = &text[i..end];
            // Rust also parses "NaN", "inf" and "Infinity" (in any case).
            if token.parse::<f64>().is_ok_and(|x| !x.is_finite()) {
                out.push_str(&format!("{MARK_OPEN}{token}\""));
                changed = true;
            } else {
                out.push_str(token);
            }
            continue;
        }
        out.push(c);
    }
    changed.then_some(out)
}

fn json_repr(v: &Value) -> String {
    if let Value::String(x) = v {
        if let Some(literal) = x.strip_prefix(OVERFLOW_MARK) {
            return literal.to_string();
        }
    }
    let s = v.to_string();
    if s.len() > 40 {
        // At a character boundary: `&s[..37]` panicked inside a multi-byte
        // character (`"phi": ["aééé..."]`).
        let mut end = 37;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}...", &s[..end])
    } else {
        s
    }
}

fn scalar_of(key: &Key, v: &Value) -> Result<Scalar, String> {
    match (key.kind, v) {
        (_, Value::String(s)) if s.starts_with(OVERFLOW_MARK) => {
            let literal = &s[1..];
            Err(
                if literal.starts_with(|c: char| c == '-' || c.is_ascii_digit())
                    && !literal.to_lowercase().contains("inf")
                {
                    format!(
                        "a finite number ({literal} is beyond the largest 64-bit float, 1.8e308)"
                    )
                } else {
                    format!("a finite number ({literal} is not a JSON number)")
                },
            )
        }
        (Kind::Float, Value::Number(n)) => Ok(Scalar::F(n.as_f64().unwrap_or(f64::NAN))),
        (Kind::FloatOrInf, Value::Number(n)) => Ok(Scalar::F(n.as_f64().unwrap_or(f64::NAN))),
        (Kind::FloatOrInf, Value::String(s)) if s == "inf" || s == "infinity" => {
            Ok(Scalar::F(f64::INFINITY))
        }
        (Kind::Count, Value::Number(n)) => {
            if let Some(u) = n.as_u64() {
                Ok(Scalar::U(u))
            } else {
                match n.as_f64() {
                    Some(x) if x >= 0.0 && x.fract() == 0.0 && x < 9.0e15 => {
                        Ok(Scalar::U(x as u64))
                    }
                    _ => Err(key.kind.describe()),
                }
            }
        }
        (Kind::Bool, Value::Bool(b)) => Ok(Scalar::B(*b)),
        (Kind::Choice(c), Value::String(s)) if c.contains(&s.as_str()) => Ok(Scalar::S(s.clone())),
        _ => Err(key.kind.describe()),
    }
}

impl RawManifest {
    /// Phase 1: JSON syntax, shape, keys and types.
    pub fn parse(text: &str) -> Result<RawManifest, ManifestError> {
        Self::parse_provisional(text).map_err(|(e, _)| e)
    }

    /// [`Self::parse`]; a refusal also carries, when the scene is known, the
    /// manifest without its faulty parts (no name, no seeds, no key that
    /// failed), which phase 2 can still check for ranges, so that one run of
    /// `sweep check` lists every problem rather than the first phase's.
    fn parse_provisional(text: &str) -> Result<RawManifest, (ManifestError, Option<RawManifest>)> {
        // A UTF-8 byte order mark (Windows editors write one) is not JSON:
        // it was "JSON syntax error at line 1, column 1: expected value".
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let parsed = serde_json::from_str(text)
            .or_else(|e| match mark_non_finite_literals(text) {
                Some(marked) => serde_json::from_str(&marked).map_err(|_| e),
                None => Err(e),
            })
            .map_err(|e| syntax_problem(&e, None));
        // serde_json keeps the last of a key given twice; refuse it instead.
        // (On the text as given, for the right column; the marked text only
        // where non-finite literals keep that from parsing.)
        let parsed = parsed.and_then(|doc: Value| {
            match serde_json::from_str::<NoDuplicateKeys>(text) {
                Err(e) if e.is_syntax() => match mark_non_finite_literals(text) {
                    Some(marked) => serde_json::from_str::<NoDuplicateKeys>(&marked)
                        .map_err(|e| syntax_problem(&e, Some(&marked))),
                    None => Err(syntax_problem(&e, None)),
                },
                r => r.map_err(|e| syntax_problem(&e, None)),
            }
            .map(|_| doc)
        });
        let doc: Value = parsed.map_err(|p| (ManifestError { problems: vec![p] }, None))?;
        let mut problems = vec![];
        let Value::Object(top) = doc else {
            let problems = vec![Problem::Value {
                field: "manifest".into(),
                value: json_repr(&doc),
                allowed: "a JSON object {\"name\": ..., \"scene\": ..., ...}".into(),
                location: String::new(),
                points: 1,
            }];
            return Err((ManifestError { problems }, None));
        };

        let name = match top.get("name") {
            Some(Value::String(s)) if valid_name(s) => s.clone(),
            Some(v) => {
                problems.push(Problem::Value {
                    field: "name".into(),
                    value: json_repr(v),
                    allowed: "a string of letters, digits, '_', '-', '.' (it names the output file), not starting with '.'".into(),
                    location: String::new(),
                    points: 1,
                });
                String::new()
            }
            None => {
                problems.push(Problem::Missing {
                    field: "name".into(),
                    location: String::new(),
                    allowed: "the sweep's name, used for the output file <name>.h5".into(),
                });
                String::new()
            }
        };

        let scene_names = Scene::ALL
            .iter()
            .filter(|s| s.implemented())
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(", ");
        let scene = match top.get("scene") {
            Some(Value::String(s)) => match Scene::from_name(s) {
                Some(sc) if sc.implemented() => Some(sc),
                Some(sc) => {
                    problems.push(Problem::Value {
                        field: "scene".into(),
                        value: format!("\"{sc}\""),
                        allowed: format!("a scene the engine runs; {sc} is planned but not implemented yet (available: {scene_names})"),
                        location: String::new(),
                        points: 1,
                    });
                    Some(sc)
                }
                None => {
                    problems.push(Problem::Value {
                        field: "scene".into(),
                        value: format!("\"{s}\""),
                        allowed: format!("one of: {scene_names}"),
                        location: String::new(),
                        points: 1,
                    });
                    None
                }
            },
            Some(v) => {
                problems.push(Problem::Value {
                    field: "scene".into(),
                    value: json_repr(v),
                    allowed: format!("a string, one of: {scene_names}"),
                    location: String::new(),
                    points: 1,
                });
                None
            }
            None => {
                problems.push(Problem::Missing {
                    field: "scene".into(),
                    location: String::new(),
                    allowed: format!("one of: {scene_names}"),
                });
                None
            }
        };

        if let Some(v) = top.get("description") {
            if !v.is_string() {
                problems.push(Problem::Value {
                    field: "description".into(),
                    value: json_repr(v),
                    allowed: "a string".into(),
                    location: String::new(),
                    points: 1,
                });
            }
        }

        let mut wrong_scene: BTreeMap<&'static str, ()> = BTreeMap::new();
        let (base_axes, base_seeds) =
            parse_params(&top, "", scene, &mut problems, &mut wrong_scene, true);

        let mut sources = vec![];
        match top.get("points") {
            None => {
                // (A `seeds` present but invalid has its own problem already.)
                if base_seeds.is_none() && !top.contains_key("seeds") {
                    problems.push(Problem::Missing {
                        field: "seeds".into(),
                        location: String::new(),
                        allowed:
                            "a count n (seeds 0..n) or a list of distinct non-negative integers"
                                .into(),
                    });
                }
                sources.push(Source {
                    location: "manifest".into(),
                    axes: base_axes,
                    seeds: base_seeds,
                });
            }
            Some(Value::Array(entries)) if !entries.is_empty() => {
                for (i, e) in entries.iter().enumerate() {
                    let loc = format!("points[{i}]: ");
                    let Value::Object(obj) = e else {
                        problems.push(Problem::Value {
                            field: "points[i]".into(),
                            value: json_repr(e),
                            allowed: "an object of parameter keys".into(),
                            location: loc,
                            points: 1,
                        });
                        continue;
                    };
                    let (axes, seeds) =
                        parse_params(obj, &loc, scene, &mut problems, &mut wrong_scene, false);
                    let mut merged = base_axes.clone();
                    for (k, vals) in axes {
                        if let Some(slot) = merged.iter_mut().find(|(mk, _)| mk.name == k.name) {
                            slot.1 = vals;
                        } else {
                            merged.push((k, vals));
                        }
                    }
                    let given = obj.contains_key("seeds") || top.contains_key("seeds");
                    let seeds = seeds.or_else(|| base_seeds.clone());
                    if seeds.is_none() && !given {
                        problems.push(Problem::Missing {
                            field: "seeds".into(),
                            location: loc.clone(),
                            allowed: "seeds at the top level or in every point: a count or a list"
                                .into(),
                        });
                    }
                    sources.push(Source {
                        location: format!("points[{i}]"),
                        axes: merged,
                        seeds,
                    });
                }
            }
            Some(v) => problems.push(Problem::Value {
                field: "points".into(),
                value: json_repr(v),
                allowed: "a non-empty list of objects, each a set of parameter keys".into(),
                location: String::new(),
                points: 1,
            }),
        }

        let raw = scene.filter(|s| s.implemented()).map(|scene| RawManifest {
            name,
            scene,
            sources,
        });
        match raw {
            Some(raw) if problems.is_empty() => Ok(raw),
            raw => Err((ManifestError { problems }, raw)),
        }
    }

    /// Phase 2: grids expanded, defaults applied, ranges checked by the engine.
    pub fn expand(&self) -> Result<Manifest, ManifestError> {
        let mut problems: Vec<Problem> = vec![];
        let mut warnings: Vec<String> = vec![];
        let mut points = vec![];
        for src in &self.sources {
            let mut axes = src.axes.clone();
            // Grid order follows KEYS so the expansion does not depend on the
            // order keys appear in the document.
            axes.sort_by_key(|(k, _)| KEYS.iter().position(|kk| kk.name == k.name));
            for assignment in cartesian(&axes) {
                let built = match self.scene {
                    Scene::FreeCooling => build_free_cooling(&assignment, &src.location),
                    Scene::Explosion => build_explosion(&assignment, &src.location),
                    Scene::Aggregation => build_aggregation(&assignment, &src.location),
                    Scene::ViscoelasticExplosion => build_viscoelastic(&assignment, &src.location),
                };
                match built {
                    Ok((spec, params, warn)) => {
                        for w in warn {
                            if !warnings.contains(&w) {
                                warnings.push(w);
                            }
                        }
                        points.push(PointSpec {
                            params,
                            spec,
                            seeds: src.seeds.as_ref().map(Seeds::to_vec).unwrap_or_default(),
                            location: src.location.clone(),
                        });
                    }
                    Err(ps) => {
                        for p in ps {
                            add_problem(&mut problems, p);
                        }
                    }
                }
            }
        }
        if problems.is_empty() {
            Ok(Manifest {
                name: self.name.clone(),
                scene: self.scene,
                points,
                warnings,
            })
        } else {
            Err(ManifestError { problems })
        }
    }
}

/// Adds a problem, merging it with an identical one from another grid point.
fn add_problem(problems: &mut Vec<Problem>, p: Problem) {
    for q in problems.iter_mut() {
        match (q, &p) {
            (
                Problem::Value {
                    field,
                    value,
                    allowed,
                    location,
                    points,
                },
                Problem::Value {
                    field: f2,
                    value: v2,
                    allowed: a2,
                    location: l2,
                    ..
                },
            ) if field == f2 && value == v2 && allowed == a2 && location == l2 => {
                *points += 1;
                return;
            }
            (q, p) if q == p => return,
            _ => {}
        }
    }
    problems.push(p);
}

fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 100
        && !s.starts_with('.')
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

/// Parses the parameter keys (and `seeds`) of one JSON object.
fn parse_params(
    obj: &serde_json::Map<String, Value>,
    loc: &str,
    scene: Option<Scene>,
    problems: &mut Vec<Problem>,
    wrong_scene: &mut BTreeMap<&'static str, ()>,
    top_level: bool,
) -> (Axes, Option<Seeds>) {
    let mut axes: Axes = vec![];
    let mut seeds = None;
    for (k, v) in obj {
        if k == "seeds" {
            seeds = parse_seeds(v, loc, problems);
            continue;
        }
        if STRUCTURAL.contains(&k.as_str()) {
            if !top_level {
                problems.push(Problem::Value {
                    field: k.clone(),
                    value: json_repr(v),
                    allowed: format!(
                        "`{k}` only at the top level of the manifest, not inside points"
                    ),
                    location: loc.into(),
                    points: 1,
                });
            }
            continue;
        }
        let Some(key) = key(k) else {
            problems.push(Problem::UnknownKey {
                key: k.clone(),
                location: loc.into(),
                suggestion: suggest(k),
            });
            continue;
        };
        if let Some(sc) = scene {
            if !key.scenes.contains(&sc) {
                if wrong_scene.insert(key.name, ()).is_none() {
                    problems.push(Problem::WrongScene {
                        key: key.name.into(),
                        scene: sc,
                        belongs_to: key.scenes.to_vec(),
                    });
                }
                continue;
            }
        }
        let items: Vec<&Value> = match v {
            Value::Array(a) => {
                if a.is_empty() {
                    problems.push(Problem::Value {
                        field: k.clone(),
                        value: "[]".into(),
                        allowed: format!("{} or a non-empty list of them", key.kind.describe()),
                        location: loc.into(),
                        points: 1,
                    });
                    continue;
                }
                a.iter().collect()
            }
            other => vec![other],
        };
        let mut vals = vec![];
        let mut repeated = 0;
        for it in items {
            match scalar_of(key, it) {
                Ok(s) => {
                    if vals.contains(&s) {
                        repeated += 1;
                    } else {
                        vals.push(s);
                    }
                }
                // A list inside the list is shown as written (`r: [[0.9]]`
                // was reported as `r = [0.9]`; found by a user audit).
                Err(allowed) if it.is_array() => problems.push(Problem::Value {
                    field: k.clone(),
                    value: json_repr(v),
                    allowed: format!(
                        "{allowed} ({}), or a list of them (a flat list: its entry {} is itself a list)",
                        key.doc,
                        json_repr(it)
                    ),
                    location: loc.into(),
                    points: 1,
                }),
                Err(allowed) => problems.push(Problem::Value {
                    field: k.clone(),
                    value: json_repr(it),
                    allowed: format!("{allowed} ({}), or a list of them", key.doc),
                    location: loc.into(),
                    points: 1,
                }),
            }
        }
        // Once per list, however many entries repeat (it was once per
        // repeat: the same line twice for [0.5, 0.50, 5e-1]).
        if repeated > 0 {
            problems.push(Problem::Value {
                field: k.clone(),
                value: json_repr(v),
                allowed: format!(
                    "a list of distinct values (each value once; {repeated} {} an earlier one)",
                    if repeated == 1 {
                        "entry repeats"
                    } else {
                        "entries repeat"
                    }
                ),
                location: loc.into(),
                points: 1,
            });
        }
        // A key none of whose values was accepted is left out (its problem is
        // already said), so that the second phase still checks the point with
        // its default: an empty axis made the grid empty, and `"integrator":
        // "euler"` hid `h` and `samples` out of range (found by an audit).
        if !vals.is_empty() {
            axes.push((key, vals));
        }
    }
    (axes, seeds)
}

fn parse_seeds(v: &Value, loc: &str, problems: &mut Vec<Problem>) -> Option<Seeds> {
    let bad = |problems: &mut Vec<Problem>, value: String, allowed: String| {
        problems.push(Problem::Value {
            field: "seeds".into(),
            value,
            allowed,
            location: loc.into(),
            points: 1,
        });
    };
    match v {
        Value::Number(n) => match n.as_u64() {
            Some(c) if (1..=MAX_SEEDS).contains(&c) => Some(Seeds::Count(c)),
            _ => {
                bad(
                    problems,
                    n.to_string(),
                    format!("a count 1 <= seeds <= {MAX_SEEDS}, or a list of seeds"),
                );
                None
            }
        },
        Value::Array(a) if !a.is_empty() => {
            let mut out: Vec<u64> = vec![];
            for x in a {
                match x.as_u64() {
                    Some(s) if !out.contains(&s) => out.push(s),
                    Some(s) => {
                        bad(
                            problems,
                            s.to_string(),
                            "distinct seeds (this one is listed twice)".into(),
                        );
                        return None;
                    }
                    None => {
                        bad(
                            problems,
                            json_repr(x),
                            "integers from 0 to 2^64 - 1 = 18446744073709551615".into(),
                        );
                        return None;
                    }
                }
            }
            Some(Seeds::List(out))
        }
        other => {
            bad(
                problems,
                json_repr(other),
                "a count n (seeds 0..n) or a non-empty list of distinct non-negative integers"
                    .into(),
            );
            None
        }
    }
}

fn cartesian(axes: &Axes) -> Vec<Vec<(&'static Key, Scalar)>> {
    let mut out: Vec<Vec<(&'static Key, Scalar)>> = vec![vec![]];
    for (k, vals) in axes {
        let mut next = Vec::with_capacity(out.len() * vals.len());
        for prefix in &out {
            for v in vals {
                let mut p = prefix.clone();
                p.push((*k, v.clone()));
                next.push(p);
            }
        }
        out = next;
    }
    out
}

/// Enskog pair correlation at contact (physics.md section 8).
pub fn enskog_g2(dim: usize, phi: f64) -> f64 {
    if dim == 2 {
        (1.0 - 7.0 * phi / 16.0) / (1.0 - phi).powi(2)
    } else {
        (2.0 - phi) / (2.0 * (1.0 - phi).powi(3))
    }
}

/// Enskog collision frequency per particle at temperature T = 1 (m = d = 1):
/// omega = n g2 S_D sqrt(1/pi) with S_D the area of the unit sphere, i.e.
/// 2 n g2 sqrt(pi) in 2D and 4 n g2 sqrt(pi) in 3D.
pub fn enskog_collision_frequency(gas: &GasSpec) -> f64 {
    let c = if gas.dim == 2 { 2.0 } else { 4.0 };
    c * gas.number_density() * enskog_g2(gas.dim, gas.realised_phi()) * std::f64::consts::PI.sqrt()
}

type Built = (SceneSpec, Vec<(&'static str, Scalar)>, Vec<String>);

/// Free cooling: keys -> `FreeCoolingSpec` with defaults, then engine validation.
fn build_free_cooling(a: &[(&'static Key, Scalar)], location: &str) -> Result<Built, Vec<Problem>> {
    let loc = if location == "manifest" {
        String::new()
    } else {
        format!("{location}: ")
    };
    let get = |n: &str| a.iter().find(|(k, _)| k.name == n).map(|(_, v)| v.clone());
    let f = |n: &str| match get(n) {
        Some(Scalar::F(x)) => Some(x),
        _ => None,
    };
    let u = |n: &str| match get(n) {
        Some(Scalar::U(x)) => Some(x),
        _ => None,
    };
    let b = |n: &str| matches!(get(n), Some(Scalar::B(true)));
    let mut problems = vec![];
    let mut warnings = vec![];
    let mut need = |n: &str, what: &str| {
        if get(n).is_none() {
            problems.push(Problem::Missing {
                field: n.into(),
                location: loc.clone(),
                allowed: what.into(),
            });
        }
    };
    need("dim", "dimension, 2 or 3");
    need("L", "box side in particle diameters");
    need("phi", "volume fraction");
    need("r", "normal restitution 0..=1");
    need("t_max", "last sample time");
    if !problems.is_empty() {
        return Err(problems);
    }
    let dim = u("dim").unwrap_or(0) as usize;
    let gas = GasSpec {
        dim,
        side: f("L").unwrap_or(f64::NAN),
        phi: f("phi").unwrap_or(f64::NAN),
    };
    let r0 = f("r").unwrap_or(f64::NAN);
    let delta = f("delta").unwrap_or(0.0);
    let sigma = f("sigma").unwrap_or(f64::INFINITY);
    let restitution = Restitution { r0, delta, sigma };
    let rough = get("beta").is_some();
    let default_q = if dim == 2 { 0.5 } else { 0.4 };
    let law = if rough {
        LawSpec::Rough {
            restitution,
            beta: f("beta").unwrap_or(f64::NAN),
            q: f("q").unwrap_or(default_q),
        }
    } else {
        for n in ["q", "K0"] {
            if get(n).is_some() {
                problems.push(Problem::Value {
                    field: n.into(),
                    value: get(n).map(|v| v.to_string()).unwrap_or_default(),
                    allowed: format!("`{n}` only for rough particles: give `beta` too (beta = -1 smooth ..= 1 perfectly rough)"),
                    location: loc.clone(),
                    points: 1,
                });
            }
        }
        LawSpec::Smooth(restitution)
    };
    let k0 = if rough {
        Some(f("K0").unwrap_or(1.0))
    } else {
        None
    };
    let t_max = f("t_max").unwrap_or(f64::NAN);
    let gas_ok = {
        let mut e = vec![];
        gas.validate(&mut e);
        e.is_empty()
    };
    let t_first = match f("t_first") {
        Some(t) => t,
        None if gas_ok && t_max.is_finite() => {
            (0.1 / enskog_collision_frequency(&gas)).min(t_max / 1000.0)
        }
        None => t_max / 1000.0,
    };
    let samples = u("samples")
        .map(|s| s.min(usize::MAX as u64) as usize)
        .unwrap_or(60);
    let spec = SceneSpec::FreeCooling(FreeCoolingSpec {
        gas,
        law,
        k0,
        grid: SampleGrid {
            t_max,
            t_first,
            samples,
        },
        max_collisions: u("max_collisions"),
        extras: Extras {
            clusters: b("clusters"),
            velocity_distribution: b("velocity_distribution"),
        },
    });
    let t_first_defaulted = get("t_first").is_none();
    for e in spec.validate() {
        // A defaulted t_first is wrong only because t_max is; say that once.
        if t_first_defaulted && e.field == "t_first" {
            continue;
        }
        problems.push(Problem::Value {
            field: e.field,
            value: e.value,
            allowed: e.allowed,
            location: loc.clone(),
            points: 1,
        });
    }
    if !problems.is_empty() {
        return Err(problems);
    }
    warnings.extend(collapse_warning(&restitution));
    warnings.extend(ordered_start_warning(&gas));

    if law.rotation_decoupled() {
        warnings.push(
            "beta = -1: the tangential impulse vanishes and every spin keeps its initial value \
             (K = K0 for ever); this point runs as smooth particles and stores no K or K_over_T"
                .into(),
        );
    }

    // Effective parameters, in KEYS order: what the point id hashes.
    let mut params: Vec<(&'static str, Scalar)> =
        vec![("scene", Scalar::S(Scene::FreeCooling.name().into()))];
    let mut push = |n: &'static str, v: Scalar| params.push((n, v));
    push("dim", Scalar::U(dim as u64));
    push("L", Scalar::F(gas.side));
    push("phi", Scalar::F(gas.phi));
    push("r", Scalar::F(r0));
    push("delta", Scalar::F(delta));
    push("sigma", Scalar::F(sigma));
    if let LawSpec::Rough { beta, q, .. } = law {
        push("beta", Scalar::F(beta));
        push("q", Scalar::F(q));
        push("K0", Scalar::F(k0.unwrap_or(1.0)));
    }
    push("t_max", Scalar::F(t_max));
    push("t_first", Scalar::F(t_first));
    push("samples", Scalar::U(samples as u64));
    if let Some(m) = u("max_collisions") {
        push("max_collisions", Scalar::U(m));
    }
    push("clusters", Scalar::B(b("clusters")));
    push(
        "velocity_distribution",
        Scalar::B(b("velocity_distribution")),
    );
    Ok((spec, params, warnings))
}

/// Typed access to one grid point's keys, for the `build_*` functions.
struct Args<'a> {
    a: &'a [(&'static Key, Scalar)],
    loc: String,
    problems: Vec<Problem>,
    params: Vec<(&'static str, Scalar)>,
}

impl<'a> Args<'a> {
    fn new(a: &'a [(&'static Key, Scalar)], location: &str, scene: Scene) -> Self {
        let loc = if location == "manifest" {
            String::new()
        } else {
            format!("{location}: ")
        };
        Self {
            a,
            loc,
            problems: vec![],
            params: vec![("scene", Scalar::S(scene.name().into()))],
        }
    }
    fn get(&self, n: &str) -> Option<Scalar> {
        self.a
            .iter()
            .find(|(k, _)| k.name == n)
            .map(|(_, v)| v.clone())
    }
    fn given(&self, n: &str) -> bool {
        self.get(n).is_some()
    }
    fn f(&self, n: &str) -> Option<f64> {
        match self.get(n) {
            Some(Scalar::F(x)) => Some(x),
            _ => None,
        }
    }
    fn u(&self, n: &str) -> Option<u64> {
        match self.get(n) {
            Some(Scalar::U(x)) => Some(x),
            _ => None,
        }
    }
    fn b(&self, n: &str) -> Option<bool> {
        match self.get(n) {
            Some(Scalar::B(x)) => Some(x),
            _ => None,
        }
    }
    fn require(&mut self, keys: &[&str], scene: Scene) {
        for n in keys {
            if !self.given(n) {
                self.problems.push(Problem::Missing {
                    field: (*n).into(),
                    location: self.loc.clone(),
                    allowed: format!("required for {scene}"),
                });
            }
        }
    }
    /// Engine validation; a defaulted t_first is only wrong because t_max is.
    fn validate(&mut self, spec: &SceneSpec) {
        let t_first_defaulted = !self.given("t_first");
        for e in spec.validate() {
            if t_first_defaulted && e.field == "t_first" {
                continue;
            }
            self.problems.push(Problem::Value {
                field: e.field,
                value: e.value,
                allowed: e.allowed,
                location: self.loc.clone(),
                points: 1,
            });
        }
    }
    fn grid(&self) -> SampleGrid {
        let t_max = self.f("t_max").unwrap_or(f64::NAN);
        SampleGrid {
            t_max,
            t_first: self.f("t_first").unwrap_or(t_max / 1000.0),
            samples: self
                .u("samples")
                .map(|s| s.min(usize::MAX as u64) as usize)
                .unwrap_or(60),
        }
    }
    fn push(&mut self, n: &'static str, v: Scalar) {
        self.params.push((n, v));
    }
    fn push_grid(&mut self, g: &SampleGrid) {
        self.push("t_max", Scalar::F(g.t_max));
        self.push("t_first", Scalar::F(g.t_first));
        self.push("samples", Scalar::U(g.samples as u64));
    }
}

/// Explosion: keys -> `ExplosionSpec` with defaults, then engine validation.
fn build_explosion(a: &[(&'static Key, Scalar)], location: &str) -> Result<Built, Vec<Problem>> {
    let mut x = Args::new(a, location, Scene::Explosion);
    x.require(&["L", "r", "t_max"], Scene::Explosion);
    if !x.problems.is_empty() {
        return Err(x.problems);
    }
    let dim = x.u("dim").unwrap_or(2) as usize;
    let gas = GasSpec {
        dim,
        side: x.f("L").unwrap_or(f64::NAN),
        phi: x.f("phi").unwrap_or(0.2),
    };
    let restitution = Restitution {
        r0: x.f("r").unwrap_or(f64::NAN),
        delta: x.f("delta").unwrap_or(1e-4),
        sigma: x.f("sigma").unwrap_or(f64::INFINITY),
    };
    let grid = x.grid();
    let ex = ExplosionSpec {
        gas,
        v0: x.f("v0").unwrap_or(1.0),
        restitution,
        lambda: x.f("lambda").unwrap_or(0.0),
        kappa: x.f("kappa"),
        n_check: x.u("n_check").unwrap_or(100),
        grid,
        snapshots: x.u("snapshots").unwrap_or(0).min(usize::MAX as u64) as usize,
        max_collisions: x.u("max_collisions"),
    };
    let spec = SceneSpec::Explosion(ex);
    x.validate(&spec);
    if !x.problems.is_empty() {
        return Err(x.problems);
    }
    x.push("dim", Scalar::U(dim as u64));
    x.push("L", Scalar::F(gas.side));
    x.push("phi", Scalar::F(gas.phi));
    x.push("r", Scalar::F(restitution.r0));
    x.push("delta", Scalar::F(restitution.delta));
    x.push("sigma", Scalar::F(restitution.sigma));
    x.push("v0", Scalar::F(ex.v0));
    x.push("lambda", Scalar::F(ex.lambda));
    if let Some(k) = ex.kappa {
        x.push("kappa", Scalar::F(k));
        x.push("n_check", Scalar::U(ex.n_check));
    }
    x.push_grid(&grid);
    if ex.snapshots > 0 {
        x.push("snapshots", Scalar::U(ex.snapshots as u64));
    }
    if let Some(m) = ex.max_collisions {
        x.push("max_collisions", Scalar::U(m));
    }
    let mut warnings: Vec<String> = collapse_warning(&restitution).into_iter().collect();
    if ex.lambda == 0.0 {
        warnings.extend(front_reach_warning(
            "explosion",
            format!(
                "L = {}, r = {}, delta = {}, t_max = {}",
                gas.side, restitution.r0, restitution.delta, grid.t_max
            ),
            (ex.front_reach(), ex.v0 * grid.t_max),
            ex.boundary_distance(),
            "",
        ));
    }
    if ex.kappa.is_none() && x.given("n_check") {
        warnings.push("explosion: `n_check` (collisions between hopping checks) has no effect without `kappa`".into());
    }
    if ex.conserves_energy() {
        warnings.push(
            "explosion with r = 1 and no kappa: every collision is elastic and no particle leaves, \
             so E(t) is constant; it is checked for drift but not stored"
                .into(),
        );
    }
    Ok((spec, x.params, warnings))
}

/// Ballistic aggregation: keys -> `AggregationSpec` with defaults.
fn build_aggregation(a: &[(&'static Key, Scalar)], location: &str) -> Result<Built, Vec<Problem>> {
    let mut x = Args::new(a, location, Scene::Aggregation);
    x.require(&["dim", "L", "phi", "t_max"], Scene::Aggregation);
    if !x.problems.is_empty() {
        return Err(x.problems);
    }
    let dim = x.u("dim").unwrap_or(0) as usize;
    let gas = GasSpec {
        dim,
        side: x.f("L").unwrap_or(f64::NAN),
        phi: x.f("phi").unwrap_or(f64::NAN),
    };
    let rotation = x.b("rotation").unwrap_or(false);
    let q = x.f("q").unwrap_or(if dim == 2 { 0.5 } else { 0.4 });
    let grid = x.grid();
    let ag = AggregationSpec {
        gas,
        rotation,
        q,
        k0: x.f("K0"),
        grid,
        max_collisions: x.u("max_collisions"),
        extras: Extras {
            clusters: x.b("clusters").unwrap_or(false),
            velocity_distribution: x.b("velocity_distribution").unwrap_or(false),
        },
    };
    let spec = SceneSpec::Aggregation(ag);
    x.validate(&spec);
    if !rotation && (x.given("K0")) {
        x.problems.push(Problem::Value {
            field: "K0".into(),
            value: x.get("K0").map(|v| v.to_string()).unwrap_or_default(),
            allowed: "`K0` only with \"rotation\": true".into(),
            location: x.loc.clone(),
            points: 1,
        });
    }
    if !x.problems.is_empty() {
        return Err(x.problems);
    }
    x.push("dim", Scalar::U(dim as u64));
    x.push("L", Scalar::F(gas.side));
    x.push("phi", Scalar::F(gas.phi));
    x.push("rotation", Scalar::B(rotation));
    x.push("q", Scalar::F(q));
    if let Some(k) = ag.k0 {
        x.push("K0", Scalar::F(k));
    }
    x.push_grid(&grid);
    if let Some(m) = ag.max_collisions {
        x.push("max_collisions", Scalar::U(m));
    }
    x.push("clusters", Scalar::B(ag.extras.clusters));
    x.push(
        "velocity_distribution",
        Scalar::B(ag.extras.velocity_distribution),
    );
    let mut warnings = vec![];
    if ag.extras.clusters {
        warnings.push(
            "aggregation with \"clusters\": true: the clusters of an aggregating gas are its aggregates, \
             whose mass distribution is always stored; the free-cooling cluster statistics are not recorded"
                .into(),
        );
    }
    if !rotation && x.given("q") {
        warnings.push(
            "aggregation: `q` (moment of inertia) has no effect without \"rotation\": true".into(),
        );
    }
    warnings.extend(ordered_start_warning(&gas));
    Ok((spec, x.params, warnings))
}

/// Above the elastic fluid's limit (see [`engine::init::fluid_limit`]) a
/// lattice start does not melt: the gas starts partly ordered, which a user
/// asking for a dense gas should know before the campaign, not from the
/// realization's notes (found by a user audit at phi = 0.6 in 3D).
fn ordered_start_warning(gas: &GasSpec) -> Option<String> {
    let limit = engine::init::fluid_limit(gas.dim);
    let (phase, particle) = engine::init::beyond_fluid_limit(gas.dim);
    (gas.phi > limit).then(|| {
        format!(
            "phi = {} is above the {}D hard-{particle} fluid's limit {limit}: its elastic \
             equilibrium is {phase}, so the lattice start is not melted into a fluid (the gas \
             starts partly ordered)",
            gas.phi, gas.dim,
        )
    })
}

/// Viscoelastic explosion (force-based MD): keys -> `ViscoelasticSpec` with
/// the literature defaults. Lengths here are in particle radii.
fn build_viscoelastic(a: &[(&'static Key, Scalar)], location: &str) -> Result<Built, Vec<Problem>> {
    let mut x = Args::new(a, location, Scene::ViscoelasticExplosion);
    x.require(&["L", "t_max"], Scene::ViscoelasticExplosion);
    if !x.problems.is_empty() {
        return Err(x.problems);
    }
    let dim = x.u("dim").unwrap_or(2) as usize;
    let mut ve = ViscoelasticSpec::new(dim, x.f("L").unwrap_or(f64::NAN), x.grid());
    if let Some(v) = x.f("phi") {
        ve.phi = v;
    }
    if let Some(v) = x.f("v0") {
        ve.v0 = v;
    }
    if let Some(v) = x.f("rho") {
        ve.rho = v;
    }
    if let Some(v) = x.f("A") {
        ve.a_visc = v;
    }
    if let Some(v) = x.f("h") {
        ve.h = v;
    }
    if let Some(v) = x.u("snapshots") {
        ve.snapshots = v.min(usize::MAX as u64) as usize;
    }
    if let Some(Scalar::S(s)) = x.get("integrator") {
        ve.integrator = if s == "verlet" {
            Integrator::VelocityVerlet
        } else {
            Integrator::Rk4
        };
    }
    let spec = SceneSpec::ViscoelasticExplosion(ve);
    x.validate(&spec);
    if !x.problems.is_empty() {
        return Err(x.problems);
    }
    x.push("dim", Scalar::U(dim as u64));
    x.push("L", Scalar::F(ve.side));
    x.push("phi", Scalar::F(ve.phi));
    x.push("v0", Scalar::F(ve.v0));
    x.push("rho", Scalar::F(ve.rho));
    x.push("A", Scalar::F(ve.a_visc));
    x.push("h", Scalar::F(ve.h));
    let integ = match ve.integrator {
        Integrator::VelocityVerlet => "verlet",
        _ => "rk4",
    };
    x.push("integrator", Scalar::S(integ.into()));
    x.push_grid(&ve.grid);
    if ve.snapshots > 0 {
        x.push("snapshots", Scalar::U(ve.snapshots as u64));
    }
    let warnings = front_reach_warning(
        "viscoelastic explosion",
        format!("L = {}", ve.side),
        (ve.front_reach(), ve.v0 * ve.grid.t_max),
        ve.boundary_distance(),
        ", L/2 minus two diameters",
    );
    Ok((spec, x.params, warnings.into_iter().collect()))
}

/// The warning of the hard-particle scenes whose restitution allows an
/// inelastic collapse (delta = 0 with r < 1; physics.md section 2: accepted
/// only with a warning that the run may stall).
fn collapse_warning(restitution: &Restitution) -> Option<String> {
    restitution.allows_collapse().then(|| {
        format!(
            "delta = 0 with r = {} < 1: inelastic collapse possible (the run may stop with an error); \
             set delta, e.g. \"delta\": 1e-4, so slow collisions are elastic",
            restitution.r0
        )
    })
}

/// The warning of both explosion scenes when `reach`, how far the front
/// can get by t_max (`front_reach` of the scene's spec; with v0 t_max
/// beside it), exceeds the distance `limit` from the impulse point at which
/// the run stops (`what` says what it is, if anything); `point` names the
/// parameters it depends on. Until session 12 this compared v0 t_max
/// alone, which the front outruns early on: a 2D viscoelastic explosion at
/// L = 50, t_max = 20 stopped at the boundary without a warning. Since
/// session 13 an inelastic blast is bounded by its snowplough law
/// (`engine::spec::inelastic_front_reach`), where v0 t_max warned for every
/// shipped inelastic campaign.
fn front_reach_warning(
    scene: &str,
    point: String,
    (reach, ballistic): (f64, f64),
    limit: f64,
    what: &str,
) -> Option<String> {
    (reach > limit).then(|| {
        format!(
            "{scene} with {point}: {}, beyond the distance to the boundary ({limit}{what}), so it may \
             reach it; such a run stops cleanly there and its series end early (raise L or lower t_max)",
            engine::spec::front_reach_text(reach, ballistic)
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn explosion_defaults_and_variants() {
        let m = Manifest::from_json(
            r#"{"name": "e", "scene": "explosion", "L": 30, "r": 0.5, "t_max": 10, "seeds": 2}"#,
        )
        .unwrap();
        let SceneSpec::Explosion(ex) = m.points[0].spec else {
            panic!()
        };
        assert_eq!(
            (ex.gas.dim, ex.gas.phi, ex.v0, ex.restitution.delta),
            (2, 0.2, 1.0, 1e-4)
        );
        assert_eq!((ex.lambda, ex.kappa), (0.0, None));
        let m = Manifest::from_json(
            r#"{"name": "e", "scene": "explosion", "L": 30, "r": 0.5, "t_max": 10, "kappa": 0.3, "seeds": 2}"#,
        )
        .unwrap();
        assert!(m.points[0]
            .params
            .iter()
            .any(|(k, v)| *k == "n_check" && *v == Scalar::U(100)));
        let p = problems(
            r#"{"name": "e", "scene": "explosion", "L": 30, "r": 0.5, "beta": 0.3, "t_max": 10, "seeds": 2}"#,
        );
        assert!(
            p.iter()
                .any(|m| m.contains("`beta` is not a parameter of scene explosion")),
            "{p:?}"
        );
    }

    /// Whether a small explosion manifest with the keys `extra` (",
    /// \"r\": 1", ...) gets a warning containing `needle`.
    fn explosion_warns(extra: &str, needle: &str) -> bool {
        let m = Manifest::from_json(&format!(
            r#"{{"name": "e", "scene": "explosion", "L": 30, "t_max": 10, "seeds": 1{extra}}}"#
        ))
        .unwrap();
        m.warnings.iter().any(|w| w.contains(needle))
    }

    /// E(t) is stored only where it can change: `check` says so for
    /// r = 1 without hopping, and only there.
    #[test]
    fn elastic_explosion_warns_that_e_is_not_stored() {
        let warned = |extra: &str| explosion_warns(extra, "E(t) is constant");
        assert!(warned(r#", "r": 1"#));
        assert!(warned(r#", "r": 1, "lambda": 0.5"#));
        assert!(!warned(r#", "r": 0.99"#));
        assert!(!warned(r#", "r": 1, "kappa": 0.3"#));
    }

    /// A key given twice in one object is refused (serde_json would keep
    /// the last silently), at the top level and inside `points`.
    #[test]
    fn duplicate_keys_are_refused() {
        let p = problems(
            r#"{"name": "d", "scene": "free_cooling", "dim": 2, "L": 20, "phi": 0.1, "r": 0.9,
                "L": 30, "t_max": 10, "seeds": 1}"#,
        );
        assert!(
            p.len() == 1 && p[0].contains("key `L` appears twice"),
            "{p:?}"
        );
        let p = problems(
            r#"{"name": "d", "scene": "free_cooling", "dim": 2, "L": 20, "phi": 0.1, "r": 0.9,
                "t_max": 10, "seeds": 1, "points": [{"r": 0.5, "r": 0.6}]}"#,
        );
        assert!(
            p.len() == 1 && p[0].contains("key `r` appears twice"),
            "{p:?}"
        );
        // The same key in two objects is fine.
        assert!(problems(
            r#"{"name": "d", "scene": "free_cooling", "dim": 2, "L": 20, "phi": 0.1, "r": 0.9,
                "t_max": 10, "seeds": 1, "points": [{"r": 0.5}, {"r": 0.6}]}"#
        )
        .is_empty());
    }

    /// The duplicate-key check runs on the marked text where a non-finite
    /// literal keeps the original from parsing: its column is the one in the
    /// text as given (it was 8 too far per literal before it on the line).
    #[test]
    fn duplicate_key_column_ignores_the_marks() {
        let text = r#"{"name": "d", "scene": "free_cooling", "r": NaN, "phi": Infinity, "r": 1}"#;
        let at = text.rfind(r#""r""#).unwrap();
        let e = RawManifest::parse(text).unwrap_err();
        let (line, column) = match &e.problems[..] {
            [Problem::Syntax {
                line,
                column,
                message,
            }] => {
                assert!(message.contains("key `r` appears twice"), "{message}");
                (*line, *column)
            }
            p => panic!("{p:?}"),
        };
        // serde_json reports the position just after the key's string.
        assert_eq!(line, 1);
        assert!(
            (at + 1..=at + 5).contains(&column),
            "column {column}, the key starts at {}",
            at + 1
        );
        // No mark before it: the column is serde_json's own.
        let plain = r#"{"name": "d", "r": 1, "r": 2, "phi": NaN}"#;
        let at = plain.rfind(r#""r""#).unwrap();
        let e = RawManifest::parse(plain).unwrap_err();
        assert!(
            matches!(&e.problems[..], [Problem::Syntax { column, .. }] if (at + 1..=at + 5).contains(column)),
            "{:?}",
            e.problems
        );
    }

    /// A collision budget of zero would run nothing: refused in every scene
    /// that has one.
    #[test]
    fn zero_max_collisions_is_refused() {
        for scene in [
            r#""scene": "free_cooling", "dim": 2, "phi": 0.1, "r": 0.9"#,
            r#""scene": "explosion", "r": 0.5"#,
            r#""scene": "aggregation", "dim": 2, "phi": 0.1"#,
        ] {
            let p = problems(&format!(
                r#"{{"name": "z", {scene}, "L": 30, "t_max": 10, "seeds": 1, "max_collisions": 0}}"#
            ));
            assert!(
                p.len() == 1 && p[0].contains("max_collisions >= 1"),
                "{scene}: {p:?}"
            );
        }
    }

    /// Keys that a scene accepts but that change nothing in the given
    /// combination are named in a warning.
    #[test]
    fn keys_without_effect_warn() {
        let warnings = |text: &str| Manifest::from_json(text).unwrap().warnings;
        let ag = r#""name": "a", "scene": "aggregation", "dim": 2, "L": 20, "phi": 0.1, "t_max": 10, "seeds": 1"#;
        let w = warnings(&format!(r#"{{{ag}, "clusters": true}}"#));
        assert!(w.iter().any(|w| w.contains("mass distribution")), "{w:?}");
        let w = warnings(&format!(r#"{{{ag}, "q": 0.3}}"#));
        assert!(w.iter().any(|w| w.contains("`q`")), "{w:?}");
        assert!(warnings(&format!(r#"{{{ag}, "q": 0.3, "rotation": true}}"#)).is_empty());
        // (t_max = 2: the front stays clear of the boundary, no warning of that.)
        let ex = r#""name": "e", "scene": "explosion", "L": 30, "r": 0.5, "t_max": 2, "seeds": 1"#;
        let w = warnings(&format!(r#"{{{ex}, "n_check": 50}}"#));
        assert!(w.iter().any(|w| w.contains("`n_check`")), "{w:?}");
        assert!(warnings(&format!(r#"{{{ex}, "n_check": 50, "kappa": 0.3}}"#)).is_empty());
    }

    /// A gas denser than the elastic fluid's limit (0.494 for spheres,
    /// 0.700 for disks) is warned about: its lattice start does not melt
    /// (found by a user audit at phi = 0.6 in 3D, whose note said "melted").
    /// Below the limit, above the insertion limit, no warning.
    #[test]
    fn a_gas_beyond_the_fluid_limit_warns_that_it_starts_ordered() {
        let warnings = |scene: &str, dim: usize, phi: f64| {
            Manifest::from_json(&format!(
                r#"{{"name": "d", "scene": "{scene}", "dim": {dim}, "L": 20, "phi": {phi}, "r": 0.9, "delta": 1e-4, "t_max": 10, "seeds": 1}}"#
            ))
            .unwrap()
            .warnings
        };
        let ordered = |w: &[String]| w.iter().any(|w| w.contains("not melted into a fluid"));
        let w = warnings("free_cooling", 3, 0.6);
        assert!(ordered(&w) && w[0].contains("0.494"), "{w:?}");
        assert!(ordered(&warnings("free_cooling", 2, 0.75)));
        assert!(!ordered(&warnings("free_cooling", 3, 0.45)));
        assert!(!ordered(&warnings("free_cooling", 2, 0.65)));
    }

    /// Both explosion scenes warn when the front can get farther than the
    /// distance from the impulse point at which the run stops (the
    /// viscoelastic one did not, and its runs went on past the boundary;
    /// both compared v0 t_max alone, which the front outruns early on).
    #[test]
    fn explosions_warn_when_the_front_may_reach_the_boundary() {
        let warnings = |text: &str| Manifest::from_json(text).unwrap().warnings;
        let w = warnings(
            r#"{"name": "v", "scene": "viscoelastic_explosion", "dim": 2, "L": 50, "phi": 0.2,
                "t_max": 1000, "t_first": 0.5, "samples": 20, "seeds": 2}"#,
        );
        assert!(
            w.iter()
                .any(|w| w.contains("the front can get v0 t_max = 1000 from")
                    && w.contains("beyond the distance to the boundary (21")
                    && w.contains("stops cleanly there")),
            "{w:?}"
        );
        // v0 t_max = 20 < 21, but this run stops at the boundary (measured:
        // 4 seeds end at samples 57-60 of 61 at t_max = 20-30): it warns.
        let w = warnings(
            r#"{"name": "v", "scene": "viscoelastic_explosion", "dim": 2, "L": 50, "t_max": 20, "seeds": 1}"#,
        );
        assert!(
            w.iter().any(|w| w.contains("(more than v0 t_max = 20:")),
            "{w:?}"
        );
        let w = warnings(
            r#"{"name": "v", "scene": "viscoelastic_explosion", "dim": 2, "L": 50, "t_max": 2, "seeds": 1}"#,
        );
        assert!(w.is_empty(), "{w:?}");
        // Hard spheres, v0 t_max = 4 < 6.5: these 4 seeds stop at the boundary
        // (measured), so it warns.
        let w = warnings(
            r#"{"name": "e", "scene": "explosion", "dim": 3, "L": 16, "r": 1, "t_max": 4, "seeds": 4}"#,
        );
        assert!(
            w.iter()
                .any(|w| w.contains("(more than v0 t_max = 4:") && w.contains("boundary (6.5)")),
            "{w:?}"
        );
        let w = warnings(
            r#"{"name": "e", "scene": "explosion", "L": 30, "r": 0.5, "t_max": 20, "seeds": 1}"#,
        );
        assert!(
            w.iter()
                .any(|w| w.contains("beyond the distance to the boundary (13.5)")),
            "{w:?}"
        );
        // The shipped 2D inelastic campaign's point (L = 800, r = 0.1, to
        // t = 10^5): its front got to 190 of the 398.5 (measured at L = 600;
        // it warned on v0 t_max until session 13). With the cut-off at
        // delta = 10^-2 the blast turns elastic-like once its front slows
        // (measured: 298 by t = 10^5), and the elastic blast of r = 1 gets
        // there soon after 10^4: those two still warn, and say which point.
        let campaign = |r: f64, delta: f64, t_max: f64| {
            warnings(&format!(
                r#"{{"name": "e", "scene": "explosion", "L": 800, "r": {r}, "delta": {delta}, "t_max": {t_max}, "seeds": 1}}"#
            ))
            .into_iter()
            .filter(|w| w.contains("boundary"))
            .collect::<Vec<_>>()
        };
        assert_eq!(campaign(0.1, 1e-4, 1e5), Vec::<String>::new());
        assert_eq!(campaign(0.5, 1e-4, 1e5), Vec::<String>::new());
        let w = campaign(0.1, 1e-2, 1e5);
        assert!(
            w.len() == 1
                && w[0].contains("r = 0.1, delta = 0.01, t_max = 100000")
                && w[0].contains("inelastic blast can get about 670"),
            "{w:?}"
        );
        assert_eq!(campaign(1.0, 1e-4, 1e4).len(), 1);
    }

    #[test]
    fn aggregation_and_viscoelastic_defaults() {
        let m = Manifest::from_json(
            r#"{"name": "a", "scene": "aggregation", "dim": 3, "L": 10, "phi": 0.1, "rotation": true, "t_max": 10, "seeds": 1}"#,
        )
        .unwrap();
        let SceneSpec::Aggregation(ag) = m.points[0].spec else {
            panic!()
        };
        assert_eq!((ag.q, ag.rotation, ag.k0), (0.4, true, None));
        let p = problems(
            r#"{"name": "a", "scene": "aggregation", "dim": 2, "L": 10, "phi": 0.1, "K0": 1, "t_max": 10, "seeds": 1}"#,
        );
        assert!(
            p.iter().any(|m| m.contains("only with \"rotation\": true")),
            "{p:?}"
        );
        let m = Manifest::from_json(
            r#"{"name": "v", "scene": "viscoelastic_explosion", "L": 40, "t_max": 5, "integrator": "verlet", "seeds": 1}"#,
        )
        .unwrap();
        let SceneSpec::ViscoelasticExplosion(ve) = m.points[0].spec else {
            panic!()
        };
        assert_eq!((ve.rho, ve.a_visc, ve.h, ve.phi), (1e4, 0.028, 0.005, 0.2));
        assert!(matches!(
            ve.integrator,
            engine::soft::Integrator::VelocityVerlet
        ));
        let p = problems(
            r#"{"name": "v", "scene": "viscoelastic_explosion", "L": 40, "t_max": 5, "r": 0.5, "seeds": 1}"#,
        );
        assert!(
            p.iter()
                .any(|m| m.contains("`r` is not a parameter of scene viscoelastic_explosion")),
            "{p:?}"
        );
    }

    fn problems(text: &str) -> Vec<String> {
        match Manifest::from_json(text) {
            Ok(_) => vec![],
            Err(e) => e.problems.iter().map(|p| p.to_string()).collect(),
        }
    }

    const OK: &str = r#"{"name": "t", "scene": "free_cooling", "dim": 2, "L": [10, 20], "phi": 0.1,
        "r": [0.9, 0.5], "delta": 1e-4, "t_max": 10, "seeds": 3}"#;

    #[test]
    fn grid_is_cartesian_product_in_key_order() {
        let m = Manifest::from_json(OK).unwrap();
        assert_eq!(m.points.len(), 4);
        let lr: Vec<(String, String)> = m
            .points
            .iter()
            .map(|p| {
                let g = |n| {
                    p.params
                        .iter()
                        .find(|(k, _)| *k == n)
                        .unwrap()
                        .1
                        .to_string()
                };
                (g("L"), g("r"))
            })
            .collect();
        assert_eq!(lr[0], ("10".into(), "0.9".into()));
        assert_eq!(lr[1], ("10".into(), "0.5".into()));
        assert_eq!(lr[2], ("20".into(), "0.9".into()));
        assert_eq!(m.points[0].seeds, vec![0, 1, 2]);
        assert!(m.warnings.is_empty());
    }

    #[test]
    fn defaults_and_collapse_warning() {
        let m = Manifest::from_json(r#"{"name": "t", "scene": "free_cooling", "dim": 3, "L": 10, "phi": 0.1, "r": 0.9, "t_max": 100, "seeds": [4, 2]}"#).unwrap();
        let p = &m.points[0];
        let SceneSpec::FreeCooling(fc) = p.spec else {
            panic!()
        };
        assert_eq!(fc.grid.samples, 60);
        assert!(fc.grid.t_first > 0.0 && fc.grid.t_first <= 0.1);
        assert!(
            m.warnings[0].contains("inelastic collapse possible"),
            "{:?}",
            m.warnings
        );
        assert_eq!(p.seeds, vec![4, 2]);
    }

    /// Explosions with delta = 0 and r < 1 get the same warning as free
    /// cooling (physics.md section 2; until session 13 they got none); the
    /// default delta (1e-4) and r = 1 do not.
    #[test]
    fn explosions_warn_of_collapse_too() {
        let warned = |extra: &str| explosion_warns(extra, "inelastic collapse possible");
        assert!(warned(r#", "r": 0.5, "delta": 0"#));
        assert!(!warned(r#", "r": 0.5"#));
        assert!(!warned(r#", "r": 1, "delta": 0"#));
    }

    #[test]
    fn typo_gets_suggestion() {
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "L": 10, "phii": 0.1, "r": 0.9, "t_max": 1, "seeds": 1}"#,
        );
        assert!(
            p.iter()
                .any(|m| m.contains("unknown key `phii`; did you mean `phi`?")),
            "{p:?}"
        );
    }

    /// A user audit: `D` was taken for a typo of `L`.
    #[test]
    fn d_suggests_dim() {
        assert_eq!(suggest("D").as_deref(), Some("dim"));
        assert_eq!(suggest("d").as_deref(), Some("dim"));
        assert_eq!(suggest("Dimension").as_deref(), Some("dim"));
        // Typos still find their key.
        assert_eq!(suggest("l").as_deref(), Some("L"));
        assert_eq!(suggest("phii").as_deref(), Some("phi"));
        assert_eq!(suggest("betta").as_deref(), Some("beta"));
        let p = problems(&OK.replace(r#""dim": 2"#, r#""D": 2"#));
        assert!(
            p.iter()
                .any(|m| m == "unknown key `D`; did you mean `dim`?"),
            "{p:?}"
        );
    }

    /// A user audit: a UTF-8 byte order mark was "JSON syntax error at
    /// line 1, column 1: expected value".
    #[test]
    fn a_leading_byte_order_mark_is_skipped() {
        let with_bom = format!("\u{feff}{OK}");
        let m = Manifest::from_json(&with_bom).unwrap();
        assert_eq!(m, Manifest::from_json(OK).unwrap());
        // Only at the start: elsewhere it is still not JSON.
        assert!(!problems(&format!("{OK}\u{feff}")).is_empty());
    }

    /// A long value is cut at a character boundary (it panicked when byte
    /// 37 fell inside a multi-byte character).
    #[test]
    fn a_long_non_ascii_value_is_shortened_without_a_panic() {
        let long = format!("a{}", "é".repeat(30));
        let p = problems(&OK.replace(r#""phi": 0.1"#, &format!(r#""phi": ["{long}"]"#)));
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(
            p[0].starts_with(r#"phi = "aéééé"#) && p[0].contains("... is not allowed"),
            "{p:?}"
        );
    }

    /// A user audit: `r: [[0.9]]` was reported as `r = [0.9]`.
    #[test]
    fn a_nested_list_is_shown_as_written() {
        let p = problems(&OK.replace(r#""r": [0.9, 0.5]"#, r#""r": [[0.9]]"#));
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].starts_with("r = [[0.9]] is not allowed: "), "{p:?}");
        assert!(p[0].contains("its entry [0.9] is itself a list"), "{p:?}");
        // A bad entry of a flat list is still named alone.
        let p = problems(&OK.replace(r#""r": [0.9, 0.5]"#, r#""r": [0.9, 3]"#));
        assert!(p[0].starts_with("r = 3 is not allowed"), "{p:?}");
    }

    /// A misspelt or wrongly typed key hides nothing elsewhere: the other
    /// points' values of the key it resembles are still checked (until
    /// session 13 every later problem naming that key was dropped, found
    /// by a review), and the point where the key was misspelt is not also
    /// told the key is missing.
    #[test]
    fn a_misspelt_key_hides_no_other_point_s_range_error() {
        let base = r#""name": "t", "scene": "free_cooling", "dim": 3, "L": 16, "phi": 0.05, "r": 0.7, "delta": 1e-3, "t_max": 50, "seeds": 3"#;
        let p = problems(&format!(
            r#"{{{base}, "points": [{{"betta": 0.2}}, {{"beta": 7}}, {{"r": 3}}]}}"#
        ));
        assert_eq!(p.len(), 3, "{p:?}");
        assert!(
            p[0].contains("points[0]: unknown key `betta`; did you mean `beta`?"),
            "{p:?}"
        );
        assert!(p[1].contains("points[1]: beta = 7 is not allowed"), "{p:?}");
        assert!(p[2].contains("points[2]: r = 3 is not allowed"), "{p:?}");
        let p = problems(&format!(
            r#"{{{base}, "betta": 0.2, "points": [{{"beta": 7}}, {{"beta": 0}}]}}"#
        ));
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[1].contains("points[0]: beta = 7"), "{p:?}");
        let p = problems(&format!(
            r#"{{{base}, "points": [{{"sigma": "Inf"}}, {{"beta": 7}}, {{"sigma": -1}}]}}"#
        ));
        assert_eq!(p.len(), 3, "{p:?}");
        assert!(
            p[2].contains("points[2]: sigma = -1 is not allowed"),
            "{p:?}"
        );
        // A required key of the wrong type is not also reported missing,
        // but where it is missing elsewhere, that is said; and a key really
        // missing beside it is (r here: the refused L's empty list of
        // values used to empty the grid and hide it).
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "L": "ten", "phi": 0.1, "t_max": 1, "seeds": 1}"#,
        );
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[1].contains("missing key `r`"), "{p:?}");
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "phi": 0.1, "t_max": 1, "seeds": 1, "r": 0.5,
                "points": [{"L": "ten"}, {"phi": 0.2}]}"#,
        );
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[0].contains("points[0]: L = \"ten\""), "{p:?}");
        assert!(p[1].contains("points[1]") && p[1].contains("L"), "{p:?}");
        // Nor does one bad element of a list hide another, nor a misspelt
        // key's suggestion the value of the key it suggests.
        let short =
            r#""name": "t", "scene": "free_cooling", "dim": 2, "phi": 0.1, "t_max": 1, "seeds": 1"#;
        let p = problems(&format!(r#"{{{short}, "L": 10, "r": [0.5, "x", 3]}}"#));
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(
            p.iter().any(|m| m.contains("r = 3 is not allowed")),
            "{p:?}"
        );
        let p = problems(&format!(r#"{{{short}, "r": 0.5, "L": -5, "LL": 10}}"#));
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(
            p.iter().any(|m| m.contains("L = -5 is not allowed")),
            "{p:?}"
        );
    }

    #[test]
    fn wrong_scene_named() {
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "L": 10, "phi": 0.1, "r": 0.9, "v0": 1, "t_max": 1, "seeds": 1}"#,
        );
        assert!(
            p.iter()
                .any(|m| m.contains("`v0` is not a parameter of scene free_cooling")),
            "{p:?}"
        );
    }

    #[test]
    fn syntax_error_has_line_and_column() {
        let p = problems("{\"name\": \"t\",\n \"dim\": 2,,\n}");
        assert!(p[0].contains("line 2, column"), "{p:?}");
    }

    #[test]
    fn ranges_from_engine_one_message_per_problem() {
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 3, "L": [10, 12, 14], "phi": 0.7, "r": 1.5, "delta": -1, "t_max": 1, "seeds": 1}"#,
        );
        assert_eq!(p.len(), 3, "{p:?}");
        assert!(
            p.iter().any(|m| m.starts_with("phi = 0.7")
                && m.contains("0.64")
                && m.contains("(in 3 points)")),
            "{p:?}"
        );
        assert!(p.iter().any(|m| m.starts_with("r = 1.5")));
        assert!(p.iter().any(|m| m.starts_with("delta = -1")));
    }

    /// Found with a manifest holding `seeds: 0` and `t_max: -1`: the first
    /// phase refused the seeds and the range of t_max went unreported, so a
    /// user fixed one problem per run while the message said "1 problem".
    #[test]
    fn first_phase_problems_do_not_hide_range_problems() {
        let p = problems(
            r#"{"name": "a/b", "scene": "free_cooling", "dim": 4, "L": 10, "phi": 0.1, "r": 0.5, "sigm": 2, "t_max": -1, "seeds": 0}"#,
        );
        assert_eq!(p.len(), 5, "{p:?}");
        for start in [
            "name = ",
            "unknown key `sigm`",
            "seeds = 0",
            "dim = 4",
            "t_max = -1",
        ] {
            assert!(p.iter().any(|m| m.starts_with(start)), "{start}: {p:?}");
        }
        // A key refused in the first phase is not reported again by the
        // second (a value of the wrong type is not also "missing").
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "L": 10, "phi": "x", "r": 0.5, "t_max": 1, "seeds": 1}"#,
        );
        assert_eq!(p.len(), 1, "{p:?}");
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "L": 10, "ph": 0.1, "r": 0.5, "t_max": 1, "seeds": 1}"#,
        );
        assert_eq!(p.len(), 1, "{p:?}");
    }

    /// Found: a bad `dim` stopped the gas's checks, so `"dim": 4` hid
    /// `"L": -5` (and phi, whose bound depends on dim) in every scene.
    #[test]
    fn a_bad_dim_hides_no_other_problem() {
        for (scene, extra, more) in [
            ("free_cooling", r#""r": 0.5, "#, ""),
            ("explosion", r#""r": 0.5, "#, ""),
            ("aggregation", "", ""),
            ("viscoelastic_explosion", r#""h": -1, "#, "h = -1"),
        ] {
            let p = problems(&format!(
                r#"{{"name": "t", "scene": "{scene}", "dim": 4, "L": -5, "phi": 0.9, {extra}"t_max": 1, "seeds": 1}}"#
            ));
            for start in ["dim = 4", "L = -5", "phi = 0.9", more]
                .into_iter()
                .filter(|m| !m.is_empty())
            {
                assert!(
                    p.iter().any(|m| m.starts_with(start)),
                    "{scene}: {start}: {p:?}"
                );
            }
        }
        // Without a dimension phi is held to the loosest bound: 0.7 would
        // be refused in 3D but not in 2D, so it is not reported.
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 5, "L": 10, "phi": 0.7, "r": 0.5, "t_max": 1, "seeds": 1}"#,
        );
        assert_eq!(p.len(), 1, "{p:?}");
    }

    #[test]
    fn nan_and_strings_refused() {
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "L": "NaN", "phi": 0.1, "r": 0.9, "t_max": 1, "seeds": 1}"#,
        );
        assert!(
            p.iter()
                .any(|m| m.starts_with("L = \"NaN\"") && m.contains("a number")),
            "{p:?}"
        );
    }

    /// Issue 10: `1e999`, `NaN`, `-Infinity` are syntax errors to serde_json;
    /// they are reported against their field instead, and strings that merely
    /// look like them are left alone.
    #[test]
    fn non_finite_literals_are_named_by_field() {
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "L": 1e999, "phi": [0.1, NaN],
                "r": 0.9, "t_max": -Infinity, "seeds": 1, "description": "1e999 NaN"}"#,
        );
        assert_eq!(p.len(), 3, "{p:?}");
        assert!(p[0].starts_with("L = 1e999 is not allowed: a finite number (1e999 is beyond"));
        assert!(p[1].starts_with("phi = NaN is not allowed: a finite number"));
        assert!(p[2].starts_with("t_max = -Infinity is not allowed"));
        let marked = mark_non_finite_literals(r#"{"a": "NaN 1e999", "b": 1e999, "c": 1e3}"#);
        assert_eq!(
            marked.as_deref(),
            Some("{\"a\": \"NaN 1e999\", \"b\": \"\\u00011e999\", \"c\": 1e3}")
        );
        // A real syntax error stays one, with its position.
        let p = problems(r#"{"name": "t", "L": NaN, "phi": yes}"#);
        assert!(
            p[0].starts_with("JSON syntax error at line 1, column"),
            "{p:?}"
        );
    }

    #[test]
    fn points_override_top_level() {
        let m = Manifest::from_json(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "phi": 0.1, "r": 0.9, "delta": 1e-4, "t_max": 1, "seeds": 2,
                "points": [{"L": 10}, {"L": 20, "r": [0.5, 0.6], "seeds": [7]}]}"#,
        )
        .unwrap();
        assert_eq!(m.points.len(), 3);
        assert_eq!(m.points[2].seeds, vec![7]);
    }

    #[test]
    fn smooth_only_refuses_q() {
        let p = problems(
            r#"{"name": "t", "scene": "free_cooling", "dim": 2, "L": 10, "phi": 0.1, "r": 0.9, "q": 0.5, "t_max": 1, "seeds": 1}"#,
        );
        assert!(p.iter().any(|m| m.contains("give `beta` too")), "{p:?}");
    }
}
