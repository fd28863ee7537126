//! The chi-square quantile against table values (Abramowitz & Stegun, NIST).

use coopnav::simulate::{chi_square_quantile, nees_bounds};

#[test]
fn table_values() {
    let table = [
        (1.0, 0.025, 0.000_982_069),
        (1.0, 0.975, 5.023_886),
        (2.0, 0.05, 0.102_586_589), // -2 ln 0.95,
        (2.0, 0.95, 5.991_464_547), // -2 ln 0.05,
        (6.0, 0.025, 1.237_344),
        (6.0, 0.975, 14.449_375),
        (10.0, 0.025, 3.246_973),
        (10.0, 0.975, 20.483_177),
        (30.0, 0.025, 16.790_772),
        (30.0, 0.975, 46.979_242),
        (100.0, 0.025, 74.221_927),
        (100.0, 0.975, 129.561_197),
        (100.0, 0.5, 99.334_129),
    ];
    for (dof, p, expected) in table {
        let x = chi_square_quantile(p, dof);
        assert!(
            ((x - expected) / expected).abs() < 2e-6,
            "chi2({dof}) at {p}: {x}, table {expected}"
        );
    }
}

#[test]
fn nees_bounds_shrink_towards_the_dimension() {
    let (lo1, hi1) = nees_bounds(1, 6);
    assert!((lo1 - 1.237_344).abs() < 1e-5 && (hi1 - 14.449_375).abs() < 1e-4);
    let (lo, hi) = nees_bounds(100, 6);
    // Wilson–Hilferty is very accurate at 600 degrees of freedom.
    let wh = |z: f64| {
        let c: f64 = 2.0 / (9.0 * 600.0);
        600.0 * (1.0 - c + z * c.sqrt()).powi(3) / 100.0
    };
    assert!((lo - wh(-1.959_964)).abs() < 1e-3, "{lo}");
    assert!((hi - wh(1.959_964)).abs() < 1e-3, "{hi}");
    assert!(lo < 6.0 && hi > 6.0 && hi - lo < hi1 - lo1);
}
