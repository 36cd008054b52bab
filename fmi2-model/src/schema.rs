//! The FMI 2.0 schema (fmi2ModelDescription.xsd and the files it includes) as data, and the
//! check of a document against it: which elements may appear where, in which order and how
//! often, which attributes each has, which of them are required and what their values must
//! look like.
//!
//! A table instead of an XSD engine: the schema is small and fixed, and a table gives
//! messages that name the FMI element and say how to fix it, with the line of the element
//! or attribute at fault.

use std::collections::HashSet;

use crate::types::{Causality, Initial, Variability};
use crate::validate::Problem;
use crate::xml::View;
use crate::xs;

/// What an attribute value must be.
#[derive(Clone, Copy)]
enum Ty {
    /// xs:string, xs:normalizedString: anything.
    Text,
    Double,
    Int,
    UnsignedInt,
    Boolean,
    DateTime,
    /// One of the names.
    OneOf(&'static [&'static str]),
    /// A white-space separated list of xs:unsignedInt.
    UnsignedInts,
    /// A white-space separated list of the names.
    ListOf(&'static [&'static str]),
    /// Exactly this text.
    Fixed(&'static str),
}

impl Ty {
    /// Why `value` is not of this type, as the end of "`attr="value"` …".
    fn mismatch(self, value: &str) -> Option<String> {
        let ok = match self {
            Ty::Text => true,
            Ty::Double => xs::parse_xs_double(value).is_some(),
            Ty::Int => xs::parse_xs_int(value).is_some(),
            Ty::UnsignedInt => xs::parse_xs_unsigned_int(value).is_some(),
            Ty::Boolean => xs::parse_xs_boolean(value).is_some(),
            Ty::DateTime => xs::is_xs_date_time(value),
            Ty::OneOf(names) => names.contains(&value),
            Ty::UnsignedInts => value
                .split_whitespace()
                .all(|v| xs::parse_xs_unsigned_int(v).is_some()),
            Ty::ListOf(names) => value.split_whitespace().all(|v| names.contains(&v)),
            Ty::Fixed(text) => value == text,
        };
        if ok {
            return None;
        }
        Some(match self {
            Ty::Text => unreachable!("text is always valid"),
            Ty::Double => "is not a number (xs:double: for example 0.5, -1e-3, INF, -INF or NaN)".into(),
            Ty::Int => "is not a 32-bit integer (xs:int)".into(),
            Ty::UnsignedInt => "is not an unsigned 32-bit integer (xs:unsignedInt)".into(),
            Ty::Boolean => "is not a boolean: write true or false".into(),
            Ty::DateTime => "is not an xs:dateTime: write it like 2024-01-31T12:00:00Z \
                             (date, T, time, optional time zone), or leave the attribute out"
                .into(),
            Ty::OneOf(names) => format!("is not one of {} (names are case-sensitive)", names.join(", ")),
            Ty::UnsignedInts => {
                "is not a list of 1-based variable indices (unsigned integers separated by spaces)".into()
            }
            Ty::ListOf(names) => format!("has an entry that is not one of {}", names.join(", ")),
            Ty::Fixed(text) => {
                format!("is not allowed: this is an FMI 2.0 model description, which must say {text:?}")
            }
        })
    }
}

#[derive(Clone, Copy)]
struct Attr {
    name: &'static str,
    ty: Ty,
    required: bool,
}

const fn opt(name: &'static str, ty: Ty) -> Attr {
    Attr {
        name,
        ty,
        required: false,
    }
}

const fn req(name: &'static str, ty: Ty) -> Attr {
    Attr {
        name,
        ty,
        required: true,
    }
}

/// One position of a content model: one of `choice`, between `min` and `max` times.
struct Slot {
    choice: &'static [&'static Spec],
    min: usize,
    max: usize,
    /// Each element of the choice at most once (ModelExchange and CoSimulation).
    once_each: bool,
}

