use fmu_network::topology::{
    AgentKind, AgentSpec, Dim, DropoutMode, EdgeSpec, FaultKind, FaultSpec, LeaderSpec, LinkRef,
    NetworkConfig, PinSpec,
};

fn edge(from: usize, to: usize) -> EdgeSpec {
    EdgeSpec {
        from,
        to,
        weight: 1.0,
    }
}

fn expect_err(cfg: &NetworkConfig, needles: &[&str]) -> String {
    let err = cfg.validate().expect_err("config should be rejected");
    for n in needles {
        assert!(err.contains(n), "error {err:?} should mention {n:?}");
    }
    err
}

#[test]
fn paper_config_validates() {
    let cfg = NetworkConfig::paper();
    cfg.validate().unwrap();
    assert_eq!(cfg.n_agents(), 9);
    assert_eq!(cfg.agents_with(Dim::Z), vec![1, 2, 3, 4, 5]);
    assert_eq!(cfg.agents_with(Dim::X), (1..=9).collect::<Vec<_>>());
    assert_eq!(cfg.edges.len(), 10);
    assert_eq!(cfg.seed, 1);
    assert_eq!(cfg.leader, LeaderSpec::default());
    assert_eq!(cfg.faults[0].link, LinkRef::Edge { from: 1, to: 2 });
    assert_eq!((cfg.faults[0].start, cfg.faults[0].end), (10.0, 15.0));
    assert_eq!(cfg.faults[1].link, LinkRef::Pin { agent: 5 });
    assert_eq!((cfg.faults[1].start, cfg.faults[1].end), (20.0, 25.0));
    assert_eq!(cfg.agent(6).unwrap().name.as_deref(), Some("ugv6"));
}

#[test]
fn dims_follow_the_agent_kind() {
    assert_eq!(AgentKind::Uav.dims(), &[Dim::X, Dim::Y, Dim::Z]);
    assert_eq!(AgentKind::Ugv.dims(), &[Dim::X, Dim::Y]);
    let names: Vec<_> = Dim::ALL.iter().map(Dim::name).collect();
    assert_eq!(names, ["x", "y", "z"]);
}

#[test]
fn toml_round_trip_gives_an_equal_config() {
    let mut cfg = NetworkConfig::paper();
    // Values without a short decimal form, and defaults left out, must survive too.
    cfg.edges[3].weight = 0.1 + 0.2;
    cfg.pins[1].weight = 1.0 / 3.0;
    cfg.faults[0].tau = 1e-7;
    cfg.faults[1].end = f64::INFINITY;
    cfg.agents[2].name = None;
    cfg.seed = (1 << 62) + 12345;
    cfg.leader.omega_y = std::f64::consts::PI;
    cfg.leader.vx = 1e300;
    cfg.leader.amp_y = 5e-324;
    cfg.leader.t0 = -1.2345678901234567e-20;
    cfg.leader.z = -0.0;
    cfg.faults[0].amplitude = -1.5e-7;
    cfg.agents[4].name = Some("a \"quoted\"\tname\\ é\n\u{1}".to_string());
    let text = cfg.to_toml_string();
    let back = NetworkConfig::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(back, cfg, "{text}");
    assert!(back.leader.z.is_sign_negative());

    let paper = NetworkConfig::paper();
    assert_eq!(
        NetworkConfig::from_toml_str(&paper.to_toml_string()).unwrap(),
        paper
    );
}

#[test]
fn toml_output_uses_the_documented_link_form() {
    let text = NetworkConfig::paper().to_toml_string();
    assert!(text.contains("link = { from = 1, to = 2 }"), "{text}");
    assert!(text.contains("link = { pin = 5 }"), "{text}");
    assert!(text.contains("{ from = 6, to = 7, weight = 1.0 }"), "{text}");
    assert!(
        text.contains("{ id = 6, kind = \"ugv\", name = \"ugv6\" }"),
        "{text}"
    );
}

