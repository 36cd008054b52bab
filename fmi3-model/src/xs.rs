//! Values of FMI 3.0 variables as modelDescription.xml writes them: the xs:double of
//! Float32/Float64 (read by `fmi2_model`'s one xs:double reader), the eight integer types
//! with their ranges, xs:boolean, strings and xs:hexBinary, and the space-separated lists
//! that hold an array's start values.

use fmi2_model::{format_xs_double, parse_xs_boolean, parse_xs_double};

use crate::types::{Value, VarType};

/// One value of type `ty` as written in modelDescription.xml (one element of a start list,
/// a `min`, a `max`). Errors say what the text is not.
pub fn parse_value(ty: VarType, s: &str) -> Result<Value, String> {
    let t = s.trim();
    match ty {
        VarType::Float64 => parse_xs_double(t)
            .map(Value::Float)
            .ok_or_else(|| format!("{s:?} is not a Float64 number")),
        VarType::Float32 => {
            let x = parse_xs_double(t).ok_or_else(|| format!("{s:?} is not a Float32 number"))?;
            let y = x as f32;
            if x.is_finite() && y.is_infinite() {
                return Err(format!("{s:?} is beyond the range of Float32"));
            }
            Ok(Value::Float(f64::from(y)))
        }
        VarType::Boolean => parse_xs_boolean(t)
            .map(Value::Boolean)
            .ok_or_else(|| format!("{s:?} is not a Boolean (true/false)")),
        VarType::String => Ok(Value::String(s.to_owned())),
        VarType::Binary => parse_hex(t)
            .map(Value::Binary)
            .ok_or_else(|| format!("{s:?} is not hexadecimal bytes (xs:hexBinary)")),
        VarType::Clock => Err("a Clock has no start value".to_string()),
        _ => {
            let (lo, hi) = ty.integer_range().expect("the remaining types are integers");
            // xs:integer allows a leading '+'; Rust's parse does too
            let n: i128 = t
                .parse()
                .map_err(|_| format!("{s:?} is not an integer ({} expected)", ty.xml_name()))?;
            if n < lo || n > hi {
                return Err(format!(
                    "{n} is beyond the range of {} [{lo}, {hi}]",
                    ty.xml_name()
                ));
            }
            Ok(if lo < 0 {
                Value::Int(n as i64)
            } else {
                Value::UInt(n as u64)
            })
        }
    }
}

/// A `start` attribute of a type other than String and Binary: its values separated by
/// white space (one for a scalar). Every unreadable value is an error; the first one is
/// reported.
pub fn parse_start_list(ty: VarType, s: &str) -> Result<Vec<Value>, String> {
    if ty == VarType::String {
        return Ok(vec![Value::String(s.to_owned())]);
    }
    s.split_ascii_whitespace().map(|t| parse_value(ty, t)).collect()
}

/// xs:hexBinary: pairs of hexadecimal digits.
fn parse_hex(s: &str) -> Option<Vec<u8>> {
    if s.len() & 1 == 1 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).ok())
        .collect()
}

/// A value as written for type `ty`: the shortest text that reads back to the same value
/// (Float32 with f32's shortest spelling), xs:double's INF/-INF/NaN, lower-case hex bytes.
pub fn format_value(ty: VarType, v: &Value) -> String {
    match v {
        Value::Float(x) if ty == VarType::Float32 && x.is_finite() => format!("{:?}", *x as f32),
        Value::Float(x) => format_xs_double(*x),
        Value::Int(x) => x.to_string(),
        Value::UInt(x) => x.to_string(),
        Value::Boolean(b) => if *b { "true" } else { "false" }.to_owned(),
        Value::String(s) => s.clone(),
        Value::Binary(bytes) => bytes.iter().map(|b| format!("{b:02x}")).collect(),
    }
}

/// A start list as a `start` attribute: the values separated by single spaces.
pub(crate) fn format_list(ty: VarType, values: &[Value]) -> String {
    values
        .iter()
        .map(|v| format_value(ty, v))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Whether `s` is a C identifier (what `modelIdentifier` must be: it prefixes the C
/// functions of a source FMU and names the binary).
pub fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}
