//! The in-memory input of a collapse: one [`SizeSeries`] per system size,
//! and [`group_series`], which sorts series into groups that differ only in
//! the system size (refusing mixed groups with a message that names the
//! differing parameters).

use std::collections::{BTreeMap, BTreeSet};

use super::FssError;

/// Keys that legitimately differ between the sizes of one series: the size
/// itself and what follows from it, and bookkeeping of the sweep (`index`:
/// position in the manifest; `t_first`: by default derived from the
/// realised density, which rounding N makes differ in the last digits;
/// `notes`, `stop_reasons`, `n_realizations`: attributes of a point that
/// describe its runs, not its parameters).
pub const SIZE_DEPENDENT_KEYS: [&str; 11] = [
    "L",
    "N",
    "seeds",
    "n_seeds",
    "id",
    "point_id",
    "index",
    "t_first",
    "notes",
    "stop_reasons",
    "n_realizations",
];

/// What plays the system size in a collapse: a parameter raised to a
/// power, `L` (the default) or e.g. `lambda^-1` for an explosion into an
/// ambient gas, whose crossover time grows as lambda falls.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeParam {
    pub key: String,
    pub exp: f64,
}

impl Default for SizeParam {
    fn default() -> Self {
        Self {
            key: "L".into(),
            exp: 1.0,
        }
    }
}

impl SizeParam {
    /// `KEY` or `KEY^EXP` (EXP finite and nonzero), e.g. `L`, `lambda^-1`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (key, exp) = match s.split_once('^') {
            None => (s.trim(), 1.0),
            Some((k, e)) => (
                k.trim(),
                e.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|e| e.is_finite() && *e != 0.0)
                    .ok_or_else(|| {
                        format!("size {s:?}: exponent {e:?} must be a finite nonzero number")
                    })?,
            ),
        };
        if key.is_empty() {
            return Err(format!(
                "size {s:?}: expected PARAM or PARAM^EXP, e.g. L or lambda^-1"
            ));
        }
        Ok(Self {
            key: key.into(),
            exp,
        })
    }

    /// The size of a point whose parameter has value `v`: `v^exp`, or None
    /// when that cannot be a size (v <= 0 or not finite).
    pub fn size_of(&self, v: f64) -> Option<f64> {
        (v.is_finite() && v > 0.0).then(|| v.powf(self.exp))
    }

    /// The symbol in labels: `L`, or `lambda^-1`.
    pub fn symbol(&self) -> String {
        if self.exp == 1.0 {
            self.key.clone()
        } else {
            format!("{}^{}", self.key, self.exp)
        }
    }

    /// Legend label of a series of size `l`, naming the parameter's value.
    pub fn label(&self, l: f64) -> String {
        let v = l.powf(1.0 / self.exp);
        format!("{} = {}", self.key, (v * 1e6).round() / 1e6)
    }
}

/// The time series of one observable at one system size.
#[derive(Clone, Debug, PartialEq)]
pub struct SizeSeries {
    /// System size L (box side, in particle diameters).
    pub l: f64,
    /// Sample times, strictly increasing.
    pub time: Vec<f64>,
    /// Ensemble mean at each time.
    pub mean: Vec<f64>,
    /// Standard error of the mean at each time.
    pub stderr: Vec<f64>,
    /// `realizations[seed][t]`; may be empty when only mean and stderr are
    /// known (the bootstrap is then parametric).
    pub realizations: Vec<Vec<f64>>,
    /// Every parameter of the point, values normalised with [`normalise_value`].
    pub params: BTreeMap<String, String>,
    /// Where it came from (`file:/points/<id>`), for messages.
    pub source: String,
}

