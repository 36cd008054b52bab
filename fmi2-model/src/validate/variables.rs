//! One variable at a time: its type and variability, causality × variability × initial
//! (FMI 2.0 §2.2.7), start values, the independent variable, min and max.

use crate::types::{initial_rule, Causality, Initial, Value, VarType, Variability};

use super::{Cx, Problem};

pub(super) fn check(cx: &Cx<'_>, out: &mut Vec<Problem>) {
    for i in 0..cx.vars.len() {
        if !cx.src[i].readable {
            continue;
        }
        type_variability(cx, i, out);
        if combination(cx, i, out) {
            start(cx, i, out);
        }
        bounds(cx, i, out);
    }
    independent(cx, out);
}

/// "variability = continuous: only a variable of type Real can be continuous"; for other
/// types the attribute is required in effect, since its default is continuous.
fn type_variability(cx: &Cx<'_>, i: usize, out: &mut Vec<Problem>) {
    let v = &cx.vars[i];
    if v.ty == VarType::Real || v.variability != Variability::Continuous {
        return;
    }
    let said = if cx.src[i].variability_given {
        "has variability=\"continuous\"".to_string()
    } else {
        "has no variability attribute, so it is continuous (the default),".to_string()
    };
    let fix = match v.causality {
        Causality::Parameter | Causality::CalculatedParameter => "variability=\"fixed\" or \"tunable\"",
        _ => "variability=\"discrete\" (or constant, fixed, tunable where it fits)",
    };
    out.push(cx.problem(
        v.line,
        "type-variability",
        format!(
            "{} is of type {} and {said} but only Real variables can be continuous; declare {fix}",
            cx.name(i),
            v.ty
        ),
    ));
}

/// causality-variability and initial; true when both hold (the start rules follow from
/// them).
fn combination(cx: &Cx<'_>, i: usize, out: &mut Vec<Problem>) -> bool {
    let v = &cx.vars[i];
    let Some(rule) = initial_rule(v.causality, v.variability) else {
        let allowed: Vec<&str> = Variability::ALL
            .iter()
            .filter(|&&x| initial_rule(v.causality, x).is_some())
            .map(|x| x.xml_name())
            .collect();
        let given = if cx.src[i].variability_given {
            format!("variability=\"{}\"", v.variability)
        } else {
            format!("no variability (so \"{}\", the default)", v.variability)
        };
        out.push(cx.problem(
            v.line,
            "causality-variability",
            format!(
                "{} has causality=\"{}\" with {given}, a combination FMI 2.0 §2.2.7 does not allow: \
                 a {} variable is {}; change the variability or the causality",
                cx.name(i),
                v.causality,
                v.causality,
                allowed.join(" or ")
            ),
        ));
        return false;
    };
    let Some(initial) = v.initial else {
        return true;
    };
    if rule.allowed.contains(&initial) {
        return true;
    }
    let what = format!("causality=\"{}\", variability=\"{}\"", v.causality, v.variability);
    let fix = if rule.allowed.is_empty() {
        format!("a variable with {what} has no initial attribute: remove it")
    } else {
        let names: Vec<&str> = rule.allowed.iter().map(|x| x.xml_name()).collect();
        format!(
            "with {what} initial may only be {} (default {}); change or remove it",
            names.join(" or "),
            rule.default.map_or("none", Initial::xml_name)
        )
    };
    let p = cx.problem(
        v.line,
        "initial",
        format!(
            "{} has initial=\"{initial}\", which FMI 2.0 §2.2.7 does not allow: {fix}",
            cx.name(i)
        ),
    );
    // an input's value is exact anyway: fmpy's table of combinations has input with
    // initial="exact", and it simulates such an FMU
    let harmless = v.causality == Causality::Input && initial == Initial::Exact;
    out.push(if harmless { p.warning() } else { p });
    false
}

