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

/// The descriptions of the project's three FMUs: uav, ugv and the network of the paper's
/// graph.
fn descriptions() -> Vec<(&'static str, fmi2_slave::ModelDescription)> {
    let network = fmu_network::topology::NetworkConfig::paper();
    vec![
        ("uav", fmu_uav::describe().0),
        ("ugv", fmu_ugv::describe().0),
        (
            "network",
            fmu_network::describe(&network).expect("the paper's graph").0,
        ),
    ]
}

#[test]
fn written_descriptions_parse_back_and_validate_without_errors() {
    for (name, d) in descriptions() {
        let xml = crate::model_description_xml3(&d);
        let md = fmi3_model::parse(&xml).unwrap_or_else(|e| panic!("{name}: {e}"));
        let errors: Vec<_> = fmi3_model::validate(&md)
            .into_iter()
            .filter(|p| p.is_error())
            .collect();
        assert!(errors.is_empty(), "{name}: {errors:#?}");
        assert_eq!(md.fmi_version, "3.0", "{name}");
        assert_eq!(md.instantiation_token, d.guid, "{name}");
        assert_eq!(md.co_simulation_identifier(), Some(name));
        // time, then the table with value references unchanged
        assert_eq!(md.variables.len(), d.vars.len() + 1, "{name}");
        let time = md.variable("time").expect("the independent variable");
        assert_eq!(time.vr, crate::time_vr(&d));
        assert_eq!(time.causality, fmi3_model::Causality::Independent);
        for (vr, v) in d.vars.vars().iter().enumerate() {
            let w = md
                .variable(&v.name)
                .unwrap_or_else(|| panic!("{name}: {}", v.name));
            assert_eq!(w.vr as usize, vr, "{name}: {}", v.name);
            assert_eq!(w.ty.xml_name(), crate::ffi3::fmi3_type_name(v.ty));
        }
        let outputs = d
            .vars
            .vars()
            .iter()
            .filter(|v| v.causality == fmi2_slave::Causality::Output)
            .count();
        assert_eq!(md.model_structure.outputs.len(), outputs, "{name}");
        assert_eq!(
            md.model_structure
                .initial_unknowns
                .iter()
                .map(|u| u.vr)
                .collect::<Vec<_>>(),
            md.expected_initial_unknowns(),
            "{name}"
        );
    }
}

#[test]
fn writing_is_deterministic_and_parsing_gives_the_description_back() {
    for (name, d) in descriptions() {
        let xml = crate::model_description_xml3(&d);
        assert_eq!(xml, crate::model_description_xml3(&d), "{name}");
        let md = fmi3_model::parse(&xml).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(fmi3_model::write(&md), xml, "{name}");
        let mut read = md.variables.clone();
        read.iter_mut().for_each(|v| v.line = 0);
        assert_eq!(read, crate::xml3::model3(&d).variables, "{name}");
    }
}