/// Slot shorthands: exactly one, at most one, one or more, any number of `$spec`.
macro_rules! one {
    ($spec:expr) => {
        Slot {
            choice: &[&$spec],
            min: 1,
            max: 1,
            once_each: false,
        }
    };
}
macro_rules! optional {
    ($spec:expr) => {
        Slot {
            choice: &[&$spec],
            min: 0,
            max: 1,
            once_each: false,
        }
    };
}
macro_rules! many {
    ($spec:expr) => {
        Slot {
            choice: &[&$spec],
            min: 1,
            max: usize::MAX,
            once_each: false,
        }
    };
}
macro_rules! any_number {
    ($spec:expr) => {
        Slot {
            choice: &[&$spec],
            min: 0,
            max: usize::MAX,
            once_each: false,
        }
    };
}

enum Content {
    /// No child elements.
    Empty,
    /// Child elements in this order.
    Sequence(&'static [Slot]),
    /// Anything (the inside of a vendor's `<Tool>` annotation).
    Any,
}

/// One element of the schema.
struct Spec {
    name: &'static str,
    attrs: &'static [Attr],
    content: Content,
}

const REAL_ATTRIBUTES: [Attr; 8] = [
    opt("quantity", Ty::Text),
    opt("unit", Ty::Text),
    opt("displayUnit", Ty::Text),
    opt("relativeQuantity", Ty::Boolean),
    opt("min", Ty::Double),
    opt("max", Ty::Double),
    opt("nominal", Ty::Double),
    opt("unbounded", Ty::Boolean),
];

const DEPENDENCY_KINDS: &[&str] = &["dependent", "constant", "fixed", "tunable", "discrete"];

static TOOL: Spec = Spec {
    name: "Tool",
    attrs: &[req("name", Ty::Text)],
    content: Content::Any,
};
static ANNOTATIONS: Spec = Spec {
    name: "Annotations",
    attrs: &[],
    content: Content::Sequence(&[many!(TOOL)]),
};
static VENDOR_ANNOTATIONS: Spec = Spec {
    name: "VendorAnnotations",
    attrs: &[],
    content: Content::Sequence(&[many!(TOOL)]),
};

static FILE: Spec = Spec {
    name: "File",
    attrs: &[req("name", Ty::Text)],
    content: Content::Empty,
};
static SOURCE_FILES: Spec = Spec {
    name: "SourceFiles",
    attrs: &[],
    content: Content::Sequence(&[many!(FILE)]),
};

static MODEL_EXCHANGE: Spec = Spec {
    name: "ModelExchange",
    attrs: &[
        req("modelIdentifier", Ty::Text),
        opt("needsExecutionTool", Ty::Boolean),
        opt("completedIntegratorStepNotNeeded", Ty::Boolean),
        opt("canBeInstantiatedOnlyOncePerProcess", Ty::Boolean),
        opt("canNotUseMemoryManagementFunctions", Ty::Boolean),
        opt("canGetAndSetFMUstate", Ty::Boolean),
        opt("canSerializeFMUstate", Ty::Boolean),
        opt("providesDirectionalDerivative", Ty::Boolean),
    ],
    content: Content::Sequence(&[optional!(SOURCE_FILES)]),
};
static CO_SIMULATION: Spec = Spec {
    name: "CoSimulation",
    attrs: &[
        req("modelIdentifier", Ty::Text),
        opt("needsExecutionTool", Ty::Boolean),
        opt("canHandleVariableCommunicationStepSize", Ty::Boolean),
        opt("canInterpolateInputs", Ty::Boolean),
        opt("maxOutputDerivativeOrder", Ty::UnsignedInt),
        opt("canRunAsynchronuously", Ty::Boolean),
        opt("canBeInstantiatedOnlyOncePerProcess", Ty::Boolean),
        opt("canNotUseMemoryManagementFunctions", Ty::Boolean),
        opt("canGetAndSetFMUstate", Ty::Boolean),
        opt("canSerializeFMUstate", Ty::Boolean),
        opt("providesDirectionalDerivative", Ty::Boolean),
    ],
    content: Content::Sequence(&[optional!(SOURCE_FILES)]),
};

static BASE_UNIT: Spec = Spec {
    name: "BaseUnit",
    attrs: &[
        opt("kg", Ty::Int),
        opt("m", Ty::Int),
        opt("s", Ty::Int),
        opt("A", Ty::Int),
        opt("K", Ty::Int),
        opt("mol", Ty::Int),
        opt("cd", Ty::Int),
        opt("rad", Ty::Int),
        opt("factor", Ty::Double),
        opt("offset", Ty::Double),
    ],
    content: Content::Empty,
};
static DISPLAY_UNIT: Spec = Spec {
    name: "DisplayUnit",
    attrs: &[
        req("name", Ty::Text),
        opt("factor", Ty::Double),
        opt("offset", Ty::Double),
    ],
    content: Content::Empty,
};
static UNIT: Spec = Spec {
    name: "Unit",
    attrs: &[req("name", Ty::Text)],
    content: Content::Sequence(&[optional!(BASE_UNIT), any_number!(DISPLAY_UNIT)]),
};
static UNIT_DEFINITIONS: Spec = Spec {
    name: "UnitDefinitions",
    attrs: &[],
    content: Content::Sequence(&[many!(UNIT)]),
};

static TYPE_REAL: Spec = Spec {
    name: "Real",
    attrs: &REAL_ATTRIBUTES,
    content: Content::Empty,
};
static TYPE_INTEGER: Spec = Spec {
    name: "Integer",
    attrs: &[
        opt("quantity", Ty::Text),
        opt("min", Ty::Int),
        opt("max", Ty::Int),
    ],
    content: Content::Empty,
};
static TYPE_BOOLEAN: Spec = Spec {
    name: "Boolean",
    attrs: &[],
    content: Content::Empty,
};
static TYPE_STRING: Spec = Spec {
    name: "String",
    attrs: &[],
    content: Content::Empty,
};
static ITEM: Spec = Spec {
    name: "Item",
    attrs: &[
        req("name", Ty::Text),
        req("value", Ty::Int),
        opt("description", Ty::Text),
    ],
    content: Content::Empty,
};
static TYPE_ENUMERATION: Spec = Spec {
    name: "Enumeration",
    attrs: &[opt("quantity", Ty::Text)],
    content: Content::Sequence(&[many!(ITEM)]),
};
static SIMPLE_TYPE: Spec = Spec {
    name: "SimpleType",
    attrs: &[req("name", Ty::Text), opt("description", Ty::Text)],
    content: Content::Sequence(&[Slot {
        choice: &[
            &TYPE_REAL,
            &TYPE_INTEGER,
            &TYPE_BOOLEAN,
            &TYPE_STRING,
            &TYPE_ENUMERATION,
        ],
        min: 1,
        max: 1,
        once_each: false,
    }]),
};
static TYPE_DEFINITIONS: Spec = Spec {
    name: "TypeDefinitions",
    attrs: &[],
    content: Content::Sequence(&[many!(SIMPLE_TYPE)]),
};

static CATEGORY: Spec = Spec {
    name: "Category",
    attrs: &[req("name", Ty::Text), opt("description", Ty::Text)],
    content: Content::Empty,
};
static LOG_CATEGORIES: Spec = Spec {
    name: "LogCategories",
    attrs: &[],
    content: Content::Sequence(&[many!(CATEGORY)]),
};

static DEFAULT_EXPERIMENT: Spec = Spec {
    name: "DefaultExperiment",
    attrs: &[
        opt("startTime", Ty::Double),
        opt("stopTime", Ty::Double),
        opt("tolerance", Ty::Double),
        opt("stepSize", Ty::Double),
    ],
    content: Content::Empty,
};

static VAR_REAL: Spec = Spec {
    name: "Real",
    attrs: &[
        opt("declaredType", Ty::Text),
        REAL_ATTRIBUTES[0],
        REAL_ATTRIBUTES[1],
        REAL_ATTRIBUTES[2],
        REAL_ATTRIBUTES[3],
        REAL_ATTRIBUTES[4],
        REAL_ATTRIBUTES[5],
        REAL_ATTRIBUTES[6],
        REAL_ATTRIBUTES[7],
        opt("start", Ty::Double),
        opt("derivative", Ty::UnsignedInt),
        opt("reinit", Ty::Boolean),
    ],
    content: Content::Empty,
};
static VAR_INTEGER: Spec = Spec {
    name: "Integer",
    attrs: &[
        opt("declaredType", Ty::Text),
        opt("quantity", Ty::Text),
        opt("min", Ty::Int),
        opt("max", Ty::Int),
        opt("start", Ty::Int),
    ],
    content: Content::Empty,
};
static VAR_BOOLEAN: Spec = Spec {
    name: "Boolean",
    attrs: &[opt("declaredType", Ty::Text), opt("start", Ty::Boolean)],
    content: Content::Empty,
};
static VAR_STRING: Spec = Spec {
    name: "String",
    attrs: &[opt("declaredType", Ty::Text), opt("start", Ty::Text)],
    content: Content::Empty,
};
static VAR_ENUMERATION: Spec = Spec {
    name: "Enumeration",
    attrs: &[
        req("declaredType", Ty::Text),
        opt("quantity", Ty::Text),
        opt("min", Ty::Int),
        opt("max", Ty::Int),
        opt("start", Ty::Int),
    ],
    content: Content::Empty,
};
static SCALAR_VARIABLE: Spec = Spec {
    name: "ScalarVariable",
    attrs: &[
        req("name", Ty::Text),
        req("valueReference", Ty::UnsignedInt),
        opt("description", Ty::Text),
        opt("causality", Ty::OneOf(Causality::XML_NAMES)),
        opt("variability", Ty::OneOf(Variability::XML_NAMES)),
        opt("initial", Ty::OneOf(Initial::XML_NAMES)),
        opt("canHandleMultipleSetPerTimeInstant", Ty::Boolean),
    ],
    content: Content::Sequence(&[
        Slot {
            choice: &[
                &VAR_REAL,
                &VAR_INTEGER,
                &VAR_BOOLEAN,
                &VAR_STRING,
                &VAR_ENUMERATION,
            ],
            min: 1,
            max: 1,
            once_each: false,
        },
        optional!(ANNOTATIONS),
    ]),
};
static MODEL_VARIABLES: Spec = Spec {
    name: "ModelVariables",
    attrs: &[],
    content: Content::Sequence(&[many!(SCALAR_VARIABLE)]),
};

static UNKNOWN: Spec = Spec {
    name: "Unknown",
    attrs: &[
        req("index", Ty::UnsignedInt),
        opt("dependencies", Ty::UnsignedInts),
        opt("dependenciesKind", Ty::ListOf(DEPENDENCY_KINDS)),
    ],
    content: Content::Empty,
};
static OUTPUTS: Spec = Spec {
    name: "Outputs",
    attrs: &[],
    content: Content::Sequence(&[many!(UNKNOWN)]),
};
static DERIVATIVES: Spec = Spec {
    name: "Derivatives",
    attrs: &[],
    content: Content::Sequence(&[many!(UNKNOWN)]),
};
static INITIAL_UNKNOWNS: Spec = Spec {
    name: "InitialUnknowns",
    attrs: &[],
    content: Content::Sequence(&[many!(UNKNOWN)]),
};
static MODEL_STRUCTURE: Spec = Spec {
    name: "ModelStructure",
    attrs: &[],
    content: Content::Sequence(&[
        optional!(OUTPUTS),
        optional!(DERIVATIVES),
        optional!(INITIAL_UNKNOWNS),
    ]),
};

static FMI_MODEL_DESCRIPTION: Spec = Spec {
    name: "fmiModelDescription",
    attrs: &[
        req("fmiVersion", Ty::Fixed("2.0")),
        req("modelName", Ty::Text),
        req("guid", Ty::Text),
        opt("description", Ty::Text),
        opt("author", Ty::Text),
        opt("version", Ty::Text),
        opt("copyright", Ty::Text),
        opt("license", Ty::Text),
        opt("generationTool", Ty::Text),
        opt("generationDateAndTime", Ty::DateTime),
        opt("variableNamingConvention", Ty::OneOf(&["flat", "structured"])),
        opt("numberOfEventIndicators", Ty::UnsignedInt),
    ],
    content: Content::Sequence(&[
        // The schema lets the two come in either order; FMI 2.0 wants at least one of them
        // (an FMU is for model exchange, for co-simulation, or both) and each once.
        Slot {
            choice: &[&MODEL_EXCHANGE, &CO_SIMULATION],
            min: 1,
            max: 2,
            once_each: true,
        },
        optional!(UNIT_DEFINITIONS),
        optional!(TYPE_DEFINITIONS),
        optional!(LOG_CATEGORIES),
        optional!(DEFAULT_EXPERIMENT),
        optional!(VENDOR_ANNOTATIONS),
        one!(MODEL_VARIABLES),
        one!(MODEL_STRUCTURE),
    ]),
};

/// The name of the root element.
pub(crate) const ROOT: &str = "fmiModelDescription";

/// Every way the document of root element `root` departs from the FMI 2.0 schema, in document order.
pub(crate) fn check(root: View<'_>) -> Vec<Problem> {
    let mut out = Vec::new();
    check_element(root, root, &FMI_MODEL_DESCRIPTION, None, &mut out);
    out.sort_by_key(|p| p.line);
    out
}

/// How an element is named in messages: with its `name` attribute when it has one.
fn label(e: View<'_>) -> String {
    match e.attr("name") {
        Some(n) => format!("<{} name={n:?}>", e.qname()),
        None => format!("<{}>", e.qname()),
    }
}

/// An element in context: an element without a name of its own is named with its parent
/// (`<Real> in <ScalarVariable name="u">`).
fn label_in(e: View<'_>, parent: Option<&str>) -> String {
    match (e.attr("name"), parent) {
        (None, Some(p)) => format!("<{}> in {p}", e.qname()),
        _ => label(e),
    }
}

/// The XML Schema instance attributes (`xsi:…`) may appear on any element without the
/// schema declaring them (namespace declarations are not attributes to the reader).
fn is_xml_infrastructure(attr: &str) -> bool {
    attr.starts_with("xsi:")
}

fn check_element(root: View<'_>, e: View<'_>, spec: &Spec, parent: Option<&str>, out: &mut Vec<Problem>) {
    let problem = |line: usize, rule: &'static str, message: String| Problem {
        line: Some(line),
        rule,
        message,
        // what the schema refuses, fmpy refuses to simulate (it validates against the XSD)
        severity: crate::validate::Severity::Error,
    };
    let here = label_in(e, parent);
    for a in e.attrs() {
        if is_xml_infrastructure(a.qname) {
            continue;
        }
        match spec.attrs.iter().find(|s| s.name == a.qname) {
            None => {
                let allowed: Vec<&str> = spec.attrs.iter().map(|s| s.name).collect();
                let allowed = if allowed.is_empty() {
                    "it has no attributes".to_string()
                } else {
                    format!("its attributes are {}", allowed.join(", "))
                };
                out.push(problem(
                    a.line,
                    "unknown-attribute",
                    format!(
                        "{here} has an attribute {:?} that FMI 2.0 does not define ({allowed}); remove it \
                         or check its spelling",
                        a.qname
                    ),
                ));
            }
            Some(s) => {
                if let Some(why) = s.ty.mismatch(a.value) {
                    out.push(problem(
                        a.line,
                        "attribute-value",
                        format!("{here}: {}={:?} {why}", a.qname, a.value),
                    ));
                }
            }
        }
    }
    for s in spec.attrs.iter().filter(|s| s.required) {
        if e.attr(s.name).is_none() {
            out.push(problem(
                e.line(),
                "missing-attribute",
                format!(
                    "{here} has no {} attribute, which FMI 2.0 requires; add it",
                    s.name
                ),
            ));
        }
    }
    let slots = match &spec.content {
        Content::Any => return,
        Content::Empty => &[][..],
        Content::Sequence(slots) => slots,
    };
    if let Some(t) = e.text().1 {
        out.push(problem(
            t,
            "unexpected-text",
            format!("{here} holds text, but FMI 2.0 puts values in attributes only; remove the text"),
        ));
    }
    // the children of the root need no "in <fmiModelDescription>"
    let context = (!e.same_as(root)).then(|| label(e));
    check_children(root, e, &here, context.as_deref(), slots, out);
}

