//! The TOML writer: the configuration as the document of the module docs, built with
//! `toml_edit` so that quoting, escaping and number formats are the TOML library's.

use toml_edit::{value, Array, ArrayOfTables, DocumentMut, InlineTable, Item, Table, Value};

use super::{FaultKind, FaultSpec, LinkRef, NetworkConfig};

fn floats(xs: &[f64]) -> Array {
    xs.iter().copied().map(Value::from).collect()
}

impl NetworkConfig {
    /// The root table of the document [`to_toml_string`](Self::to_toml_string) writes, for
    /// a caller that places it inside a larger document (a scenario's `[network]` table):
    /// it has no position of its own, so it is written where it is inserted.
    ///
    /// One inline table per agent, edge and pin, one per line, so that a 1000-agent graph
    /// stays a readable list; then one `[[faults]]` table per fault and `[leader]`.
    pub fn to_toml_table(&self) -> Table {
        let mut doc = Table::new();
        doc.insert("seed", value(seed(self.seed)));
        let agents = self.agents.iter().map(|a| {
            let mut t = InlineTable::new();
            t.insert("id", int(a.id));
            t.insert("kind", a.kind.name().into());
            if let Some(name) = &a.name {
                t.insert("name", name.as_str().into());
            }
            t
        });
        let edges = self.edges.iter().map(|e| {
            let mut t = InlineTable::new();
            t.insert("from", int(e.from));
            t.insert("to", int(e.to));
            t.insert("weight", e.weight.into());
            t
        });
        let pins = self.pins.iter().map(|p| {
            let mut t = InlineTable::new();
            t.insert("agent", int(p.agent));
            t.insert("weight", p.weight.into());
            t
        });
        for (key, list, comment) in [
            ("agents", one_per_line(agents), ""),
            ("edges", one_per_line(edges), "# i listens to j: a_ij\n"),
            ("pins", one_per_line(pins), "# i listens to the leader: b_i\n"),
        ] {
            doc.insert(key, value(list));
            if let Some(mut k) = doc.key_mut(key) {
                k.leaf_decor_mut().set_prefix(format!("\n{comment}"));
            }
        }
        if !self.faults.is_empty() {
            let mut faults = ArrayOfTables::new();
            for f in &self.faults {
                faults.push(fault_table(f));
            }
            doc.insert("faults", Item::ArrayOfTables(faults));
        }
        let l = &self.leader;
        let mut leader = Table::new();
        for (key, x) in [
            ("t0", l.t0),
            ("vx", l.vx),
            ("amp_y", l.amp_y),
            ("omega_y", l.omega_y),
            ("z", l.z),
        ] {
            leader.insert(key, value(x));
        }
        if l.input {
            leader.insert("input", value(true));
        }
        leader.decor_mut().set_prefix("\n");
        doc.insert("leader", Item::Table(leader));
        if let Some(c) = &self.certified {
            let mut t = Table::new();
            t.insert("margin", value(c.margin));
            if let Some(u0) = c.leader_accel {
                t.insert("leader_accel", value(floats(&u0)));
            }
            t.insert("noise_sigmas", value(c.noise_sigmas));
            t.insert("speed_bound", value(floats(&c.speed_bound)));
            t.insert("accel_bound", value(floats(&c.accel_bound)));
            t.insert("max_hold", value(c.max_hold));
            t.decor_mut().set_prefix("\n");
            doc.insert("certified", Item::Table(t));
        }
        doc
    }

    /// TOML that [`from_toml_str`](Self::from_toml_str) reads back to an equal config, in
    /// the form of the module docs ([`to_toml_table`](Self::to_toml_table)).
    ///
    /// Floats are written with the shortest digits that round-trip. A seed ≥ 2⁶³ has no
    /// TOML integer: it is written as a string, which does not read back
    /// ([`validate`](Self::validate) rejects such a seed).
    pub fn to_toml_string(&self) -> String {
        DocumentMut::from(self.to_toml_table()).to_string()
    }
}

/// A fault's table: link, window, then, for the paper's kind, its historical layout
/// (amplitude, tau, kind last); the other kinds name their kind first, then its parameters.
fn fault_table(f: &FaultSpec) -> Table {
    let mut link = InlineTable::new();
    match f.link {
        LinkRef::Edge { from, to } => {
            link.insert("from", int(from));
            link.insert("to", int(to));
        }
        LinkRef::Pin { agent } => {
            link.insert("pin", int(agent));
        }
    }
    let mut t = Table::new();
    t.decor_mut().set_prefix("\n");
    t.insert("link", value(link));
    t.insert("start", value(f.start));
    t.insert("end", value(f.end));
    let params: Vec<(&str, Value)> = match f.kind {
        FaultKind::SinRand => {
            t.insert("amplitude", value(f.amplitude));
            t.insert("tau", value(f.tau));
            t.insert("kind", value(f.kind.name()));
            return t;
        }
        FaultKind::Loss => vec![],
        FaultKind::Scale { factor } => vec![("factor", factor.into())],
        FaultKind::Dropout { p, mode } => vec![
            ("p", p.into()),
            ("tau", f.tau.into()),
            ("mode", mode.name().into()),
        ],
        FaultKind::Delay { d } => vec![("d", d.into())],
        FaultKind::Noise { sigma } => vec![("sigma", sigma.into()), ("tau", f.tau.into())],
    };
    t.insert("kind", value(f.kind.name()));
    for (k, v) in params {
        t.insert(k, value(v));
    }
    t
}

/// An array with one element per line, each indented by two spaces, and a trailing comma.
fn one_per_line(items: impl Iterator<Item = InlineTable>) -> Array {
    let mut list = Array::new();
    for t in items {
        let mut v = Value::InlineTable(t);
        v.decor_mut().set_prefix("\n  ");
        list.push_formatted(v);
    }
    list.set_trailing_comma(true);
    list.set_trailing("\n");
    list
}

/// An id or index as a TOML integer; no list of agents or links reaches 2⁶³.
fn int(n: usize) -> Value {
    Value::from(i64::try_from(n).expect("an id or index below 2^63"))
}

/// The seed as a TOML integer, or as a string when it has none (see `to_toml_string`).
fn seed(s: u64) -> Value {
    match i64::try_from(s) {
        Ok(i) => i.into(),
        Err(_) => s.to_string().into(),
    }
}
