//! How helplab prints numbers, in tables, figures and the terminal: integers with thousands
//! separators, other values with a few significant digits.

/// Formats a number for a table: integers without decimals, others with 3 significant digits.
pub fn number(value: f64) -> String {
    if !value.is_finite() {
        return value.to_string();
    }
    if (value - value.round()).abs() < 1e-9 && value.abs() < 1e15 {
        return thousands(value.round() as i64);
    }
    if value.abs() >= 100.0 {
        thousands(value.round() as i64)
    } else if value.abs() >= 1.0 {
        format!("{value:.2}")
    } else {
        format!("{value:.3}")
    }
}

pub fn thousands(n: i64) -> String {
    let digits = n.unsigned_abs().to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    if n < 0 {
        format!("-{out}")
    } else {
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_readable() {
        assert_eq!(number(106859.0), "106,859");
        assert_eq!(number(-1234.0), "-1,234");
        assert_eq!(number(0.25), "0.250");
        assert_eq!(number(12.345), "12.35");
        assert_eq!(number(529.0), "529");
        assert_eq!(number(5094.4), "5,094");
    }
}
