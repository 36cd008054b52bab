//! `libnetwork.so`: the FMI 2.0 Co-Simulation exports for the network model (see fmu-uav/export).
fmi2_slave::export_fmu!(fmu_network::Network);
