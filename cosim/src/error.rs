//! Error classes of the orchestrator and the exit codes they map to.
//!
//! Every fallible function of the library returns [`anyhow::Result`]. Errors caused by what
//! the user gave us (a scenario file, an FMU, a command-line value, an output folder) carry
//! an [`InputError`] somewhere in their chain and make the CLI exit with code 2; a run that
//! started and then failed (an FMU returned `fmi2Error`, the user pressed Ctrl-C) carries a
//! [`SimulationError`] and exits with code 1. Anything else (an I/O error while writing
//! results, a bug) also exits with 1. A run that completed but whose scenario checks failed
//! under `run --check` carries a [`CheckFailure`] and exits with code 3, so that a CI job
//! can tell a regression from a broken setup.
//!
//! The message of an error always says which file and which field it is about and how to
//! fix it; it never contains a backtrace.

use std::fmt;

/// A problem with the user's input: exit code 2.
#[derive(Debug, Clone)]
pub struct InputError(pub(crate) String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// A simulation that started and failed: exit code 1.
#[derive(Debug, Clone)]
pub struct SimulationError(pub(crate) String);

impl fmt::Display for SimulationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SimulationError {}

/// Exit code for usage and input errors.
const EXIT_INPUT: i32 = 2;
/// Exit code for simulation failures (and anything unexpected).
const EXIT_SIMULATION: i32 = 1;

/// The process exit code for an error: 2 when the chain holds an [`InputError`], else 1.
pub fn exit_code(err: &anyhow::Error) -> i32 {
    if err.chain().any(|e| e.is::<CheckFailure>()) {
        EXIT_CHECK
    } else if err.chain().any(|e| e.is::<SimulationError>()) {
        EXIT_SIMULATION
    } else if err.chain().any(|e| e.is::<InputError>()) {
        EXIT_INPUT
    } else {
        EXIT_SIMULATION
    }
}

/// A run that completed but whose scenario checks failed (`run --check`): exit code 3.
#[derive(Debug, Clone)]
pub struct CheckFailure(pub(crate) String);

impl fmt::Display for CheckFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CheckFailure {}

/// Exit code of a run whose checks failed under `--check`.
pub const EXIT_CHECK: i32 = 3;

/// Builds a [`CheckFailure`] as an [`anyhow::Error`].
pub fn check_failure(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(CheckFailure(msg.into()))
}

/// Builds an [`InputError`] as an [`anyhow::Error`].
pub fn input(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(msg.into()))
}

/// Builds a [`SimulationError`] as an [`anyhow::Error`].
pub fn simulation(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(SimulationError(msg.into()))
}

/// `" (did you mean `x`?)"` or an empty string.
pub(crate) fn did_you_mean<'a, I>(word: &str, candidates: I) -> String
where
    I: IntoIterator<Item = &'a str>,
{
    match fmi2_model::hint::did_you_mean(word, candidates) {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_typo_gets_its_suggestion_in_backquotes() {
        assert_eq!(
            did_you_mean("stpo", ["start", "stop", "step"]),
            " (did you mean `stop`?)"
        );
        assert_eq!(did_you_mean("zzzzzz", ["start", "stop"]), "");
    }

    #[test]
    fn exit_codes() {
        assert_eq!(exit_code(&input("x")), 2);
        assert_eq!(exit_code(&simulation("x")), 1);
        assert_eq!(exit_code(&input("x").context("while loading")), 2);
        assert_eq!(exit_code(&anyhow::anyhow!("io")), 1);
    }
}