/// The serde form is the file's shape in any format: JSON gives the same tables.
#[test]
fn json_round_trip_gives_an_equal_config() {
    let cfg = NetworkConfig::paper();
    let json = serde_json::to_string_pretty(&cfg).unwrap();
    let back: NetworkConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, cfg);
    let j: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(j["faults"][0]["link"], serde_json::json!({"from": 1, "to": 2}));
    assert_eq!(j["faults"][1]["link"], serde_json::json!({"pin": 5}));
    assert_eq!(j["faults"][0]["kind"], "sin_rand");
    assert_eq!(j["agents"][0]["kind"], "uav");
}

#[test]
fn defaults_fill_optional_fields() {
    let cfg = NetworkConfig::from_toml_str(
        r#"
        agents = [{ id = 1, kind = "ugv" }]
        edges = []
        pins = [{ agent = 1 }]
        [[faults]]
        link = { pin = 1 }
        start = 1.0
        end = 2.0
        [leader]
        z = 2.5
        "#,
    )
    .unwrap();
    assert_eq!(cfg.seed, 1);
    assert_eq!(cfg.pins[0].weight, 1.0);
    let f = &cfg.faults[0];
    assert_eq!((f.amplitude, f.tau, f.kind), (0.5, 0.01, FaultKind::SinRand));
    assert_eq!(
        cfg.leader,
        LeaderSpec {
            z: 2.5,
            ..LeaderSpec::default()
        }
    );
}

#[test]
fn parse_errors_name_the_field() {
    let err = NetworkConfig::from_toml_str("agents = []\npins = []\n").unwrap_err();
    assert!(err.contains("edges"), "{err}");
    let err = NetworkConfig::from_toml_str(
        "edges = []\npins = []\nagents = [{ id = 1, kind = \"ugv\", mass = 3 }]\n",
    )
    .unwrap_err();
    assert!(err.contains("mass"), "{err}");
    let err = NetworkConfig::from_toml_str("edges = []\npins = []\nagents = [{ id = 1, kind = \"boat\" }]\n")
        .unwrap_err();
    assert!(err.contains("boat") && err.contains("uav"), "{err}");
}

#[test]
fn link_must_be_an_edge_or_a_pin() {
    let base = "agents = [{ id = 1, kind = \"ugv\" }, { id = 2, kind = \"ugv\" }]\n\
                edges = [{ from = 1, to = 2 }]\npins = [{ agent = 1 }]\n";
    for bad in [
        "{ from = 1 }",
        "{ from = 1, to = 2, pin = 1 }",
        "{}",
        "{ edge = [1, 2] }",
    ] {
        let text = format!("{base}[[faults]]\nlink = {bad}\nstart = 0.0\nend = 1.0\n");
        let err = NetworkConfig::from_toml_str(&text).unwrap_err();
        assert!(err.contains("link"), "{bad}: {err}");
    }
    for good in ["{ from = 1, to = 2 }", "{ pin = 1 }"] {
        let text = format!("{base}[[faults]]\nlink = {good}\nstart = 0.0\nend = 1.0\n");
        NetworkConfig::from_toml_str(&text).unwrap_or_else(|e| panic!("{good}: {e}"));
    }
}

#[test]
fn unreachable_agents_in_z_are_named() {
    // UAVs 7 and 8 only hear UGV 6, which has no z: in z nothing reaches them.
    let mut cfg = NetworkConfig::paper();
    cfg.agents.push(AgentSpec {
        id: 10,
        kind: AgentKind::Uav,
        name: None,
    });
    cfg.agents[6].kind = AgentKind::Uav; // 7
    cfg.agents[7].kind = AgentKind::Uav; // 8
    cfg.edges.retain(|e| e.to != 7 && e.to != 8);
    cfg.edges.push(edge(6, 7));
    cfg.edges.push(edge(7, 8));
    cfg.edges.push(edge(5, 10));
    let err = expect_err(&cfg, &["dimension z", "agents 7, 8", "add a pin"]);
    assert!(!err.contains("dimension x"), "{err}");
    assert!(
        err.contains("6 -> 7"),
        "the ignored UGV edge is pointed out: {err}"
    );

    // Giving 7 a z-carrying source repairs both.
    cfg.edges.push(edge(1, 7));
    cfg.validate().unwrap();
}

