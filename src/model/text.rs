//! How numbers and names are shown in text meant for people (reports, tables, messages): one
//! place, so that no output prints a 309-digit number or a raw control character.

/// Magnitudes at or above this are shown in exponent notation.
const LARGE: f64 = 1e9;
/// Non-zero magnitudes below this are shown in exponent notation.
const SMALL: f64 = 1e-4;

/// Whether `x` is shown in exponent notation.
fn needs_exponent(x: f64) -> bool {
    x.is_finite() && x != 0.0 && !(SMALL..LARGE).contains(&x.abs())
}

/// A number in its shortest exact form (`0.23`, `1600`), in exponent notation (`1e308`,
/// `2.5e-7`) when its magnitude is 1e9 or more, or below 1e-4 but not zero.
pub fn number(x: f64) -> String {
    if needs_exponent(x) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A number with `decimals` digits after the point (`1.4200`), in exponent notation with as many
/// digits (`5.0800e30`) when its magnitude is 1e9 or more, or below 1e-4 but not zero.
pub fn fixed(x: f64, decimals: usize) -> String {
    if needs_exponent(x) {
        format!("{x:.decimals$e}")
    } else {
        format!("{x:.decimals$}")
    }
}

/// Whether `c` may appear in a name: any character but a control character.
pub fn allowed_in_name(c: char) -> bool {
    !c.is_control()
}

/// A name for a message or a report: as written when it is plain, escaped (`\u{1b}`) otherwise,
/// and cut after 64 characters.
pub fn name(s: &str) -> String {
    const SHOWN: usize = 64;
    let mut out = String::new();
    for (k, c) in s.chars().enumerate() {
        if k == SHOWN {
            out.push_str("...");
            break;
        }
        if allowed_in_name(c) {
            out.push(c);
        } else {
            out.extend(c.escape_default());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_beyond_the_range_use_exponents() {
        assert_eq!(number(1e308), "1e308");
        assert_eq!(number(-1e308), "-1e308");
        assert_eq!(number(1600.0), "1600");
        assert_eq!(number(0.23), "0.23");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(2.5e-7), "2.5e-7");
        assert_eq!(number(999_999_999.0), "999999999");
        assert_eq!(number(1e9), "1e9");
        assert_eq!(number(f64::INFINITY), "inf");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(fixed(1.42, 4), "1.4200");
        assert_eq!(fixed(5.08e30, 4), "5.0800e30");
        assert_eq!(fixed(1e-300, 3), "1.000e-300");
        assert_eq!(fixed(0.0, 2), "0.00");
        assert!(fixed(f64::MAX, 6).len() < 20);
    }

    #[test]
    fn names_are_escaped_and_cut() {
        assert_eq!(name("UAV1"), "UAV1");
        assert_eq!(name("a\u{1b}[2Jb"), "a\\u{1b}[2Jb");
        assert_eq!(name("x\ny"), "x\\ny");
        let long = "é".repeat(100);
        assert_eq!(name(&long), format!("{}...", "é".repeat(64)));
    }
}
