use fmu_network::topology::{
    AgentKind, AgentSpec, Dim, EdgeSpec, FaultKind, FaultSpec, LeaderSpec, LinkRef, NetworkConfig, PinSpec,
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

#[test]
fn json_round_trip_gives_an_equal_config() {
    let cfg = NetworkConfig::paper();
    let back = NetworkConfig::from_json_str(&cfg.to_json_string()).unwrap();
    assert_eq!(back, cfg);
    let j: serde_json::Value = serde_json::from_str(&cfg.to_json_string()).unwrap();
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