#[test]
fn unreachable_agent_in_every_dimension_is_named() {
    let mut cfg = NetworkConfig::paper();
    cfg.edges.retain(|e| e.to != 6);
    cfg.edges.retain(|e| !(e.from == 2 && e.to == 7));
    // 6 and 7 (UGVs) now hear nothing from the leader's side in x and y.
    let err = expect_err(&cfg, &["dimension x: agents 6, 7", "dimension y: agents 6, 7"]);
    assert!(!err.contains("dimension z"), "{err}");
}

#[test]
fn config_without_pins_is_rejected() {
    let mut cfg = NetworkConfig::paper();
    cfg.pins.clear();
    cfg.faults.pop();
    expect_err(&cfg, &["dimension x", "not reachable from the leader"]);
}

#[test]
fn duplicate_edge_is_rejected() {
    let mut cfg = NetworkConfig::paper();
    cfg.edges.push(edge(2, 3));
    expect_err(&cfg, &["edges[10] (2 -> 3)", "duplicate"]);
}

#[test]
fn reverse_edge_is_not_a_duplicate() {
    let mut cfg = NetworkConfig::paper();
    cfg.edges.push(edge(3, 2));
    cfg.validate().unwrap();
}

#[test]
fn self_loop_is_rejected() {
    let mut cfg = NetworkConfig::paper();
    cfg.edges.push(edge(4, 4));
    expect_err(&cfg, &["(4 -> 4)", "self loop"]);
}

#[test]
fn bad_ids_are_rejected() {
    let mut cfg = NetworkConfig::paper();
    cfg.agents[3].id = 7;
    expect_err(&cfg, &["agents[3] has id 7, expected 4"]);

    let mut cfg = NetworkConfig::paper();
    cfg.edges.push(edge(1, 12));
    expect_err(&cfg, &["agent 12 does not exist"]);

    let mut cfg = NetworkConfig::paper();
    cfg.edges.push(edge(0, 3));
    expect_err(&cfg, &["pin", "agent = 3"]);

    let mut cfg = NetworkConfig::paper();
    cfg.pins.push(PinSpec {
        agent: 10,
        weight: 1.0,
    });
    expect_err(&cfg, &["pins[2]", "agent 10 does not exist"]);

    let mut cfg = NetworkConfig::paper();
    cfg.pins.push(PinSpec {
        agent: 1,
        weight: 1.0,
    });
    expect_err(&cfg, &["pins[2]", "duplicate pin"]);

    let mut cfg = NetworkConfig::paper();
    cfg.agents.clear();
    cfg.edges.clear();
    cfg.pins.clear();
    cfg.faults.clear();
    expect_err(&cfg, &["agents", "empty"]);
}

#[test]
fn bad_weights_are_rejected() {
    for w in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut cfg = NetworkConfig::paper();
        cfg.edges[2].weight = w;
        expect_err(&cfg, &["edges[2] (3 -> 4)", "finite and > 0"]);
        let mut cfg = NetworkConfig::paper();
        cfg.pins[0].weight = w;
        expect_err(&cfg, &["pins[0] (agent 1)", "finite and > 0"]);
    }
}

#[test]
fn bad_faults_are_rejected() {
    let mut cfg = NetworkConfig::paper();
    cfg.faults[0].end = 10.0;
    expect_err(&cfg, &["faults[0]", "start must be < end"]);

    let mut cfg = NetworkConfig::paper();
    cfg.faults[1].tau = 0.0;
    expect_err(&cfg, &["faults[1]", "tau"]);

    let mut cfg = NetworkConfig::paper();
    cfg.faults[1].amplitude = f64::NAN;
    expect_err(&cfg, &["faults[1]", "amplitude"]);

    let mut cfg = NetworkConfig::paper();
    cfg.faults.push(FaultSpec {
        link: LinkRef::Edge { from: 2, to: 1 },
        start: 0.0,
        end: 1.0,
        amplitude: 0.5,
        tau: 0.01,
        kind: FaultKind::SinRand,
    });
    expect_err(&cfg, &["faults[2]", "edge 2 -> 1", "no such edge"]);

    let mut cfg = NetworkConfig::paper();
    cfg.faults[1].link = LinkRef::Pin { agent: 4 };
    expect_err(&cfg, &["faults[1]", "no such pin"]);
}

