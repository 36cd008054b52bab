//! What the master does with the values of a run, decided before any FMU is instantiated.
//!
//! A [`Plan`] depends only on the model descriptions and the scenario's wiring, so that the
//! store layout, the input gathers, the columns and the Gauss–Seidel stages can be tested
//! without loading an FMU; [`crate::master::Master::new`] then instantiates one FMU
//! instance per [`UnitPlan`] and moves the plan's lists into the [`crate::master::Unit`]s
//! that the stepping loop reads.

use std::collections::HashSet;

use crate::master::ColumnNames;
use crate::scenario::Wiring;
use fmi2_model::{ModelDescription, VarType};

/// Value references read or written with one FMI call, with the store slot of each: the
/// slot written (outputs) or the source slot read (inputs).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct Group {
    pub(crate) vrs: Vec<u32>,
    pub(crate) slots: Vec<usize>,
}

impl Group {
    fn push(&mut self, vr: u32, slot: usize) {
        self.vrs.push(vr);
        self.slots.push(slot);
    }
}

/// One instance's share of the plan: everything its `Unit` holds but the FMU instance and
/// the state of the run.
#[derive(Clone, Debug, Default)]
pub(crate) struct UnitPlan {
    pub(crate) name: String,
    pub(crate) feedthrough: bool,
    /// Real variables read from the instance, their values going to
    /// `store[real_off..real_off + real_vrs.len()]`: one `fmi2GetReal` call fills the
    /// slice.
    pub(crate) real_vrs: Vec<u32>,
    pub(crate) real_off: usize,
    /// `real_vrs[..real_every_step]` are read at every step (connection sources, columns
    /// read at every step), so that a step between recorded rows reads a prefix.
    pub(crate) real_every_step: usize,
    /// Integer and Enumeration variables read (both travel as fmi2Integer).
    pub(crate) get_int: Group,
    pub(crate) get_bool: Group,
    /// Connected and external Real inputs, and the slots their values come from.
    pub(crate) in_real_vrs: Vec<u32>,
    pub(crate) in_real_src: Vec<u32>,
    pub(crate) set_int: Group,
    pub(crate) set_bool: Group,
    /// (row index, store slot) of the columns this instance owns, those read at every step
    /// first: `snap[..snap_every_step]`.
    pub(crate) snap: Vec<(u32, u32)>,
    pub(crate) snap_every_step: usize,
}

impl UnitPlan {
    /// The store slots the instance writes when its outputs are read.
    fn writes(&self) -> impl Iterator<Item = usize> + '_ {
        (self.real_off..self.real_off + self.real_vrs.len())
            .chain(self.get_int.slots.iter().copied())
            .chain(self.get_bool.slots.iter().copied())
    }

    /// The store slots read on the instance's turn: its inputs and its columns (a recorded
    /// connected input reads its source's slot).
    fn reads(&self) -> impl Iterator<Item = usize> + '_ {
        self.in_real_src
            .iter()
            .map(|&s| s as usize)
            .chain(self.set_int.slots.iter().copied())
            .chain(self.set_bool.slots.iter().copied())
            .chain(self.snap.iter().map(|&(_, s)| s as usize))
    }
}

/// A column of the row.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Column {
    pub(crate) name: String,
    /// The instance at whose turn the column is taken: the one the variable belongs to,
    /// also when it is a connected input whose value comes from elsewhere.
    pub(crate) owner: usize,
    pub(crate) slot: usize,
    pub(crate) every_step: bool,
}

/// A piece of the Gauss–Seidel order: one instance, or a run of consecutive instances
/// without direct feedthrough of which none reads what another writes (its inputs, its
/// columns), so that setting all their inputs, stepping all and reading all gives the
/// values of one instance after the other.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Stage {
    One(usize),
    Many {
        members: Vec<usize>,
        /// Per instance: is a member (the pool's threads step blocks of all instances).
        mask: Vec<bool>,
        /// The members' (row, slot) column pairs, so that the row can be taken while the
        /// members step: those read at every step, then those only recorded rows need.
        snap: Vec<(u32, u32)>,
        snap_rest: Vec<(u32, u32)>,
    },
}

