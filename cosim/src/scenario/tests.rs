use super::errors::line_of;
use super::*;
use std::path::PathBuf;

fn origin() -> Origin {
    Origin {
        name: "test.toml".into(),
        dir: PathBuf::from("."),
        stem: "test".into(),
        text: None,
    }
}

const MINI: &str = r#"connections = ["a.y -> b.u"]
[experiment]
start = 0.0
stop = 1.0
step = 0.1
[fmus]
f = "f.fmu"
[[instances]]
name = "a"
fmu = "f"
[[instances]]
name = "b"
fmu = "f"
start = { k = 2.0 }
"#;

#[test]
fn parses_and_round_trips() {
    let sc = Scenario::from_toml_str(MINI, origin()).unwrap();
    assert_eq!(sc.experiment.algorithm, Algorithm::GaussSeidel);
    assert_eq!(sc.instances[1].start["k"], StartValue::Float(2.0));
    let grid = sc.grid().unwrap();
    assert_eq!(grid.n_steps, 10);
    let text = toml::to_string(&sc).unwrap();
    let back = Scenario::from_toml_str(&text, origin()).unwrap();
    assert_eq!(back, sc);
}

#[test]
fn unknown_key_names_line_and_suggests() {
    let bad = MINI.replace("stop = 1.0", "stpo = 1.0");
    let e = Scenario::from_toml_str(&bad, origin()).unwrap_err().to_string();
    assert!(e.contains("test.toml"), "{e}");
    assert!(e.contains("line 4"), "{e}");
    assert!(e.contains("stpo"), "{e}");
    assert!(e.contains("did you mean `stop`"), "{e}");
}

#[test]
fn grid_checks() {
    use LastStep::{MustDivide, Shorten};
    assert!(make_grid(0.0, 1.0, 0.3, None, MustDivide).is_err());
    assert!(make_grid(0.0, 1.0, 0.0, None, Shorten).is_err());
    assert!(make_grid(1.0, 0.5, 0.1, None, Shorten).is_err());
    assert_eq!(
        make_grid(0.001, 40.0, 0.001, Some(0.01), Shorten)
            .unwrap()
            .n_steps,
        39999
    );
    assert_eq!(
        make_grid(0.001, 40.0, 0.001, Some(0.01), Shorten)
            .unwrap()
            .record_every,
        10
    );
    assert!(make_grid(0.0, 1.0, 0.1, Some(0.15), Shorten).is_err());
    // a shortened last step lands on stop
    let g = make_grid(0.001, 10.0, 0.002, Some(0.01), Shorten).unwrap();
    assert_eq!((g.n_steps, g.t(g.n_steps)), (5000, 10.0));
    assert!((g.step_size(4999) - 0.001).abs() < 1e-12 && g.step_size(0) == 0.002);
    assert_eq!(suggest_steps(9.999, 0.002), ["0.001", "0.0005"]);
    assert_eq!(suggest_steps(1.0, 0.3), ["0.25", "0.2"]);
}

#[test]
fn semantic_error_has_line() {
    let bad = MINI.replace("a.y -> b.u", "a.y -> c.u");
    let e = Scenario::from_toml_str(&bad, origin()).unwrap_err().to_string();
    assert!(e.contains("line 1"), "{e}");
    assert!(e.contains("connections[0]"), "{e}");
    let bad = MINI.replace("fmu = \"f\"\n[[", "fmu = \"g\"\n[[");
    let e = Scenario::from_toml_str(&bad, origin()).unwrap_err().to_string();
    assert!(e.contains("line 10"), "{e}");
    assert!(e.contains("instances[0].fmu"), "{e}");
}

#[test]
fn line_of_start_value() {
    assert_eq!(
        line_of(
            MINI,
            &[
                Seg::Key("instances"),
                Seg::Index(1),
                Seg::Key("start"),
                Seg::Key("k")
            ]
        ),
        Some(14)
    );
}

#[test]
fn cli_values() {
    assert_eq!(StartValue::parse_cli("3"), StartValue::Int(3));
    assert_eq!(StartValue::parse_cli("3.5"), StartValue::Float(3.5));
    assert_eq!(StartValue::parse_cli("1e-3"), StartValue::Float(1e-3));
    assert_eq!(StartValue::parse_cli("true"), StartValue::Bool(true));
    assert_eq!(StartValue::parse_cli("\"3\""), StartValue::Str("3".into()));
    assert_eq!(StartValue::parse_cli("leader"), StartValue::Str("leader".into()));
}
