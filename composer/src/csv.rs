//! The CSV codec of the composer's files: cells written with Reals in Rust's shortest
//! round-trip form (so a reader gets the exact bits back), fast; Booleans as 0/1;
//! Strings quoted as RFC 4180 has it; and lines split back into their fields.

use cosim_master::Value;

/// The CSV text of one value (Reals in Rust's shortest round-trip form, so a reader gets
/// the exact bits back; Booleans as 0/1).
pub fn cell(v: &Value, out: &mut String, real: &mut ryu::Buffer) {
    use std::fmt::Write as _;
    let _ = match v {
        Value::Real(x) => {
            write_real(*x, out, real);
            Ok(())
        }
        Value::Integer(x) | Value::Enumeration { value: x, .. } => write!(out, "{x}"),
        Value::Boolean(b) => write!(out, "{}", u8::from(*b)),
        Value::String(s) => write!(out, "\"{}\"", s.replace('"', "\"\"")),
    };
}

/// The fields of one CSV line: commas inside double quotes are kept, `""` inside quotes
/// is one `"` (RFC 4180).
pub fn fields(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().expect("one field").push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(String::new()),
            (c, _) => out.last_mut().expect("one field").push(c),
        }
    }
    out
}

/// Appends `x` exactly as `write!(out, "{x}")` does (Rust's shortest round-trip digits,
/// never an exponent: `0.000001`, `1000000000000000000000`, `-0`), in about 60 % of the
/// time.
///
/// The digits come from `ryu`, which finds the same shortest digit string as Rust's `{}`
/// in every case but one: when `x` lies exactly halfway between the two nearest candidates of that
/// length, ryu rounds the last digit to even and `{}` rounds it up (2^50 + 0.25 is
/// `1125899906842624.2` to ryu, `1125899906842624.3` to `{}`). Such a tie needs x to be
/// m·2^−(j+1) with m odd, for j the number of fractional digits: those values (x·2^(j+1)
/// an odd integer) are left to `{}`, as are NaN and the infinities.
pub fn write_real(x: f64, out: &mut String, buf: &mut ryu::Buffer) {
    use std::fmt::Write as _;
    if !x.is_finite() {
        let _ = write!(out, "{x}");
        return;
    }
    // ryu writes `123000.0` and `0.0` for integers, `123.456` and `0.000123` for others
    // in [1e-5, 1e16), and `1.2345e17`, `1e-7` outside: the middle form is `{}`'s own.
    let text = buf.format_finite(x);
    let Some(e) = text.rfind('e') else {
        if let Some(integer) = text.strip_suffix(".0") {
            out.push_str(integer);
        } else {
            let fraction_digits = text.len() - text.find('.').map_or(text.len(), |p| p + 1);
            if halfway(x, fraction_digits as i32) {
                let _ = write!(out, "{x}");
            } else {
                out.push_str(text);
            }
        }
        return;
    };
    // d.ddd·10^exponent: the digits `first` then `rest`.
    let exponent = decimal_exponent(&text.as_bytes()[e + 1..]);
    let (negative, mantissa) = match text[..e].strip_prefix('-') {
        Some(m) => (true, m),
        None => (false, &text[..e]),
    };
    let (first, rest) = mantissa.split_at(1);
    let rest = rest.strip_prefix('.').unwrap_or(rest);
    let n = 1 + rest.len() as i32;
    if exponent < 0 && halfway(x, n - 1 - exponent) {
        let _ = write!(out, "{x}");
        return;
    }
    if negative {
        out.push('-');
    }
    if exponent < 0 {
        out.push_str("0.");
        zeros(out, (-exponent - 1) as usize);
        out.push_str(first);
        out.push_str(rest);
    } else if exponent + 1 >= n {
        out.push_str(first);
        out.push_str(rest);
        zeros(out, (exponent + 1 - n) as usize);
    } else {
        // Not written by ryu (it uses this form only from 1e16 up), kept for safety.
        let point = exponent as usize;
        out.push_str(first);
        out.push_str(&rest[..point]);
        out.push('.');
        out.push_str(&rest[point..]);
    }
}

/// The exponent ryu writes after `e`: an optional `-`, then digits.
fn decimal_exponent(text: &[u8]) -> i32 {
    let (negative, digits) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    let e = digits
        .iter()
        .fold(0i32, |e, &d| 10 * e + i32::from(d - b'0'));
    if negative {
        -e
    } else {
        e
    }
}

