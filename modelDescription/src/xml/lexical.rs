//! Lexical checks: XML text, C identifiers, FMI names and xs:dateTime.

use super::XmlError;
use crate::Fmu;

pub(super) fn check_text(field: impl FnOnce() -> String, s: &str) -> Result<(), XmlError> {
    // XML 1.0 Char excludes C0 controls (tab/LF/CR are legal but an
    // attribute value normalises them to spaces, so refuse them too) and
    // U+FFFE / U+FFFF.
    if s.chars()
        .any(|c| c < ' ' || c == '\u{FFFE}' || c == '\u{FFFF}')
    {
        return Err(XmlError::InvalidText {
            field: field(),
            reason: "contains control characters, which an XML attribute cannot carry",
        });
    }
    Ok(())
}

pub(super) fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c == '_' || c.is_ascii_alphabetic())
        && chars.all(|c| c == '_' || c.is_ascii_alphanumeric())
}

/// FMI 2.0 "structured" name grammar, without quoted names:
/// `B-name [indices] {"." B-name [indices]}` or `der(` that `[, n] )`.
pub(super) fn is_structured_name(s: &str) -> bool {
    fn identifier(s: &str) -> bool {
        !s.is_empty()
            && s.split('.').all(|part| {
                let (base, indices) = match part.find('[') {
                    Some(i) => (&part[..i], Some(&part[i..])),
                    None => (part, None),
                };
                is_c_identifier(base)
                    && indices.is_none_or(|ix| {
                        ix.len() > 2
                            && ix.ends_with(']')
                            && ix[1..ix.len() - 1]
                                .split(',')
                                .all(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
                    })
            })
    }
    if let Some(inner) = s.strip_prefix("der(").and_then(|r| r.strip_suffix(')')) {
        match inner.rsplit_once(',') {
            Some((id, n)) if !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()) => {
                identifier(id)
            }
            _ => identifier(inner),
        }
    } else {
        identifier(s)
    }
}

pub(super) fn naming_convention(fmu: &Fmu) -> &'static str {
    if fmu.variables.iter().all(|v| is_structured_name(v.name)) {
        "structured"
    } else {
        "flat"
    }
}

fn is_leap(y: i64) -> bool {
    (y % 4 == 0 && y % 100 != 0) || y % 400 == 0
}

/// Lexical check of an xs:dateTime: `-?YYYY-MM-DDThh:mm:ss(.s+)?(Z|(+|-)hh:mm)?`
/// with field ranges (days per month, leap years) checked.
pub(crate) fn is_xs_date_time(s: &str) -> bool {
    fn num(s: &str, n: usize) -> Option<(i64, &str)> {
        if s.len() < n || !s.as_bytes()[..n].iter().all(u8::is_ascii_digit) {
            return None;
        }
        Some((s[..n].parse().ok()?, &s[n..]))
    }
    fn lit(s: &str, c: char) -> Option<&str> {
        s.strip_prefix(c)
    }
    let check = || -> Option<()> {
        let (neg, r) = match s.strip_prefix('-') {
            Some(r) => (true, r),
            None => (false, s),
        };
        let ylen = r.find('-')?;
        if ylen < 4 || (ylen > 4 && r.starts_with('0')) {
            return None;
        }
        let (year, r) = num(r, ylen)?;
        let year = if neg { -year } else { year };
        let (month, r) = num(lit(r, '-')?, 2)?;
        let (day, r) = num(lit(r, '-')?, 2)?;
        let (hour, r) = num(lit(r, 'T')?, 2)?;
        let (minute, r) = num(lit(r, ':')?, 2)?;
        let (second, mut r) = num(lit(r, ':')?, 2)?;
        if let Some(frac) = r.strip_prefix('.') {
            let digits = frac.bytes().take_while(u8::is_ascii_digit).count();
            if digits == 0 {
                return None;
            }
            r = &frac[digits..];
        }
        match r.chars().next() {
            None => {}
            Some('Z') if r.len() == 1 => {}
            Some('+' | '-') => {
                let (tzh, rr) = num(&r[1..], 2)?;
                let (tzm, rr) = num(lit(rr, ':')?, 2)?;
                if !rr.is_empty() || tzm > 59 || tzh > 14 || (tzh == 14 && tzm != 0) {
                    return None;
                }
            }
            _ => return None,
        }
        let days_in_month = match month {
            1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
            4 | 6 | 9 | 11 => 30,
            2 if is_leap(year) => 29,
            2 => 28,
            _ => return None,
        };
        (year != 0
            && (1..=days_in_month).contains(&day)
            && hour <= 23
            && minute <= 59
            && second <= 59)
            .then_some(())
    };
    check().is_some()
}
