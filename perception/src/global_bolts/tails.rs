//! Tail probabilities the head fit scores with: the log of the standard normal CDF and of
//! its differences far into both tails (the height's flat prior marginalised in closed
//! form), and the Wilson-Hilferty normal score of a chi-square value.

/// Wilson-Hilferty normal score of a chi-square value with `dof` degrees of freedom.
pub(super) fn wilson_hilferty(chi2: f64, dof: f64) -> f64 {
    let s = 2.0 / (9.0 * dof);
    ((chi2 / dof).cbrt() - (1.0 - s)) / s.sqrt()
}

/// `ln erfc(x)` for `x >= 0` (Numerical Recipes' Chebyshev fit, relative error < 1.2e-7),
/// without underflow.
fn ln_erfc_pos(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.5 * x);
    let poly = -1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    t.ln() - x * x + poly
}

/// `ln Phi(x)`, the standard normal CDF, without underflow.
fn ln_phi(x: f64) -> f64 {
    let y = -x / std::f64::consts::SQRT_2;
    if y >= 0.0 {
        ln_erfc_pos(y) - std::f64::consts::LN_2
    } else {
        // Phi(x) = 1 - 0.5 erfc(x / sqrt 2).
        (1.0 - 0.5 * ln_erfc_pos(-y).exp()).ln()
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
}
