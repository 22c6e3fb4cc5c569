//! Number formatting for tables: `%.Ng`-style, with two-digit exponents.

/// `x` with `digits` significant digits: fixed notation for magnitudes in
/// [1e-3, 1e6), otherwise scientific (`1.2345e-05`); zero prints as `0`.
pub fn g(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return if x == 0.0 { "0".into() } else { x.to_string() };
    }
    let digits = digits.max(1);
    let exp = x.abs().log10().floor() as i32;
    if (-3..6).contains(&exp) {
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        let s = format!("{x:.prec$e}", prec = digits - 1);
        let (mantissa, e) = s.split_once('e').expect("exponent");
        let e: i32 = e.parse().expect("integer exponent");
        format!("{mantissa}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
    }
}

/// A 3-vector as `[a, b, c]`.
pub fn v3(v: [f64; 3], digits: usize) -> String {
    format!(
        "[{}, {}, {}]",
        g(v[0], digits),
        g(v[1], digits),
        g(v[2], digits)
    )
}

#[cfg(test)]
mod tests {
    use super::g;

    #[test]
    fn formats() {
        assert_eq!(g(0.7354342215, 6), "0.735434");
        assert_eq!(g(1.0e-1, 6), "0.100000");
        assert_eq!(g(9.368588809e-5, 6), "9.36859e-05");
        assert_eq!(g(-5.29e-11, 3), "-5.29e-11");
        assert_eq!(g(210e9, 4), "2.100e+11");
        assert_eq!(g(1234.5, 6), "1234.50");
        assert_eq!(g(0.0, 6), "0");
    }
}
