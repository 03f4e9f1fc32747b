//! Quantities as a person reads them: a time in the unit that suits it, with no more
//! digits than it has (`396.47 µs`, `20 s`, not `3.9646999999999995e-4 s` or `2e1 s`).
//! For messages and summaries only: files keep every bit (see composer's `csv`).

/// Significant digits shown.
const DIGITS: i32 = 6;

/// `t` \[s\] in s, ms, µs or ns, whichever puts it in [1, 1000) (seconds from 1 s up, and
/// in exponent form beyond 10⁶ s or below 1 ns), to six significant digits with trailing
/// zeros dropped.
pub fn seconds(t: f64) -> String {
    if t == 0.0 || !t.is_finite() {
        return format!("{t} s");
    }
    let a = t.abs();
    let (scale, unit) = match a {
        a if a >= 1e6 => return format!("{} s", exponent(t)),
        a if a >= 1.0 => (1.0, "s"),
        a if a >= 1e-3 => (1e3, "ms"),
        a if a >= 1e-6 => (1e6, "µs"),
        a if a >= 1e-9 => (1e9, "ns"),
        _ => return format!("{} s", exponent(t)),
    };
    format!("{} {unit}", significant(t * scale))
}

/// `x` to six significant digits, trailing zeros dropped (`396.47`, `20`, `1.5`).
pub fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let before = x.abs().log10().floor() as i32 + 1;
    let decimals = (DIGITS - before).max(0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `x` as a person writes it: six significant digits, in exponent form below 10⁻⁴ and
/// from 10⁶ up (`0.00160764`, `-9.6e-17`, `2.5e9`).
pub fn number(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e6).contains(&x.abs()) {
        exponent(x)
    } else {
        significant(x)
    }
}

/// `x` as `m.mmmmme±n` with six significant digits, trailing zeros dropped (`1.2e7`).
fn exponent(x: f64) -> String {
    let s = format!("{x:.*e}", (DIGITS - 1) as usize);
    let (m, e) = s.split_once('e').expect("exponent form");
    let m = if m.contains('.') {
        m.trim_end_matches('0').trim_end_matches('.')
    } else {
        m
    };
    format!("{m}e{e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_read_in_their_unit() {
        for (t, shown) in [
            (3.9646999999999995e-4, "396.47 µs"),
            (2e1, "20 s"),
            (1e-6, "1 µs"),
            (5e-3, "5 ms"),
            (9.0, "9 s"),
            (0.0, "0 s"),
            (-2.5e-6, "-2.5 µs"),
            (1.0 / 3.0 * 1e-3, "333.333 µs"),
            (2.5e-9, "2.5 ns"),
            (1.23456789e7, "1.23457e7 s"),
            (3e-12, "3e-12 s"),
            (999.9999999, "1000 s"),
        ] {
            assert_eq!(seconds(t), shown, "{t:e}");
        }
        assert_eq!(seconds(f64::NAN), "NaN s");
    }

    #[test]
    fn numbers_read_short() {
        for (x, shown) in [
            (-9.6e-17, "-9.6e-17"),
            (0.0016076423307116259, "0.00160764"),
            (4.956352788505164e-19, "4.95635e-19"),
            (100.0, "100"),
            (2.5e9, "2.5e9"),
            (0.0, "0"),
        ] {
            assert_eq!(number(x), shown, "{x:e}");
        }
    }
}
