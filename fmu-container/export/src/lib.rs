//! `libcontainer.so`: the FMI 2.0 Co-Simulation exports of a container FMU (the whole
//! scenario as one FMU, `orchestrator export-fmu`). The model lives in the `fmu-container`
//! library, which the orchestrator links to write the same modelDescription.xml.
fmi2_slave::export_fmu!(fmu_container::Container);
