//! What names or numbers refer to: value references (aliases), declared types, units and
//! display units, `derivative` attributes.

use std::collections::HashMap;

use crate::types::{Causality, Initial, VarType, Variability, Variable};

use super::{Cx, Problem};

pub(super) fn check(cx: &Cx<'_>, out: &mut Vec<Problem>) {
    value_references(cx, out);
    for i in 0..cx.vars.len() {
        if cx.src[i].readable {
            declared_type(cx, i, out);
            units(cx, i, out);
            derivative(cx, i, out);
        }
    }
    simple_types(cx, out);
}

/// The value-reference space of a base type: Integer and Enumeration share one (both are
/// fmi2Integer).
fn space(ty: VarType) -> u8 {
    match ty {
        VarType::Real => 0,
        VarType::Integer | VarType::Enumeration => 1,
        VarType::Boolean => 2,
        VarType::String => 3,
    }
}

/// Whether the environment may set the variable with fmi2SetXXX (before or after
/// initialization).
fn settable(v: &Variable) -> bool {
    v.variability != Variability::Constant
        && (v.causality == Causality::Input
            || matches!(v.initial_or_default(), Some(Initial::Exact | Initial::Approx)))
}

/// value-reference. "The valueReference must be unique for a particular base data type,
/// with exception of variables that have identical values (alias variables)" (FMI 2.0
/// §2.2.7), and for aliases: variables that can both be set with fmi2SetXXX cannot be
/// aliases; at most one variable of an alias set with variability ≠ constant has a start
/// attribute; a constant is aliased only to constants, with identical start values.
fn value_references(cx: &Cx<'_>, out: &mut Vec<Problem>) {
    let mut sets: HashMap<(u8, u32), Vec<usize>> = HashMap::new();
    for (i, v) in cx.vars.iter().enumerate() {
        if !cx.trusted[i] {
            continue;
        }
        let set = sets.entry((space(v.ty), v.vr)).or_default();
        let conflict = set
            .iter()
            .find_map(|&j| alias_conflict(cx, j, i).map(|why| (j, why)));
        // A variable in conflict is reported and left out of the set: the variables after it
        // are judged against the aliases that hold together, and its one mistake gives one
        // problem.
        if let Some((j, why)) = conflict {
            let (a, b) = (&cx.vars[j], v);
            out.push(cx.problem(
                b.line,
                "value-reference",
                format!(
                    "{} has valueReference {} like {:?} (line {}), which makes the two aliases of \
                     one {} value, but {why}; give it a value reference of its own",
                    cx.name(i),
                    b.vr,
                    a.name,
                    a.line,
                    if b.ty.is_integer_like() {
                        "Integer"
                    } else {
                        b.ty.xml_name()
                    }
                ),
            ));
        } else {
            set.push(i);
        }
    }
}

