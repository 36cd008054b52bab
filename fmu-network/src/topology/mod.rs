//! The network configuration: the agents, the directed communication links
//! a_ij, the leader pins b_i, the link-fault schedule (eq. faultmodel) and the
//! virtual leader (eq. VL), as data (docs/model.md#scenario).
//!
//! Conventions follow the paper's graph theory: agent 0 is the virtual leader
//! and is never listed; followers are agents 1..=N. An edge `from = j, to = i`
//! means that i listens to j, i.e. a_ij > 0 (the paper's (v_j, v_i) ∈ E). A pin
//! `agent = i` means that i listens to the leader, b_i > 0.
//!
//! # File format
//!
//! TOML. A fault names its link with an inline table: `link = { from = j, to = i }`
//! for the edge j → i (the paper's a_ij) or `link = { pin = i }` for the leader
//! pin of agent i (the paper's b_i). Its `kind` (default `sin_rand`, the paper's) and the
//! kind's parameters are defined in fmu-network/FAULTS.md.
//!
//! Agents, edges and pins may equally be written as arrays of inline tables,
//! `edges = [{ from = 1, to = 2 }, ...]`, which is the form
//! [`NetworkConfig::to_toml_string`] writes.
//!
//! ```
//! use fmu_network::topology::{DropoutMode, FaultKind, LinkRef, NetworkConfig};
//!
//! let cfg = NetworkConfig::from_toml_str(r#"
//! seed = 7                       # optional, default 1
//!
//! [[agents]]
//! id = 1
//! kind = "uav"                   # "uav" has x, y, z; "ugv" has x, y
//! name = "uav1"                  # optional
//!
//! [[agents]]
//! id = 2
//! kind = "ugv"
//!
//! [[edges]]                      # agent 2 listens to agent 1: a_21
//! from = 1
//! to = 2
//! weight = 1.0                   # optional, default 1
//!
//! [[pins]]                       # agent 1 listens to the leader: b_1
//! agent = 1
//!
//! [[faults]]                     # a_21^f = a_21 + 0.5 sin(t) rand(t) on [10, 15)
//! link = { from = 1, to = 2 }
//! start = 10.0
//! end = 15.0
//! amplitude = 0.5                # optional, default 0.5
//! tau = 0.01                     # optional, default 0.01 (rand(t) hold period)
//! kind = "sin_rand"              # optional, the default kind
//!
//! [[faults]]                     # b_1^f = b_1 + Δb_1(t) on [20, 25)
//! link = { pin = 1 }
//! start = 20.0
//! end = 25.0
//!
//! [[faults]]                     # a_21 lost with probability 0.3 in each 10 ms period
//! link = { from = 1, to = 2 }
//! start = 30.0
//! end = 35.0
//! kind = "dropout"               # or "loss", "scale", "delay", "noise" (FAULTS.md)
//! p = 0.3
//! mode = "hold"                  # agent 2 keeps the last value it got
//!
//! [leader]                       # optional; every field defaults to the paper's value
//! t0 = 5.0
//! vx = 1.0
//! amp_y = 2.0
//! omega_y = 0.5
//! z = 4.0
//! "#).unwrap();
//! assert_eq!(cfg.n_agents(), 2);
//! assert_eq!(cfg.faults[0].link, LinkRef::Edge { from: 1, to: 2 });
//! assert_eq!(cfg.faults[1].link, LinkRef::Pin { agent: 1 });
//! assert_eq!(cfg.faults[2].kind, FaultKind::Dropout { p: 0.3, mode: DropoutMode::Hold });
//! ```
//!
//! # Modules
//!
//! The types and their accessors are in `schema`, the file forms of a fault and its link
//! (what a file may say, and the errors for what it may not) in `file_form`, the checks in
//! `validate`, the reachability analysis (Assumption 1 in `validate`, Assumption 3 in
//! [`NetworkConfig::leader_cutoffs`]) in `cutoffs`, the paper's network in `paper`, and
//! the TOML writer in `writer`. Every public item is re-exported here.

mod cutoffs;
mod file_form;
mod paper;
mod schema;
mod validate;
mod writer;

pub use cutoffs::LeaderCutoff;
pub(crate) use schema::LinkIndex;
pub use schema::{
    AgentKind, AgentSpec, CertifiedSpec, Dim, DropoutMode, EdgeSpec, FaultKind, FaultSpec, LeaderSpec,
    LinkRef, NetworkConfig, PinSpec,
};
