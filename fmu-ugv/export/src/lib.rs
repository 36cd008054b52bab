//! `libugv.so`: the FMI 2.0 Co-Simulation exports for the UGV model (see fmu-uav/export).
fmi2_slave::export_fmu!(fmu_ugv::Ugv);
