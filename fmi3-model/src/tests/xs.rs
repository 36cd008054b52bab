//! The values of the fifteen base types: ranges, spellings, and their writing back.

use crate::{format_value, is_c_identifier, parse_start_list, parse_value, Value, VarType};

#[test]
fn each_integer_type_reads_its_whole_range_and_nothing_beyond() {
    for ty in VarType::ALL.iter().copied().filter(|t| t.is_integer()) {
        let (lo, hi) = ty.integer_range().unwrap();
        for n in [lo, hi] {
            let v = parse_value(ty, &n.to_string()).unwrap();
            assert_eq!(format_value(ty, &v), n.to_string(), "{ty}");
        }
        for n in [lo - 1, hi + 1] {
            let e = parse_value(ty, &n.to_string()).unwrap_err();
            assert!(e.contains("beyond the range"), "{ty}: {e}");
        }
    }
    assert_eq!(parse_value(VarType::UInt8, "+7"), Ok(Value::UInt(7)));
    assert!(parse_value(VarType::Int32, "1.0").is_err());
}

#[test]
fn floats_read_xs_double_and_float32_keeps_the_nearest_f32() {
    assert_eq!(parse_value(VarType::Float64, "1e-3"), Ok(Value::Float(1e-3)));
    assert_eq!(
        parse_value(VarType::Float64, "-INF"),
        Ok(Value::Float(f64::NEG_INFINITY))
    );
    assert!(
        parse_value(VarType::Float64, "inf").is_err(),
        "Rust's spelling is not xs:double's"
    );
    let v = parse_value(VarType::Float32, "0.1").unwrap();
    assert_eq!(v, Value::Float(f64::from(0.1f32)));
    assert_eq!(format_value(VarType::Float32, &v), "0.1");
    assert_eq!(format_value(VarType::Float64, &v), "0.10000000149011612");
    assert!(parse_value(VarType::Float32, "1e39")
        .unwrap_err()
        .contains("beyond the range of Float32"));
    assert_eq!(
        format_value(VarType::Float32, &Value::Float(f64::INFINITY)),
        "INF"
    );
}

#[test]
fn start_lists_split_on_white_space_and_fail_on_any_bad_element() {
    assert_eq!(
        parse_start_list(VarType::Boolean, " true\n0  1 "),
        Ok(vec![
            Value::Boolean(true),
            Value::Boolean(false),
            Value::Boolean(true)
        ])
    );
    let e = parse_start_list(VarType::Int16, "1 2 x").unwrap_err();
    assert!(e.contains("\"x\""), "{e}");
    assert_eq!(
        parse_start_list(VarType::String, "a b"),
        Ok(vec![Value::String("a b".into())]),
        "a String is one value, spaces and all"
    );
}

#[test]
fn binary_is_hexadecimal_bytes() {
    assert_eq!(
        parse_value(VarType::Binary, "00aBfF"),
        Ok(Value::Binary(vec![0, 0xab, 0xff]))
    );
    assert!(
        parse_value(VarType::Binary, "abc").is_err(),
        "an odd number of digits"
    );
    assert!(parse_value(VarType::Binary, "zz").is_err());
    assert_eq!(
        format_value(VarType::Binary, &Value::Binary(vec![1, 0xfe])),
        "01fe"
    );
    assert!(parse_value(VarType::Clock, "1").is_err());
}

#[test]
fn model_identifiers_are_c_identifiers() {
    for ok in ["BouncingBall", "_x1", "uav_3"] {
        assert!(is_c_identifier(ok), "{ok}");
    }
    for bad in ["", "1uav", "uav-3", "uav 3", "é"] {
        assert!(!is_c_identifier(bad), "{bad}");
    }
}

#[test]
fn every_type_has_an_element_name_and_a_type_definition_name_that_read_back() {
    for &ty in VarType::ALL {
        assert_eq!(VarType::from_xml(ty.xml_name()), Some(ty));
        assert_eq!(
            VarType::from_type_definition_name(ty.type_definition_name()),
            Some(ty)
        );
    }
    assert_eq!(VarType::ALL.len(), 15);
}
