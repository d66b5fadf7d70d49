//! Static equilibrium `Q_int(q, 0) - F_ext + Phi_q^T lambda = 0, Phi = 0` by
//! Newton at rest (no damping forces, no damping matrix), with load
//! stepping when the full load fails: the load factor advances by an
//! increment that halves on failure and doubles on success.

use super::newton::{Failure, Newton, Problem};
use super::{Dae, Stats};
use crate::error::{At, Cause, Error};

/// Smallest load increment tried before giving up.
const MIN_LOAD_STEP: f64 = 1.0 / 1024.0;

/// The reason a singular statics matrix gives when no null space names
/// its cause.
const SINGULAR_STATIC: &str = "the structure is a mechanism (a rigid-body motion is not held by any joint), \
     or a constraint is redundant; a mechanism started where its loads have no restoring moment \
     (a pendulum held horizontal) has no equilibrium nearby";

/// Solves for the static equilibrium from `q0`; returns `(q, lambda, stats)`.
pub fn solve_static<D: Dae>(
    dae: &mut D,
    newton: &mut Newton,
    q0: &[f64],
) -> Result<(Vec<f64>, Vec<f64>, Stats), Error> {
    let mut q = q0.to_vec();
    let mut lambda = vec![0.0; dae.n_lambda()];
    if !lambda.is_empty() {
        // Start from the multipliers that hold the full load at rest (the
        // initial acceleration's): a pendulum's only stiffness is its pin's
        // reaction through the joint's curvature `(Phi_q^T lambda)_q`, which
        // zero multipliers leave out of the first tangent, making it
        // singular even where the body hangs at its equilibrium. Zero where
        // that solve fails (the iteration then reports its own cause).
        let mut a = vec![0.0; q.len()];
        let at_rest = vec![0.0; q.len()];
        let solved = newton.initial_acceleration(dae, 0.0, (&q, &at_rest), &mut a, &mut lambda);
        if solved.is_err() || !lambda.iter().all(|l| l.is_finite()) {
            lambda.fill(0.0);
        }
    }
    let (mut q_try, mut l_try) = (q.clone(), lambda.clone());
    let (mut load, mut inc) = (0.0_f64, 1.0_f64);
    let rest = vec![
        0.0;
        if dae.velocity_dependent() {
            q0.len()
        } else {
            0
        }
    ];
    let at = At::STATICS;
    let problem = |load: f64| Problem {
        t: 0.0,
        c_mass: 0.0,
        c_damp: 0.0,
        q_tilde: q0,
        v_tilde: &rest,
        offset: None,
        load,
    };
    while load < 1.0 {
        let target = (load + inc).min(1.0);
        q_try.copy_from_slice(&q);
        l_try.copy_from_slice(&lambda);
        match newton.solve(dae, &problem(target), &mut q_try, &mut l_try) {
            Ok(_) => {
                std::mem::swap(&mut q, &mut q_try);
                std::mem::swap(&mut lambda, &mut l_try);
                load = target;
                inc *= 2.0;
            }
            Err(f @ Failure::Singular) => {
                return Err(newton.error(dae, &q_try, f, at, SINGULAR_STATIC));
            }
            Err(f) if inc <= MIN_LOAD_STEP => {
                // Why Newton failed from the last equilibrium: the tangent
                // there (a free motion makes it singular, to round-off).
                let cause = newton.cause_at(dae, &problem(load), &q, &lambda);
                return Err(Error::NoEquilibrium {
                    load_factor: load,
                    reason: f.at(at, SINGULAR_STATIC, Cause::Unknown).to_string(),
                    cause,
                });
            }
            Err(_) => inc *= 0.5,
        }
    }
    dae.check_state(0.0, &q).map_err(|v| v.at(at))?;
    Ok((q, lambda, newton.stats()))
}
