//! Checks of one value of a scenario file: numbers, ranges, names, counts, state vectors and
//! requirements. Each names the key and the place at fault; the messages are part of coopnav's
//! output and tests hold them to the letter.

use super::ranges::{LONG_NAME, Range, STATE_RANGE, VARIANCE_RANGE};
use crate::model::location::{ErrorSite, FileError};
use crate::model::text;
use toml::Spanned;

/// A finite number > 0.
pub(super) fn positive(site: &ErrorSite, key: &str, v: &Spanned<f64>) -> Result<f64, FileError> {
    let x = *v.get_ref();
    if !x.is_finite() || x <= 0.0 {
        return Err(site.at(
            key,
            v.span(),
            format!("must be a finite number > 0, got {}", text::number(x)),
        ));
    }
    Ok(x)
}

/// A finite number.
pub(super) fn finite(site: &ErrorSite, key: &str, v: &Spanned<f64>) -> Result<f64, FileError> {
    let x = *v.get_ref();
    if !x.is_finite() {
        return Err(site.at(
            key,
            v.span(),
            format!("must be a finite number, got {}", text::number(x)),
        ));
    }
    Ok(x)
}

/// The message for a number outside its accepted range.
fn out_of_range(x: f64, range: Range) -> String {
    format!(
        "must be a number from {} to {}, got {}: outside this range the covariance analysis \
         cannot be trusted to give finite numbers (accepted ranges: docs/spec.md §1)",
        text::number(range.min),
        text::number(range.max),
        text::number(x)
    )
}

/// A finite number > 0 inside `range`.
pub(super) fn positive_in(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<f64>,
    range: Range,
) -> Result<f64, FileError> {
    let x = positive(site, key, v)?;
    if !range.contains(x) {
        return Err(site.at(key, v.span(), out_of_range(x, range)));
    }
    Ok(x)
}

/// A finite number inside `range`.
pub(super) fn finite_in(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<f64>,
    range: Range,
) -> Result<f64, FileError> {
    let x = finite(site, key, v)?;
    if !range.contains(x) {
        return Err(site.at(key, v.span(), out_of_range(x, range)));
    }
    Ok(x)
}

/// A name: trimmed, not empty, no control characters; a very long one gives a warning.
pub(super) fn name(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<String>,
    warnings: &mut Vec<FileError>,
) -> Result<String, FileError> {
    let name = v.get_ref().trim().to_string();
    if name.is_empty() {
        return Err(site.at(key, v.span(), "must not be empty"));
    }
    if let Some((k, c)) = name
        .chars()
        .enumerate()
        .find(|(_, c)| !text::allowed_in_name(*c))
    {
        return Err(site.at(
            key,
            v.span(),
            format!(
                "must not contain control characters, found U+{:04X} at character {} of \"{}\"",
                u32::from(c),
                k + 1,
                text::name(&name)
            ),
        ));
    }
    let len = name.chars().count();
    if len > LONG_NAME {
        warnings.push(site.at(
            key,
            v.span(),
            format!("the name is {len} characters long; reports show only its first {LONG_NAME}"),
        ));
    }
    Ok(name)
}

/// Refuses a name already used by an earlier entry of the same list (`what` = `agent`).
pub(super) fn unique<'a>(
    site: &ErrorSite,
    what: &str,
    names: impl Iterator<Item = (&'a str, std::ops::Range<usize>)>,
) -> Result<(), FileError> {
    let mut seen: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    for (k, (name, span)) in names.enumerate() {
        if let Some(first) = seen.insert(name, k + 1) {
            return Err(site.at(
                format!("{what}[{}].name", k + 1),
                span,
                format!(
                    "the name \"{}\" is already used by {what}[{first}]; names must be distinct",
                    text::name(name)
                ),
            ));
        }
    }
    Ok(())
}

/// The free-text description: any text but control characters other than newline and tab.
pub(super) fn description(site: &ErrorSite, v: &Spanned<String>) -> Result<String, FileError> {
    let d = v.get_ref();
    if let Some(c) = d
        .chars()
        .find(|c| c.is_control() && *c != '\n' && *c != '\t')
    {
        return Err(site.at(
            "description",
            v.span(),
            format!(
                "must not contain control characters other than newline and tab, found U+{:04X}",
                u32::from(c)
            ),
        ));
    }
    Ok(d.clone())
}

pub(super) fn state6(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<Vec<Spanned<f64>>>,
) -> Result<[f64; 6], FileError> {
    let items = v.get_ref();
    if items.len() != 6 {
        return Err(site.at(
            key,
            v.span(),
            format!(
                "must have 6 entries [px, vx, ax, py, vy, ay], got {}",
                items.len()
            ),
        ));
    }
    let mut out = [0.0; 6];
    for (d, item) in items.iter().enumerate() {
        out[d] = finite_in(site, &format!("{key}[{}]", d + 1), item, STATE_RANGE)?;
    }
    Ok(out)
}

/// A requirement: one positive number r (Req = r I6) or six positive diagonal entries.
pub(super) fn requirement(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<toml::Value>,
) -> Result<[f64; 6], FileError> {
    let bad = |msg: String| site.at(key, v.span(), msg);
    let number = |x: &toml::Value| match x {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    };
    let check = |x: f64, what: &str| {
        if !(x.is_finite() && x > 0.0) {
            Err(bad(format!(
                "{what} must be a finite number > 0, got {}",
                text::number(x)
            )))
        } else if !VARIANCE_RANGE.contains(x) {
            Err(bad(format!("{what} {}", out_of_range(x, VARIANCE_RANGE))))
        } else {
            Ok(x)
        }
    };
    match v.get_ref() {
        toml::Value::Array(items) => {
            if items.len() != 6 {
                return Err(bad(format!(
                    "must be one number or a list of six (px, vx, ax, py, vy, ay), \
                     got a list of {}",
                    items.len()
                )));
            }
            let mut out = [0.0; 6];
            for (d, item) in items.iter().enumerate() {
                let x = number(item).ok_or_else(|| {
                    bad(format!(
                        "entry {} must be a number, got {}",
                        d + 1,
                        item.type_str()
                    ))
                })?;
                out[d] = check(x, &format!("entry {}", d + 1))?;
            }
            Ok(out)
        }
        other => match number(other) {
            Some(x) => Ok([check(x, "the requirement")?; 6]),
            None => Err(bad(format!(
                "must be one number or a list of six numbers, got {}",
                other.type_str()
            ))),
        },
    }
}

/// A whole number from `min` to `max` (a bound of coopnav's, tighter than [`count`]'s).
pub(super) fn count_at_most(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<i64>,
    min: i64,
    max: usize,
) -> Result<usize, FileError> {
    let x = *v.get_ref();
    if x < min {
        return Err(site.at(
            key,
            v.span(),
            format!("must be a whole number from {min} to {max}, got {x}"),
        ));
    }
    match usize::try_from(x) {
        Ok(n) if n <= max => Ok(n),
        _ => Err(site.at(key, v.span(), format!("must be at most {max}, got {x}"))),
    }
}

pub(super) fn count(
    site: &ErrorSite,
    key: &str,
    v: &Spanned<i64>,
    min: i64,
) -> Result<usize, FileError> {
    let x = *v.get_ref();
    if x < min || x > 100_000_000 {
        return Err(site.at(
            key,
            v.span(),
            format!("must be a whole number from {min} to 100000000, got {x}"),
        ));
    }
    Ok(x as usize)
}
