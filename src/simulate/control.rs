//! The truth model of a Monte Carlo flight: open loop (drift), or formation keeping by
//! a per-axis state-feedback law on each UAV's own filter estimate.
//!
//! Per UAV and axis the deviation from the nominal trajectory, d = x - x_nom with
//! x = [p, v, a], obeys d_k = F d_{k-1} + g (u_{k-1} + w) with g = [dt^2/2, dt, 1]: the
//! command u enters through the same channel as the process noise (an acceleration increment
//! over the step). The law is u_{k-1} = -K (x̂_{k-1} - x_nom_{k-1}), x̂ the estimate of that UAV
//! reported by the filter that estimates it. The default K is the discrete LQR gain of (F, g)
//! with the weights of [`LqrWeights::default`].

use crate::model::text::{fixed, number};
use nalgebra::{Matrix3, RowVector3, Vector3};
use serde::Serialize;

/// Cost weights of the per-axis LQR: sum_k d^T diag(position, velocity, acceleration) d +
/// input u^2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LqrWeights {
    /// Weight on the squared position deviation, 1/m^2.
    pub position: f64,
    /// Weight on the squared velocity deviation, s^2/m^2.
    pub velocity: f64,
    /// Weight on the squared acceleration deviation, s^4/m^2.
    pub acceleration: f64,
    /// Weight on the squared command (acceleration increment per step), s^4/m^2.
    pub input: f64,
}

impl Default for LqrWeights {
    /// Bryson's rule: 0.1 m of position, 0.5 m/s of velocity and 2 m/s^2 of acceleration
    /// deviation cost as much as a command of 1 m/s^2 per step.
    fn default() -> Self {
        LqrWeights {
            position: 1.0 / 0.01,
            velocity: 1.0 / 0.25,
            acceleration: 1.0 / 4.0,
            input: 1.0,
        }
    }
}

/// A per-axis state-feedback gain whose closed loop F - g K is stable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Controller {
    /// K = [k_p, k_v, k_a].
    pub gains: [f64; 3],
    /// The spectral radius of F - g K (< 1).
    pub spectral_radius: f64,
}

/// The truth model of a flight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "truth", rename_all = "kebab-case")]
pub enum Truth {
    /// x_k = F x_{k-1} + g w: the UAVs drift away from the nominal formation.
    OpenLoop,
    /// x_k = F x_{k-1} + g (u + w) with u = -K (x̂ - x_nom): the UAVs keep formation.
    FormationKeeping(Controller),
}

impl Truth {
    /// `"open-loop"` or `"formation-keeping"`.
    pub fn name(&self) -> &'static str {
        match self {
            Truth::OpenLoop => "open-loop",
            Truth::FormationKeeping(_) => "formation-keeping",
        }
    }

    /// Formation keeping with the default LQR gain for time step `dt`.
    pub fn formation_keeping(dt: f64) -> Truth {
        Truth::FormationKeeping(Controller::lqr(dt, LqrWeights::default()))
    }
}

/// The largest magnitude of a gain. With `dt` at most 1e3 s (docs/spec.md §1) the entries of
/// F - g K are then below 1e106, so its eigenvalues (bounded by its Frobenius norm, below
/// 1e107) and every product the eigenvalue solver forms (below 1e214) are finite: the
/// spectral radius of any accepted gain is a finite number.
pub const MAX_GAIN: f64 = 1e100;

/// A controller setting that cannot be flown.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControllerError {
    /// Some gain is not a finite number of magnitude at most [`MAX_GAIN`].
    #[error(
        "controller gains must be finite numbers of magnitude at most 1e100, got {}",
        shown(.0)
    )]
    OutOfRange([f64; 3]),
    /// The closed loop is not stable.
    #[error(
        "controller gains {} are unstable with dt = {}: \
         the closed loop F - gK has spectral radius {} (must be below 1)",
        shown(.gains),
        number(*.dt),
        fixed(*.radius, 6)
    )]
    Unstable {
        /// The gains given.
        gains: [f64; 3],
        /// The time step.
        dt: f64,
        /// The spectral radius of F - g K.
        radius: f64,
    },
}

/// `[kp, kv, ka]` in the text form of reports.
fn shown(gains: &[f64; 3]) -> String {
    let k: Vec<String> = gains.iter().map(|x| number(*x)).collect();
    format!("[{}]", k.join(", "))
}

/// F and g of one axis.
fn model(dt: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let f = crate::eval::dynamics::transition(dt);
    (
        Matrix3::from_fn(|r, c| f[r][c]),
        Vector3::new(dt * dt / 2.0, dt, 1.0),
    )
}

impl Controller {
    /// The controller with gains `gains`, refused when they are not finite or the closed loop
    /// is not stable (spectral radius of F - g K >= 1).
    pub fn new(dt: f64, gains: [f64; 3]) -> Result<Controller, ControllerError> {
        if gains
            .iter()
            .any(|k| !(k.is_finite() && k.abs() <= MAX_GAIN))
        {
            return Err(ControllerError::OutOfRange(gains));
        }
        let radius = spectral_radius(dt, gains);
        if radius.is_finite() && radius < 1.0 {
            Ok(Controller {
                gains,
                spectral_radius: radius,
            })
        } else {
            Err(ControllerError::Unstable { gains, dt, radius })
        }
    }