fn zeros(out: &mut String, mut n: usize) {
    const TEN: &str = "0000000000";
    while n >= TEN.len() {
        out.push_str(TEN);
        n -= TEN.len();
    }
    out.push_str(&TEN[..n]);
}

/// Whether finite `x` ≠ 0 is m·2^−(j+1) with m odd, i.e. exactly halfway between two
/// decimals of `j` fractional digits: whether its binary expansion has exactly j + 1
/// fractional digits.
fn halfway(x: f64, j: i32) -> bool {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    // x = ±significand · 2^exponent, the significand an integer.
    let (significand, exponent) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1 << 52), biased - 1075)
    };
    significand != 0 && -(exponent + significand.trailing_zeros() as i32) == j + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoted_fields_keep_their_commas_and_quotes() {
        assert_eq!(fields("1,2,,x"), ["1", "2", "", "x"]);
        assert_eq!(
            fields(r#"0,"a,b","say ""hi""""#),
            ["0", "a,b", r#"say "hi""#]
        );
        let mut line = String::new();
        cell(
            &Value::String("a \"b\", c".into()),
            &mut line,
            &mut ryu::Buffer::new(),
        );
        assert_eq!(
            fields(&line),
            ["a \"b\", c"],
            "what cell writes, fields reads"
        );
    }

    /// SplitMix64: a reproducible stream of test values without a dependency.
    struct Stream(u64);
    impl Stream {
        fn next(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
    }

    fn same_as_display(x: f64, buf: &mut ryu::Buffer, line: &mut String) {
        line.clear();
        write_real(x, line, buf);
        assert_eq!(*line, format!("{x}"), "bits {:#018x}", x.to_bits());
    }

    /// 2^50, where doubles are quarters: 2^50 + 0.25 lies halfway between
    /// 1125899906842624.2 and 1125899906842624.3.
    const TWO_50: f64 = (1u64 << 50) as f64;

    /// How many of each kind of value (fewer in unoptimised builds).
    const N: u64 = if cfg!(debug_assertions) {
        100_000
    } else {
        1_000_000
    };

    #[test]
    fn reals_are_written_exactly_as_display_writes_them() {
        let (mut buf, mut line) = (ryu::Buffer::new(), String::new());
        let mut r = Stream(7);
        let specials = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.3,
            1e-6,
            2e-6,
            5e-324,
            -5e-324,
            f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            1e15,
            1e16,
            1e21,
            1e22,
            123456789012345680.0,
            9007199254740993.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            // Ties: halfway between two shortest candidates (`{}` rounds up).
            TWO_50 + 0.25,
            TWO_50 + 0.75,
            -TWO_50 - 0.25,
        ];
        for x in specials {
            same_as_display(x, &mut buf, &mut line);
        }
        for _ in 0..N {
            // Every bit pattern: all exponents, subnormals, NaNs.
            same_as_display(f64::from_bits(r.next()), &mut buf, &mut line);
            // Communication points and simulation-like values.
            let k = r.next() % 100_000_000;
            same_as_display(k as f64 * 1e-6, &mut buf, &mut line);
            same_as_display(k as f64 / 7.0, &mut buf, &mut line);
            // m·2^-q with m odd: where ties live, at every scale.
            let m = (r.next() >> (11 + r.next() % 50)) | 1;
            let q = (r.next() % 1100) as i32;
            same_as_display(m as f64 * 2f64.powi(-q), &mut buf, &mut line);
            // Short decimals, integers and powers of two.
            let digits = 10f64.powi((r.next() % 12) as i32);
            same_as_display((r.next() % 100_000) as f64 / digits, &mut buf, &mut line);
            same_as_display((r.next() >> (r.next() % 64)) as f64, &mut buf, &mut line);
            same_as_display(
                2f64.powi((r.next() % 2098) as i32 - 1074),
                &mut buf,
                &mut line,
            );
        }
    }

    #[test]
    fn ties_are_recognised() {
        // 2^50 + 0.25: the 17-digit candidates ...4.2 and ...4.3 are equally near.
        assert!(halfway(TWO_50 + 0.25, 1));
        assert!(halfway(-TWO_50 - 0.75, 1));
        assert!(!halfway(0.3, 1));
        assert!(!halfway(1.5, 1)); // 1.5·4 = 6: even, no tie at one digit
        assert!(halfway(0.25, 1)); // 0.2 and 0.3 are equally near (not shortest: 0.25 is)
        assert!(halfway(0.125, 2));
        assert!(!halfway(0.125, 1));
        assert!(halfway(5e-324, 1073)); // 2^-1074
        assert!(!halfway(3.0, 1));
    }
}
