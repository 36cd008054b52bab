//! Reading callgrind's output (written with `--compress-strings=no --compress-pos=no`):
//! the total instruction count and the inclusive cost of calls.
//!
//! In the format, `ob=` and `fn=` name the object file and function whose cost lines
//! follow; a call is `cob=` (callee's object, when not the caller's), `cfn=`, `calls=N pos`
//! and then one cost line that holds the call's inclusive cost.

use anyhow::{bail, Result};

/// One call site's inclusive cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Call {
    pub caller_ob: String,
    pub caller_fn: String,
    pub callee_ob: String,
    pub callee_fn: String,
    /// Instructions of the calls, callees included.
    pub inclusive: u64,
}

/// What the report uses of a profile.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Profile {
    /// Instructions of the whole run (the `summary:`/`totals:` line).
    pub total: u64,
    pub calls: Vec<Call>,
}

fn cost_of(line: &str) -> Option<u64> {
    // "<position> <Ir> [more events]"; the event is the first (and only, without --cache-sim).
    line.split_whitespace().nth(1)?.parse().ok()
}

impl Profile {
    pub fn parse(text: &str) -> Result<Profile> {
        let mut p = Profile::default();
        let (mut ob, mut func) = (String::new(), String::new());
        let (mut cob, mut cfn): (Option<String>, Option<String>) = (None, None);
        let mut in_call = false;
        let mut total = None;
        for line in text.lines() {
            if in_call {
                in_call = false;
                let Some(c) = cost_of(line) else {
                    bail!("callgrind output: no cost line after a calls= line: {line:?}");
                };
                p.calls.push(Call {
                    caller_ob: ob.clone(),
                    caller_fn: func.clone(),
                    callee_ob: cob.take().unwrap_or_else(|| ob.clone()),
                    callee_fn: cfn.take().unwrap_or_default(),
                    inclusive: c,
                });
                continue;
            }
            if let Some(v) = line.strip_prefix("ob=") {
                ob = v.to_string();
            } else if let Some(v) = line.strip_prefix("fn=") {
                func = v.to_string();
            } else if let Some(v) = line.strip_prefix("cob=") {
                cob = Some(v.to_string());
            } else if let Some(v) = line.strip_prefix("cfn=") {
                cfn = Some(v.to_string());
            } else if line.starts_with("calls=") {
                in_call = true;
            } else if let Some(v) = line
                .strip_prefix("summary:")
                .or_else(|| line.strip_prefix("totals:"))
            {
                total = v.split_whitespace().next().and_then(|x| x.parse().ok());
            }
        }
        let Some(t) = total else {
            bail!("callgrind output without a summary: line (was valgrind interrupted?)");
        };
        p.total = t;
        Ok(p)
    }

    /// Instructions inside the calls whose callee (object, function) `callee` selects, made
    /// from callers it does not select (so that a selected function calling another one is
    /// not counted twice).
    pub fn inclusive(&self, callee: &dyn Fn(&str, &str) -> bool) -> u64 {
        self.calls
            .iter()
            .filter(|c| callee(&c.callee_ob, &c.callee_fn) && !callee(&c.caller_ob, &c.caller_fn))
            .map(|c| c.inclusive)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str = "\
version: 1
creator: callgrind-3.19.0
positions: line
events: Ir
summary: 1000

ob=/x/harness
fl=main.rs
fn=main
10 5
cob=/tmp/a/binaries/linux64/uav.so
cfi=lib.rs
cfn=fmi2DoStep
calls=3 20
12 600
cfn=helper
calls=1 30
13 50

ob=/tmp/a/binaries/linux64/uav.so
fl=lib.rs
fn=fmi2DoStep
20 100
cob=/lib/libm.so.6
cfn=sincos
calls=10 1
21 300
cfn=fmi2DoStep
calls=1 20
22 7
totals: 1000
";

    #[test]
    fn calls_carry_the_inclusive_cost_of_the_line_after_them() {
        let p = Profile::parse(SAMPLE).unwrap();
        assert_eq!(p.total, 1000);
        assert_eq!(p.calls.len(), 4);
        assert_eq!(p.calls[0].callee_ob, "/tmp/a/binaries/linux64/uav.so");
        assert_eq!(p.calls[1].callee_ob, "/x/harness", "no cob=: the caller's object");
        assert_eq!(p.calls[2].callee_fn, "sincos");
    }

    #[test]
    fn inclusive_cost_counts_calls_from_outside_the_selection_only() {
        let p = Profile::parse(SAMPLE).unwrap();
        let into_uav = |ob: &str, _: &str| ob.ends_with("/uav.so");
        assert_eq!(
            p.inclusive(&into_uav),
            600,
            "the recursive call is inside the 600"
        );
        assert_eq!(p.inclusive(&|_, f| f == "sincos"), 300);
        assert_eq!(p.inclusive(&|_, f| f == "helper"), 50);
    }

    #[test]
    fn a_profile_without_a_summary_is_an_error() {
        assert!(Profile::parse("events: Ir\nfn=main\n1 2\n").is_err());
    }
}
