//! Small special functions for the consistency test: the chi-square quantile (inverse of the
//! regularized lower incomplete gamma function, refined by Newton's method from the
//! Wilson–Hilferty approximation) and the two-sided NEES bounds.

use std::f64::consts::PI;

/// The `p`-quantile of the chi-square distribution with `dof` degrees of freedom: the `x` with
/// `P(X <= x) = p`. Accurate to about 1e-12 relative for any `dof > 0`. Returns NaN when
/// `dof <= 0` or `p` lies outside [0, 1]; 0 for `p = 0` and infinity for `p = 1`.
pub fn chi_square_quantile(p: f64, dof: f64) -> f64 {
    if dof.is_nan() || dof <= 0.0 || p.is_nan() || !(0.0..=1.0).contains(&p) {
        return f64::NAN;
    }
    if p == 0.0 {
        return 0.0;
    }
    if p == 1.0 {
        return f64::INFINITY;
    }
    let a = dof / 2.0;
    // Start from Wilson–Hilferty; where it fails (small dof, small p) from the small-x form
    // P(a, x/2) ~ (x/2)^a / Gamma(a + 1).
    let z = normal_quantile(p);
    let c = 2.0 / (9.0 * dof);
    let wh = dof * (1.0 - c + z * c.sqrt()).powi(3);
    let mut x = if wh > 0.0 {
        wh
    } else {
        2.0 * ((p.ln() + ln_gamma(a + 1.0)) / a).exp()
    };
    // Newton's method, kept inside a bracket [lo, hi] of the root (bisection when a step
    // leaves it), so that it converges for every dof and p.
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    let ln_norm = ln_gamma(a) + 2f64.ln();
    for _ in 0..300 {
        let f = lower_regularized_gamma(a, x / 2.0) - p;
        if f == 0.0 {
            break;
        }
        if f < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        // Density of chi-square(dof) at x.
        let density = ((a - 1.0) * (x / 2.0).ln() - x / 2.0 - ln_norm).exp();
        let mut next = x - f / density;
        if !(next > lo && next < hi) {
            next = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * x
            };
        }
        let converged = (next - x).abs() <= 1e-15 * x;
        x = next;
        if converged {
            break;
        }
    }
    x
}

/// Two-sided 95% bounds of the NEES of a `dim`-state estimate averaged over `runs`
/// independent runs: `runs * NEES_avg ~ chi-square(dim * runs)`, so the bounds are the 2.5% and
/// 97.5% quantiles of chi-square(dim * runs) divided by `runs`. NaN for `runs = 0`.
pub fn nees_bounds(runs: usize, dim: usize) -> (f64, f64) {
    let n = runs as f64;
    let dof = (dim * runs) as f64;
    (
        chi_square_quantile(0.025, dof) / n,
        chi_square_quantile(0.975, dof) / n,
    )
}

/// The regularized lower incomplete gamma function P(a, x), a > 0, x >= 0
/// (series for x < a + 1, Lentz's continued fraction otherwise).
fn lower_regularized_gamma(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let log_prefactor = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut ap = a;
        for _ in 0..10_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (sum.ln() + log_prefactor).exp().min(1.0)
    } else {
        const TINY: f64 = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (1.0 - (log_prefactor.exp() * h)).max(0.0)
    }
}

/// ln Gamma(x) for x > 0 (Lanczos, g = 7, nine coefficients; ~1e-15 relative).
fn ln_gamma(x: f64) -> f64 {
    const COEF: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Gamma(x) Gamma(1 - x) = pi / sin(pi x).
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = COEF[0];
    for (i, &c) in COEF.iter().enumerate().skip(1) {
        sum += c / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// The standard normal quantile (Acklam's rational approximation, ~1e-9 relative; the
/// starting point of the Newton iteration, and the BCa percentiles, which need far less).
pub(super) fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.024_25 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.024_25 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// The standard normal distribution function Phi(z) = erfc(-z / sqrt 2) / 2, with erfc from
/// the Chebyshev fit of Numerical Recipes (`erfcc`, relative error below 1.2e-7 everywhere).
pub(super) fn normal_cdf(z: f64) -> f64 {
    let x = -z / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * x.abs());
    let poly = -x * x - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    0.5 * if x >= 0.0 { erfc } else { 2.0 - erfc }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials() {
        for (n, fact) in [(1.0, 1.0), (2.0, 1.0), (5.0, 24.0), (11.0, 3_628_800.0f64)] {
            assert!((ln_gamma(n) - fact.ln()).abs() < 1e-12, "n = {n}");
        }
        assert!((ln_gamma(0.5) - PI.sqrt().ln()).abs() < 1e-12);
    }

    #[test]
    fn quantile_inverts_the_cdf() {
        for dof in [0.5, 1.0, 3.0, 6.0, 17.0, 600.0, 6000.0] {
            for p in [1e-6, 0.025, 0.3, 0.5, 0.9, 0.975, 0.999_999] {
                let x = chi_square_quantile(p, dof);
                let back = lower_regularized_gamma(dof / 2.0, x / 2.0);
                assert!((back - p).abs() < 1e-10 * p.max(1e-3), "dof {dof} p {p}");
            }
        }
    }

    #[test]
    fn normal_cdf_inverts_the_quantile() {
        for p in [1e-6, 0.001, 0.025, 0.3, 0.5, 0.8, 0.975, 0.999] {
            let back = normal_cdf(normal_quantile(p));
            assert!((back - p).abs() < 2e-7 * p.max(1e-3), "p {p}: {back}");
        }
        assert!((normal_cdf(1.959_963_985) - 0.975).abs() < 1e-7);
    }

    #[test]
    fn normal_quantile_known_values() {
        assert!((normal_quantile(0.975) - 1.959_963_985).abs() < 1e-8);
        assert!(normal_quantile(0.5).abs() < 1e-12);
    }

    #[test]
    fn edge_cases() {
        assert_eq!(chi_square_quantile(0.0, 6.0), 0.0);
        assert!(chi_square_quantile(1.0, 6.0).is_infinite());
        assert!(chi_square_quantile(0.5, 0.0).is_nan());
        assert!(chi_square_quantile(1.5, 6.0).is_nan());
    }
}