impl SizeSeries {
    /// A series whose mean and standard error are computed from its realizations.
    pub fn from_realizations(
        l: f64,
        time: Vec<f64>,
        realizations: Vec<Vec<f64>>,
        params: BTreeMap<String, String>,
        source: impl Into<String>,
    ) -> Result<Self, FssError> {
        let source = source.into();
        if let Some((i, r)) = realizations
            .iter()
            .enumerate()
            .find(|(_, r)| r.len() != time.len())
        {
            return Err(FssError::BadSeries {
                source_name: source,
                message: format!(
                    "realization {i} has {} values but time has {}",
                    r.len(),
                    time.len()
                ),
            });
        }
        let (mean, stderr) = mean_stderr(&realizations, time.len());
        Ok(SizeSeries {
            l,
            time,
            mean,
            stderr,
            realizations,
            params,
            source,
        })
    }

    /// Number of realizations (seeds).
    pub fn n_seeds(&self) -> usize {
        self.realizations.len()
    }

    /// Check lengths, ordering and the value of L.
    pub fn validate(&self) -> Result<(), FssError> {
        let bad = |message: String| FssError::BadSeries {
            source_name: self.source.clone(),
            message,
        };
        if !(self.l.is_finite() && self.l > 0.0) {
            return Err(bad(format!("system size L = {} must be positive", self.l)));
        }
        let n = self.time.len();
        if self.mean.len() != n || self.stderr.len() != n {
            return Err(bad(format!(
                "time has {n} values, mean {}, stderr {}",
                self.mean.len(),
                self.stderr.len()
            )));
        }
        if let Some(r) = self.realizations.iter().find(|r| r.len() != n) {
            return Err(bad(format!(
                "a realization has {} values, time has {n}",
                r.len()
            )));
        }
        if self
            .time
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(bad("time must be strictly increasing".into()));
        }
        Ok(())
    }

    /// The same series with the realizations `idx` (a bootstrap resample):
    /// mean and stderr recomputed.
    pub fn resampled(&self, idx: &[usize]) -> SizeSeries {
        let realizations: Vec<Vec<f64>> =
            idx.iter().map(|&i| self.realizations[i].clone()).collect();
        let (mean, stderr) = mean_stderr(&realizations, self.time.len());
        SizeSeries {
            l: self.l,
            time: self.time.clone(),
            mean,
            stderr,
            realizations,
            params: self.params.clone(),
            source: self.source.clone(),
        }
    }
}

/// Point-by-point mean and standard error of the mean of realizations of
/// `n_t` values each: [`crate::store::mean_stderr`], the one definition the
/// ensemble files are written with (sample standard deviation with n - 1,
/// divided by sqrt(n); zero for a single realization), and NaN at every
/// time for no realization.
pub fn mean_stderr(realizations: &[Vec<f64>], n_t: usize) -> (Vec<f64>, Vec<f64>) {
    if realizations.is_empty() {
        return (vec![f64::NAN; n_t], vec![f64::NAN; n_t]);
    }
    debug_assert!(realizations.iter().all(|r| r.len() == n_t));
    let rows: Vec<&[f64]> = realizations.iter().map(Vec::as_slice).collect();
    crate::store::mean_stderr(&rows)
}

/// Normalise a parameter value so that `0.9`, `0.90` and `9e-1` compare
/// equal: numbers are printed in Rust's shortest round-trip form (`16.0`
/// becomes `16`), everything else is kept as is.
pub fn normalise_value(v: &str) -> String {
    let t = v.trim();
    match t.parse::<f64>() {
        Ok(x) if x.is_finite() => format!("{x}"),
        _ => t.to_string(),
    }
}

/// One series of system sizes: every parameter equal except the size.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// Values of the `--group-by` keys that define the group (empty without grouping).
    pub key: BTreeMap<String, String>,
    /// The sizes, sorted by increasing L.
    pub series: Vec<SizeSeries>,
}

