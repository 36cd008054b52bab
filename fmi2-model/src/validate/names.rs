//! Names: unique variable names, the naming convention, unique definition names.

use std::collections::HashMap;

use super::{Cx, Problem};

pub(super) fn check(cx: &Cx<'_>, out: &mut Vec<Problem>) {
    unique_names(cx, out);
    variable_names(cx, out);
    definition_names(cx, out);
}

/// unique-name: "The name of a ScalarVariable must be unique with respect to all other
/// elements of the ModelVariables list" (FMI 2.0 §2.2.7). A missing name is the schema's
/// problem, not a duplicate.
fn unique_names(cx: &Cx<'_>, out: &mut Vec<Problem>) {
    let mut first: HashMap<&str, usize> = HashMap::new();
    for (i, v) in cx.vars.iter().enumerate() {
        if v.name.is_empty() {
            continue;
        }
        if let Some(&j) = first.get(v.name.as_str()) {
            out.push(cx.problem(
                v.line,
                "unique-name",
                format!(
                    "{} is declared again (first at line {}); variable names must be unique: rename one",
                    cx.name(i),
                    cx.vars[j].line
                ),
            ));
        } else {
            first.insert(&v.name, i);
        }
    }
}

/// variable-name: flat names hold no line feed, carriage return or tab; structured names
/// follow the grammar of FMI 2.0 §2.2.9 (as fmpy checks them).
fn variable_names(cx: &Cx<'_>, out: &mut Vec<Problem>) {
    let structured = cx.md.variable_naming_convention.as_deref() == Some("structured");
    for (i, v) in cx.vars.iter().enumerate() {
        if v.name.is_empty() {
            continue;
        }
        let why = if structured {
            (!is_structured_name(&v.name)).then(|| {
                "is not a structured name (FMI 2.0 §2.2.9: identifiers such as a.b[1,2], 'quoted \
                 name' or der(x)); rename it, or declare variableNamingConvention=\"flat\""
                    .to_string()
            })
        } else {
            [
                ('\n', "a line feed"),
                ('\r', "a carriage return"),
                ('\t', "a tab"),
            ]
            .iter()
            .find(|(c, _)| v.name.contains(*c))
            .map(|(_, what)| format!("contains {what}, which a flat name may not; remove it"))
        };
        if let Some(why) = why {
            out.push(cx.problem(v.line, "variable-name", format!("{} {why}", cx.name(i))));
        }
    }
}

/// definition-name: units, the display units of one unit, simple types and log categories
/// have unique names, and "the name of a SimpleType must be different to all names of
/// ScalarVariable" (FMI 2.0 §2.2.3).
fn definition_names(cx: &Cx<'_>, out: &mut Vec<Problem>) {
    // a unit, display unit or type defined twice is an error: which definition a variable
    // refers to is ambiguous (fmpy keeps the last); log categories are only names
    let mut duplicates = |what: &str, names: &mut dyn Iterator<Item = (&str, usize)>| {
        let mut first: HashMap<&str, usize> = HashMap::new();
        for (name, line) in names {
            match first.get(name) {
                Some(&l) => {
                    let p = cx.problem(
                        line,
                        "definition-name",
                        format!("{what} {name:?} is defined again (first at line {l}); give it a name of its own or remove it"),
                    );
                    out.push(if what == "log category" { p.warning() } else { p });
                }
                None => {
                    first.insert(name, line);
                }
            }
        }
    };
    let md = cx.md;
    duplicates("unit", &mut md.units.iter().map(|u| (u.name.as_str(), u.line)));
    for u in &md.units {
        duplicates(
            &format!("display unit of {:?}", u.name),
            &mut u.display_units.iter().map(|d| (d.name.as_str(), u.line)),
        );
    }
    duplicates(
        "type",
        &mut md.type_definitions.iter().map(|t| (t.name.as_str(), t.line)),
    );
    duplicates(
        "log category",
        &mut md.log_categories.iter().map(|c| (c.name.as_str(), c.line)),
    );
    for t in &md.type_definitions {
        if let Some(v) = cx.vars.iter().find(|v| v.name == t.name) {
            // types and variables live in separate name spaces of the file: nothing refers to
            // one by the other's name, and fmpy simulates it
            out.push(
                cx.problem(
                    t.line,
                    "definition-name",
                    format!(
                        "type {:?} has the name of the variable at line {}; FMI 2.0 wants type \
                         names different from variable names: rename the type",
                        t.name, v.line
                    ),
                )
                .warning(),
            );
        }
    }
}

/// Whether `name` follows the structured naming convention of FMI 2.0 §2.2.9:
///
/// ```text
/// name       = identifier | "der(" identifier ["," unsignedInteger] ")"
/// identifier = B-name [arrayIndices] {"." B-name [arrayIndices]}
/// B-name     = nondigit {digit | nondigit} | Q-name
/// Q-name     = "'" (Q-char | escape) {Q-char | escape} "'"
/// arrayIndices = "[" unsignedInteger {"," unsignedInteger} "]"
/// ```
pub fn is_structured_name(name: &str) -> bool {
    struct P<'a> {
        s: &'a [u8],
        at: usize,
    }
    impl P<'_> {
        fn peek(&self) -> Option<u8> {
            self.s.get(self.at).copied()
        }
        fn eat(&mut self, c: u8) -> bool {
            let hit = self.peek() == Some(c);
            self.at += usize::from(hit);
            hit
        }
        fn unsigned(&mut self) -> bool {
            let start = self.at;
            while self.peek().is_some_and(|c| c.is_ascii_digit()) {
                self.at += 1;
            }
            self.at > start
        }
        fn b_name(&mut self) -> bool {
            match self.peek() {
                Some(b'\'') => {
                    self.at += 1;
                    let start = self.at;
                    loop {
                        match self.peek() {
                            None => return false,
                            Some(b'\'') => break,
                            Some(b'\\') => {
                                self.at += 1;
                                if !self.peek().is_some_and(|c| b"'\"?\\abfnrtv".contains(&c)) {
                                    return false;
                                }
                                self.at += 1;
                            }
                            Some(c)
                                if c.is_ascii_alphanumeric()
                                    || b"_!#$%&()*+,-./:;<>=?@[]^{}|~ ".contains(&c) =>
                            {
                                self.at += 1
                            }
                            Some(_) => return false,
                        }
                    }
                    let nonempty = self.at > start;
                    self.at += 1;
                    nonempty
                }
                Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                    while self
                        .peek()
                        .is_some_and(|c| c.is_ascii_alphanumeric() || c == b'_')
                    {
                        self.at += 1;
                    }
                    true
                }
                _ => false,
            }
        }
        fn identifier(&mut self) -> bool {
            loop {
                if !self.b_name() {
                    return false;
                }
                if self.eat(b'[') {
                    loop {
                        if !self.unsigned() {
                            return false;
                        }
                        if !self.eat(b',') {
                            break;
                        }
                    }
                    if !self.eat(b']') {
                        return false;
                    }
                }
                if !self.eat(b'.') {
                    return true;
                }
            }
        }
    }
    let mut p = P {
        s: name.as_bytes(),
        at: 0,
    };
    let ok = if let Some(rest) = name.strip_prefix("der(") {
        p.at = name.len() - rest.len();
        p.identifier() && (!p.eat(b',') || p.unsigned()) && p.eat(b')')
    } else {
        p.identifier()
    };
    ok && p.at == name.len()
}
