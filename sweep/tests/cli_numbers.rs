//! Numbers on the command line: a count option given a negative, fractional
//! or too small value is refused with a message that names the option, the
//! value and the allowed range (found by a user audit: `--jobs -1` got
//! clap's generic "to pass '-1' as a value, use '-- -1'"), and a negative
//! float reaches the range check that names it.

mod common;

use common::{refused, s, sweep};

/// 4 tiny jobs (2 points x 2 seeds).
const TINY: &str = r#"{
  "name": "tiny", "scene": "free_cooling", "dim": 2, "L": [12, 16], "phi": 0.15,
  "r": 0.9, "delta": 1e-4, "t_max": 10, "samples": 5, "seeds": 2
}"#;

#[test]
fn count_options_name_the_option_the_value_and_the_range() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("m.json");
    std::fs::write(&m, TINY).unwrap();
    let m = s(&m);
    // (arguments before the option, option, value, the range in the message)
    let cases: &[(&[&str], &str, &str, &str)] = &[
        (&["run", m], "--jobs", "-1", "a whole number of at least 1"),
        (&["run", m], "--jobs", "0", "a whole number of at least 1"),
        (&["run", m], "--jobs", "1.5", "a whole number of at least 1"),
        (
            &["run", m],
            "--jobs",
            "four",
            "a whole number of at least 1",
        ),
        (&["bench"], "--n", "-5", "a whole number of at least 2"),
        (&["bench"], "--n", "0", "a whole number of at least 2"),
        (
            &["bench"],
            "--collisions",
            "-1",
            "a whole number of at least 1",
        ),
        (
            &["bench"],
            "--collisions",
            "0",
            "a whole number of at least 1",
        ),
        (&["bench"], "--dim", "-3", "2 or 3"),
        (&["bench"], "--dim", "4", "2 or 3"),
        (
            &["slurm", m],
            "--pack",
            "-2",
            "a whole number of at least 1",
        ),
        (
            &["slurm", m],
            "--cpus-per-task",
            "-4",
            "a whole number of at least 1",
        ),
        (
            &["slurm", m],
            "--array-limit",
            "-1",
            "a whole number of at least 1",
        ),
        (
            &["slurm", m],
            "--max-array-size",
            "-1",
            "a whole number of at least 1",
        ),
        (
            &["collapse", m],
            "--n-bootstrap",
            "-1",
            "a whole number of at least 0",
        ),
        (
            &["collapse", m],
            "--seed",
            "-1",
            "a whole number of at least 0",
        ),
    ];
    let mut failures = vec![];
    for (before, opt, value, range) in cases {
        for joined in [false, true] {
            let mut cmd = sweep();
            cmd.args(*before);
            if joined {
                cmd.arg(format!("{opt}={value}"));
            } else {
                cmd.args([opt, value]);
            }
            let err = refused(&mut cmd);
            let named = err.contains(&format!("'{value}'")) && err.contains(opt);
            if !named || !err.contains(range) || err.contains("tip:") {
                failures.push(format!(
                    "{before:?} {opt} {value} (joined: {joined}):\n{err}"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn negative_floats_reach_the_validation_of_bench() {
    // The engine's own range check names them, not clap's "unexpected argument".
    for (opt, field) in [
        ("--phi", "phi = -0.2"),
        ("--r", "r = -0.5"),
        ("--delta", "delta = -0.1"),
    ] {
        let value = field.rsplit(' ').next().unwrap();
        let err = refused(sweep().args(["bench", "--n", "100", opt, value]));
        assert!(
            err.contains(field) && !err.contains("unexpected argument"),
            "{opt}: {err}"
        );
    }
    let acc = [
        "accuracy", "--rho", "1e4", "--A", "0", "--u", "1", "--h", "0.01",
    ];
    for (opt, expect) in [
        ("--rho", "--rho -1 must be finite and > 0"),
        ("--A", "--A -1 must be finite and >= 0"),
        ("--u", "--u -1 must be finite and > 0"),
        ("--h", "--h -1 must be finite and > 0"),
        ("--min-time", "--min-time -1 must be finite and >= 0"),
    ] {
        let mut args: Vec<&str> = acc.to_vec();
        match args.iter().position(|a| *a == opt) {
            Some(k) => args[k + 1] = "-1",
            None => args.extend([opt, "-1"]),
        }
        let err = refused(sweep().args(&args));
        assert!(err.contains(expect), "{opt}: {err}");
    }
    // Values that start with '-' but are no numbers reach their own parsers.
    for (opt, value, expect) in [
        ("--shard", "-1/2", "expected i/n with 1 <= i <= n"),
        (
            "--checkpoint-every",
            "-5s",
            "expected a wall time such as 30s",
        ),
    ] {
        let err = refused(sweep().args(["run", "m.json", opt, value]));
        assert!(
            err.contains(&format!("'{value}' for '{opt}")) && err.contains(expect),
            "{opt} {value}: {err}"
        );
    }
    let err = refused(sweep().args(["status", "x", "--target-error", "-0.5"]));
    assert!(
        err.contains("--target-error -0.5") && err.contains("between 0 and 1"),
        "{err}"
    );
}
