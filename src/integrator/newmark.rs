//! Newmark's implicit integrator for the index-3 DAE (formulation section 4):
//!
//! ```text
//! q''_{n+1} = (q_{n+1} - q_n - h q'_n) / (beta h^2) - (1/(2 beta) - 1) q''_n
//! q'_{n+1}  = q'_n + h [ (1 - gamma) q''_n + gamma q''_{n+1} ]
//! ```
//!
//! with Newton on `(q_{n+1}, lambda_{n+1})` each step. Unconditionally
//! stable for `gamma >= 1/2`, `beta >= gamma / 2`; `gamma > 1/2` damps high
//! frequencies (and makes the method first-order accurate).

use super::newton::Newton;
use super::{Dae, Stats};
use crate::error::{At, Error};

/// Newmark parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newmark {
    /// `beta` (> 0).
    pub beta: f64,
    /// `gamma` (>= 1/2).
    pub gamma: f64,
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

/// Integrates `dae` from `q0` at rest over `steps` steps of size `h`,
/// calling `observe` at t = 0 and after every step. All buffers are
/// allocated before the first step.
pub fn integrate<D: Dae>(
    dae: &mut D,
    newton: &mut Newton,
    method: Newmark,
    q0: &[f64],
    h: f64,
    steps: usize,
    mut observe: impl FnMut(&State),
) -> Result<Stats, Error> {
    let (nq, nl) = (dae.n_q(), dae.n_lambda());
    let Newmark { beta, gamma } = method;
    let mut q = q0.to_vec();
    let mut v = vec![0.0; nq];
    let mut a = vec![0.0; nq];
    let mut lambda = vec![0.0; nl];
    let mut q_tilde = vec![0.0; nq];
    let at = |dae: &D, k: usize| At {
        time: dae.physical_time(k as f64 * h),
        step: k,
    };
    dae.check_state(&q).map_err(|v| v.at(at(dae, 0)))?;
    newton
        .initial_acceleration(dae, 0.0, &q, &mut a, &mut lambda)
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
        // q~ = q_n + h v_n + h^2 (1/2 - beta) a_n; predictor a_{n+1} = a_n.
        for i in 0..nq {
            q_tilde[i] = q[i] + h * v[i] + h * h * (0.5 - beta) * a[i];
            q[i] = q_tilde[i] + beta * h * h * a[i];
        }
        let iterations = newton
            .solve(dae, t, c_mass, &q_tilde, 1.0, &mut q, &mut lambda)
            .map_err(|f| f.at(at(dae, k), SINGULAR_DYNAMIC))?;
        max_step_iterations = max_step_iterations.max(iterations);
        for i in 0..nq {
            let a_new = c_mass * (q[i] - q_tilde[i]);
            v[i] += h * ((1.0 - gamma) * a[i] + gamma * a_new);
            a[i] = a_new;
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
