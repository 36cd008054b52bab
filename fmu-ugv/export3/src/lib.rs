//! `libugv_fmi3.so`: the FMI 3.0 Co-Simulation exports for the UGV model, over the same
//! model and variable table as `libugv.so` (FMI 2.0). Packed as `ugv.so` under
//! `binaries/x86_64-linux/` by `orchestrator pack --fmi-version 3`.
fmi3_slave::export_fmu3!(fmu_ugv::Ugv);
