//! `libnetwork_fmi3.so`: the FMI 3.0 Co-Simulation exports for the network model, over the same
//! model and variable table as `libnetwork.so` (FMI 2.0). Packed as `network.so` under
//! `binaries/x86_64-linux/` by `orchestrator pack --fmi-version 3`.
fmi3_slave::export_fmu3!(fmu_network::Network);
