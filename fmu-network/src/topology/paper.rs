//! The seed paper's network (docs/model.md#scenario).

use super::schema::{default_seed, half, tau};
use super::{
    AgentKind, AgentSpec, EdgeSpec, FaultKind, FaultSpec, LeaderSpec, LinkRef, NetworkConfig, PinSpec,
};

impl NetworkConfig {
    /// The seed paper's scenario (docs/model.md#scenario): UAVs 1–5, UGVs 6–9, the listed edges and pins, faults on a21 (edge from 1 to 2) in [10,15) and b5 in [20,25), amplitude 0.5, tau 0.01, seed 1.
    pub fn paper() -> Self {
        let agents = (1..=9)
            .map(|id| {
                let kind = if id <= 5 { AgentKind::Uav } else { AgentKind::Ugv };
                AgentSpec {
                    id,
                    kind,
                    // Instance names of docs/model.md#names.
                    name: Some(format!("{}{id}", kind.name())),
                }
            })
            .collect();
        let edges = [
            (1, 2),
            (2, 3),
            (3, 4),
            (5, 4),
            (1, 6),
            (2, 7),
            (6, 7),
            (3, 8),
            (4, 9),
            (5, 9),
        ]
        .into_iter()
        .map(|(from, to)| EdgeSpec {
            from,
            to,
            weight: 1.0,
        })
        .collect();
        let pins = [1, 5]
            .into_iter()
            .map(|agent| PinSpec { agent, weight: 1.0 })
            .collect();
        let fault = |link, start, end| FaultSpec {
            link,
            start,
            end,
            amplitude: half(),
            tau: tau(),
            kind: FaultKind::SinRand,
        };
        NetworkConfig {
            agents,
            edges,
            pins,
            faults: vec![
                fault(LinkRef::Edge { from: 1, to: 2 }, 10.0, 15.0),
                fault(LinkRef::Pin { agent: 5 }, 20.0, 25.0),
            ],
            seed: default_seed(),
            leader: LeaderSpec::default(),
            certified: None,
        }
    }
}