#[test]
fn bad_leader_and_seed_are_rejected() {
    let mut cfg = NetworkConfig::paper();
    cfg.leader.amp_y = f64::INFINITY;
    expect_err(&cfg, &["leader.amp_y"]);
    let mut cfg = NetworkConfig::paper();
    cfg.seed = u64::MAX;
    expect_err(&cfg, &["seed"]);
}

#[test]
fn all_problems_are_reported_at_once() {
    let mut cfg = NetworkConfig::paper();
    cfg.edges.push(edge(4, 4));
    cfg.edges[0].weight = -2.0;
    cfg.faults[0].end = 0.0;
    let err = expect_err(&cfg, &["self loop", "edges[0]", "faults[0]"]);
    assert_eq!(err.lines().count(), 3, "{err}");
}

#[test]
fn link_indices_point_into_the_lists() {
    let cfg = NetworkConfig::paper();
    let e = cfg.edge_index(6, 7).unwrap();
    assert_eq!((cfg.edges[e].from, cfg.edges[e].to), (6, 7));
    assert_eq!(cfg.edge_index(7, 6), None);
    assert_eq!(cfg.pin_index(5), Some(1));
    assert_eq!(cfg.pin_index(2), None);
}

/// The paper's graph with `faults` (TOML `[[faults]]` tables) instead of its own.
fn with_faults(faults: &str) -> Result<NetworkConfig, String> {
    let mut text = NetworkConfig::paper().to_toml_string();
    let cut = text.find("\n[[faults]]").unwrap();
    let leader = text.find("\n[leader]").unwrap();
    text.replace_range(cut..leader, &format!("\n{faults}\n"));
    NetworkConfig::from_toml_str(&text)
}

fn expect_fault_err(faults: &str, needles: &[&str]) {
    let err = with_faults(faults).expect_err("the fault should be rejected");
    for n in needles {
        assert!(err.contains(n), "error {err:?} should mention {n:?}");
    }
}

const EVERY_KIND: &str = r#"
[[faults]]
link = { from = 1, to = 2 }
start = 10.0
end = 15.0
kind = "loss"

[[faults]]
link = { from = 2, to = 3 }
start = 1.0
end = 2.0
kind = "scale"
factor = -0.25

[[faults]]
link = { pin = 5 }
start = 3.0
end = 4.0
kind = "dropout"
p = 0.3
tau = 0.02
mode = "hold"

[[faults]]
link = { from = 3, to = 4 }
start = 3.0
end = 4.0
kind = "dropout"
p = 1.0

[[faults]]
link = { from = 1, to = 6 }
start = 5.0
end = 1e300
kind = "delay"
d = 0.05

[[faults]]
link = { pin = 1 }
start = 0.0
end = 40.0
kind = "noise"
sigma = 0.001
"#;

#[test]
fn every_kind_parses_with_its_parameters_and_defaults() {
    let cfg = with_faults(EVERY_KIND).unwrap();
    let kinds: Vec<FaultKind> = cfg.faults.iter().map(|f| f.kind).collect();
    assert_eq!(
        kinds,
        [
            FaultKind::Loss,
            FaultKind::Scale { factor: -0.25 },
            FaultKind::Dropout {
                p: 0.3,
                mode: DropoutMode::Hold
            },
            FaultKind::Dropout {
                p: 1.0,
                mode: DropoutMode::Zero
            },
            FaultKind::Delay { d: 0.05 },
            FaultKind::Noise { sigma: 0.001 },
        ]
    );
    assert_eq!(cfg.faults[2].tau, 0.02);
    assert_eq!(cfg.faults[3].tau, 0.01, "tau defaults to 10 ms");
    assert_eq!(cfg.faults[5].tau, 0.01);
    let names: Vec<&str> = kinds.iter().map(FaultKind::name).collect();
    assert_eq!(names, ["loss", "scale", "dropout", "dropout", "delay", "noise"]);
}

