//! What makes a configuration valid: the graph's references and weights, Assumption 1 in
//! every dimension, the fault windows and parameters, the leader and the seed.

use super::{Dim, DropoutMode, FaultKind, FaultSpec, LinkRef, NetworkConfig};

impl FaultSpec {
    /// Problems with the kind's parameters (not the window or the link), as (field, what is
    /// wrong and how to fix it): shared by [`NetworkConfig::validate`] and the FMU, which
    /// names its parameters differently.
    pub(crate) fn parameter_errors(&self) -> Vec<(&'static str, String)> {
        let mut errs = Vec::new();
        let uses_tau = matches!(
            self.kind,
            FaultKind::SinRand | FaultKind::Dropout { .. } | FaultKind::Noise { .. }
        );
        if uses_tau && !(self.tau.is_finite() && self.tau > 0.0) {
            errs.push((
                "tau",
                format!(
                    "tau = {} (the period a draw of the generator is held) must be finite and > 0",
                    self.tau
                ),
            ));
        }
        match self.kind {
            FaultKind::SinRand => {
                if !self.amplitude.is_finite() {
                    errs.push((
                        "amplitude",
                        format!("amplitude {} must be finite", self.amplitude),
                    ));
                }
            }
            FaultKind::Loss => {}
            FaultKind::Scale { factor } => {
                if !factor.is_finite() {
                    errs.push((
                        "factor",
                        format!(
                            "factor = {factor} must be finite (factor = 0 is a lost link: kind = \"loss\")"
                        ),
                    ));
                }
            }
            FaultKind::Dropout { p, .. } => {
                if !(0.0..=1.0).contains(&p) {
                    errs.push((
                        "p",
                        format!(
                            "p = {p} is a probability (of losing the link in each period tau); \
                             use a value in [0, 1]"
                        ),
                    ));
                }
            }
            FaultKind::Delay { d } => {
                if !(d.is_finite() && d >= 0.0) {
                    errs.push((
                        "d",
                        format!(
                            "d = {d} is how late the values arrive, in seconds; use a finite d >= 0 \
                             (a link cannot deliver values early)"
                        ),
                    ));
                }
            }
            FaultKind::Noise { sigma } => {
                if !(sigma.is_finite() && sigma >= 0.0) {
                    errs.push((
                        "sigma",
                        format!("sigma = {sigma} is a standard deviation; use a finite sigma >= 0"),
                    ));
                }
            }
        }
        errs
    }
}

impl NetworkConfig {
    /// Checks: ids 1..=N contiguous, edges/pins reference existing agents, no self loops or duplicate edges, weights finite and > 0, fault windows start < end, fault links exist, and for every dimension the sub-graph induced by the agents having it (with their pins) contains a spanning tree rooted at the leader. Errors say what is wrong and how to fix it (e.g. "dimension z: agents 7, 8 are not reachable from the leader; add a pin or an edge from an agent that is").
    ///
    /// Every problem found is reported, one per line. Also checked: each fault
    /// kind's parameters (sin_rand's amplitude finite, a scale's factor finite, a
    /// dropout's p in [0, 1], a delay's d and a noise's σ finite and ≥ 0, τ finite
    /// and > 0 where the kind draws from the generator), leader parameters finite,
    /// and the seed below 2⁶³ (TOML integers are signed 64-bit). An unknown kind or
    /// a missing parameter is already refused by the parser. Faults that break the
    /// paper's Assumption 3 are valid: see [`leader_cutoffs`](Self::leader_cutoffs).
    pub fn validate(&self) -> Result<(), String> {
        let mut errs = self.graph_errors();
        if errs.is_empty() {
            for dim in Dim::ALL {
                if let Err(e) = self.check_reachable(dim) {
                    errs.push(e);
                }
            }
        }
        errs.extend(self.fault_errors());
        errs.extend(self.leader_errors());
        errs.extend(self.certified_errors());
        if self.seed > i64::MAX as u64 {
            errs.push(format!(
                "seed {} does not fit a TOML integer; use a seed below 2^63 \
                 (only its low 32 bits enter the fault generator's key anyway)",
                self.seed
            ));
        }
        if errs.is_empty() {
            Ok(())
        } else {
            Err(errs.join("\n"))
        }
    }

    /// The checks a per-dimension graph needs before it can be built; the
    /// fault schedule and the leader are not among them.
    pub(crate) fn validate_graph(&self) -> Result<(), String> {
        let errs = self.graph_errors();
        if errs.is_empty() {
            Ok(())
        } else {
            Err(errs.join("\n"))
        }
    }

