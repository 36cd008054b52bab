//! The layer the project's FMUs share. [`AgentModel`] is one agent of the formation for any
//! [`Plant`]: per dimension the leader observer (docs/model.md#leader-observer) and the VPPB
//! formation controller (docs/model.md#formation-controller), integrated together with the
//! plant; `fmu-uav` and `fmu-ugv` only add their plant and its variables. [`variables!`]
//! declares the variable tables of every FMU, the network's too.
#![forbid(unsafe_code)]

mod certified;
mod controller;
mod model;
pub mod table;

pub use controller::AgentDefaults;
pub use model::{describe, documentation, state_len, AgentModel, AgentVars, Plant, PlantState};