/// Why variables `a` and `b` (same base type, same value reference) cannot be aliases.
fn alias_conflict(cx: &Cx<'_>, a: usize, b: usize) -> Option<&'static str> {
    let (va, vb) = (&cx.vars[a], &cx.vars[b]);
    let constant = |v: &Variable| v.variability == Variability::Constant;
    let has_start = |i: usize| cx.src[i].start_given;
    if constant(va) != constant(vb) {
        return Some("a constant can only be an alias of constants");
    }
    if constant(va) {
        return (va.start != vb.start).then_some("aliased constants must have the same start value");
    }
    if settable(va) && settable(vb) {
        return Some("two variables that can both be set with fmi2SetXXX cannot be aliases");
    }
    if has_start(a) && has_start(b) {
        return Some("at most one variable of an alias set may have a start value");
    }
    None
}

/// declared-type: the type exists and has the variable's base type.
fn declared_type(cx: &Cx<'_>, i: usize, out: &mut Vec<Problem>) {
    let v = &cx.vars[i];
    let Some(name) = &v.declared_type else {
        return;
    };
    let ty = cx.md.type_definitions.iter().find(|t| &t.name == name);
    let message = match ty {
        None => format!(
            "{} has declaredType={name:?}, but <TypeDefinitions> has no SimpleType of that name; \
             define it or remove the attribute",
            cx.name(i)
        ),
        Some(t) if t.ty != v.ty => format!(
            "{} is of type {} but its declaredType {name:?} (line {}) is a {} type; declare a type \
             of the variable's base type",
            cx.name(i),
            v.ty,
            t.line,
            t.ty
        ),
        Some(_) => return,
    };
    let p = cx.problem(v.line, "declared-type", message);
    // a type of another base type gives the variable nothing (attributes are inherited from
    // a type of the same base type only), and fmpy simulates it; an undefined one it refuses
    out.push(if ty.is_some() { p.warning() } else { p });
}

/// Where a unit name is used, whether it is defined: `None` when it is, else the problem's
/// message (beginning with `who`).
fn undefined_unit(cx: &Cx<'_>, who: &str, unit: &str) -> Option<String> {
    (!cx.md.units.iter().any(|u| u.name == unit)).then(|| {
        format!(
            "{who} has unit={unit:?}, which <UnitDefinitions> does not define; add <Unit name={unit:?}> \
             there (with its BaseUnit) or correct the name"
        )
    })
}

/// Whether `display` is a display unit of `unit`: `None` when it is, else the message.
fn undefined_display_unit(cx: &Cx<'_>, who: &str, unit: Option<&str>, display: &str) -> Option<String> {
    let Some(unit) = unit else {
        return Some(format!(
            "{who} has displayUnit={display:?} but no unit; a display unit converts from a unit: \
             add the unit or remove displayUnit"
        ));
    };
    let u = cx.md.units.iter().find(|u| u.name == unit)?; // an undefined unit is its own problem
    (!u.display_units.iter().any(|d| d.name == display)).then(|| {
        format!(
            "{who} has displayUnit={display:?}, which is not a <DisplayUnit> of unit {unit:?} \
             (line {}); add it there or correct the name",
            u.line
        )
    })
}

/// unit and display-unit of a variable: its own unit must be defined (an inherited one is
/// judged at its type), and its display unit must belong to its unit.
fn units(cx: &Cx<'_>, i: usize, out: &mut Vec<Problem>) {
    let v = &cx.vars[i];
    let src = &cx.src[i];
    let who = cx.name(i);
    if src.unit_given {
        if let Some(m) = v.unit.as_deref().and_then(|u| undefined_unit(cx, &who, u)) {
            out.push(cx.problem(v.line, "unit", m));
            return;
        }
    }
    if let Some(d) = &src.display_unit {
        if let Some(m) = undefined_display_unit(cx, &who, v.unit.as_deref(), d) {
            out.push(cx.problem(v.line, "display-unit", m));
        }
    }
}

/// derivative: `derivative="k"` names variable k (1-based), a continuous Real that is not
/// the variable itself: the state whose derivative this variable is.
fn derivative(cx: &Cx<'_>, i: usize, out: &mut Vec<Problem>) {
    let v = &cx.vars[i];
    let Some(k) = cx.src[i].derivative else {
        return;
    };
    let why = match cx.position(k) {
        None => format!(
            "is not a position in ModelVariables (1..={}; indices are 1-based positions, not \
             value references)",
            cx.vars.len()
        ),
        Some(j) if j == i => "is the variable itself".to_string(),
        Some(j) if cx.vars[j].ty != VarType::Real || cx.vars[j].variability != Variability::Continuous => {
            format!(
                "names {:?}, a {} {} variable; a state is a continuous Real",
                cx.vars[j].name, cx.vars[j].variability, cx.vars[j].ty
            )
        }
        Some(_) => return,
    };
    let p = cx.problem(
        v.line,
        "derivative",
        format!(
            "{} has derivative=\"{k}\", which {why}; point it at the state this variable is the \
             derivative of",
            cx.name(i)
        ),
    );
    // a co-simulation run never reads the attribute: only one that points nowhere (which
    // fmpy refuses) is an error
    out.push(if cx.position(k).is_some() { p.warning() } else { p });
}

/// A SimpleType's own unit, display unit and bounds.
fn simple_types(cx: &Cx<'_>, out: &mut Vec<Problem>) {
    for t in &cx.md.type_definitions {
        let who = format!("type {:?}", t.name);
        if let Some(u) = t.unit.as_deref() {
            if let Some(m) = undefined_unit(cx, &who, u) {
                out.push(cx.problem(t.line, "unit", m));
                continue;
            }
        }
        if let Some(d) = t.display_unit.as_deref() {
            if let Some(m) = undefined_display_unit(cx, &who, t.unit.as_deref(), d) {
                out.push(cx.problem(t.line, "display-unit", m));
            }
        }
        if let (Some(min), Some(max)) = (t.min, t.max) {
            if min > max {
                out.push(cx.problem(
                    t.line,
                    "min-max",
                    format!("{who} has min={min} above max={max}; swap or correct them"),
                ));
            }
        }
    }
}