/// An FMU that declares `canBeInstantiatedOnlyOncePerProcess="true"` and is used by more
/// than one instance: the second instantiation may share, or break, the first one's global
/// state (docs/fmi-notes.md#importing).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct OnlyOncePerProcess {
    /// Index of the FMU.
    pub(crate) fmu: usize,
    /// The instances that use it.
    pub(crate) instances: Vec<String>,
}

/// The layout of a run's values and the order of its calls.
#[derive(Clone, Debug)]
pub(crate) struct Plan {
    /// Slots in the store: every instance's read variables, then the external signals.
    pub(crate) store_len: usize,
    pub(crate) units: Vec<UnitPlan>,
    pub(crate) columns: Vec<Column>,
    /// The Gauss–Seidel order cut into stages.
    pub(crate) stages: Vec<Stage>,
    /// Every instance's (row, slot) column pairs, for Jacobi, which takes the whole row at
    /// once: those read at every step, and those only recorded rows need.
    pub(crate) all_snap: Vec<(u32, u32)>,
    pub(crate) all_snap_rest: Vec<(u32, u32)>,
}

/// A store slot or row index as the stepping keeps it: 4 bytes, so that the index lists read
/// at every step take half the cache lines (BENCHMARKS.md, "Cache lines per agent-step").
/// Saturates; the master refuses a plan whose store or row has `u32::MAX` entries or more
/// (`Master::assemble`), so that no saturated index is ever used.
fn narrow(i: usize) -> u32 {
    u32::try_from(i).unwrap_or(u32::MAX)
}

/// "No entry" in the planner's flat tables.
const NONE: u32 = u32::MAX;

/// The position of every (instance, variable index) in one flat table: each instance's
/// variables after the previous instance's. 32 bits are enough: 2^32 variables could not be
/// described in memory (a parsed variable takes over 100 bytes), and no store slot, being
/// one of them, reaches [`NONE`] either.
struct FlatIndex {
    first: Vec<usize>,
    len: usize,
}

impl FlatIndex {
    fn new(models: &[&ModelDescription], instances: &[(String, usize)]) -> FlatIndex {
        let mut first = Vec::with_capacity(instances.len());
        let mut len = 0;
        for (_, m) in instances {
            first.push(len);
            len += models[*m].variables.len();
        }
        FlatIndex { first, len }
    }

    fn len(&self) -> usize {
        self.len
    }

    fn at(&self, (instance, variable): (usize, usize)) -> usize {
        self.first[instance] + variable
    }
}

/// How often the master reads a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Read {
    Never,
    ForRecordedRows,
    EveryStep,
}