    /// The discrete infinite-horizon LQR gain of (F, g) for `weights`, by iterating the
    /// Riccati equation P = Q + F^T P F - F^T P g (r + g^T P g)^-1 g^T P F to convergence.
    /// Stable for positive weights ((F, g) is controllable).
    pub fn lqr(dt: f64, weights: LqrWeights) -> Controller {
        let (f, g) = model(dt);
        let q = Matrix3::from_diagonal(&Vector3::new(
            weights.position,
            weights.velocity,
            weights.acceleration,
        ));
        let r = weights.input;
        let mut p = q;
        let mut k = RowVector3::zeros();
        for _ in 0..100_000 {
            let pg = p * g;
            k = (g.transpose() * p * f) / (r + g.dot(&pg));
            let next = q + f.transpose() * p * (f - g * k);
            let next = (next + next.transpose()) * 0.5;
            let change = (next - p).abs().max();
            p = next;
            if change <= 1e-13 * p.abs().max() {
                break;
            }
        }
        let gains = [k[0], k[1], k[2]];
        Controller {
            gains,
            spectral_radius: spectral_radius(dt, gains),
        }
    }

    /// The command u = -K d for a deviation d = [p, v, a] of one axis.
    pub fn command(&self, deviation: [f64; 3]) -> f64 {
        -(self.gains[0] * deviation[0]
            + self.gains[1] * deviation[1]
            + self.gains[2] * deviation[2])
    }
}

/// The largest eigenvalue modulus of F - g K.
pub fn spectral_radius(dt: f64, gains: [f64; 3]) -> f64 {
    let (f, g) = model(dt);
    let k = RowVector3::new(gains[0], gains[1], gains[2]);
    let closed = f - g * k;
    closed
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_gain_is_marginal_and_refused() {
        // F alone has the triple eigenvalue 1.
        assert!((spectral_radius(0.1, [0.0; 3]) - 1.0).abs() < 1e-6);
        assert!(matches!(
            Controller::new(0.1, [0.0; 3]),
            Err(ControllerError::Unstable { .. })
        ));
        assert!(matches!(
            Controller::new(0.1, [f64::NAN, 0.0, 0.0]),
            Err(ControllerError::OutOfRange(_))
        ));
        // The largest gains accepted give a finite radius; a larger one is refused.
        let big = Controller::new(1e3, [MAX_GAIN, -MAX_GAIN, MAX_GAIN]).unwrap_err();
        let ControllerError::Unstable { radius, .. } = big else {
            panic!("{big:?}")
        };
        assert!(radius.is_finite() && radius > 1.0, "{radius}");
        assert!(matches!(
            Controller::new(0.1, [1.7e308, 0.0, 0.0]),
            Err(ControllerError::OutOfRange(_))
        ));
    }

    #[test]
    fn deadbeat_gain_has_radius_zero() {
        // Place all three poles at 0: the characteristic polynomial of F - gK is z^3.
        // With dt = 1, F - gK has trace 3 - (k_p/2 + k_v + k_a) and the other coefficients
        // follow; solving for z^3 gives K = [1, 1.5, 1] (checked by the eigenvalues here).
        let c = Controller::new(1.0, [1.0, 1.5, 1.0]).expect("stable");
        assert!(c.spectral_radius < 1e-4, "{}", c.spectral_radius);
    }

    #[test]
    fn lqr_is_stable_and_a_fixed_point() {
        let dt = 0.1;
        let w = LqrWeights::default();
        let c = Controller::lqr(dt, w);
        assert!(c.spectral_radius < 1.0, "{c:?}");
        assert!(Controller::new(dt, c.gains).is_ok());
        // The LQR gain minimises the quadratic cost: perturbing it raises the cost of a
        // deviation flown to rest from a unit position error.
        let cost = |gains: [f64; 3]| {
            let (f, g) = model(dt);
            let k = RowVector3::new(gains[0], gains[1], gains[2]);
            let mut d = Vector3::new(1.0, 0.0, 0.0);
            let mut j = 0.0;
            for _ in 0..20_000 {
                let u = -(k * d)[0];
                j += w.position * d[0] * d[0]
                    + w.velocity * d[1] * d[1]
                    + w.acceleration * d[2] * d[2]
                    + w.input * u * u;
                d = f * d + g * u;
            }
            j
        };
        let best = cost(c.gains);
        for i in 0..3 {
            for s in [0.9, 1.1] {
                let mut g = c.gains;
                g[i] *= s;
                assert!(cost(g) > best, "gain {i} scaled by {s}");
            }
        }
    }

    #[test]
    fn command_is_minus_k_d() {
        let c = Controller {
            gains: [1.0, 2.0, 3.0],
            spectral_radius: 0.5,
        };
        assert_eq!(c.command([1.0, -1.0, 2.0]), -(1.0 - 2.0 + 6.0));
    }
}
