//! `libuav.so`: the FMI 2.0 Co-Simulation exports for the UAV model. The model lives in
//! the `fmu-uav` library so that the orchestrator can link it too (packaging, in-process
//! reference runs) without clashing symbols.
fmi2_slave::export_fmu!(fmu_uav::Uav);
