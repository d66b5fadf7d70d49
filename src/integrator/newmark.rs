//! Implicit Newmark, HHT-alpha and generalized-alpha integration of the
//! index-3 DAE (formulation section 4), Newton on `(q_{n+1}, lambda_{n+1})`
//! each step. Newmark and HHT-alpha:
//!
//! ```text
//! q''_{n+1} = (q_{n+1} - q_n - h q'_n) / (beta h^2) - (1/(2 beta) - 1) q''_n
//! q'_{n+1}  = q'_n + h [ (1 - gamma) q''_n + gamma q''_{n+1} ]
//! M q''_{n+1} + (1 + alpha) f_{n+1} - alpha f_n = 0,   Phi(q_{n+1}) = 0
//! ```
//!
//! with `f = Q_int(q, q') - F_ext + Phi_q^T lambda`, damping forces
//! included (so HHT weights them too). Newton solves for `q_{n+1}`, with
//! `q''_{n+1}` and `q'_{n+1}` from the formulas above:
//! `d q'' / d q = 1 / (beta h^2)`, `d q' / d q = gamma / (beta h)`, the
//! weights of `M` and of the damping matrix `C` in its iteration matrix.
//! Newmark is `alpha = 0`:
//! unconditionally stable for `gamma >= 1/2`, `beta >= gamma / 2`, and only
//! first-order accurate when `gamma > 1/2`. HHT-alpha (Hilber, Hughes &
//! Taylor 1977), `alpha in [-1/3, 0]` with `gamma = (1 - 2 alpha) / 2`,
//! `beta = (1 - alpha)^2 / 4`, damps high frequencies and stays second
//! order; `alpha = 0` is the trapezoidal rule.
//!
//! Generalized-alpha (Chung & Hulbert 1993) in the form of Arnold & Bruls
//! (2007) for index-3 DAEs: the equations hold at `t_{n+1}` exactly, and
//! the Newmark formulas above run on an *algorithmic* acceleration `a`,
//!
//! ```text
//! M q''_{n+1} + f_{n+1} = 0,   Phi(q_{n+1}) = 0,
//! (1 - alpha_m) a_{n+1} + alpha_m a_n = (1 - alpha_f) q''_{n+1} + alpha_f q''_n,
//! ```
//!
//! with, for the spectral radius `rho_inf in [0, 1]` at infinite `omega h`,
//! `alpha_m = (2 rho - 1)/(rho + 1)`, `alpha_f = rho/(rho + 1)`,
//! `gamma = 1/2 - alpha_m + alpha_f`, `beta = (1 - alpha_m + alpha_f)^2 / 4`:
//! second order, with the least low-frequency damping for a given
//! high-frequency damping (at `omega h = 0.088`, the steel cantilever's
//! first mode at h = 1e-3 s, and `rho = 0.9`: period error 6.5e-4, damping
//! ratio 5e-8, against HHT's 7.4e-4 and 4e-6 at the same `rho`). Exudyn's
//! default integrator. It starts from `a_0 = q''_0`, as Exudyn does;
//! Arnold and Bruls show that for index-3 systems this start leaves an O(h)
//! transient in `a` and the multipliers (their remedy is a perturbed start,
//! not implemented) while the positions stay second order (tested on the
//! pinned pendulum, released from rest).

use super::newton::{Newton, Problem};
use super::{Dae, Stats, Unknowns};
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
    /// Generalized-alpha with `rho_inf in [0, 1]`.
    GeneralizedAlpha {
        /// Spectral radius at infinite `omega h` (1: no damping).
        rho_inf: f64,
    },
}

/// A method's coefficients.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// Newmark's `beta`.
    pub beta: f64,
    /// Newmark's `gamma`.
    pub gamma: f64,
    /// Weight of the previous acceleration (generalized-alpha's `alpha_m`).
    pub alpha_m: f64,
    /// Weight of the previous forces (`alpha_f`; HHT's `-alpha`).
    pub alpha_f: f64,
}

impl Method {
    /// Checks the parameters' ranges: `Err((field, message))`, the field
    /// named as in a scene's `solver` section.
    pub fn check(self) -> Result<(), (&'static str, String)> {
        match self {
            Method::Newmark { beta, gamma } => {
                if !(beta.is_finite() && beta > 0.0) {
                    return Err((
                        "newmark.beta",
                        format!("must be a finite number > 0, got {beta}"),
                    ));
                }
                if !(gamma >= 0.5 && 2.0 * beta >= gamma) {
                    return Err((
                        "newmark",
                        format!(
                            "beta = {beta}, gamma = {gamma} is not unconditionally stable: \
                             need gamma >= 1/2 and beta >= gamma / 2 (e.g. beta = 0.3025, gamma = 0.6)"
                        ),
                    ));
                }
            }
            Method::Hht { alpha } if !(-1.0 / 3.0..=0.0).contains(&alpha) => {
                return Err(("hht.alpha", format!("must lie in [-1/3, 0], got {alpha}")));
            }
            Method::GeneralizedAlpha { rho_inf } if !(0.0..=1.0).contains(&rho_inf) => {
                return Err((
                    "generalized_alpha.rho_inf",
                    format!("must lie in [0, 1], got {rho_inf}"),
                ));
            }
            _ => {}
        }
        Ok(())
    }

