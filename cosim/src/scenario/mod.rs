//! Scenario files: which FMUs, which instances with which start values, how they are wired,
//! the master algorithm, the time grid, what is recorded and where results go.
//!
//! # Format (TOML)
//!
//! ```toml
//! connections = [                 # must come before any table (TOML rule)
//!   "source.y -> sink.u",         # "instance.variable -> instance.variable"
//! ]
//!
//! [experiment]
//! start = 0.0            # s; optional, default 0
//! stop = 10.0            # s; > start
//! step = 0.001           # communication step h, s; must divide (stop - start) to within
//!                        # 1e-9 relative; t_k = start + k·h (multiplied, never accumulated)
//! algorithm = "gauss-seidel"   # or "jacobi"; optional, default "gauss-seidel"
//! order = ["source", "sink"]   # optional Gauss–Seidel order: every instance exactly once
//!
//! [record]               # optional
//! interval = 0.01        # optional, default = step; must be a multiple of step
//! variables = []         # optional "instance.variable" list; empty/absent = every output
//!                        # of every instance (instance order, then ModelVariables order)
//!
//! [output]               # optional
//! dir = "out/system"     # relative to the current directory; `--out` overrides;
//!                        # default "out/<scenario file stem>"
//!
//! [fmus]                 # name = a path to a .fmu, relative to the scenario file,
//! plant = "plant.fmu"    #        or "builtin:<name>" for an FMU the resolver provides
//!
//! [[instances]]
//! name = "source"        # letters, digits, '_' and '-'; unique
//! fmu = "plant"          # a key of [fmus]
//! start = { k = 2.0 }    # optional start values by variable name
//! ```
//!
//! Unknown keys are errors everywhere (with a suggestion for near misses). Errors name the
//! scenario file, the line and the field.
//!
//! # Extensions: what a study adds
//! A study (a particular model on top of this generic co-simulation) reads its scenarios
//! with a [`Resolver`] ([`Scenario::from_file_with`]), which adds two things:
//! * extension tables: the top-level tables named by [`Resolver::tables`] are accepted
//!   beside the ones above and kept, as read, in [`Scenario::extensions`]; the resolver
//!   checks them in [`Resolver::check`]; they are written back after the generic tables in
//!   the effective scenario next to the results, and travel in an exported SSP's annotation;
//! * builtin FMUs: `builtin:<name>` in `[fmus]` is accepted for each name in
//!   [`Resolver::builtins`]; the resolver builds those FMUs when a run or an SSP export
//!   needs them ([`Resolver::pack`]), and fills in the configuration it built them with when
//!   the scenario left it implicit ([`Resolver::effective`]), so that the effective scenario
//!   reproduces the run.
//!
//! Without a resolver (the plain co-simulation, [`Scenario::from_file`]) there are neither:
//! any other top-level table is an unknown key and `builtin:` names no FMU.
//!
//! For example, the formation study (`formation_study::study`) claims a `[network]` table
//! (the communication graph, faults and leader) and provides `builtin:uav`, `builtin:ugv`
//! and `builtin:network`, the last built from that `[network]` (the paper's network when
//! the table is absent).
//!
//! # Rules checked before a run
//! * experiment: all times finite, `step > 0`, `stop > start`, `step` divides
//!   `stop - start` (relative tolerance [`fmi2_model::time::TOLERANCE`], 1e-9),
//!   `record.interval` a multiple of `step`;
//! * `order` (if given) lists every instance exactly once;
//! * instance names are unique and use only letters, digits, `_`, `-`; every instance's `fmu`
//!   is a key of `[fmus]`; `builtin:` names one of the resolver's builtin FMUs;
//! * connections: both ends exist, the source is an `output`, the target an `input`, the
//!   types agree (Real→Real, Integer/Enumeration→Integer/Enumeration, Boolean→Boolean;
//!   String connections are not supported), every input is fed at most once;
//! * start values: the variable exists, has causality `parameter` or `input` (not `output`,
//!   `calculatedParameter`, `local`, `independent`) and is not `constant`; the TOML type
//!   fits (float or integer for Real, integer for Integer/Enumeration, boolean for Boolean,
//!   string for String); numbers lie within the variable's min/max;
//! * recorded variables exist, are not String, and are listed once;
//! * the extension tables pass the resolver's own checks.

mod errors;
mod file;
mod grid;
mod resolver;
#[cfg(test)]
mod tests;
mod types;
mod validation;
mod wiring;

pub use errors::toml_error;
pub(crate) use grid::{make_grid, LastStep};
pub use grid::{shortest, suggest_steps, Grid};
pub use resolver::{Resolver, ResolverHandle};
pub use types::{
    parse_connection, Algorithm, ConnectionSpec, Experiment, FmuSource, InstanceSpec, Origin, Output, Record,
    Scenario, Seg, StartValue,
};
pub(crate) use validation::check_start;
#[cfg(test)]
pub(crate) use wiring::Connection;
pub use wiring::Wiring;
