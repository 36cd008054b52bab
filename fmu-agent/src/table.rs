//! Variable tables as data: [`variables!`](crate::variables) turns a list of rows into a
//! struct of value references and the function that declares its variables, in row order.
//! Each row names the field it fills, so a table cannot bind a value reference to the wrong
//! field, and the declaration order (the value references of modelDescription.xml) is the
//! order the rows are written in.

use std::fmt::Display;
use std::ops::{RangeFull, RangeInclusive};

pub use fmi2_slave::Vr;
use fmi2_slave::{Causality, Dependencies, Initial, Start, VarTable, VarType, Variability, Variable};

/// A unit of modelDescription.xml (one of `fmi2_slave::variables::UNITS`), or none.
pub type Unit = Option<&'static str>;

/// Declares a struct of value references and its `declare` function from a table of rows.
///
/// A row is `field: kind(arguments)`, `kind` one of the methods of [`Decl`]; the struct's
/// parenthesised arguments are in scope in the rows. `Gains::declare(&mut decl, args)`
/// declares the rows top to bottom; `{key}` in names and descriptions is filled from `decl`.
///
/// ```
/// use fmi2_slave::VarTable;
/// use fmu_agent::table::Decl;
///
/// fmu_agent::variables! {
///     /// The gains of one dimension.
///     pub struct Gains(k_s: f64) {
///         k_s: parameter("k_s_{dim}", k_s, Some("1/s"), 0.0..=f64::INFINITY, "Sliding-mode gain in {dim}"),
///         v: output("v_{dim}", Some("m/s2"), "Virtual control in {dim}"),
///     }
/// }
///
/// let mut table = VarTable::new();
/// let gains = Gains::declare(&mut Decl::new(&mut table).with("dim", "z"), 10.0);
/// assert_eq!(table.vars()[gains.v].name, "v_z");
/// ```
#[macro_export]
macro_rules! variables {
    (
        $(#[$attr:meta])*
        $vis:vis struct $name:ident ($($arg:ident : $ty:ty),* $(,)?) {
            $( $(#[$field_attr:meta])* $field:ident : $kind:ident ( $($value:expr),* $(,)? ) ),* $(,)?
        }
    ) => {
        $(#[$attr])*
        #[derive(Clone, Copy, Debug)]
        $vis struct $name {
            $( $(#[$field_attr])* $vis $field: $crate::table::Vr, )*
        }

        impl $name {
            /// Declares the table's variables, in row order.
            $vis fn declare(decl: &mut $crate::table::Decl<'_>, $($arg: $ty),*) -> Self {
                // Struct-literal fields are evaluated in the order written: the row order.
                Self { $( $field: decl.$kind($($value),*), )* }
            }
        }
    };
}

/// The admissible values of a Real parameter: `..` for any, `min..=max` for a range.
pub trait Bounds {
    fn min_max(self) -> Option<(f64, f64)>;
}

impl Bounds for RangeFull {
    fn min_max(self) -> Option<(f64, f64)> {
        None
    }
}

impl Bounds for RangeInclusive<f64> {
    fn min_max(self) -> Option<(f64, f64)> {
        Some(self.into_inner())
    }
}

/// A variable table being declared into, with the values of the `{key}` placeholders in the
/// names and descriptions of the rows.
pub struct Decl<'a> {
    table: &'a mut VarTable,
    keys: Vec<(&'static str, String)>,
}

impl<'a> Decl<'a> {
    pub fn new(table: &'a mut VarTable) -> Self {
        Self {
            table,
            keys: Vec::new(),
        }
    }

    /// The same table, `{key}` standing for `value` in addition to the keys of `self`.
    pub fn with(&mut self, key: &'static str, value: impl Display) -> Decl<'_> {
        let mut keys = self.keys.clone();
        keys.push((key, value.to_string()));
        Decl {
            table: self.table,
            keys,
        }
    }

    fn fill(&self, template: &str) -> String {
        let filled = self
            .keys
            .iter()
            .fold(template.to_owned(), |s, (k, v)| s.replace(&format!("{{{k}}}"), v));
        debug_assert!(!filled.contains('{'), "unfilled placeholder in {template:?}");
        filled
    }

    /// A fixed Real parameter with an exact start value.
    pub fn parameter(
        &mut self,
        name: &str,
        start: f64,
        unit: Unit,
        bounds: impl Bounds,
        description: &str,
    ) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        match bounds.min_max() {
            Some((min, max)) => self
                .table
                .parameter_in(&name, start, unit, min, max, &description),
            None => self.table.parameter(&name, start, unit, &description),
        }
    }

    /// A fixed Integer parameter, at least `min` if given.
    pub fn parameter_int(&mut self, name: &str, start: i32, min: Option<i32>, description: &str) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        self.table.parameter_int(&name, start, min, &description)
    }

    /// A fixed Integer parameter restricted to `[min, max]` (declared in modelDescription.xml,
    /// so an importer and the export layer's setter refuse a value outside).
    pub fn parameter_int_in(&mut self, name: &str, start: i32, min: i32, max: i32, description: &str) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        self.table.push(Variable {
            name,
            ty: VarType::Integer,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            start: Some(Start::Integer(start)),
            unit: None,
            description,
            min: Some(f64::from(min)),
            max: Some(f64::from(max)),
            dependencies: Dependencies::None,
        })
    }

    /// A fixed Boolean parameter.
    pub fn parameter_bool(&mut self, name: &str, start: bool, description: &str) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        self.table.push(Variable {
            name,
            ty: VarType::Boolean,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            start: Some(Start::Boolean(start)),
            unit: None,
            description,
            min: None,
            max: None,
            dependencies: Dependencies::None,
        })
    }

    /// A continuous Real local variable: readable with fmi2GetReal and recordable by name,
    /// but not an output, so a master that records every output (the paper run's
    /// results.csv) does not see it.
    pub fn local(&mut self, name: &str, unit: Unit, description: &str) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        self.table.push(Variable {
            name,
            ty: VarType::Real,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            start: None,
            unit,
            description,
            min: None,
            max: None,
            dependencies: Dependencies::None,
        })
    }

    /// A fixed String parameter.
    pub fn parameter_string(&mut self, name: &str, start: &str, description: &str) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        self.table.parameter_string(&name, start, &description)
    }

    /// A continuous Real input.
    pub fn input(&mut self, name: &str, unit: Unit, description: &str) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        self.table.input(&name, unit, &description)
    }

    /// A continuous Real input starting at `start`: a value no connection would deliver
    /// tells an input that is not connected.
    pub fn input_start(&mut self, name: &str, start: f64, unit: Unit, description: &str) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        self.table.push(Variable {
            name,
            ty: VarType::Real,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            start: Some(Start::Real(start)),
            unit,
            description,
            min: None,
            max: None,
            dependencies: Dependencies::None,
        })
    }

    /// A continuous Real output without direct feedthrough.
    pub fn output(&mut self, name: &str, unit: Unit, description: &str) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        self.table.output(&name, unit, &description)
    }

    /// A continuous Real output with direct feedthrough from `deps`.
    pub fn output_depending(&mut self, name: &str, unit: Unit, description: &str, deps: Dependencies) -> Vr {
        let (name, description) = (self.fill(name), self.fill(description));
        self.table.output_depending(&name, unit, &description, deps)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi2_slave::{Causality, Start};

    const INF: f64 = f64::INFINITY;

    variables! {
        struct Rows(start: f64) {
            bounded: parameter("gain_{dim}", start, None, 0.0..=INF, "Gain in {dim} of agent {id}"),
            free: parameter("offset", -start, Some("m"), .., "Offset"),
            out: output("out_{dim}", Some("m"), "Output in {dim}"),
        }
    }

    #[test]
    fn rows_are_declared_in_order_with_their_placeholders_filled() {
        let mut t = VarTable::new();
        let mut decl = Decl::new(&mut t);
        let mut agent = decl.with("id", 7);
        let rows = Rows::declare(&mut agent.with("dim", "z"), 2.0);
        assert_eq!((rows.bounded, rows.free, rows.out), (0, 1, 2));
        let v = t.vars();
        assert_eq!(v[0].name, "gain_z");
        assert_eq!(v[0].description, "Gain in z of agent 7");
        assert_eq!((v[0].min, v[0].max), (Some(0.0), Some(INF)));
        assert_eq!(v[1].start, Some(Start::Real(-2.0)));
        assert_eq!((v[1].min, v[1].max), (None, None));
        assert_eq!((v[2].name.as_str(), v[2].causality), ("out_z", Causality::Output));
    }
}
