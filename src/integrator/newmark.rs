//! Implicit Newmark and HHT-alpha integration of the index-3 DAE
//! (formulation section 4), Newton on `(q_{n+1}, lambda_{n+1})` each step:
//!
//! ```text
//! q''_{n+1} = (q_{n+1} - q_n - h q'_n) / (beta h^2) - (1/(2 beta) - 1) q''_n
//! q'_{n+1}  = q'_n + h [ (1 - gamma) q''_n + gamma q''_{n+1} ]
//! M q''_{n+1} + (1 + alpha) f_{n+1} - alpha f_n = 0,   Phi(q_{n+1}) = 0
//! ```
//!
//! with `f = Q_int - F_ext + Phi_q^T lambda`. Newmark is `alpha = 0`:
//! unconditionally stable for `gamma >= 1/2`, `beta >= gamma / 2`, and only
//! first-order accurate when `gamma > 1/2`. HHT-alpha (Hilber, Hughes &
//! Taylor 1977), `alpha in [-1/3, 0]` with `gamma = (1 - 2 alpha) / 2`,
//! `beta = (1 - alpha)^2 / 4`, damps high frequencies and stays second
//! order; `alpha = 0` is the trapezoidal rule.

use super::newton::{Newton, Problem};
use super::{Dae, Stats};
use crate::error::{At, Error};

/// The integration method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Newmark with `beta > 0`, `gamma >= 1/2`.
    Newmark {
        /// `beta`.
        beta: f64,
        /// `gamma`.
        gamma: f64,
    },
    /// HHT-alpha with `alpha in [-1/3, 0]`.
    Hht {
        /// `alpha` (<= 0).
        alpha: f64,
    },
}

impl Method {
    /// `(beta, gamma, alpha)`.
    pub fn parameters(self) -> (f64, f64, f64) {
        match self {
            Method::Newmark { beta, gamma } => (beta, gamma, 0.0),
            Method::Hht { alpha } => (
                (1.0 - alpha).powi(2) / 4.0,
                (1.0 - 2.0 * alpha) / 2.0,
                alpha,
            ),
        }
    }
}

/// The state handed to the observer after every accepted step (and at t = 0),
/// in the DAE's units.
#[derive(Debug)]
pub struct State<'a> {
    /// Step index (0 = initial state).
    pub step: usize,
    /// Time.
    pub t: f64,
    /// Coordinates.
    pub q: &'a [f64],
    /// Velocities.
    pub v: &'a [f64],
    /// Accelerations.
    pub a: &'a [f64],
    /// Multipliers.
    pub lambda: &'a [f64],
}

const SINGULAR_DYNAMIC: &str =
    "a constraint is redundant or a coordinate carries neither mass nor stiffness";

/// `offset = -alpha / (1 + alpha) f(q, lambda)` on the coordinate rows:
/// the HHT term of the previous state, in the Newton residual scaled by
/// `1 / (1 + alpha)`.
fn hht_offset(
    dae: &mut impl Dae,
    t: f64,
    q: &[f64],
    lambda: &[f64],
    alpha: f64,
    zeros: &[f64],
    offset: &mut [f64],
) {
    dae.residual(t, q, zeros, lambda, 1.0, offset);
    let nq = dae.n_q();
    let c = -alpha / (1.0 + alpha);
    offset[..nq].iter_mut().for_each(|x| *x *= c);
    offset[nq..].fill(0.0);
}

/// Integrates `dae` from the state `(q0, v0)` (consistent with the
/// constraints: see [`super::consistent_initial_state`]) over `steps`
/// steps of size `h`, calling `observe` at t = 0 and after every step. All
/// buffers are allocated before the first step.
#[allow(clippy::too_many_arguments)]
pub fn integrate<D: Dae>(
    dae: &mut D,
    newton: &mut Newton,
    method: Method,
    (q0, v0): (&[f64], &[f64]),
    h: f64,
    steps: usize,
    mut observe: impl FnMut(&State),
) -> Result<Stats, Error> {
    let (nq, nl) = (dae.n_q(), dae.n_lambda());
    let (beta, gamma, alpha) = method.parameters();
    let mut q = q0.to_vec();
    let mut v = v0.to_vec();
    let mut a = vec![0.0; nq];
    let mut lambda = vec![0.0; nl];
    let mut q_tilde = vec![0.0; nq];
    let mut a_prev = vec![0.0; nq];
    let zeros = vec![0.0; nq];
    let mut offset = vec![0.0; if alpha != 0.0 { nq + nl } else { 0 }];
    let mut inertia = vec![0.0; if alpha != 0.0 { nq } else { 0 }];
    let at = |dae: &D, k: usize| At {
        time: dae.physical_time(k as f64 * h),
        step: k,
    };
    dae.check_state(&q).map_err(|v| v.at(at(dae, 0)))?;
    newton
        .initial_acceleration(dae, 0.0, (&q, &v), &mut a, &mut lambda)
        .map_err(|f| f.at(at(dae, 0), SINGULAR_DYNAMIC))?;
    observe(&State {
        step: 0,
        t: 0.0,
        q: &q,
        v: &v,
        a: &a,
        lambda: &lambda,
    });
    let c_mass = 1.0 / (beta * h * h);
    let mut max_step_iterations = 0;
    for k in 1..=steps {
        let t = k as f64 * h;
        if alpha != 0.0 && k == 1 {
            hht_offset(dae, t - h, &q, &lambda, alpha, &zeros, &mut offset);
        }
        // q~ = q_n + h v_n + h^2 (1/2 - beta) a_n; predictor: the
        // acceleration extrapolated linearly, 2 a_n - a_{n-1} (a_n on the
        // first step).
        let w = if k > 1 { 1.0 } else { 0.0 };
        for i in 0..nq {
            q_tilde[i] = q[i] + h * v[i] + h * h * (0.5 - beta) * a[i];
            q[i] = q_tilde[i] + beta * h * h * (a[i] + w * (a[i] - a_prev[i]));
        }
        // The residual M a + (1 + alpha) f - alpha f_n, divided by (1 + alpha).
        let problem = Problem {
            t,
            c_mass: c_mass / (1.0 + alpha),
            q_tilde: &q_tilde,
            offset: (alpha != 0.0).then_some(offset.as_slice()),
            load: 1.0,
        };
        let iterations = newton
            .solve(dae, &problem, &mut q, &mut lambda)
            .map_err(|f| f.at(at(dae, k), SINGULAR_DYNAMIC))?;
        max_step_iterations = max_step_iterations.max(iterations);
        for i in 0..nq {
            let a_new = c_mass * (q[i] - q_tilde[i]);
            v[i] += h * ((1.0 - gamma) * a[i] + gamma * a_new);
            a_prev[i] = a[i];
            a[i] = a_new;
        }
        if alpha != 0.0 {
            // The next step's HHT term from this step's converged equation
            // `M a / (1 + alpha) + f_{n+1} + offset_n = 0`, instead of one
            // more residual: f_{n+1} = -M a_{n+1} / (1 + alpha) - offset_n.
            dae.inertia(&a, &mut inertia);
            let c = -alpha / (1.0 + alpha);
            for (o, m) in offset[..nq].iter_mut().zip(&inertia) {
                *o = c * (-m / (1.0 + alpha) - *o);
            }
        }
        dae.check_state(&q).map_err(|v| v.at(at(dae, k)))?;
        observe(&State {
            step: k,
            t,
            q: &q,
            v: &v,
            a: &a,
            lambda: &lambda,
        });
    }
    Ok(Stats {
        steps,
        max_step_iterations,
        ..newton.stats()
    })
}
