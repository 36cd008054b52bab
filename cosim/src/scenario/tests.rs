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

/// A scenario file's generic part as a [`Scenario`] and its other top-level tables as the
/// extensions a resolver would claim (the builtin FMUs are not checked: nothing is run).
fn with_extensions(text: &str) -> Scenario {
    let table: toml::Table = toml::from_str(text).unwrap();
    let (generic, ext): (toml::Table, toml::Table) = table
        .into_iter()
        .partition(|(k, _)| file::TOP_LEVEL_KEYS.contains(&k.as_str()));
    let mut sc: Scenario = toml::from_str(&toml::to_string(&generic).unwrap()).unwrap();
    sc.extensions = ext.into_iter().collect();
    sc
}

#[test]
fn the_effective_scenario_written_in_pieces_is_the_text_written_at_once() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "the project's scenarios: {files:?}");
    let mut cases: Vec<(String, Scenario)> = files
        .iter()
        .map(|p| {
            (
                p.display().to_string(),
                with_extensions(&std::fs::read_to_string(p).unwrap()),
            )
        })
        .collect();
    // more instances than one piece holds, start values of every kind, checks, a record
    // interval, an explicit order, and an extension with nested tables and arrays of them
    let mut many = String::from("connections = [");
    for i in 0..600 {
        many += &format!("\"a{i}.y -> b{i}.u\", ");
    }
    many += "]\n[experiment]\nstop = 1.0\nstep = 0.1\norder = [\"a0\", \"b0\"]\n[record]\ninterval = 0.2\n\
             variables = [\"a0.y\"]\n[fmus]\nf = \"f.fmu\"\n";
    for i in 0..600 {
        many += &format!(
            "[[instances]]\nname = \"a{i}\"\nfmu = \"f\"\n[[instances]]\nname = \"b{i}\"\nfmu = \"f\"\n"
        );
        if i % 3 == 0 {
            many += &format!("start = {{ k = {i}.5, n = {i}, on = true, s = \"x y\" }}\n");
        }
    }
    many += "[[checks]]\nname = \"c\"\nvariable = \"a0.y\"\nbelow = 2.0\n\
             [net]\nseed = 1\n[[net.edges]]\nfrom = 1\nto = 2\n[net.sub]\nx = [1, 2]\n";
    cases.push(("600 pairs".into(), with_extensions(&many)));
    for (name, sc) in &cases {
        let whole = file::toml_whole(sc).unwrap();
        let pieces = file::toml_in_pieces(sc)
            .unwrap_or_else(|| panic!("{name}: not written in pieces"))
            .unwrap();
        if pieces != whole {
            let at = pieces
                .bytes()
                .zip(whole.bytes())
                .take_while(|(a, b)| a == b)
                .count();
            panic!(
                "{name}: the pieces differ at byte {at}: {:?} against {:?}",
                &pieces[at.saturating_sub(40)..(at + 40).min(pieces.len())],
                &whole[at.saturating_sub(40)..(at + 40).min(whole.len())]
            );
        }
    }
    // what the pieces cannot be sure to write as toml would is written at once
    let mut odd = cases[0].1.clone();
    odd.connections.push("a.\"y\" -> b.u".into());
    assert!(file::toml_in_pieces(&odd).is_none());
}