impl Group {
    /// `r0=0.9, phi=0.1`, or `all points` without grouping keys.
    pub fn describe(&self) -> String {
        if self.key.is_empty() {
            "all points".into()
        } else {
            self.key
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    }
    /// Parameters shared by every size (L and N excluded).
    pub fn common_params(&self) -> BTreeMap<String, String> {
        let mut out = self.series[0].params.clone();
        out.retain(|k, v| {
            !SIZE_DEPENDENT_KEYS.contains(&k.as_str())
                && self.series.iter().all(|s| s.params.get(k) == Some(v))
        });
        out
    }
}

/// Refuse a name of `option` (`--group-by`, `--ignore`) that no point of
/// `series` has as a parameter: grouping by it put every point in one group
/// labelled `foo=<absent>`, and ignoring it did nothing, silently (found by a
/// user audit). A parameter that only some points have is a real value
/// (absent at the others) and passes.
pub fn check_param_names(
    series: &[SizeSeries],
    option: &str,
    names: &[String],
) -> Result<(), FssError> {
    let known: BTreeSet<&str> = series
        .iter()
        .flat_map(|s| s.params.keys().map(String::as_str))
        .collect();
    // The reader also gives the point's bookkeeping attributes; they are
    // not parameters to list.
    use crate::store::names;
    let bookkeeping = [
        names::INDEX,
        names::N_REALIZATIONS,
        names::NOTES,
        names::STOP,
        names::REALIZATION_STOPS,
    ];
    for name in names {
        // A bookkeeping attribute is refused too: `--group-by notes` grouped
        // by the runs' notes (found by a helper).
        if !known.contains(name.as_str()) || bookkeeping.contains(&name.as_str()) {
            return Err(FssError::UnknownParameter(crate::store::no_such_parameter(
                option,
                name,
                name,
                known.iter().copied().filter(|k| !bookkeeping.contains(k)),
            )));
        }
    }
    Ok(())
}

/// Split `series` into groups by the values of `group_by`, and check that
/// within each group all parameters except the size-dependent ones (and
/// `ignore`) agree and every L appears once. A group needs two sizes.
pub fn group_series(
    series: Vec<SizeSeries>,
    group_by: &[String],
    ignore: &[String],
) -> Result<Vec<Group>, FssError> {
    for s in &series {
        s.validate()?;
    }
    let mut groups: BTreeMap<Vec<String>, Vec<SizeSeries>> = BTreeMap::new();
    for s in series {
        let key: Vec<String> = group_by
            .iter()
            .map(|k| {
                s.params
                    .get(k)
                    .cloned()
                    .unwrap_or_else(|| "<absent>".into())
            })
            .collect();
        groups.entry(key).or_default().push(s);
    }
    let mut out = Vec::new();
    for (key, mut members) in groups {
        members.sort_by(|a, b| a.l.total_cmp(&b.l));
        let key: BTreeMap<String, String> = group_by.iter().cloned().zip(key).collect();
        let label = if key.is_empty() {
            String::new()
        } else {
            format!(
                " in group {}",
                key.iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        // Parameters that differ.
        let keys: BTreeSet<&String> = members.iter().flat_map(|s| s.params.keys()).collect();
        let mut differing = Vec::new();
        for k in keys {
            if SIZE_DEPENDENT_KEYS.contains(&k.as_str())
                || group_by.contains(k)
                || ignore.contains(k)
            {
                continue;
            }
            let values: BTreeSet<&str> = members
                .iter()
                .map(|s| s.params.get(k).map(String::as_str).unwrap_or("<absent>"))
                .collect();
            if values.len() > 1 {
                differing.push(format!(
                    "{k} ({})",
                    values.into_iter().collect::<Vec<_>>().join(", ")
                ));
            }
        }
        let sizes: BTreeSet<u64> = members.iter().map(|s| s.l.to_bits()).collect();
        if !differing.is_empty() && sizes.len() < 2 {
            // One size whose points differ otherwise: --group-by or --ignore
            // cannot help (an audit was sent to --ignore beta, then told the
            // size "appears twice").
            return Err(FssError::TooFewSizes {
                n: 1,
                context: format!(
                    "{label} (one size only: {}, at every point; they differ in {})",
                    members[0].l,
                    differing.join(", ")
                ),
            });
        }
        if !differing.is_empty() {
            let keys: Vec<&str> = differing
                .iter()
                .map(|d| d.split(' ').next().unwrap_or(""))
                .collect();
            // Grouping by a key that changes with the size (a t_max chosen
            // per L or per lambda) leaves one size per group, which cannot
            // collapse (found by a review on manifests/explosion_lambda.json):
            // then the way on is to ignore it.
            let one_size_each = {
                let mut per: BTreeMap<Vec<&str>, usize> = BTreeMap::new();
                for s in &members {
                    let key: Vec<&str> = keys
                        .iter()
                        .map(|k| s.params.get(*k).map(String::as_str).unwrap_or("<absent>"))
                        .collect();
                    *per.entry(key).or_default() += 1;
                }
                per.values().all(|&n| n < 2)
            };
            let advice = if one_size_each {
                format!(
                    "they change with the size, so --group-by {} would leave groups of one size: if the difference does not matter to the scaling, pass --ignore {}, else select points that share them",
                    keys.join(","),
                    keys.join(",")
                )
            } else {
                let mut suggested: Vec<String> = group_by.to_vec();
                suggested.extend(keys.iter().map(|k| k.to_string()));
                format!(
                    "pass --group-by {} to collapse each series separately (or select the files of one series)",
                    suggested.join(",")
                )
            };
            return Err(FssError::MixedGroup(format!(
                "the points{label} differ in parameters other than the system size: {}; a collapse needs one series of sizes with everything else equal: {advice}",
                differing.join(", "),
            )));
        }
        for w in members.windows(2) {
            if w[0].l == w[1].l {
                return Err(FssError::DuplicateSize(format!(
                    "size {} appears twice{label} ({} and {}); merge them or select one",
                    w[0].l, w[0].source, w[1].source
                )));
            }
        }
        if members.len() < 2 {
            return Err(FssError::TooFewSizes {
                n: members.len(),
                context: format!(
                    "{label} (one size only: {})",
                    members.first().map(|s| s.l).unwrap_or(f64::NAN)
                ),
            });
        }
        out.push(Group {
            key,
            series: members,
        });
    }
    if out.is_empty() {
        return Err(FssError::TooFewSizes {
            n: 0,
            context: " (no points were read)".into(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(l: f64, params: &[(&str, &str)]) -> SizeSeries {
        let mut p: BTreeMap<String, String> = params
            .iter()
            .map(|(k, v)| (k.to_string(), normalise_value(v)))
            .collect();
        p.insert("L".into(), normalise_value(&l.to_string()));
        SizeSeries::from_realizations(
            l,
            vec![1.0, 2.0],
            vec![vec![1.0, 0.5], vec![1.2, 0.6]],
            p,
            format!("L{l}"),
        )
        .unwrap()
    }

    /// A user audit: `--group-by foo` ran and labelled the group
    /// `[foo=<absent>]`, `--ignore foo` passed silently.
    #[test]
    fn unknown_parameter_names_are_refused() {
        let series = vec![
            s(8.0, &[("r", "0.9")]),
            s(16.0, &[("r", "0.9"), ("kappa", "1")]),
        ];
        let err = check_param_names(&series, "--group-by", &["foo".into()]).unwrap_err();
        assert!(matches!(err, FssError::UnknownParameter(_)));
        assert_eq!(
            err.to_string(),
            "--group-by foo: no point has a parameter foo; the points have: L, kappa, r"
        );
        let err = check_param_names(&series, "--ignore", &["r".into(), "bar".into()]).unwrap_err();
        assert!(err.to_string().starts_with("--ignore bar: "), "{err}");
        // Present at some points only: a value like any other.
        check_param_names(&series, "--group-by", &["kappa".into(), "r".into()]).unwrap();
        check_param_names(&series, "--ignore", &[]).unwrap();
        // Bookkeeping attributes the reader gives are not parameters.
        let mut noted = s(8.0, &[("r", "0.9")]);
        noted.params.insert("notes".into(), "lattice start".into());
        let err = check_param_names(&[noted], "--group-by", &["notes".into()]).unwrap_err();
        assert!(err.to_string().ends_with("the points have: L, r"), "{err}");
    }

    #[test]
    fn mean_and_stderr() {
        let x = s(8.0, &[]);
        assert!((x.mean[0] - 1.1).abs() < 1e-12);
        assert!((x.stderr[0] - 0.1).abs() < 1e-12);
    }

    #[test]
    fn no_realizations_give_nan_at_every_time() {
        let (m, s) = mean_stderr(&[], 3);
        assert_eq!((m.len(), s.len()), (3, 3));
        assert!(m.iter().chain(&s).all(|x| x.is_nan()));
    }

    #[test]
    fn normalises_numbers() {
        assert_eq!(normalise_value("0.90"), normalise_value("9e-1"));
        assert_eq!(normalise_value("16.0"), "16");
        assert_eq!(normalise_value("smooth"), "smooth");
    }

    #[test]
    fn mixed_groups_refused_and_split() {
        let v = vec![
            s(8.0, &[("r0", "0.9"), ("N", "10")]),
            s(16.0, &[("r0", "0.9"), ("N", "40")]),
            s(8.0, &[("r0", "0.8"), ("N", "10")]),
            s(16.0, &[("r0", "0.8"), ("N", "40")]),
        ];
        let err = group_series(v.clone(), &[], &[]).unwrap_err().to_string();
        assert!(err.contains("r0 (0.8, 0.9)"), "{err}");
        assert!(err.contains("--group-by r0"), "{err}");
        let g = group_series(v, &["r0".into()], &[]).unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].describe(), "r0=0.8");
        assert_eq!(g[1].series.len(), 2);
    }

    /// A t_max that changes with the size (manifests/explosion_lambda.json:
    /// one t_max per lambda): --group-by t_max would leave one size per
    /// group, so the message says --ignore, which works.
    #[test]
    fn a_key_that_changes_with_the_size_is_to_be_ignored_not_grouped() {
        let v = vec![
            s(8.0, &[("t_max", "800")]),
            s(16.0, &[("t_max", "4000")]),
            s(32.0, &[("t_max", "20000")]),
        ];
        let err = group_series(v.clone(), &[], &[]).unwrap_err().to_string();
        assert!(err.contains("t_max (20000, 4000, 800)"), "{err}");
        assert!(err.contains("--ignore t_max"), "{err}");
        assert!(!err.contains("pass --group-by"), "{err}");
        assert_eq!(group_series(v, &[], &["t_max".into()]).unwrap().len(), 1);
        // r = 0.5 at three sizes and r = 0.9 at one (found by a review): r
        // does not change with the size, one group has three sizes, and
        // ignoring r would merge two physics series: --group-by it.
        let v = vec![
            s(20.0, &[("r", "0.5")]),
            s(30.0, &[("r", "0.5")]),
            s(40.0, &[("r", "0.5")]),
            s(20.0, &[("r", "0.9")]),
        ];
        let err = group_series(v, &[], &[]).unwrap_err().to_string();
        assert!(err.contains("--group-by r"), "{err}");
        assert!(!err.contains("--ignore"), "{err}");
    }

    #[test]
    fn duplicates_and_single_sizes_refused() {
        let err = group_series(vec![s(8.0, &[]), s(8.0, &[])], &[], &[]).unwrap_err();
        assert!(matches!(err, FssError::DuplicateSize(_)));
        let err = group_series(vec![s(8.0, &[])], &[], &[]).unwrap_err();
        assert!(matches!(err, FssError::TooFewSizes { .. }));
        // One size at points that differ otherwise: that is what is said,
        // not --ignore (after which the size "appeared twice").
        let one = vec![s(40.0, &[("beta", "0")]), s(40.0, &[("beta", "0.5")])];
        let err = group_series(one, &[], &[]).unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, FssError::TooFewSizes { .. }), "{text}");
        assert!(
            text.contains("one size only: 40") && text.contains("beta (0, 0.5)"),
            "{text}"
        );
        assert!(!text.contains("--ignore"), "{text}");
    }
}
