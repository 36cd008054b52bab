//! The mathematics of the paper (Zhang, Jiang, Ma: distributed fault-tolerant formation
//! control of a heterogeneous UAV–UGV system with prescribed performance), free of FMI.
//!
//! Every function here is a pure function of its arguments, so the FMUs, the in-process
//! reference run and the tests share one implementation.
#![forbid(unsafe_code)]

pub mod actuator;
pub mod certified;
pub mod channel;
pub mod integrate;
pub mod observer;
pub mod perf;
pub mod saturation;
pub mod trajectory;
pub mod ugv;
pub mod vppb;