/// start-required and start-forbidden (FMI 2.0 §2.2.7, `start` and `initial`): exact and
/// approx need a start value, and so do inputs; calculated and the independent variable
/// have none.
fn start(cx: &Cx<'_>, i: usize, out: &mut Vec<Problem>) {
    let v = &cx.vars[i];
    let src = &cx.src[i];
    let initial = v.initial_or_default();
    let written = if v.initial.is_some() { "" } else { " (the default)" };
    let required =
        matches!(initial, Some(Initial::Exact | Initial::Approx)) || v.causality == Causality::Input;
    let forbidden = initial == Some(Initial::Calculated) || v.causality == Causality::Independent;
    if required && !src.start_given {
        let why = match (v.causality, initial) {
            (Causality::Input, _) => "an input".to_string(),
            (_, Some(i)) => format!("initial=\"{i}\"{written}"),
            (_, None) => unreachable!("required without input or initial"),
        };
        out.push(cx.problem(
            v.line,
            "start-required",
            format!(
                "{} has no start value, which it needs as {why}; add start=\"…\" to its <{}> element",
                cx.name(i),
                v.ty
            ),
        ));
    }
    if forbidden && src.start_given {
        let fix = if v.causality == Causality::Independent {
            "the independent variable has no start value: remove it".to_string()
        } else {
            let alternatives: Vec<String> = initial_rule(v.causality, v.variability)
                .map(|r| r.allowed)
                .unwrap_or_default()
                .iter()
                .filter(|&&x| x != Initial::Calculated)
                .map(|x| format!("initial=\"{x}\""))
                .collect();
            if alternatives.is_empty() {
                "remove the start value".to_string()
            } else {
                format!(
                    "remove the start value, or declare {} if the value is meant to be used",
                    alternatives.join(" or ")
                )
            }
        };
        let why = if v.causality == Causality::Independent {
            "is the independent variable".to_string()
        } else {
            format!("has initial=\"calculated\"{written}")
        };
        out.push(cx.problem(
            v.line,
            "start-forbidden",
            format!("{} {why} but a start value; {fix}", cx.name(i)),
        ));
    }
}

/// min-max and start-range. Bounds a variable inherits from its declared type are judged
/// at the type (by references::simple_types), not at every variable of that type.
fn bounds(cx: &Cx<'_>, i: usize, out: &mut Vec<Problem>) {
    let v = &cx.vars[i];
    let src = &cx.src[i];
    if let (Some(min), Some(max)) = (v.min, v.max) {
        if min > max {
            if src.min_given || src.max_given {
                out.push(cx.problem(
                    v.line,
                    "min-max",
                    format!(
                        "{} has min={min} above max={max}; swap or correct them",
                        cx.name(i)
                    ),
                ));
            }
            return;
        }
    }
    let x = match v.start {
        Some(Value::Real(x)) => x,
        Some(Value::Integer(x)) => f64::from(x),
        _ => return,
    };
    let (low, high) = (v.min.is_some_and(|m| x < m), v.max.is_some_and(|m| x > m));
    if low || high {
        let (side, bound) = if low {
            ("below min", v.min)
        } else {
            ("above max", v.max)
        };
        out.push(cx.problem(
            v.line,
            "start-range",
            format!(
                "{} has start={x}, {side}={}; FMI 2.0 wants min ≤ start ≤ max: correct the start \
                 value or the bound",
                cx.name(i),
                bound.unwrap_or_default()
            ),
        ));
    }
}

/// independent: "the independent variable (usually time)": at most one.
fn independent(cx: &Cx<'_>, out: &mut Vec<Problem>) {
    let mut first: Option<usize> = None;
    for (i, v) in cx.vars.iter().enumerate() {
        if v.causality != Causality::Independent || !cx.src[i].readable {
            continue;
        }
        match first {
            None => first = Some(i),
            Some(j) => out.push(cx.problem(
                v.line,
                "independent",
                format!(
                    "{} is a second independent variable (the first is {:?} at line {}); a model \
                     has at most one: make this one local or output",
                    cx.name(i),
                    cx.vars[j].name,
                    cx.vars[j].line
                ),
            )),
        }
    }
}
