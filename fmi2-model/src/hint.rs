//! "Did you mean" suggestions for a misspelt name, shared by every message that refuses a
//! name (the importer's scenario and SSP errors, the network FMU's fault kinds), so that
//! one typo is caught by one rule everywhere.

/// The candidate closest to `word` (Levenshtein distance, ignoring case), if it is a
/// plausible typo of it: at most a third of its letters, and at least two, are wrong.
pub fn did_you_mean<'a, I>(word: &str, candidates: I) -> Option<&'a str>
where
    I: IntoIterator<Item = &'a str>,
{
    let limit = (word.chars().count() / 3).max(2);
    let word = word.to_lowercase();
    candidates
        .into_iter()
        .map(|c| (strsim::levenshtein(&word, &c.to_lowercase()), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::did_you_mean;

    #[test]
    fn a_transposition_is_suggested_and_an_unrelated_word_is_not() {
        assert_eq!(did_you_mean("stpo", ["start", "stop", "step"]), Some("stop"));
        assert_eq!(did_you_mean("STOP", ["start", "stop"]), Some("stop"));
        assert_eq!(did_you_mean("zzzzzz", ["start", "stop"]), None);
    }

    #[test]
    fn a_long_name_tolerates_a_third_of_its_letters_wrong() {
        assert_eq!(
            did_you_mean("formation_errr_x", ["form_err_x", "formation_error_x"]),
            Some("formation_error_x")
        );
        assert_eq!(did_you_mean("abcdefghi", ["abcxyzghi"]), Some("abcxyzghi"));
        assert_eq!(did_you_mean("abcdefghi", ["axyzwfghi"]), None);
    }
}