    /// `[certified]`: finite, non-negative declarations, and a leader bound the leader keeps.
    fn certified_errors(&self) -> Vec<String> {
        let Some(c) = &self.certified else {
            return Vec::new();
        };
        let mut errs = Vec::new();
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        for (name, x) in [
            ("margin", c.margin),
            ("noise_sigmas", c.noise_sigmas),
            ("max_hold", c.max_hold),
        ] {
            if !ok(x) {
                errs.push(format!("certified.{name} = {x} must be finite and >= 0"));
            }
        }
        for (name, xs) in [("speed_bound", c.speed_bound), ("accel_bound", c.accel_bound)] {
            if !xs.iter().all(|&x| ok(x)) {
                errs.push(format!(
                    "certified.{name} = {xs:?} must be three finite values >= 0 (x, y, z)"
                ));
            }
        }
        let own = crate::certified::leader_bounds(&crate::certified::leader_of(self)).1;
        if let Some(u0) = c.leader_accel {
            for ((d, declared), own) in Dim::ALL.iter().zip(u0).zip(own) {
                if !ok(declared) || declared < own {
                    errs.push(format!(
                        "certified.leader_accel {} = {declared} is below the leader's own {own} m/s2 (or not a finite value >= 0): the certified bound would not hold; declare at least {own}, or leave leader_accel out to use the leader's",
                        d.name()
                    ));
                }
            }
        }
        errs
    }

    pub(super) fn graph_errors(&self) -> Vec<String> {
        let mut errs = Vec::new();
        let n = self.n_agents();
        if n == 0 {
            errs.push("agents: the list is empty; add at least one [[agents]] entry".to_string());
        }
        for (k, a) in self.agents.iter().enumerate() {
            if a.id != k + 1 {
                errs.push(format!(
                    "agents[{k}] has id {}, expected {}; list the followers with ids 1, 2, ..., N \
                     in order (the leader is agent 0 and is not listed)",
                    a.id,
                    k + 1
                ));
            }
        }
        let exists = |id: usize| (1..=n).contains(&id);
        let mut seen_edges = std::collections::HashSet::new();
        for (k, e) in self.edges.iter().enumerate() {
            let what = format!("edges[{k}] ({} -> {})", e.from, e.to);
            if e.from == 0 {
                errs.push(format!(
                    "{what}: the leader (agent 0) is linked by a pin, not an edge; \
                     write [[pins]] agent = {} instead",
                    e.to
                ));
            } else if !exists(e.from) {
                errs.push(format!(
                    "{what}: agent {} does not exist (agents are 1..={n})",
                    e.from
                ));
            }
            if e.to == 0 {
                errs.push(format!(
                    "{what}: the leader (agent 0) listens to no one; remove this edge"
                ));
            } else if !exists(e.to) {
                errs.push(format!(
                    "{what}: agent {} does not exist (agents are 1..={n})",
                    e.to
                ));
            }
            if e.from == e.to {
                errs.push(format!(
                    "{what}: self loop; an agent does not listen to itself, remove it"
                ));
            }
            if !seen_edges.insert((e.from, e.to)) {
                errs.push(format!(
                    "{what}: duplicate edge; keep one and put the combined weight on it"
                ));
            }
            if !(e.weight.is_finite() && e.weight > 0.0) {
                errs.push(format!(
                    "{what}: weight {} must be finite and > 0 (remove the edge to drop the link)",
                    e.weight
                ));
            }
        }
        let mut seen_pins = std::collections::HashSet::new();
        for (k, p) in self.pins.iter().enumerate() {
            let what = format!("pins[{k}] (agent {})", p.agent);
            if !exists(p.agent) {
                errs.push(format!(
                    "{what}: agent {} does not exist (agents are 1..={n})",
                    p.agent
                ));
            }
            if !seen_pins.insert(p.agent) {
                errs.push(format!(
                    "{what}: duplicate pin; keep one and put the combined weight on it"
                ));
            }
            if !(p.weight.is_finite() && p.weight > 0.0) {
                errs.push(format!(
                    "{what}: weight {} must be finite and > 0 (remove the pin to drop the link)",
                    p.weight
                ));
            }
        }
        errs
    }