impl Plan {
    /// Plans a run of `instances` (name, index into `models`, the model descriptions of the
    /// FMUs) wired by `wiring`. `columns` are (instance, variable index); `every_step` says
    /// per column whether it is read at every step or only for recorded rows (empty: all at
    /// every step); `external` are (instance, variable index) inputs fed from the last
    /// store slots, in this order.
    pub(crate) fn new(
        models: &[&ModelDescription],
        instances: &[(String, usize)],
        wiring: &Wiring,
        columns: &[(usize, usize)],
        every_step: &[bool],
        names: ColumnNames,
        external: &[(usize, usize)],
    ) -> Result<Plan, OnlyOncePerProcess> {
        check_once_per_process(models, instances)?;
        let n = instances.len();
        let desc = |i: usize| models[instances[i].1];
        let column_every_step = |c: usize| every_step.get(c).copied().unwrap_or(true);

        // Every (instance, variable) has a place in flat tables: the maps they replace held
        // 5.4 MB at 2 000 agents while the run was planned (valgrind massif).
        let flat = FlatIndex::new(models, instances);
        // A connected input is not read from its instance: its value is its source's.
        let mut connected_input: Vec<u32> = vec![NONE; flat.len()];
        for c in &wiring.connections {
            connected_input[flat.at(c.to)] = narrow(flat.at(c.from));
        }
        let source_of = |iv: (usize, usize)| match connected_input[flat.at(iv)] {
            NONE => flat.at(iv),
            from => from as usize,
        };
        let mut wanted: Vec<Vec<Read>> = (0..n)
            .map(|i| vec![Read::Never; desc(i).variables.len()])
            .collect();
        for (c, &(i, vi)) in columns.iter().enumerate() {
            if connected_input[flat.at((i, vi))] == NONE {
                let level = if column_every_step(c) {
                    Read::EveryStep
                } else {
                    Read::ForRecordedRows
                };
                wanted[i][vi] = wanted[i][vi].max(level);
            }
        }
        for c in &wiring.connections {
            wanted[c.from.0][c.from.1] = Read::EveryStep;
        }
        // Every-step variables first, so that a step between recorded rows reads a prefix.
        let fetch: Vec<Vec<usize>> = wanted
            .iter()
            .map(|w| {
                let at = |level: Read| {
                    w.iter()
                        .enumerate()
                        .filter(move |(_, &b)| b == level)
                        .map(|(vi, _)| vi)
                };
                at(Read::EveryStep).chain(at(Read::ForRecordedRows)).collect()
            })
            .collect();

        // Per instance, the Reals contiguous (one fmi2GetReal straight into the store's
        // slice), then the Integers and Booleans in the order they are read; the external
        // signals at the end, where the caller finds them by counting back.
        let mut slot: Vec<u32> = vec![NONE; flat.len()];
        let mut next = 0usize;
        let mut units: Vec<UnitPlan> = Vec::with_capacity(n);
        for (i, f) in fetch.iter().enumerate() {
            let d = desc(i);
            let mut u = UnitPlan {
                name: instances[i].0.clone(),
                feedthrough: wiring.feedthrough[i],
                real_off: next,
                ..UnitPlan::default()
            };
            for &vi in f {
                if d.variables[vi].ty == VarType::Real {
                    u.real_every_step += usize::from(wanted[i][vi] == Read::EveryStep);
                    u.real_vrs.push(d.variables[vi].vr);
                    slot[flat.at((i, vi))] = narrow(next);
                    next += 1;
                }
            }
            for &vi in f {
                let v = &d.variables[vi];
                let g = match v.ty {
                    VarType::Integer | VarType::Enumeration => &mut u.get_int,
                    VarType::Boolean => &mut u.get_bool,
                    _ => continue,
                };
                g.push(v.vr, next);
                slot[flat.at((i, vi))] = narrow(next);
                next += 1;
            }
            units.push(u);
        }
        for &iv in external {
            slot[flat.at(iv)] = narrow(next);
            next += 1;
        }
        let slot_of = |at: usize| match slot[at] {
            NONE => panic!("internal error: a connection's source or an external signal has no slot"),
            s => s as usize,
        };

        // Inputs in ModelVariables order per instance.
        let mut feeds: Vec<((usize, usize), usize)> = wiring
            .connections
            .iter()
            .map(|c| (c.to, slot_of(flat.at(c.from))))
            .chain(external.iter().map(|&e| (e, slot_of(flat.at(e)))))
            .collect();
        feeds.sort_by_key(|((i, vi), _)| (*i, *vi));
        for ((i, vi), src) in feeds {
            let v = &desc(i).variables[vi];
            let u = &mut units[i];
            match v.ty {
                VarType::Real => {
                    u.in_real_vrs.push(v.vr);
                    u.in_real_src.push(narrow(src));
                }
                VarType::Integer | VarType::Enumeration => u.set_int.push(v.vr, src),
                VarType::Boolean => u.set_bool.push(v.vr, src),
                VarType::String => {}
            }
        }

        let columns: Vec<Column> = columns
            .iter()
            .enumerate()
            .map(|(c, &(i, vi))| {
                let v = &desc(i).variables[vi];
                Column {
                    name: match names {
                        ColumnNames::Qualified => format!("{}.{}", instances[i].0, v.name),
                        ColumnNames::Bare => v.name.clone(),
                    },
                    owner: i,
                    slot: slot_of(source_of((i, vi))),
                    every_step: column_every_step(c),
                }
            })
            .collect();

        let mut rest: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n];
        for (r, col) in columns.iter().enumerate() {
            let pair = (narrow(r), narrow(col.slot));
            if col.every_step {
                units[col.owner].snap.push(pair);
            } else {
                rest[col.owner].push(pair);
            }
        }
        for (u, rest) in units.iter_mut().zip(rest) {
            u.snap_every_step = u.snap.len();
            u.snap.extend(rest);
        }