/// The children of `e` (named `here` in messages, `context` in those of its children)
/// against its content model `slots`.
fn check_children(
    root: View<'_>,
    e: View<'_>,
    here: &str,
    context: Option<&str>,
    slots: &[Slot],
    out: &mut Vec<Problem>,
) {
    let problem = |line: usize, rule: &'static str, message: String| Problem {
        line: Some(line),
        rule,
        message,
        // what the schema refuses, fmpy refuses to simulate (it validates against the XSD)
        severity: crate::validate::Severity::Error,
    };
    let order = || {
        slots
            .iter()
            .map(|s| s.choice.iter().map(|c| c.name).collect::<Vec<_>>().join("/"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // Slot of each child, None for an element that has no place here at all.
    let placed: Vec<Option<usize>> = e
        .children()
        .map(|c| {
            slots
                .iter()
                .position(|s| s.choice.iter().any(|sp| sp.name == c.qname()))
        })
        .collect();
    // The children in order are the longest run that never goes back in the sequence; the
    // others are the ones out of place (one moved element is one problem, not one per
    // element it jumped over).
    let in_order = longest_non_decreasing(&placed);
    let mut counts = vec![0usize; slots.len()];
    let mut seen: Vec<HashSet<&str>> = vec![HashSet::new(); slots.len()];
    for (k, c) in e.children().enumerate() {
        let Some(slot) = placed[k] else {
            let allowed = if slots.is_empty() {
                format!("{here} has no child elements")
            } else {
                format!("inside {here} FMI 2.0 allows, in this order: {}", order())
            };
            out.push(problem(
                c.line(),
                "unknown-element",
                format!(
                    "<{}> is not an element FMI 2.0 allows here ({allowed}); remove it",
                    c.qname()
                ),
            ));
            continue;
        };
        if !in_order[k] {
            out.push(problem(
                c.line(),
                "element-order",
                format!(
                    "<{}> is out of order inside {here}: FMI 2.0 wants the order {}; move it",
                    c.qname(),
                    order()
                ),
            ));
        }
        counts[slot] += 1;
        let s = &slots[slot];
        let repeated = s.once_each && !seen[slot].insert(c.qname());
        if counts[slot] > s.max || repeated {
            // only single slots and the once-each slot have a limit
            let limit = if s.once_each || s.choice.len() == 1 {
                format!("one <{}>", c.qname())
            } else {
                let names: Vec<String> = s.choice.iter().map(|c| format!("<{}>", c.name)).collect();
                format!("one of {}", names.join(", "))
            };
            out.push(problem(
                c.line(),
                "element-count",
                format!(
                    "{} is one more than {here} may have (it has at most {limit}); remove it",
                    label(c)
                ),
            ));
        }
        let spec = s
            .choice
            .iter()
            .find(|sp| sp.name == c.qname())
            .expect("placed in the slot that lists it");
        check_element(root, c, spec, context, out);
    }
    for (slot, s) in slots.iter().enumerate() {
        if counts[slot] < s.min {
            let names: Vec<String> = s.choice.iter().map(|c| format!("<{}>", c.name)).collect();
            let message = if names.len() == 1 {
                format!("{here} has no {}, which FMI 2.0 requires; add it", names[0])
            } else {
                format!(
                    "{here} has none of {}; FMI 2.0 requires one: add it",
                    names.join(", ")
                )
            };
            out.push(problem(e.line(), "missing-element", message));
        }
    }
}

/// Marks the elements of a longest subsequence of the `Some` entries that never decreases
/// (`None` entries are never marked).
fn longest_non_decreasing(xs: &[Option<usize>]) -> Vec<bool> {
    // Patience sorting: tails[l] is the position of the smallest possible last value of a
    // non-decreasing run of length l + 1; prev links each position to its predecessor.
    let mut tails: Vec<usize> = Vec::new();
    let mut prev: Vec<Option<usize>> = vec![None; xs.len()];
    for (i, x) in xs.iter().enumerate() {
        let Some(x) = *x else { continue };
        let l = tails.partition_point(|&t| xs[t].is_some_and(|v| v <= x));
        prev[i] = l.checked_sub(1).map(|p| tails[p]);
        if l == tails.len() {
            tails.push(i);
        } else {
            tails[l] = i;
        }
    }
    let mut marked = vec![false; xs.len()];
    let mut at = tails.last().copied();
    while let Some(i) = at {
        marked[i] = true;
        at = prev[i];
    }
    marked
}