    /// `beta`, `gamma`, `alpha_m`, `alpha_f`.
    pub fn coefficients(self) -> Coefficients {
        match self {
            Method::Newmark { beta, gamma } => Coefficients {
                beta,
                gamma,
                alpha_m: 0.0,
                alpha_f: 0.0,
            },
            Method::Hht { alpha } => Coefficients {
                beta: (1.0 - alpha).powi(2) / 4.0,
                gamma: (1.0 - 2.0 * alpha) / 2.0,
                alpha_m: 0.0,
                alpha_f: -alpha,
            },
            Method::GeneralizedAlpha { rho_inf: rho } => {
                let alpha_m = (2.0 * rho - 1.0) / (rho + 1.0);
                let alpha_f = rho / (rho + 1.0);
                Coefficients {
                    beta: (1.0 - alpha_m + alpha_f).powi(2) / 4.0,
                    gamma: 0.5 - alpha_m + alpha_f,
                    alpha_m,
                    alpha_f,
                }
            }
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

/// `offset = weight f(q, v, lambda)` on the coordinate rows, with `weight =
/// -alpha / (1 + alpha)`: the HHT term of the previous state (damping
/// forces included), in the Newton residual scaled by `1 / (1 + alpha)`.
fn hht_offset(
    dae: &mut impl Dae,
    t: f64,
    (q, v, lambda): (&[f64], &[f64], &[f64]),
    weight: f64,
    zeros: &[f64],
    offset: &mut [f64],
) {
    let x = Unknowns {
        q,
        v,
        a: zeros,
        lambda,
    };
    dae.residual(t, &x, 1.0, offset);
    let nq = dae.n_q();
    offset[..nq].iter_mut().for_each(|x| *x *= weight);
    offset[nq..].fill(0.0);
}

/// Integrates `dae` from the state `(q0, v0)` (consistent with the
/// constraints: see [`super::consistent_initial_state`]) over `steps`
/// steps of size `h`, calling `observe` with the DAE and the state at t = 0
/// and after every step. All buffers are allocated before the first step.
#[allow(clippy::too_many_arguments)]
pub fn integrate<D: Dae>(
    dae: &mut D,
    newton: &mut Newton,
    method: Method,
    (q0, v0): (&[f64], &[f64]),
    h: f64,
    steps: usize,
    mut observe: impl FnMut(&D, &State),
) -> Result<Stats, Error> {
    method
        .check()
        .map_err(|(field, message)| Error::invalid(format!("method {field}"), message))?;
    let (nq, nl) = (dae.n_q(), dae.n_lambda());
    let Coefficients {
        beta,
        gamma,
        alpha_m,
        alpha_f,
    } = method.coefficients();
    // HHT weights the forces inside the step equation (an offset of the
    // previous state's forces); generalized-alpha keeps the equation at
    // t_{n+1} and weights the accelerations (a shifted q~).
    let hht = matches!(method, Method::Hht { .. }) && alpha_f != 0.0;
    let generalized = matches!(method, Method::GeneralizedAlpha { .. });
    let mut q = q0.to_vec();
    let mut v = v0.to_vec();
    // Newmark's acceleration: the algorithmic one for generalized-alpha,
    // whose physical q'' is `accel`.
    let mut a = vec![0.0; nq];
    let mut accel = vec![0.0; if generalized { nq } else { 0 }];
    let mut lambda = vec![0.0; nl];
    let mut q_tilde = vec![0.0; nq];
    // The velocity at q = q~ (shifted for generalized-alpha), read only
    // by a velocity-dependent DAE.
    let mut v_tilde = vec![0.0; if dae.velocity_dependent() { nq } else { 0 }];
    let mut shifted = vec![0.0; if generalized { nq } else { 0 }];
    let mut a_prev = vec![0.0; nq];
    let zeros = vec![0.0; nq];
    let mut offset = vec![0.0; if hht { nq + nl } else { 0 }];
    let mut inertia = vec![0.0; if hht { nq } else { 0 }];
    let at = |dae: &D, k: usize| At::step(dae.physical_time(k as f64 * h), k);
    dae.check_state(0.0, &q).map_err(|v| v.at(at(dae, 0)))?;
    newton
        .initial_acceleration(dae, 0.0, (&q, &v), &mut a, &mut lambda)
        .map_err(|f| newton.error(dae, &q, f, at(dae, 0), SINGULAR_DYNAMIC))?;
    if generalized {
        accel.copy_from_slice(&a);
    }
    observe(
        dae,
        &State {
            step: 0,
            t: 0.0,
            q: &q,
            v: &v,
            a: if generalized { &accel } else { &a },
            lambda: &lambda,
        },
    );
    let c_mass = 1.0 / (beta * h * h);
    // q' = v~ + c_damp (q - q~): the damping matrix's weight.
    let c_damp = gamma / (beta * h);
    // q'' = c (q - q~) + d in the step equation (divided by 1 - alpha_f
    // for HHT): c = (1 - alpha_m) / ((1 - alpha_f) beta h^2).
    let c = c_mass * (1.0 - alpha_m) / (1.0 - alpha_f);
    // HHT's weight of the previous state's forces, -alpha / (1 + alpha).
    let weight = alpha_f / (1.0 - alpha_f);
    let mut max_step_iterations = 0;
    for k in 1..=steps {
        let t = k as f64 * h;
        if hht && k == 1 {
            let previous = (q.as_slice(), v.as_slice(), lambda.as_slice());
            hht_offset(dae, t - h, previous, weight, &zeros, &mut offset);
        }
        // q~ = q_n + h v_n + h^2 (1/2 - beta) a_n; predictor: the
        // acceleration extrapolated linearly, 2 a_n - a_{n-1} (a_n on the
        // first step).
        let w = if k > 1 { 1.0 } else { 0.0 };
        for i in 0..nq {
            q_tilde[i] = q[i] + h * v[i] + h * h * (0.5 - beta) * a[i];
            q[i] = q_tilde[i] + beta * h * h * (a[i] + w * (a[i] - a_prev[i]));
        }
        // Generalized-alpha: d = (alpha_m a_n - alpha_f q''_n) / (1 - alpha_f),
        // q'' = c (q - (q~ - d / c)).
        for ((s, &qt), (&ai, &qdd)) in shifted.iter_mut().zip(&q_tilde).zip(a.iter().zip(&accel)) {
            *s = qt - (alpha_m * ai - alpha_f * qdd) / ((1.0 - alpha_f) * c);
        }
        let base = if generalized { &shifted } else { &q_tilde };
        // q'_{n+1} = v_n + h (1 - gamma) a_n + c_damp (q - q~), written
        // about Newton's base q~ (shifted for generalized-alpha).
        for (i, vt) in v_tilde.iter_mut().enumerate() {
            *vt = v[i] + h * (1.0 - gamma) * a[i] + c_damp * (base[i] - q_tilde[i]);
        }
        let problem = Problem {
            t,
            c_mass: c,
            c_damp,
            q_tilde: base,
            v_tilde: &v_tilde,
            offset: hht.then_some(offset.as_slice()),
            load: 1.0,
        };
        let iterations = newton
            .solve(dae, &problem, &mut q, &mut lambda)
            .map_err(|f| newton.error(dae, &q, f, at(dae, k), SINGULAR_DYNAMIC))?;
        max_step_iterations = max_step_iterations.max(iterations);
        for (x, (&qi, &s)) in accel.iter_mut().zip(q.iter().zip(&shifted)) {
            *x = c * (qi - s);
        }
        for i in 0..nq {
            let a_new = c_mass * (q[i] - q_tilde[i]);
            v[i] += h * ((1.0 - gamma) * a[i] + gamma * a_new);
            a_prev[i] = a[i];
            a[i] = a_new;
        }
        if hht {
            // The next step's HHT term from this step's converged equation
            // `M a / (1 + alpha) + f_{n+1} + offset_n = 0`, instead of one
            // more residual: f_{n+1} = -M a_{n+1} / (1 + alpha) - offset_n.
            dae.inertia(&a, &mut inertia);
            for (o, m) in offset[..nq].iter_mut().zip(&inertia) {
                *o = weight * (-m / (1.0 - alpha_f) - *o);
            }
        }
        dae.check_state(t, &q).map_err(|v| v.at(at(dae, k)))?;
        observe(
            dae,
            &State {
                step: k,
                t,
                q: &q,
                v: &v,
                a: if generalized { &accel } else { &a },
                lambda: &lambda,
            },
        );
    }
    Ok(Stats {
        steps,
        max_step_iterations,
        ..newton.stats()
    })
}
