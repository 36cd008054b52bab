//! The message wording and the XML of the FMI 3.0 layer (the C functions are driven by
//! `tests/abi/tests/fmi3.rs` through the built libraries).

use crate::ffi3::fmi3_wording;

#[test]
fn fmi2_names_in_messages_become_their_fmi3_counterparts() {
    assert_eq!(
        fmi3_wording("fmi2GetReal: value reference 3 (x) is a Real, not a Integer"),
        "fmi3GetFloat64: value reference 3 (x) is a Float64, not an Int32"
    );
    assert_eq!(
        fmi3_wording("fmi2SetupExperiment: startTime NaN is not finite"),
        "fmi3EnterInitializationMode: startTime NaN is not finite"
    );
    assert_eq!(
        fmi3_wording("fmi2Instantiate: GUID \"a\" does not match"),
        "fmi3InstantiateCoSimulation: instantiationToken \"a\" does not match"
    );
    assert_eq!(
        fmi3_wording("fmi2DoStep: illegal call"),
        "fmi3DoStep: illegal call"
    );
}