        let stages = stages(&wiring.order, &units);
        let all_snap = units
            .iter()
            .flat_map(|u| u.snap[..u.snap_every_step].iter().copied())
            .collect();
        let all_snap_rest = units
            .iter()
            .flat_map(|u| u.snap[u.snap_every_step..].iter().copied())
            .collect();
        Ok(Plan {
            store_len: next,
            units,
            columns,
            stages,
            all_snap,
            all_snap_rest,
        })
    }
}

fn check_once_per_process(
    models: &[&ModelDescription],
    instances: &[(String, usize)],
) -> Result<(), OnlyOncePerProcess> {
    for (fi, md) in models.iter().enumerate() {
        let once = md
            .co_simulation
            .as_ref()
            .is_some_and(|c| c.can_be_instantiated_only_once_per_process);
        let users: Vec<String> = instances
            .iter()
            .filter(|(_, k)| *k == fi)
            .map(|(n, _)| n.clone())
            .collect();
        if once && users.len() > 1 {
            return Err(OnlyOncePerProcess {
                fmu: fi,
                instances: users,
            });
        }
    }
    Ok(())
}

/// Cuts `order` into stages, from the slots each unit writes and reads.
fn stages(order: &[usize], units: &[UnitPlan]) -> Vec<Stage> {
    let mut out = Vec::new();
    let mut run: Vec<usize> = Vec::new();
    let mut written: HashSet<usize> = HashSet::new();
    let mut read: HashSet<usize> = HashSet::new();
    let flush = |run: &mut Vec<usize>, out: &mut Vec<Stage>| match run.len() {
        0 => {}
        // Emptied whatever its length, or its instance would also join the next run.
        1 => out.push(Stage::One(run.remove(0))),
        _ => {
            let mut mask = vec![false; units.len()];
            let (mut snap, mut snap_rest) = (Vec::new(), Vec::new());
            for &i in run.iter() {
                mask[i] = true;
                let u = &units[i];
                snap.extend_from_slice(&u.snap[..u.snap_every_step]);
                snap_rest.extend_from_slice(&u.snap[u.snap_every_step..]);
            }
            out.push(Stage::Many {
                members: std::mem::take(run),
                mask,
                snap,
                snap_rest,
            });
        }
    };
    for &i in order {
        let u = &units[i];
        if u.feedthrough {
            flush(&mut run, &mut out);
            written.clear();
            read.clear();
            out.push(Stage::One(i));
            continue;
        }
        // Joins the run only if it reads nothing the run writes and writes nothing the run
        // reads: then the order of the members' calls changes no value.
        let conflict = u.reads().any(|s| written.contains(&s)) || u.writes().any(|s| read.contains(&s));
        if conflict {
            flush(&mut run, &mut out);
            written.clear();
            read.clear();
        }
        written.extend(u.writes());
        read.extend(u.reads());
        run.push(i);
    }
    flush(&mut run, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Algorithm, Connection, Grid};
    use crate::tests::var;
    use fmi2_model::{Causality, CoSimulation, Variable};

    fn model(vars: Vec<Variable>) -> ModelDescription {
        // Not a struct literal: the name index is private (the plan does not look names up).
        let mut md = ModelDescription::default();
        md.fmi_version = "2.0".into();
        md.co_simulation = Some(CoSimulation::default());
        md.variables = vars;
        md
    }

    /// An agent: inputs `u` (vr 0), `v` (vr 1), outputs `x` (vr 10), `y` (vr 11), `z` (vr 12).
    fn agent() -> ModelDescription {
        model(vec![
            var("u", 0, VarType::Real, Causality::Input),
            var("v", 1, VarType::Real, Causality::Input),
            var("x", 10, VarType::Real, Causality::Output),
            var("y", 11, VarType::Real, Causality::Output),
            var("z", 12, VarType::Real, Causality::Output),
        ])
    }
    const U: usize = 0;
    const V: usize = 1;
    const X: usize = 2;
    const Y: usize = 3;
    const Z: usize = 4;

    /// (instance, variable index).
    type Var = (usize, usize);

    /// `n` instances in scenario order, Real `connections` (from, to), the instances in
    /// `feedthrough` with direct feedthrough.
    fn wiring(n: usize, connections: &[(Var, Var)], feedthrough: &[usize]) -> Wiring {
        Wiring {
            grid: Grid {
                t0: 0.0,
                h: 0.01,
                n_steps: 100,
                last_step: None,
                record_every: 10,
                stop: 1.0,
            },
            connections: connections
                .iter()
                .map(|&(from, to)| Connection {
                    from,
                    to,
                    ty: VarType::Real,
                })
                .collect(),
            starts: vec![Vec::new(); n],
            record: Vec::new(),
            order: (0..n).collect(),
            feedthrough: (0..n).map(|i| feedthrough.contains(&i)).collect(),
            algorithm: Algorithm::GaussSeidel,
        }
    }

    /// `n` instances `a0`, `a1`, … of the one FMU `md`.
    fn plan(
        md: &ModelDescription,
        n: usize,
        w: &Wiring,
        columns: &[(usize, usize)],
        every_step: &[bool],
    ) -> Plan {
        let instances: Vec<(String, usize)> = (0..n).map(|i| (format!("a{i}"), 0)).collect();
        Plan::new(
            &[md],
            &instances,
            w,
            columns,
            every_step,
            ColumnNames::Qualified,
            &[],
        )
        .unwrap()
    }

    /// The store slot of Real `vr` read from `u`.
    fn real_slot(u: &UnitPlan, vr: u32) -> usize {
        u.real_off + u.real_vrs.iter().position(|&v| v == vr).expect("read")
    }

    fn stage_members(p: &Plan) -> Vec<Vec<usize>> {
        p.stages
            .iter()
            .map(|s| match s {
                Stage::One(i) => vec![*i],
                Stage::Many { members, .. } => members.clone(),
            })
            .collect()
    }

    #[test]
    fn reals_of_an_instance_are_contiguous_with_every_step_ones_first() {
        let md = agent();
        // a0.x feeds a1.u (every step); a0.y is recorded only; a0.z is read at every step.
        let w = wiring(2, &[((0, X), (1, U))], &[]);
        let p = plan(&md, 2, &w, &[(0, Y), (0, Z), (1, X)], &[false, true, true]);
        let a0 = &p.units[0];
        assert_eq!(a0.real_off, 0);
        assert_eq!(
            a0.real_vrs,
            vec![10, 12, 11],
            "every-step x, z, then recorded-only y"
        );
        assert_eq!(a0.real_every_step, 2);
        let a1 = &p.units[1];
        assert_eq!(a1.real_off, 3, "a1's slice follows a0's");
        assert_eq!(a1.real_vrs, vec![10]);
        assert_eq!(p.store_len, 4);
    }

    #[test]
    fn a_variable_neither_recorded_nor_connected_is_not_read() {
        let md = agent();
        let w = wiring(1, &[], &[]);
        let p = plan(&md, 1, &w, &[(0, Z)], &[]);
        assert_eq!(p.units[0].real_vrs, vec![12]);
        assert_eq!(p.store_len, 1);
    }

    #[test]
    fn a_connected_input_reads_its_source_slot() {
        let md = agent();
        // a0.y → a1.v, a1.z → a0.u: a1.z sits after a0's slice.
        let w = wiring(2, &[((0, Y), (1, V)), ((1, Z), (0, U))], &[]);
        let p = plan(&md, 2, &w, &[], &[]);
        assert_eq!(p.units[0].real_vrs, vec![11]);
        assert_eq!(p.units[1].real_vrs, vec![12]);
        assert_eq!(p.units[1].in_real_vrs, vec![1]);
        assert_eq!(p.units[1].in_real_src, vec![0], "a1.v reads a0.y's slot");
        assert_eq!(p.units[0].in_real_vrs, vec![0]);
        assert_eq!(p.units[0].in_real_src, vec![1], "a0.u reads a1.z's slot");
    }

    #[test]
    fn a_recorded_connected_input_shows_its_source_slot_at_its_own_turn() {
        let md = agent();
        let w = wiring(2, &[((0, Y), (1, V))], &[]);
        let p = plan(&md, 2, &w, &[(0, X), (1, V)], &[true, false]);
        let col = &p.columns[1];
        assert_eq!(col.name, "a1.v");
        assert_eq!(col.owner, 1, "taken at a1's turn, after its inputs are set");
        assert_eq!(col.slot, real_slot(&p.units[0], 11), "a0.y's slot");
        assert_ne!(col.slot, real_slot(&p.units[0], 10));
        assert!(p.units[1].real_vrs.is_empty(), "the input itself is never read");
        assert_eq!(p.units[1].snap, vec![(1, narrow(col.slot))]);
        assert_eq!(p.units[1].snap_every_step, 0);
    }

    #[test]
    fn integers_and_booleans_are_grouped_by_call_after_the_reals() {
        let md = model(vec![
            var("mode", 0, VarType::Integer, Causality::Output),
            var("on", 1, VarType::Boolean, Causality::Output),
            var("x", 2, VarType::Real, Causality::Output),
            var("gear", 3, VarType::Enumeration, Causality::Output),
            var("in_mode", 4, VarType::Integer, Causality::Input),
            var("in_on", 5, VarType::Boolean, Causality::Input),
            var("in_gear", 6, VarType::Enumeration, Causality::Input),
        ]);
        let w = Wiring {
            connections: vec![
                Connection {
                    from: (0, 0),
                    to: (1, 4),
                    ty: VarType::Integer,
                },
                Connection {
                    from: (0, 1),
                    to: (1, 5),
                    ty: VarType::Boolean,
                },
                Connection {
                    from: (0, 3),
                    to: (1, 6),
                    ty: VarType::Enumeration,
                },
            ],
            ..wiring(2, &[], &[])
        };
        let p = plan(&md, 2, &w, &[(0, 2)], &[]);
        let a0 = &p.units[0];
        assert_eq!((a0.real_off, a0.real_vrs.clone()), (0, vec![2]));
        assert_eq!(a0.get_int.vrs, vec![0, 3], "Enumeration travels as Integer");
        assert_eq!(a0.get_bool.vrs, vec![1]);
        assert_eq!(a0.get_int.slots, vec![1, 3]);
        assert_eq!(a0.get_bool.slots, vec![2]);
        let a1 = &p.units[1];
        assert!(a1.in_real_vrs.is_empty());
        assert_eq!(
            a1.set_int,
            Group {
                vrs: vec![4, 6],
                slots: vec![1, 3]
            }
        );
        assert_eq!(
            a1.set_bool,
            Group {
                vrs: vec![5],
                slots: vec![2]
            }
        );
        assert_eq!(p.store_len, 4);
    }

    #[test]
    fn external_signals_take_the_last_slots_and_feed_their_inputs() {
        let md = agent();
        let w = wiring(1, &[], &[]);
        let instances = [("m".to_owned(), 0)];
        let p = Plan::new(
            &[&md],
            &instances,
            &w,
            &[(0, X)],
            &[],
            ColumnNames::Bare,
            &[(0, V), (0, U)],
        )
        .unwrap();
        assert_eq!(p.store_len, 3);
        let u = &p.units[0];
        assert_eq!(u.in_real_vrs, vec![0, 1], "in ModelVariables order");
        assert_eq!(
            u.in_real_src,
            vec![2, 1],
            "v is the first external signal, u the second"
        );
        assert_eq!(p.columns[0].name, "x", "bare names");
    }

    #[test]
    fn columns_are_named_instance_dot_variable() {
        let md = agent();
        let w = wiring(2, &[], &[]);
        let p = plan(&md, 2, &w, &[(1, Z), (0, X)], &[]);
        let names: Vec<&str> = p.columns.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["a1.z", "a0.x"]);
    }

    #[test]
    fn every_step_columns_come_first_and_recorded_only_ones_after() {
        let md = agent();
        let w = wiring(2, &[], &[]);
        let p = plan(
            &md,
            2,
            &w,
            &[(0, X), (0, Y), (1, Z), (0, Z)],
            &[false, true, false, true],
        );
        let a0 = &p.units[0];
        assert_eq!(a0.snap_every_step, 2);
        let rows: Vec<u32> = a0.snap.iter().map(|&(r, _)| r).collect();
        assert_eq!(rows, [1, 3, 0]);
        assert_eq!(
            a0.real_every_step, 2,
            "y and z are read at every step, x only for rows"
        );
        let rows = |pairs: &[(u32, u32)]| pairs.iter().map(|&(r, _)| r).collect::<Vec<_>>();
        assert_eq!(rows(&p.all_snap), [1, 3]);
        assert_eq!(rows(&p.all_snap_rest), [0, 2]);
    }

    #[test]
    fn no_every_step_flags_means_every_column_at_every_step() {
        let md = agent();
        let w = wiring(1, &[], &[]);
        let p = plan(&md, 1, &w, &[(0, X), (0, Y)], &[]);
        assert_eq!(p.units[0].snap_every_step, 2);
        assert_eq!(p.units[0].real_every_step, 2);
        assert!(p.all_snap_rest.is_empty());
    }

    #[test]
    fn a_recorded_only_connection_source_is_read_at_every_step() {
        let md = agent();
        let w = wiring(2, &[((0, X), (1, U))], &[]);
        let p = plan(&md, 2, &w, &[(0, Y), (0, X)], &[false, false]);
        let a0 = &p.units[0];
        assert_eq!(a0.real_vrs, vec![10, 11]);
        assert_eq!(a0.real_every_step, 1, "x feeds a1 at every step");
        assert_eq!(a0.snap_every_step, 0, "but the row needs it only when recorded");
    }

    #[test]
    fn a_feedthrough_instance_is_a_stage_of_its_own() {
        let md = agent();
        let mut w = wiring(3, &[], &[2]);
        w.order = vec![2, 0, 1];
        let p = plan(&md, 3, &w, &[], &[]);
        assert_eq!(p.stages[0], Stage::One(2));
        assert_eq!(stage_members(&p), [vec![2], vec![0, 1]]);
    }

    #[test]
    fn a_feedthrough_instance_between_agents_splits_their_run() {
        let md = agent();
        let w = wiring(3, &[], &[1]);
        let p = plan(&md, 3, &w, &[], &[]);
        assert_eq!(p.stages, [Stage::One(0), Stage::One(1), Stage::One(2)]);
    }

    #[test]
    fn independent_agents_form_one_parallel_stage() {
        let md = agent();
        // Each agent reads the network's output, none reads another agent's.
        let w = wiring(4, &[((0, X), (1, U)), ((0, Y), (2, U)), ((0, Z), (3, U))], &[0]);
        let p = plan(&md, 4, &w, &[(1, X), (2, X), (3, Y)], &[true, false, true]);
        assert_eq!(p.stages.len(), 2);
        assert_eq!(p.stages[0], Stage::One(0));
        let Stage::Many {
            members,
            mask,
            snap,
            snap_rest,
        } = &p.stages[1]
        else {
            panic!("expected a parallel stage, got {:?}", p.stages[1]);
        };
        assert_eq!(members, &[1, 2, 3]);
        assert_eq!(mask, &[false, true, true, true]);
        let rows = |pairs: &[(u32, u32)]| pairs.iter().map(|&(r, _)| r).collect::<Vec<_>>();
        assert_eq!(rows(snap), [0, 2]);
        assert_eq!(rows(snap_rest), [1]);
    }

    #[test]
    fn an_agent_reading_an_earlier_members_output_starts_a_new_stage() {
        let md = agent();
        // a2 reads a1's x: a1 must step (and publish) before a2 sets its inputs.
        let w = wiring(4, &[((1, X), (2, U))], &[]);
        let p = plan(&md, 4, &w, &[], &[]);
        assert_eq!(stage_members(&p), [vec![0, 1], vec![2, 3]]);
    }

    #[test]
    fn an_agent_writing_what_an_earlier_member_reads_starts_a_new_stage() {
        let md = agent();
        // a0 reads a1's x: a1's new x must not reach the store before a0 set its inputs.
        let w = wiring(3, &[((1, X), (0, U))], &[]);
        let p = plan(&md, 3, &w, &[], &[]);
        assert_eq!(stage_members(&p), [vec![0], vec![1, 2]]);
    }

    #[test]
    fn each_instance_of_a_chain_is_stepped_in_exactly_one_stage() {
        let md = agent();
        // a0 → a1 → a2: every one reads its predecessor, so no two can share a stage (a
        // flushed run of one used to stay open and have its instance stepped twice).
        let w = wiring(3, &[((0, X), (1, U)), ((1, X), (2, U))], &[]);
        let p = plan(&md, 3, &w, &[], &[]);
        assert_eq!(p.stages, [Stage::One(0), Stage::One(1), Stage::One(2)]);
    }

    #[test]
    fn an_fmu_instantiable_once_per_process_refuses_a_second_instance() {
        let mut once = agent();
        once.co_simulation
            .as_mut()
            .unwrap()
            .can_be_instantiated_only_once_per_process = true;
        let other = agent();
        let w = wiring(3, &[], &[]);
        let instances = [("a".to_owned(), 1), ("b".to_owned(), 0), ("c".to_owned(), 1)];
        let err = Plan::new(
            &[&other, &once],
            &instances,
            &w,
            &[],
            &[],
            ColumnNames::Qualified,
            &[],
        )
        .unwrap_err();
        assert_eq!(
            err,
            OnlyOncePerProcess {
                fmu: 1,
                instances: vec!["a".into(), "c".into()]
            }
        );
    }

    #[test]
    fn an_fmu_instantiable_once_per_process_may_have_one_instance() {
        let mut once = agent();
        once.co_simulation
            .as_mut()
            .unwrap()
            .can_be_instantiated_only_once_per_process = true;
        let other = agent();
        let w = wiring(3, &[], &[]);
        let instances = [("a".to_owned(), 1), ("b".to_owned(), 0), ("c".to_owned(), 0)];
        let p = Plan::new(
            &[&other, &once],
            &instances,
            &w,
            &[],
            &[],
            ColumnNames::Qualified,
            &[],
        );
        assert_eq!(p.map(|p| p.units.len()), Ok(3));
    }
}
