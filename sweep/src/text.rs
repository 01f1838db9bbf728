//! Wording of counts in the messages the binary and the library print.

/// "1 job", "2 jobs": a count with its noun in the right number.
pub fn counted(n: impl std::fmt::Display, noun: &str) -> String {
    let n = n.to_string();
    let s = if n == "1" { "" } else { "s" };
    format!("{n} {noun}{s}")
}

#[cfg(test)]
mod tests {
    #[test]
    fn one_is_singular_and_every_other_count_plural() {
        assert_eq!(super::counted(1, "job"), "1 job");
        assert_eq!(super::counted(0usize, "job"), "0 jobs");
        assert_eq!(super::counted(12u64, "worker"), "12 workers");
    }
}