#[test]
fn every_kind_round_trips_through_toml_and_json() {
    let cfg = with_faults(EVERY_KIND).unwrap();
    let text = cfg.to_toml_string();
    assert_eq!(NetworkConfig::from_toml_str(&text).unwrap(), cfg, "{text}");
    assert!(
        text.contains("kind = \"dropout\"\np = 0.3\ntau = 0.02\nmode = \"hold\"\n"),
        "{text}"
    );
    assert!(
        !text.contains("amplitude"),
        "only sin_rand takes an amplitude: {text}"
    );
    let json = serde_json::to_string(&cfg).unwrap();
    let back: NetworkConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, cfg, "{json}");
    // What scenario files and SSP exports carry: the serde form, as a TOML value.
    let value = toml::Value::try_from(&cfg).unwrap();
    let back: NetworkConfig = value.try_into().unwrap();
    assert_eq!(back, cfg);
}

#[test]
fn the_papers_faults_serialize_as_they_always_did() {
    // The TOML value of a scenario's [network] keeps the field order.
    let v = toml::Value::try_from(NetworkConfig::paper()).unwrap();
    let keys: Vec<&String> = v["faults"][0].as_table().unwrap().keys().collect();
    assert_eq!(keys, ["link", "start", "end", "amplitude", "tau", "kind"]);
    let text = NetworkConfig::paper().to_toml_string();
    assert!(
        text.contains("start = 10.0\nend = 15.0\namplitude = 0.5\ntau = 0.01\nkind = \"sin_rand\"\n"),
        "{text}"
    );
}

#[test]
fn fault_parameters_out_of_range_name_the_field_and_the_fix() {
    let one =
        |kind: &str| format!("[[faults]]\nlink = {{ from = 1, to = 2 }}\nstart = 10.0\nend = 15.0\n{kind}\n");
    expect_fault_err(
        &one("kind = \"dropout\"\np = 1.5"),
        &["faults[0]", "dropout", "p = 1.5", "[0, 1]"],
    );
    expect_fault_err(&one("kind = \"dropout\"\np = -0.1"), &["p = -0.1", "[0, 1]"]);
    expect_fault_err(&one("kind = \"dropout\"\np = nan"), &["p = NaN", "[0, 1]"]);
    expect_fault_err(
        &one("kind = \"dropout\"\np = 0.5\ntau = 0.0"),
        &["tau = 0", "> 0"],
    );
    expect_fault_err(
        &one("kind = \"noise\"\nsigma = -1.0"),
        &["sigma = -1", "sigma >= 0"],
    );
    expect_fault_err(
        &one("kind = \"delay\"\nd = -0.01"),
        &["d = -0.01", "d >= 0", "early"],
    );
    expect_fault_err(&one("kind = \"delay\"\nd = inf"), &["d = inf", "finite"]);
    expect_fault_err(
        &one("kind = \"scale\"\nfactor = nan"),
        &["factor = NaN", "finite"],
    );
    expect_fault_err(
        "[[faults]]\nlink = { from = 1, to = 2 }\nstart = 15.0\nend = 10.0\nkind = \"loss\"\n",
        &[
            "faults[0]",
            "[15, 10)",
            "ends before it starts",
            "swap start and end",
        ],
    );
    // Every problem at once, one per line.
    let err = with_faults(&(one("kind = \"dropout\"\np = 2.0") + &one("kind = \"noise\"\nsigma = -1.0")))
        .unwrap_err();
    assert_eq!(err.lines().count(), 2, "{err}");
    assert!(err.contains("faults[1]"), "{err}");
}

#[test]
fn an_unknown_kind_or_mode_suggests_the_closest() {
    let one = |kind: &str| format!("[[faults]]\nlink = {{ pin = 5 }}\nstart = 1.0\nend = 2.0\n{kind}\n");
    expect_fault_err(
        &one("kind = \"los\""),
        &[
            "unknown kind = \"los\"",
            "did you mean kind = \"loss\"",
            "pin of agent 5",
        ],
    );
    expect_fault_err(
        &one("kind = \"dropuot\"\np = 0.1"),
        &["did you mean kind = \"dropout\""],
    );
    expect_fault_err(
        &one("kind = \"Delay\"\nd = 0.1"),
        &["did you mean kind = \"delay\""],
    );
    let err = with_faults(&one("kind = \"banana\"")).unwrap_err();
    assert!(!err.contains("did you mean"), "{err}");
    assert!(
        err.contains("sin_rand (amplitude, tau)") && err.contains("noise (sigma, tau)"),
        "{err}"
    );
    expect_fault_err(
        &one("kind = \"dropout\"\np = 0.1\nmode = \"hodl\""),
        &[
            "unknown mode = \"hodl\"",
            "did you mean mode = \"hold\"",
            "\"zero\"",
        ],
    );
}

