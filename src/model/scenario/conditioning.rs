//! The conditioning of a scenario: its precision spread, the bounds up to which the covariance
//! analysis is trusted in float64, and the check that refuses or warns about a scenario beyond
//! them (docs/model.md#precision).

use super::raw::RawScenario;
use super::types::{Agent, Dynamics, SensorCatalogue, SensorKind};
use crate::model::location::{ErrorSite, FileError};
use crate::model::text;

/// The largest accepted precision spread (see [`precision_spread`]): up to it every number is
/// finite and the fast evaluator and the reference analysis agree to about 2e-3 relative or
/// better (measured: docs/model.md#the-accuracy-sweep). Above it scenarios are refused.
pub const PRECISION_SPREAD_LIMIT: f64 = 1e11;
/// The precision spread up to which both analyses agree to 1e-6 relative (about 4e-7 at it);
/// between it and [`PRECISION_SPREAD_LIMIT`] a scenario is accepted with a warning that says
/// how far its numbers can be trusted.
pub const PRECISION_SPREAD_ACCURATE: f64 = 1e7;
/// The weight of the velocity and acceleration terms (`dt^4`) of [`precision_spread`]: states
/// a measurement resolves only through the motion model lose precision about 1e4 times faster
/// per unit of spread than the measured positions (measured: docs/model.md#the-accuracy-sweep).
pub const RATE_SPREAD_WEIGHT: f64 = 1e5;

/// The precision spread of a scenario:
/// `max(initial_variance * max(1, w dt^4), w q dt^4) / r_min` with w = [`RATE_SPREAD_WEIGHT`],
/// `initial_variance` the largest agent's, q = `accel_noise` and r_min the smallest
/// measurement variance (the top level of the most accurate sensor type). A measurement with
/// variance r_min brings the variance of a position, velocity or acceleration down, within a
/// few epochs, from its prior (about `initial_variance`, or the `q dt^4` the process noise adds
/// to a position per epoch) to about `r_min`, `r_min / dt^2` or `r_min / dt^4`; the covariance
/// analysis computes that fall as a difference of numbers near the prior and loses about
/// 1e-14 of it per unit of `initial_variance / r_min` (positions), about 1e-10 per unit of
/// `initial_variance dt^4 / r_min` or `q dt^4 / r_min` (velocities and accelerations).
/// Scenarios above [`PRECISION_SPREAD_LIMIT`] are refused, those above
/// [`PRECISION_SPREAD_ACCURATE`] accepted with a warning (docs/model.md#precision).
pub fn precision_spread(
    initial_variance: f64,
    dynamics: &Dynamics,
    sensors: &SensorCatalogue,
) -> f64 {
    let (from_prior, from_noise) = spread_terms(initial_variance, dynamics, sensors);
    from_prior.max(from_noise)
}

/// The two terms of [`precision_spread`]: from the initial variance, from the process noise.
fn spread_terms(
    initial_variance: f64,
    dynamics: &Dynamics,
    sensors: &SensorCatalogue,
) -> (f64, f64) {
    let rate = RATE_SPREAD_WEIGHT * dynamics.dt.powi(4);
    let r_min = smallest_measurement_variance(sensors).1;
    (
        initial_variance * rate.max(1.0) / r_min,
        dynamics.accel_noise * rate / r_min,
    )
}

/// The sensor type whose top level has the smallest variance, and that variance.
fn smallest_measurement_variance(sensors: &SensorCatalogue) -> (SensorKind, f64) {
    SensorKind::ALL
        .into_iter()
        .map(|k| {
            let t = sensors.get(k);
            (k, t.variance(t.max_level()))
        })
        .fold((SensorKind::Gnss, f64::INFINITY), |a, b| {
            if b.1 < a.1 { b } else { a }
        })
}

/// Refuses a scenario whose precision spread exceeds [`PRECISION_SPREAD_LIMIT`], naming the key
/// of its larger term (the agent with the largest initial variance, or `dynamics.accel_noise`)
/// and the keys it is weighed against; warns, naming the same keys, above
/// [`PRECISION_SPREAD_ACCURATE`].
pub(super) fn precision_spread_within_limit(
    site: &ErrorSite,
    raw: &RawScenario,
    dynamics: &Dynamics,
    agents: &[Agent],
    sensors: &SensorCatalogue,
    warnings: &mut Vec<FileError>,
) -> Result<(), FileError> {
    // The first agent with the largest initial variance.
    let Some((i, agent)) = agents.iter().enumerate().reduce(|best, x| {
        if x.1.initial_variance > best.1.initial_variance {
            x
        } else {
            best
        }
    }) else {
        return Ok(());
    };
    let (from_prior, from_noise) = spread_terms(agent.initial_variance, dynamics, sensors);
    let spread = from_prior.max(from_noise);
    if spread <= PRECISION_SPREAD_ACCURATE {
        return Ok(());
    }
    let (kind, r_min) = smallest_measurement_variance(sensors);
    let t = sensors.get(kind);
    let (key, span, what, formula) = if from_prior >= from_noise {
        (
            format!("agent[{}].initial_variance", i + 1),
            raw.agent[i].get_ref().initial_variance.span(),
            text::number(agent.initial_variance),
            "initial_variance * max(1, 1e5 dt^4)",
        )
    } else {
        (
            "dynamics.accel_noise".to_string(),
            raw.dynamics.accel_noise.span(),
            text::number(dynamics.accel_noise),
            "1e5 accel_noise * dt^4",
        )
    };
    let weighed = format!(
        "{what} with dynamics.dt = {} and sensors.{}.reference_variance = {} ({r_min:.2e} at \
         level {}): {formula} / smallest measurement variance is {spread:.1e}",
        text::number(dynamics.dt),
        kind.key(),
        text::number(t.reference_variance),
        t.max_level(),
    );
    if spread <= PRECISION_SPREAD_LIMIT {
        warnings.push(site.at(
            key,
            span,
            format!(
                "{weighed}, above {PRECISION_SPREAD_ACCURATE:.0e}: the covariance analysis is \
                 trusted there only to about {:.0e} relative (1e-6 up to \
                 {PRECISION_SPREAD_ACCURATE:.0e}; docs/model.md, \"Precision\")",
                trusted_to(spread),
            ),
        ));
        return Ok(());
    }
    Err(site.at(
        key,
        span,
        format!(
            "{weighed}, beyond where the covariance analysis is reliable in float64: at most \
             {PRECISION_SPREAD_LIMIT:.0e} is accepted (docs/spec.md §1; docs/model.md, \
             \"Precision\"); lower it or dt, or raise the reference_variance",
        ),
    ))
}

/// How far the numbers of a scenario with this precision spread are trusted, relative: the
/// agreement of the fast and reference analyses that the sweep measured
/// (docs/model.md#the-accuracy-sweep), rounded up by decade (4.2e-7 at 1e7, 1.1e-5 at 1e8,
/// 3.7e-5 at 1e9, 7.2e-4 at 1e10, 1.7e-3 at 1e11). The tests hold both analyses to it.
pub fn trusted_to(spread: f64) -> f64 {
    if spread <= PRECISION_SPREAD_ACCURATE {
        1e-6
    } else if spread <= 1e8 {
        2e-5
    } else if spread <= 1e9 {
        5e-5
    } else if spread <= 1e10 {
        1e-3
    } else {
        2e-3
    }
}