    /// Assumption 1 for the sub-graph of dimension `dim`: every agent having
    /// `dim` is reached from the leader through pins and edges between agents
    /// having `dim`. Needs references checked first.
    pub(crate) fn check_reachable(&self, dim: Dim) -> Result<(), String> {
        let has = |id: usize| self.agents[id - 1].kind.has(dim);
        let lost = self.unreachable(dim, &[], &[]);
        if lost.is_empty() {
            return Ok(());
        }
        // Large swarms can lose thousands at once; the first few locate the cut.
        const SHOWN: usize = 20;
        let mut list = lost
            .iter()
            .take(SHOWN)
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", ");
        if lost.len() > SHOWN {
            list.push_str(&format!(" and {} more", lost.len() - SHOWN));
        }
        let (noun, verb) = if lost.len() == 1 {
            ("agent", "is")
        } else {
            ("agents", "are")
        };
        let mut msg = format!(
            "dimension {}: {noun} {list} {verb} not reachable from the leader; \
             add a pin or an edge from an agent that is",
            dim.name()
        );
        // The usual cause: a UAV that only listens to UGVs, which carry no z.
        let ignored: Vec<String> = self
            .edges
            .iter()
            .filter(|e| lost.binary_search(&e.to).is_ok() && !has(e.from))
            .take(SHOWN)
            .map(|e| format!("{} -> {}", e.from, e.to))
            .collect();
        if !ignored.is_empty() {
            msg.push_str(&format!(
                " (edges {} do not count in {}: their source has no {})",
                ignored.join(", "),
                dim.name(),
                dim.name()
            ));
        }
        Err(msg)
    }

    fn fault_errors(&self) -> Vec<String> {
        let mut errs = Vec::new();
        let links = self.link_lookup();
        for (k, f) in self.faults.iter().enumerate() {
            let what = format!("faults[{k}] ({} on the {})", f.kind.name(), f.link);
            if f.start.is_nan() || f.end.is_nan() || f.start >= f.end {
                let how = if f.start > f.end {
                    "ends before it starts; swap start and end"
                } else {
                    "is empty"
                };
                errs.push(format!(
                    "{what}: window [{}, {}) {how}; the fault acts on start <= t < end, \
                     so start must be < end",
                    f.start, f.end
                ));
            }
            for (_, e) in f.parameter_errors() {
                errs.push(format!("{what}: {e}"));
            }
            if links.get(&f.link).is_none() {
                let fix = match f.link {
                    LinkRef::Edge { from, to } => {
                        format!("no such edge; add [[edges]] from = {from}, to = {to} or fix the link")
                    }
                    LinkRef::Pin { agent } => {
                        format!("no such pin; add [[pins]] agent = {agent} or fix the link")
                    }
                };
                errs.push(format!("{what}: {fix}"));
            }
        }
        errs
    }

    fn leader_errors(&self) -> Vec<String> {
        let l = &self.leader;
        [
            ("t0", l.t0),
            ("vx", l.vx),
            ("amp_y", l.amp_y),
            ("omega_y", l.omega_y),
            ("z", l.z),
        ]
        .into_iter()
        .filter(|(_, v)| !v.is_finite())
        .map(|(name, v)| format!("leader.{name} = {v} must be finite"))
        .chain(self.leader_input_errors())
        .collect()
    }

    /// What an input leader cannot have: the network knows no past of it (for a delayed,
    /// noisy or held leader pin) and no declared bound of it (for `[certified]`).
    fn leader_input_errors(&self) -> Vec<String> {
        if !self.leader.input {
            return Vec::new();
        }
        let mut errs: Vec<String> = self
            .faults
            .iter()
            .enumerate()
            .filter(|(_, f)| {
                matches!(f.link, LinkRef::Pin { .. })
                    && matches!(
                        f.kind,
                        FaultKind::Delay { .. }
                            | FaultKind::Noise { .. }
                            | FaultKind::Dropout {
                                mode: DropoutMode::Hold,
                                ..
                            }
                    )
            })
            .map(|(k, f)| {
                format!(
                    "faults[{k}] ({} on the {}): with leader.input = true the network has no \
                     past of the leader to delay, perturb or hold; put the fault on an edge or \
                     use loss, scale, sin_rand or a dropout with mode zero",
                    f.kind.name(),
                    f.link
                )
            })
            .collect();
        if self.certified.is_some() {
            errs.push(
                "leader.input = true and [certified]: the certified bound needs the leader's \
                 declared trajectory; drop one of them"
                    .into(),
            );
        }
        errs
    }
}