#[test]
fn a_missing_or_foreign_parameter_says_what_to_add_or_remove() {
    let one =
        |kind: &str| format!("[[faults]]\nlink = {{ from = 5, to = 9 }}\nstart = 1.0\nend = 2.0\n{kind}\n");
    expect_fault_err(
        &one("kind = \"scale\""),
        &["kind = \"scale\" needs factor", "add e.g. factor ="],
    );
    expect_fault_err(&one("kind = \"dropout\""), &["needs p", "probability"]);
    expect_fault_err(&one("kind = \"delay\""), &["needs d", "seconds late"]);
    expect_fault_err(&one("kind = \"noise\""), &["needs sigma", "standard deviation"]);
    expect_fault_err(
        &one("kind = \"scale\"\nfactor = 0.5\np = 0.2"),
        &[
            "p does not apply to kind = \"scale\"",
            "takes factor",
            "remove p",
            "kind = \"dropout\"",
        ],
    );
    expect_fault_err(
        &one("kind = \"loss\"\namplitude = 0.5"),
        &["amplitude does not apply", "takes no parameter"],
    );
    expect_fault_err(
        &one("factor = 0.5"),
        &[
            "factor does not apply to kind = \"sin_rand\"",
            "add kind = \"scale\"",
        ],
    );
    expect_fault_err(&one("kind = \"loss\"\nsigm = 0.1"), &["sigm"]);
}

fn cutoffs(faults: &str) -> Vec<fmu_network::topology::LeaderCutoff> {
    with_faults(faults).unwrap().leader_cutoffs()
}

#[test]
fn losses_cut_the_agents_downstream_off_from_the_leader_per_window() {
    // The link-loss scenario: a21 lost on [10, 15), b5 on [20, 25).
    let c = cutoffs(
        "[[faults]]\nlink = { from = 1, to = 2 }\nstart = 10.0\nend = 15.0\nkind = \"loss\"\n\
         [[faults]]\nlink = { pin = 5 }\nstart = 20.0\nend = 25.0\nkind = \"loss\"\n",
    );
    assert_eq!(c.len(), 2, "{c:?}");
    assert_eq!((c[0].start, c[0].end), (10.0, 15.0));
    assert_eq!(c[0].links, [LinkRef::Edge { from: 1, to: 2 }]);
    // 3 listens only to 2, and 8 only to 3; 4, 7 and 9 have other paths; 8 has no z.
    let xyz = vec![Dim::X, Dim::Y, Dim::Z];
    assert_eq!(
        c[0].agents,
        [(2, xyz.clone()), (3, xyz.clone()), (8, vec![Dim::X, Dim::Y])]
    );
    assert_eq!((c[1].start, c[1].end), (20.0, 25.0));
    assert_eq!(c[1].links, [LinkRef::Pin { agent: 5 }]);
    assert_eq!(c[1].agents, [(5, xyz)]);
    let msg = c[0].to_string();
    assert!(
        msg.contains("[10, 15) s") && msg.contains("edge 1 -> 2 (a_21)"),
        "{msg}"
    );
    assert!(
        msg.contains("agents 2 (x, y, z), 3 (x, y, z), 8 (x, y) are cut off"),
        "{msg}"
    );
}

