//! The XML Schema datatypes modelDescription.xml uses (xs:double, xs:int, xs:unsignedInt,
//! xs:boolean, xs:dateTime), read and written the same way by the parser, the schema check
//! and the writer.

use crate::types::{Value, VarType};

/// xs:double: decimal or scientific notation, `INF`, `-INF`, `NaN`.
pub fn parse_xs_double(s: &str) -> Option<f64> {
    match s.trim() {
        "INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        t => {
            // Rust accepts "inf"/"nan"/"infinity", xs:double does not.
            if t.chars()
                .any(|c| c.is_ascii_alphabetic() && !matches!(c, 'e' | 'E'))
            {
                None
            } else {
                t.parse().ok()
            }
        }
    }
}

/// xs:double as written: the shortest text that reads back to the same bits (Rust's `{:?}`
/// is round-trip exact), with xs:double's spelling of the infinities.
pub fn format_xs_double(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 {
            "INF".into()
        } else {
            "-INF".into()
        }
    } else {
        format!("{x:?}")
    }
}

/// xs:int (32-bit, optional sign).
pub(crate) fn parse_xs_int(s: &str) -> Option<i32> {
    s.trim().parse().ok()
}

/// xs:unsignedInt.
pub(crate) fn parse_xs_unsigned_int(s: &str) -> Option<u32> {
    s.trim().parse().ok()
}

/// xs:boolean: `true`, `false`, `1`, `0`.
pub fn parse_xs_boolean(s: &str) -> Option<bool> {
    match s.trim() {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

/// Whether `s` is an xs:dateTime: `[-]YYYY-MM-DDThh:mm:ss[.fff][Z|(+|-)hh:mm]`, with a real
/// calendar date (February 29 only in leap years) and `24:00:00` as the end of a day.
pub fn is_xs_date_time(s: &str) -> bool {
    fn digits(s: &str, n: usize) -> Option<(u32, &str)> {
        let head = s.get(..n)?;
        if !head.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        Some((head.parse().ok()?, &s[n..]))
    }
    fn sep(s: &str, c: char) -> Option<&str> {
        s.strip_prefix(c)
    }
    let check = || -> Option<()> {
        let s = s.trim();
        let s = s.strip_prefix('-').unwrap_or(s);
        // a year has at least four digits, and no leading zero beyond four
        let year_len = s.find('-')?;
        if year_len < 4 || (year_len > 4 && s.starts_with('0')) {
            return None;
        }
        let (year, s) = digits(s, year_len)?;
        let (month, s) = digits(sep(s, '-')?, 2)?;
        let (day, s) = digits(sep(s, '-')?, 2)?;
        let (hour, s) = digits(sep(s, 'T')?, 2)?;
        let (minute, s) = digits(sep(s, ':')?, 2)?;
        let (second, mut s) = digits(sep(s, ':')?, 2)?;
        let mut fraction_zero = true;
        if let Some(rest) = s.strip_prefix('.') {
            let n = rest.bytes().take_while(u8::is_ascii_digit).count();
            if n == 0 {
                return None;
            }
            fraction_zero = rest[..n].bytes().all(|b| b == b'0');
            s = &rest[n..];
        }
        match s {
            "" | "Z" => {}
            _ => {
                let rest = s.strip_prefix(['+', '-'])?;
                let (h, rest) = digits(rest, 2)?;
                let (m, rest) = digits(sep(rest, ':')?, 2)?;
                if !rest.is_empty() || m > 59 || h > 14 || (h == 14 && m != 0) {
                    return None;
                }
            }
        }
        let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
        let days = match month {
            1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
            4 | 6 | 9 | 11 => 30,
            2 if leap => 29,
            2 => 28,
            _ => return None,
        };
        let end_of_day = hour == 24 && minute == 0 && second == 0 && fraction_zero;
        let time_ok = (hour < 24 && minute < 60 && second < 60) || end_of_day;
        (day >= 1 && day <= days && time_ok).then_some(())
    };
    check().is_some()
}

/// Parses a start value written in modelDescription.xml.
pub fn parse_value(ty: VarType, s: &str) -> Result<Value, String> {
    match ty {
        VarType::Real => parse_xs_double(s)
            .map(Value::Real)
            .ok_or_else(|| "not a Real number".to_string()),
        VarType::Integer | VarType::Enumeration => parse_xs_int(s)
            .map(Value::Integer)
            .ok_or_else(|| "not a 32-bit Integer".to_string()),
        VarType::Boolean => parse_xs_boolean(s)
            .map(Value::Boolean)
            .ok_or_else(|| "not a Boolean (true/false)".to_string()),
        VarType::String => Ok(Value::String(s.to_owned())),
    }
}
