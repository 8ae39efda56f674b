//! Tail probabilities the head fit scores with: the log of the standard normal CDF and of
//! its differences far into both tails (the height's flat prior marginalised in closed
//! form), and the Wilson-Hilferty normal score of a chi-square value.

/// Wilson-Hilferty normal score of a chi-square value with `dof` degrees of freedom.
pub(super) fn wilson_hilferty(chi2: f64, dof: f64) -> f64 {
    let s = 2.0 / (9.0 * dof);
    ((chi2 / dof).cbrt() - (1.0 - s)) / s.sqrt()
}

/// From here on `ln erfc` comes from the asymptotic series, kept because `libm::erfc` turns
/// subnormal (below 2.2e-308) from 26.54 and returns 0 from 27.23 (measured), where its log
/// would be -inf and a hypothesis's likelihood NaN. The argument grows with the square root
/// of the frames averaged: the head fits of the test scenes (240 frames) reach 17.1, so a
/// longer survey or a quieter camera passes 26.
const ERFC_TAIL_FROM: f64 = 26.0;

/// `ln erfc(x)` for `x >= 0`, without underflow.
fn ln_erfc_pos(x: f64) -> f64 {
    if x < ERFC_TAIL_FROM {
        libm::erfc(x).ln()
    } else {
        ln_erfc_tail(x)
    }
}

/// `ln erfc(x)` for large `x` from the asymptotic series
/// `erfc(x) = exp(-x^2) / (x sqrt(pi)) (1 - t + 3 t^2 - 15 t^3 + 105 t^4 - 945 t^5 ..)`,
/// `t = 1 / (2 x^2)`: the first omitted term is below 2e-15 from x = 26.
fn ln_erfc_tail(x: f64) -> f64 {
    let t = 0.5 / (x * x);
    let series = 1.0 - t * (1.0 - 3.0 * t * (1.0 - 5.0 * t * (1.0 - 7.0 * t * (1.0 - 9.0 * t))));
    -x * x - (x * std::f64::consts::PI.sqrt()).ln() + series.ln()
}

/// `ln Phi(x)`, the standard normal CDF, without underflow.
fn ln_phi(x: f64) -> f64 {
    let y = -x / std::f64::consts::SQRT_2;
    if y >= 0.0 {
        ln_erfc_pos(y) - std::f64::consts::LN_2
    } else {
        // Phi(x) = 1 - 0.5 erfc(x / sqrt 2).
        (-0.5 * libm::erfc(-y)).ln_1p()
    }
}

/// `ln (Phi(b) - Phi(a))` for `a < b`, stable in both tails.
pub(super) fn ln_phi_diff(a: f64, b: f64) -> f64 {
    if a >= 0.0 {
        // Upper tail: Phi(b) - Phi(a) = Phi(-a) - Phi(-b).
        return ln_phi_diff(-b, -a);
    }
    let (la, lb) = (ln_phi(a), ln_phi(b));
    let r = (la - lb).exp();
    if r >= 1.0 {
        return f64::NEG_INFINITY;
    }
    lb + (-r).ln_1p()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_tails_are_finite_and_accurate() {
        // Phi(0) = 0.5, Phi(-1.96) = 0.025, Phi(-10) = 7.62e-24.
        assert!((ln_phi(0.0) - 0.5f64.ln()).abs() < 1e-6);
        assert!((ln_phi(-1.959_964) - 0.025f64.ln()).abs() < 1e-5);
        assert!((ln_phi(-10.0) - 7.619_853e-24f64.ln()).abs() < 1e-4);
        assert!(ln_phi(-40.0).is_finite());
        assert!((ln_phi_diff(-1.0, 1.0) - 0.682_689_5f64.ln()).abs() < 1e-6);
        assert!(ln_phi_diff(30.0, 31.0).is_finite());
        assert!(ln_phi_diff(-31.0, -30.0).is_finite());
        assert!((wilson_hilferty(40.0, 40.0)).abs() < 0.2);
    }

    #[test]
    fn the_tail_series_agrees_with_libm_where_erfc_is_finite() {
        // From 20 (series terms of 1e-11) to where erfc turns subnormal.
        let mut x = 20.0;
        while x < 26.5 {
            let exact = libm::erfc(x).ln();
            let tail = ln_erfc_tail(x);
            assert!(exact.is_finite());
            assert!(
                (tail - exact).abs() <= 1e-12 * exact.abs(),
                "{x}: {tail} {exact}"
            );
            x += 0.125;
        }
        // Past the switch the log stays finite and keeps falling like -x^2.
        assert!(libm::erfc(27.5) == 0.0);
        let (a, b) = (ln_erfc_pos(30.0), ln_erfc_pos(100.0));
        assert!(a.is_finite() && b.is_finite() && b < a);
        assert!((b + 1e4 + (100.0 * std::f64::consts::PI.sqrt()).ln()).abs() < 1e-4);
        // The switch is seamless.
        let below = ln_erfc_pos(ERFC_TAIL_FROM - 1e-9);
        let above = ln_erfc_pos(ERFC_TAIL_FROM);
        assert!((below - above).abs() < 1e-6, "{below} {above}");
    }
}