#[test]
fn cutoffs_count_dropouts_at_worst_and_the_net_sign_of_scales() {
    let on_a21 = |kind: &str, start: f64, end: f64| {
        format!("[[faults]]\nlink = {{ from = 1, to = 2 }}\nstart = {start:?}\nend = {end:?}\n{kind}\n")
    };
    // A dropout of any p > 0 may lose every period; p = 0 never does.
    assert_eq!(
        cutoffs(&on_a21("kind = \"dropout\"\np = 0.01", 1.0, 2.0)).len(),
        1
    );
    assert!(cutoffs(&on_a21("kind = \"dropout\"\np = 0.0", 1.0, 2.0)).is_empty());
    // factor <= 0 breaks the sign; two negative factors restore it where they overlap.
    let neg = on_a21("kind = \"scale\"\nfactor = -1.0", 1.0, 3.0);
    let c = cutoffs(&neg);
    assert_eq!((c.len(), c[0].start, c[0].end), (1, 1.0, 3.0));
    let c = cutoffs(&(neg.clone() + &on_a21("kind = \"scale\"\nfactor = -2.0", 2.0, 4.0)));
    let spans: Vec<(f64, f64)> = c.iter().map(|c| (c.start, c.end)).collect();
    assert_eq!(spans, [(1.0, 2.0), (3.0, 4.0)], "{c:?}");
    assert!(cutoffs(&on_a21("kind = \"scale\"\nfactor = 0.5", 1.0, 3.0)).is_empty());
    assert_eq!(
        cutoffs(&on_a21("kind = \"scale\"\nfactor = 0.0", 1.0, 3.0)).len(),
        1
    );
    // Delay, noise and the paper's sin_rand keep the information flowing.
    for kind in [
        "kind = \"delay\"\nd = 1.0",
        "kind = \"noise\"\nsigma = 1.0",
        "amplitude = 5.0",
    ] {
        assert!(cutoffs(&on_a21(kind, 1.0, 3.0)).is_empty(), "{kind}");
    }
    assert!(NetworkConfig::paper().leader_cutoffs().is_empty());
}

#[test]
fn a_redundant_lost_link_breaks_assumption_3_without_cutting_anyone_off() {
    // Agent 4 also listens to 5, which the leader pins.
    let c = cutoffs("[[faults]]\nlink = { from = 3, to = 4 }\nstart = 1.0\nend = 2.0\nkind = \"loss\"\n");
    assert_eq!(c.len(), 1);
    assert!(c[0].agents.is_empty());
    assert!(
        c[0].to_string().contains("every agent still has another path"),
        "{}",
        c[0]
    );
    // Overlapping windows on both of 4's links: cut off only where both are down.
    let c = cutoffs(
        "[[faults]]\nlink = { from = 3, to = 4 }\nstart = 1.0\nend = 3.0\nkind = \"loss\"\n\
         [[faults]]\nlink = { from = 5, to = 4 }\nstart = 2.0\nend = 4.0\nkind = \"loss\"\n",
    );
    let spans: Vec<(f64, f64, usize)> = c.iter().map(|c| (c.start, c.end, c.agents.len())).collect();
    assert_eq!(spans, [(1.0, 2.0, 0), (2.0, 3.0, 1), (3.0, 4.0, 0)], "{c:?}");
    // 9 listens to 4 and to 5, which still has its pin.
    assert_eq!(c[1].agents, [(4, vec![Dim::X, Dim::Y, Dim::Z])]);
}

/// TOML integers are signed 64-bit: a seed above them is written, but reading it back
/// fails at the seed rather than giving another seed.
#[test]
fn a_seed_above_toml_integers_does_not_read_back_as_another_seed() {
    let mut cfg = NetworkConfig::paper();
    cfg.seed = u64::MAX;
    let text = cfg.to_toml_string();
    let err = NetworkConfig::from_toml_str(&text).expect_err("the seed has no TOML integer");
    assert!(err.contains("seed"), "{err}");
}

#[test]
fn an_input_leader_round_trips_and_refuses_what_needs_its_past_or_its_bounds() {
    let mut cfg = NetworkConfig::paper();
    cfg.leader.input = true;
    cfg.validate().unwrap();
    let back = NetworkConfig::from_toml_str(&cfg.to_toml_string()).unwrap();
    assert_eq!(back, cfg);
    assert!(
        !NetworkConfig::paper().to_toml_string().contains("input"),
        "absent when false"
    );
    let (md, _) = fmu_network::describe(&cfg).unwrap();
    let inputs = md
        .vars
        .vars()
        .iter()
        .filter(|v| v.name.starts_with("leader_in_"))
        .count();
    assert_eq!(inputs, 9);
    cfg.faults[1].kind = FaultKind::Delay { d: 0.05 };
    expect_err(
        &cfg,
        &["faults[1] (delay on the pin of agent 5", "no past of the leader"],
    );
}
