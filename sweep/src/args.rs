//! Whole numbers on the command line: clap value parsers for count options
//! (`--jobs`, `--n`, `--pack`, ...), so that a negative, fractional or too
//! small value is refused before any work with a message that names the
//! option, the value (both in clap's `invalid value 'V' for '--OPT'`) and
//! the allowed range. Each such option also sets `allow_negative_numbers`,
//! without which clap takes `--jobs -1` for an unknown flag `-1` and
//! answers with a generic tip (found by a user audit).

/// Parser of a count option: a whole number from `min` to `max`
/// (inclusive), `what` saying what it counts ("worker threads").
pub fn count<T>(
    min: u64,
    max: u64,
    what: &'static str,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static
where
    T: TryFrom<u64> + Clone + Send + Sync + 'static,
{
    move |s: &str| {
        let bad = || {
            if max == u64::MAX {
                format!("give a whole number of at least {min} ({what})")
            } else if max == min + 1 {
                format!("give {min} or {max} ({what})")
            } else {
                format!("give a whole number from {min} to {max} ({what})")
            }
        };
        let n: u64 = s.trim().parse().map_err(|_| bad())?;
        if n < min || n > max {
            return Err(bad());
        }
        T::try_from(n).map_err(|_| bad())
    }
}

/// [`count`] without an upper bound.
pub fn at_least<T>(
    min: u64,
    what: &'static str,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static
where
    T: TryFrom<u64> + Clone + Send + Sync + 'static,
{
    count(min, u64::MAX, what)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_in_range_parse_and_others_say_the_range() {
        let jobs = at_least::<usize>(1, "worker threads");
        assert_eq!(jobs("4"), Ok(4));
        for bad in ["0", "-1", "1.5", "", "four", "99999999999999999999999"] {
            assert_eq!(
                jobs(bad),
                Err("give a whole number of at least 1 (worker threads)".into()),
                "{bad:?}"
            );
        }
        let dim = count::<usize>(2, 3, "dimensions");
        assert_eq!(dim("3"), Ok(3));
        assert_eq!(dim("4"), Err("give 2 or 3 (dimensions)".into()));
        let small = count::<u8>(0, 300, "x");
        assert_eq!(
            small("299"),
            Err("give a whole number from 0 to 300 (x)".into())
        );
    }
}
