//! Who the leader still reaches: the agents a cut leaves without a path from it, and the
//! stretches of time in which faults break the paper's Assumption 3.

use super::{Dim, FaultKind, FaultSpec, LinkIndex, LinkRef, NetworkConfig};

/// A stretch of time in which faults break the paper's Assumption 3 on some links
/// ([`NetworkConfig::leader_cutoffs`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LeaderCutoff {
    pub start: f64,
    pub end: f64,
    /// The links that carry nothing or a weight of the wrong sign (at worst), in the order
    /// of `edges` then `pins`.
    pub links: Vec<LinkRef>,
    /// The agents no path from the leader reaches in these dimensions, by id; empty when
    /// the graph has other paths around the broken links.
    pub agents: Vec<(usize, Vec<Dim>)>,
}

impl std::fmt::Display for LeaderCutoff {
    /// One line for a warning, e.g. "on [10, 15) s the edge 1 -> 2 (a_21) may carry nothing
    /// or a weight of the wrong sign (Assumption 3 broken): agents 2 (x, y, z), 8 (x, y) are
    /// cut off from the leader".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let links: Vec<String> = self.links.iter().map(|l| format!("the {l}")).collect();
        let noun = if self.links.len() == 1 {
            "a weight"
        } else {
            "weights"
        };
        write!(
            f,
            "on [{}, {}) s {} may carry nothing or {noun} of the wrong sign (Assumption 3 broken): ",
            self.start,
            self.end,
            links.join(", "),
        )?;
        if self.agents.is_empty() {
            return write!(f, "every agent still has another path from the leader");
        }
        let agents: Vec<String> = self
            .agents
            .iter()
            .map(|(id, dims)| {
                let dims: Vec<&str> = dims.iter().map(Dim::name).collect();
                format!("{id} ({})", dims.join(", "))
            })
            .collect();
        let (noun, verb) = if agents.len() == 1 {
            ("agent", "is")
        } else {
            ("agents", "are")
        };
        write!(f, "{noun} {} {verb} cut off from the leader", agents.join(", "))
    }
}

impl NetworkConfig {
    /// Agents having `dim` (ascending) that no path from the leader reaches once the
    /// edges with `cut_edge[e]` and the pins with `cut_pin[p]` are removed (an empty slice
    /// cuts nothing). Needs references checked first.
    pub(super) fn unreachable(&self, dim: Dim, cut_edge: &[bool], cut_pin: &[bool]) -> Vec<usize> {
        let n = self.n_agents();
        let has = |id: usize| self.agents[id - 1].kind.has(dim);
        let mut listeners = vec![Vec::new(); n + 1];
        for (k, e) in self.edges.iter().enumerate() {
            if has(e.from) && has(e.to) && !cut_edge.get(k).copied().unwrap_or(false) {
                listeners[e.from].push(e.to);
            }
        }
        let mut reached = vec![false; n + 1];
        let mut stack: Vec<usize> = self
            .pins
            .iter()
            .enumerate()
            .filter(|(k, p)| has(p.agent) && !cut_pin.get(*k).copied().unwrap_or(false))
            .map(|(_, p)| p.agent)
            .collect();
        for &i in &stack {
            reached[i] = true;
        }
        while let Some(j) = stack.pop() {
            for &i in &listeners[j] {
                if !reached[i] {
                    reached[i] = true;
                    stack.push(i);
                }
            }
        }
        (1..=n).filter(|&i| has(i) && !reached[i]).collect()
    }

    /// The stretches of time in which faults break the paper's Assumption 3 (a faulty weight
    /// keeps the sign of its nominal one) on some link, with the agents that are then cut
    /// off from the leader in some dimension: a stress test to warn about, not an input
    /// error (the configuration is valid).
    ///
    /// A link counts as broken while a `loss` or a `dropout` with p > 0 (worst case: every
    /// period lost, in either mode, since a held value is no news) is active on it, or while
    /// the product of its active `scale` factors is ≤ 0. `sin_rand` is not counted: its
    /// weight leaves the nominal sign only for |amplitude| ≥ weight, transiently, which the
    /// generated swarms accept by design; `delay` and `noise` keep the link's information
    /// flowing. The fault windows cut time into stretches; consecutive stretches with the
    /// same broken links are merged, in time order. Invalid configurations give an empty list.
    pub fn leader_cutoffs(&self) -> Vec<LeaderCutoff> {
        let links = self.link_lookup();
        if !self.graph_errors().is_empty() || self.faults.iter().any(|f| links.get(&f.link).is_none()) {
            return Vec::new();
        }
        let breaks = |f: &FaultSpec| match f.kind {
            FaultKind::Loss | FaultKind::Scale { .. } => true,
            FaultKind::Dropout { p, .. } => p > 0.0,
            _ => false,
        };
        let mut edges: Vec<f64> = self
            .faults
            .iter()
            .filter(|f| breaks(f) && f.start < f.end)
            .flat_map(|f| [f.start, f.end])
            .collect();
        edges.sort_by(f64::total_cmp);
        edges.dedup();
        let mut out: Vec<LeaderCutoff> = Vec::new();
        for w in edges.windows(2) {
            let (a, b) = (w[0], w[1]);
            let mut cut_edge = vec![false; self.edges.len()];
            let mut cut_pin = vec![false; self.pins.len()];
            // Per link: lost outright, and the product of the scale factors seen so far.
            let mut factor = vec![None::<f64>; self.edges.len() + self.pins.len()];
            let mut lost = vec![false; self.edges.len() + self.pins.len()];
            for f in self.faults.iter().filter(|f| f.start <= a && b <= f.end) {
                let slot = match links.get(&f.link) {
                    Some(LinkIndex::Edge(e)) => e,
                    Some(LinkIndex::Pin(p)) => self.edges.len() + p,
                    None => continue,
                };
                match f.kind {
                    FaultKind::Loss => lost[slot] = true,
                    FaultKind::Dropout { p, .. } if p > 0.0 => lost[slot] = true,
                    FaultKind::Scale { factor: s } => factor[slot] = Some(factor[slot].unwrap_or(1.0) * s),
                    _ => {}
                }
            }
            let mut links = Vec::new();
            for slot in 0..lost.len() {
                if lost[slot] || factor[slot].is_some_and(|x| x <= 0.0) {
                    if slot < self.edges.len() {
                        cut_edge[slot] = true;
                        let e = &self.edges[slot];
                        links.push(LinkRef::Edge {
                            from: e.from,
                            to: e.to,
                        });
                    } else {
                        cut_pin[slot - self.edges.len()] = true;
                        links.push(LinkRef::Pin {
                            agent: self.pins[slot - self.edges.len()].agent,
                        });
                    }
                }
            }
            if links.is_empty() {
                continue;
            }
            let mut agents: Vec<(usize, Vec<Dim>)> = Vec::new();
            for dim in Dim::ALL {
                for i in self.unreachable(dim, &cut_edge, &cut_pin) {
                    match agents.iter_mut().find(|(id, _)| *id == i) {
                        Some((_, dims)) => dims.push(dim),
                        None => agents.push((i, vec![dim])),
                    }
                }
            }
            agents.sort_by_key(|(id, _)| *id);
            match out.last_mut() {
                Some(last) if last.end == a && last.links == links => last.end = b,
                _ => out.push(LeaderCutoff {
                    start: a,
                    end: b,
                    links,
                    agents,
                }),
            }
        }
        out
    }
}
