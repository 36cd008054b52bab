//! `libuav_fmi3.so`: the FMI 3.0 Co-Simulation exports for the UAV model, over the same
//! model and variable table as `libuav.so` (FMI 2.0). Packed as `uav.so` under
//! `binaries/x86_64-linux/` by `orchestrator pack --fmi-version 3`.
fmi3_slave::export_fmu3!(fmu_uav::Uav);
