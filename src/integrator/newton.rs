//! Newton's method on `(q, lambda)` for one implicit step or one static
//! load level, with the accelerations and velocities tied to the
//! coordinates by `a = c_mass (q - q_tilde)` and
//! `v = v_tilde + c_damp (q - q_tilde)` (Newmark; both coefficients 0 in
//! statics).
//!
//! The iteration matrix `[c_mass M + c_damp C + K_t, Phi_q^T ; Phi_q, 0]` has its
//! constraint rows and columns multiplied by `s` = the largest diagonal
//! entry of the coordinate block, so that its two blocks are of one size
//! whatever the step (for Newmark `s ~ 1/(beta h^2)`); the multiplier
//! unknown is then `lambda / s`. This changes round-off only.

use crate::error::{At, Cause, Error};
use crate::integrator::{Dae, MatrixCoefficients, Unknowns};
use crate::linalg::{BAND_FORCED_LIMIT, LinearSolver, Lu, LuFailure, all_finite, nan_max};

/// Counters every run returns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Accepted time steps (0 in statics).
    pub steps: usize,
    /// Newton iterations (= linear solves) in all steps.
    pub newton_iterations: usize,
    /// Numeric LU factorisations.
    pub factorizations: usize,
    /// Largest number of Newton iterations in one step.
    pub max_step_iterations: usize,
    /// The LU in use, `"band"` or `"sparse"` (see [`LinearSolver`]).
    pub linear_solver: &'static str,
}

/// How often the iteration matrix is refreshed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JacobianPolicy {
    /// Full Newton: assemble and factorise at every iteration.
    Full,
    /// Modified Newton: keep the factorisation across iterations and steps;
    /// refresh within a step when the observed contraction rate exceeds
    /// [`THETA_REFRESH`] (0.5), and before a step when the last one needed
    /// at least [`EVIDENCE_ITERATIONS`] (3) iterations and more than the
    /// average since the last refresh, the refresh's [`REFRESH_COST`]
    /// included; when a solve fails, redo it from the predictor with full
    /// Newton.
    #[default]
    Reuse,
}

/// What a refresh of the iteration matrix (assembly and LU) costs, in
/// Newton iterations (residual and solve): 8.7-11.2 on the paper's beams
/// from n = 30 to 10 000 in two runs of `cargo bench --bench linear_solver`.
///
/// Between steps modified Newton renews its matrix by this cost (the
/// replacement rule of renewal theory): a cycle of `k` solves that took
/// `I` iterations since a refresh has cost `(REFRESH_COST + I) / k` per
/// solve; when the solve just done needed more iterations than that
/// average, keeping the matrix costs more than renewing it, and the next
/// solve refreshes. A matrix that stays good is then kept however long,
/// one that goes stale slowly is renewed before it costs a refresh's
/// worth. A solve that refreshed its matrix itself is not evidence (its
/// matrix is fresh), nor is one that converged in fewer than
/// [`EVIDENCE_ITERATIONS`].
///
/// Counted as iterations + 9.5 refreshes per step over 2 s at h = 1e-3 s
/// (wall times on this shared machine vary more than the differences),
/// this rule with [`THETA_REFRESH`] = 0.5 within a step against the former
/// one (refresh whenever the rate exceeds 0.3, nothing between steps);
/// iterations per step and LUs:
///
/// | case | rate 0.3 | replacement + 0.5 | cost |
/// |---|---|---|---|
/// | cantilever n = 30, generalized-alpha 0.9, tol 1e-10 | 3.365, 398 | 3.470, 267 | -9.8 % |
/// | cantilever n = 120, HHT -0.053, tol 1e-10 | 2.918, 214 | 2.952, 190 | -2.0 % |
/// | cantilever n = 120, default Newmark, tol 1e-10 | 2.074, 24 | 2.067, 27 | +0.3 % |
/// | cantilever n = 120, default Newmark, tol 1e-8 | 1.782, 2 | 1.744, 3 | -1.9 % |
/// | pendulum n = 10, default Newmark, tol 1e-10 | 4.391, 54 | 3.517, 124 | -11.6 % |
/// | pendulum n = 30, generalized-alpha 0.9, tol 1e-10 | 4.782, 186 | 4.168, 223 | -7.7 % |
/// | pendulum n = 120, default Newmark, tol 1e-10 | 3.669, 144 | 3.364, 150 | -6.3 % |
/// | pendulum n = 120, HHT -0.053, tol 1e-8 | 2.526, 122 | 2.357, 125 | -5.0 % |
///
/// Over the 36 combinations of both beams, n = 10, 30, 120, the three
/// integrators and tolerances 1e-10 and 1e-8 the geometric mean cost is
/// 5.3 % lower; two are higher, by 0.3 %. It changes by less than 1 % for
/// a refresh cost taken as 7 or 12 in the rule, or a rate of 0.4 or 0.6.
pub const REFRESH_COST: f64 = 9.5;

/// Iterations a solve must have needed to count as evidence of a stale
/// matrix in the replacement rule ([`REFRESH_COST`]): one that converged
/// within two was as fast as a fresh matrix would have been, and a floor
/// of mixed one- and two-iteration solves otherwise triggers refreshes
/// that cannot help (41 instead of 3 LUs on the n = 120 cantilever at tol
/// 1e-8).
pub const EVIDENCE_ITERATIONS: usize = 3;

/// The smallest Newton tolerance: 1e-15, five times double precision's
/// relative resolution `f64::EPSILON` (2.2e-16). A coordinate of the
/// model's size cannot be resolved more finely, so a smaller tolerance on
/// the increment relative to that size is a setting no run reaches (an
/// input error, not a run-time failure).
pub const MIN_TOLERANCE: f64 = 1e-15;

/// The largest iteration budget per solve: a step or load level that
/// needs more has diverged or stalls (full Newton converges
/// quadratically near a solution; the largest counts measured are 25,
/// the stability suite's far too large step), and a larger budget only
/// delays the error.
pub const MAX_ITERATIONS: usize = 1000;

/// A contraction rate above which the next iteration refreshes the matrix,
/// within a step: from there on each iteration removes less than half of
/// the error.
pub const THETA_REFRESH: f64 = 0.5;
/// A contraction rate at which a modified-Newton solve is abandoned.
const THETA_DIVERGE: f64 = 0.9;

/// The Newton solver with its buffers and factorisation, allocated once.
pub struct Newton {
    tolerance: f64,
    max_iterations: usize,
    policy: JacobianPolicy,
    lu: Lu,
    vals: Vec<f64>,
    rhs: Vec<f64>,
    a: Vec<f64>,
    /// Velocities of the iterate (empty for a velocity-independent DAE).
    v: Vec<f64>,
    /// Start of the current solve, for a restart with full Newton.
    q_start: Vec<f64>,
    lambda_start: Vec<f64>,
    /// Slots of the coordinate-block diagonal.
    diag_slots: Vec<usize>,
    /// Slots of the `Phi_q` and `Phi_q^T` blocks.
    constraint_slots: Vec<usize>,
    /// The factorisation in `lu`: its mass and damping coefficients,
    /// constraint scale and largest position stiffness in physical units
    /// (the measure of a multiplier increment, [`Newton::physical_diagonal`]),
    /// or `None` when there is none usable.
    factored: Option<Factored>,
    /// Refresh the matrix at the next iteration.
    refresh: bool,
    /// The replacement rule's account since the last refresh.
    cycle: Cycle,
    /// Iterations so far (all calls).
    iterations: usize,
}

/// Modified Newton's account since its last refresh (see [`REFRESH_COST`]).
#[derive(Debug, Clone, Copy, Default)]
struct Cycle {
    /// [`Newton`]'s iteration count before the refreshing iteration.
    start: usize,
    /// Solves completed since; the one that refreshed counts as the first.
    solves: usize,
}

impl Cycle {
    /// A cycle starting with a refresh at iteration `iterations + 1`.
    fn renewed(iterations: usize) -> Self {
        Self {
            start: iterations,
            solves: 0,
        }
    }

    /// Counts a converged solve of `iterations` (`total` so far); whether
    /// the next one should refresh (the replacement rule): the solve cost
    /// more than the cycle's average, the refresh included.
    fn close_solve(&mut self, iterations: usize, total: usize) -> bool {
        self.solves += 1;
        let cost = REFRESH_COST + (total - self.start) as f64;
        self.solves > 1
            && iterations >= EVIDENCE_ITERATIONS
            && iterations as f64 * self.solves as f64 > cost
    }
}

/// What [`Newton::factor`] left in the LU, for the next iteration's reuse.
#[derive(Debug, Clone, Copy)]
struct Factored {
    /// The matrix's mass and damping coefficients: a step of another size
    /// needs another matrix.
    c_mass: f64,
    c_damp: f64,
    /// The constraint scale `s` of [`Newton::factor`].
    scale: f64,
    /// [`Newton::physical_diagonal`] of the matrix.
    size: f64,
}

/// One nonlinear problem for [`Newton`]: the residual
/// `r(q, v, a, lambda) + offset` at time `t` with `a = c_mass (q - q_tilde)`,
/// `v = v_tilde + c_damp (q - q_tilde)` and the external force scaled by
/// `load`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Problem<'a> {
    pub t: f64,
    pub c_mass: f64,
    pub c_damp: f64,
    pub q_tilde: &'a [f64],
    /// The velocities at `q = q_tilde` (read only by a velocity-dependent DAE).
    pub v_tilde: &'a [f64],
    /// Added to the coordinate rows (HHT's term of the previous state).
    pub offset: Option<&'a [f64]>,
    pub load: f64,
}

/// Outcome of one Newton solve that did not succeed.
#[derive(Debug)]
pub(crate) enum Failure {
    /// The weighted increments of the run's first and last iteration,
    /// and the tolerance.
    NotConverged {
        iterations: usize,
        first: f64,
        last: f64,
        tolerance: f64,
    },
    Singular,
    NonFinite(&'static str),
}

impl Failure {
    /// The user-facing error at `at`; a singular matrix's with what its
    /// analysis found (`cause`, see [`Newton::cause`]) or, when not
    /// analysed, what it usually means for this kind of run
    /// (`singular_reason`).
    pub(crate) fn at(self, at: At, singular_reason: &str, cause: Cause) -> Error {
        match self {
            Failure::NotConverged {
                iterations,
                first,
                last,
                tolerance,
            } => Error::NewtonFailed {
                at,
                iterations,
                first_increment: first,
                increment: last,
                tolerance,
            },
            Failure::Singular => Error::Singular {
                at,
                reason: match cause {
                    Cause::Unknown => singular_reason.to_string(),
                    _ => String::new(),
                },
                cause,
            },
            Failure::NonFinite(what) => Error::NonFinite {
                at,
                what: what.to_string(),
            },
        }
    }
}

impl From<LuFailure> for Failure {
    fn from(_: LuFailure) -> Self {
        Failure::Singular
    }
}

/// Newton's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Tolerance on the weighted increment `max_i |w_i dq_i|` and on the
    /// multipliers' `max_r |w_r d lambda_r| / s` ([`Dae::multiplier_weights`]).
    pub tolerance: f64,
    /// Iteration budget per solve.
    pub max_iterations: usize,
    /// When the matrix is refreshed.
    pub jacobian: JacobianPolicy,
    /// Which LU factorises it.
    pub linear_solver: LinearSolver,
}

impl NewtonOptions {
    /// A finite tolerance of at least [`MIN_TOLERANCE`] and 1 to
    /// [`MAX_ITERATIONS`] iterations, or the invalid field as a scene's
    /// `solver` names it.
    pub fn check(&self) -> Result<(), Error> {
        if !(self.tolerance.is_finite() && self.tolerance >= MIN_TOLERANCE) {
            return Err(Error::invalid(
                "solver.tolerance",
                format!(
                    "must be a finite number >= {MIN_TOLERANCE:e} (an increment relative to the \
                     model's size below that is double precision's round-off), got {}",
                    self.tolerance
                ),
            ));
        }
        if !(1..=MAX_ITERATIONS).contains(&self.max_iterations) {
            return Err(Error::invalid(
                "solver.max_iterations",
                format!(
                    "must be in 1..={MAX_ITERATIONS}, got {} (a step that needs more will not converge: take a smaller step)",
                    self.max_iterations
                ),
            ));
        }
        Ok(())
    }
}

impl Newton {
    /// Buffers and the symbolic LU analysis for `dae`.
    pub fn new(dae: &impl Dae, options: NewtonOptions) -> Result<Self, Error> {
        options.check()?;
        let (nq, nl) = (dae.n_q(), dae.n_lambda());
        // The weights are zipped with the unknowns: a short one would
        // silently leave unknowns out of the test.
        assert_eq!(dae.increment_weights().len(), nq, "increment weights");
        assert_eq!(dae.diagonal_factors().len(), nq, "diagonal factors");
        assert_eq!(dae.multiplier_weights().len(), nl, "multiplier weights");
        let NewtonOptions {
            tolerance,
            max_iterations,
            jacobian: policy,
            linear_solver,
        } = options;
        let p = dae.pattern();
        let n = p.n();
        let lu = Lu::new(p, linear_solver).map_err(|e| match e {
            LuFailure::TooWide { storage, entries } => Error::invalid(
                "solver.linear_solver",
                format!(
                    "\"band\" would store {storage} entries for this system's {entries} \
                     ({}x; at most {BAND_FORCED_LIMIT}x): its unknowns do not form a narrow band \
                     (a body joined to many others?); use \"auto\" or \"sparse\"",
                    storage / entries.max(1)
                ),
            ),
            other => Error::Singular {
                at: At::step(0.0, 0),
                reason: format!("symbolic analysis failed: {other:?}"),
                cause: Cause::Unknown,
            },
        })?;
        Ok(Self {
            tolerance,
            max_iterations,
            policy,
            lu,
            vals: vec![0.0; p.nnz()],
            rhs: vec![0.0; n],
            a: vec![0.0; nq],
            v: vec![0.0; if dae.velocity_dependent() { nq } else { 0 }],
            q_start: vec![0.0; nq],
            lambda_start: vec![0.0; n - nq],
            diag_slots: (0..nq)
                .map(|i| p.slot(i, i).expect("diagonal in pattern"))
                .collect(),
            constraint_slots: p
                .entries()
                .filter(|&(i, j, _)| i >= nq || j >= nq)
                .map(|(_, _, k)| k)
                .collect(),
            factored: None,
            refresh: true,
            cycle: Cycle::default(),
            iterations: 0,
        })
    }

    /// Statistics of the linear algebra so far (steps left at 0).
    pub fn stats(&self) -> Stats {
        Stats {
            newton_iterations: self.iterations,
            factorizations: self.lu.factorizations(),
            linear_solver: self.lu.kind(),
            ..Stats::default()
        }
    }

    /// What the analysis of the iteration matrix last assembled (the one a
    /// factorisation or solve failed on) finds, at the coordinates `q` it
    /// was assembled at. For the error path only: it allocates, and costs
    /// up to a dense SVD ([`crate::linalg::null_space`]).
    pub(crate) fn cause(&self, dae: &impl Dae, q: &[f64]) -> Cause {
        super::diagnose::cause(dae, &self.vals, q)
    }

    /// The error of the failure `f` at `at` of a solve at the coordinates
    /// `q`, a singular matrix's with its [`Newton::cause`] (see
    /// [`Failure::at`] for `reason`).
    pub(crate) fn error(
        &self,
        dae: &impl Dae,
        q: &[f64],
        f: Failure,
        at: At,
        reason: &str,
    ) -> Error {
        let cause = match f {
            Failure::Singular => self.cause(dae, q),
            _ => Cause::Unknown,
        };
        f.at(at, reason, cause)
    }

    /// [`Newton::cause`] of the iteration matrix of `problem` at `(q,
    /// lambda)`, assembled anew (for a solve that did not converge: the
    /// matrix at its start). The next solve refreshes its matrix.
    pub(crate) fn cause_at(
        &mut self,
        dae: &mut impl Dae,
        problem: &Problem,
        q: &[f64],
        lambda: &[f64],
    ) -> Cause {
        let Problem {
            t,
            c_mass,
            c_damp,
            load,
            ..
        } = *problem;
        self.update_rates(q, problem);
        let x = Unknowns {
            q,
            v: &self.v,
            a: &self.a,
            lambda,
        };
        let c = MatrixCoefficients {
            mass: c_mass,
            damping: c_damp,
            stiffness: 1.0,
        };
        dae.iteration_matrix(t, &x, load, c, &mut self.vals);
        self.refresh = true;
        self.factored = None;
        self.cause(dae, q)
    }

    /// Factorises the current `vals` after scaling its constraint blocks;
    /// returns the scale `s`. A failure leaves no usable factorisation.
    fn factor(&mut self) -> Result<f64, Failure> {
        self.factored = None;
        let s = self
            .diag_slots
            .iter()
            .map(|&k| self.vals[k].abs())
            .fold(0.0, nan_max);
        let s = if s > 0.0 && s.is_finite() { s } else { 1.0 };
        for &k in &self.constraint_slots {
            self.vals[k] *= s;
        }
        self.lu.factor(&self.vals)?;
        Ok(s)
    }

    /// The largest position stiffness on the diagonal of `vals`, in
    /// physical units (`g`: [`Dae::diagonal_factors`]); 1 (N/m) if none is
    /// positive and finite, as in the statics of rigid bodies alone, whose
    /// positions have neither mass nor stiffness there: their multiplier
    /// test is then in SI, not relative.
    fn physical_diagonal(&self, g: &[f64]) -> f64 {
        let s = self
            .diag_slots
            .iter()
            .zip(g)
            .map(|(&k, g)| (self.vals[k] * g).abs())
            .fold(0.0, nan_max);
        if s > 0.0 && s.is_finite() { s } else { 1.0 }
    }

    /// Factorises `[c_mass M + c_stiff K_t, Phi_q^T; Phi_q, 0]` at `q` (at
    /// rest, with zero multipliers); returns the constraint scale `s` of
    /// [`Newton::factor`]. Never reused for the steps.
    fn factor_at(
        &mut self,
        dae: &mut impl Dae,
        t: f64,
        q: &[f64],
        (c_mass, c_stiff): (f64, f64),
    ) -> Result<f64, Failure> {
        self.factored = None;
        self.static_matrix(dae, t, q, (c_mass, c_stiff));
        let s = self.factor()?;
        self.factored = None;
        Ok(s)
    }

    /// `[c_mass M + c_stiff K_t, Phi_q^T; Phi_q, 0]` at `q` at rest (no
    /// damping), with zero multipliers, into `vals`.
    fn static_matrix(
        &mut self,
        dae: &mut impl Dae,
        t: f64,
        q: &[f64],
        (mass, stiffness): (f64, f64),
    ) {
        self.lambda_start.fill(0.0);
        self.a.fill(0.0);
        self.v.fill(0.0);
        let x = Unknowns {
            q,
            v: &self.v,
            a: &self.a,
            lambda: &self.lambda_start,
        };
        let c = MatrixCoefficients {
            mass,
            damping: 0.0,
            stiffness,
        };
        dae.iteration_matrix(t, &x, 1.0, c, &mut self.vals);
    }

    /// The coefficients `(c_mass, 1)` of the projection norm `K_t + c_mass M`:
    /// `c_mass` is `1e-9` of the largest diagonal ratio of `K_t` to `M`, so
    /// the norm measures elastic deformation and only separates rigid
    /// motions by their kinetic energy (1 when nothing is elastic).
    fn projection_norm(&mut self, dae: &mut impl Dae, t: f64, q: &[f64]) -> (f64, f64) {
        let mut largest = [0.0; 2];
        for (k, c) in [(1.0, 0.0), (0.0, 1.0)].into_iter().enumerate() {
            self.static_matrix(dae, t, q, c);
            largest[k] = self
                .diag_slots
                .iter()
                .map(|&d| self.vals[d].abs())
                .fold(0.0, nan_max);
        }
        let ratio = largest[1] / largest[0];
        if ratio > 0.0 && ratio.is_finite() {
            (1e-9 * ratio, 1.0)
        } else {
            (1.0, 0.0)
        }
    }

    /// Solves `[A, Phi_q^T; Phi_q, 0] [x; mu] = [f; g]` on the last
    /// [`Newton::factor_at`] (`rhs` holds `[f; g]` and receives `[x; mu]`).
    fn solve_factored(&mut self, nq: usize, s: f64) -> Result<(), Failure> {
        self.rhs[nq..].iter_mut().for_each(|x| *x *= s);
        self.lu.solve_in_place(&mut self.rhs)?;
        self.rhs[nq..].iter_mut().for_each(|x| *x *= s);
        Ok(())
    }

    /// Solves `[M, Phi_q^T; Phi_q, 0] [a; lambda] = [-(Q_int - F_ext); gamma]`
    /// for the initial acceleration and multipliers of a consistent state.
    pub(crate) fn initial_acceleration(
        &mut self,
        dae: &mut impl Dae,
        t: f64,
        state: (&[f64], &[f64]),
        a: &mut [f64],
        lambda: &mut [f64],
    ) -> Result<(), Failure> {
        let (q, v) = state;
        let nq = dae.n_q();
        a.fill(0.0);
        lambda.fill(0.0);
        let s = self.factor_at(dae, t, q, (1.0, 0.0))?;
        let x = Unknowns { q, v, a, lambda };
        dae.residual(t, &x, 1.0, &mut self.rhs);
        self.rhs[..nq].iter_mut().for_each(|x| *x = -*x);
        dae.acceleration_rhs(t, q, v, &mut self.rhs[nq..]);
        if !all_finite(&self.rhs) {
            return Err(Failure::NonFinite(
                "initial forces or acceleration-level constraint terms",
            ));
        }
        self.solve_factored(nq, s)?;
        a.copy_from_slice(&self.rhs[..nq]);
        lambda.copy_from_slice(&self.rhs[nq..]);
        Ok(())
    }

    /// The rates Newton's unknowns `q` imply: `a = c_mass (q - q~)` and
    /// `v = v~ + c_damp (q - q~)`, into the workspace (`v` is empty without
    /// dampers: no pass over the velocities).
    #[inline]
    fn update_rates(&mut self, q: &[f64], problem: &Problem) {
        let (c_mass, c_damp) = (problem.c_mass, problem.c_damp);
        for ((a, &qi), &qt) in self.a.iter_mut().zip(q).zip(problem.q_tilde) {
            *a = c_mass * (qi - qt);
        }
        for (v, (&qi, (&qt, &vt))) in self
            .v
            .iter_mut()
            .zip(q.iter().zip(problem.q_tilde.iter().zip(problem.v_tilde)))
        {
            *v = vt + c_damp * (qi - qt);
        }
    }

    /// Newton on `(q, lambda)` from their given values (the predictor) for
    /// the residual `r(q, v, a, lambda) + offset` with `a = c_mass (q - q_tilde)`
    /// and `v = v_tilde + c_damp (q - q_tilde)`
    /// (`offset` adds to the coordinate rows; HHT uses it, see
    /// [`super::newmark`]). Converged when the weighted increment `|dq|_w`
    /// and the multipliers' `max_r |w_r d lambda_r| / s`
    /// ([`Dae::multiplier_weights`]) are below the tolerance. On success
    /// `q`, `lambda` hold the solution; returns the iterations used.
    pub(crate) fn solve(
        &mut self,
        dae: &mut impl Dae,
        problem: &Problem,
        q: &mut [f64],
        lambda: &mut [f64],
    ) -> Result<usize, Failure> {
        self.q_start.copy_from_slice(q);
        self.lambda_start.copy_from_slice(lambda);
        let full = self.policy == JacobianPolicy::Full;
        let result = match self.iterate(dae, problem, q, lambda, full) {
            Ok(it) => {
                if self.cycle.close_solve(it, self.iterations) && !full {
                    self.refresh = true;
                }
                Ok(it)
            }
            Err((it, Failure::NotConverged { .. } | Failure::NonFinite(_))) if !full => {
                // Modified Newton failed: restart from the predictor with
                // full Newton, whose quadratic convergence reaches where a
                // frozen matrix diverges (large steps, strong nonlinearity).
                q.copy_from_slice(&self.q_start);
                lambda.copy_from_slice(&self.lambda_start);
                self.iterate(dae, problem, q, lambda, true)
                    .map(|more| it + more)
                    .map_err(|(_, f)| f)
            }
            Err((_, f)) => Err(f),
        };
        if result.is_err() {
            // The matrix was last factorised at a diverged iterate: the
            // next solve (statics' smaller load step) must not reuse it,
            // or its tiny increments pass for convergence.
            self.refresh = true;
        }
        result
    }

    /// One Newton run from the current `(q, lambda)`, refreshing the matrix
    /// at every iteration when `full`; on failure returns the iterations
    /// spent and the reason.
    fn iterate(
        &mut self,
        dae: &mut impl Dae,
        problem: &Problem,
        q: &mut [f64],
        lambda: &mut [f64],
        full: bool,
    ) -> Result<usize, (usize, Failure)> {
        let Problem {
            t,
            c_mass,
            c_damp,
            offset,
            load,
            ..
        } = *problem;
        let nq = dae.n_q();
        let mut increment = f64::INFINITY;
        let mut previous = f64::NAN;
        let mut first = f64::NAN;
        for it in 1..=self.max_iterations {
            self.iterations += 1;
            self.update_rates(q, problem);
            let x = Unknowns {
                q,
                v: &self.v,
                a: &self.a,
                lambda,
            };
            dae.residual(t, &x, load, &mut self.rhs);
            if let Some(off) = offset {
                for (r, o) in self.rhs.iter_mut().zip(off) {
                    *r += o;
                }
            }
            if !all_finite(&self.rhs) {
                return Err((it, Failure::NonFinite("residual")));
            }
            // Negated for the solve.
            self.rhs.iter_mut().for_each(|x| *x = -*x);
            let (s, size) = match self.factored {
                Some(f) if f.c_mass == c_mass && f.c_damp == c_damp && !self.refresh && !full => {
                    (f.scale, f.size)
                }
                _ => {
                    let c = MatrixCoefficients {
                        mass: c_mass,
                        damping: c_damp,
                        stiffness: 1.0,
                    };
                    dae.iteration_matrix(t, &x, load, c, &mut self.vals);
                    let size = self.physical_diagonal(dae.diagonal_factors());
                    let scale = self.factor().map_err(|f| (it, f))?;
                    self.factored = Some(Factored {
                        c_mass,
                        c_damp,
                        scale,
                        size,
                    });
                    self.refresh = false;
                    self.cycle = Cycle::renewed(self.iterations - 1);
                    (scale, size)
                }
            };
            self.rhs[nq..].iter_mut().for_each(|x| *x *= s);
            self.lu
                .solve_in_place(&mut self.rhs)
                .map_err(|f| (it, f.into()))?;
            let dq = &self.rhs[..nq];
            for (qi, d) in q.iter_mut().zip(dq) {
                *qi += d;
            }
            increment = weighted_max(dq, dae.increment_weights());
            // The multipliers' increment, as the coordinate change the
            // force change would cause (over the largest position
            // stiffness, in SI) relative to the model, the same number on
            // every path: a stale Phi_q can leave lambda wrong while q has
            // converged.
            let weights = dae.multiplier_weights();
            for ((l, x), w) in lambda.iter_mut().zip(&self.rhs[nq..]).zip(weights) {
                let dl = s * x;
                *l += dl;
                increment = nan_max(increment, (w * dl / size).abs());
            }
            if !increment.is_finite() {
                return Err((it, Failure::NonFinite("Newton increment")));
            }
            if increment <= self.tolerance {
                return Ok(it);
            }
            if it == 1 {
                first = increment;
            } else {
                // Contraction rate of this solve. It decides when to refresh,
                // not when to stop: a rate measured on the first increments
                // underestimates slowly contracting error components, and
                // stopping on `theta / (1 - theta) |dq|` was measured to leave
                // errors that accumulate over steps far above the tolerance.
                let theta = increment / previous;
                if theta >= THETA_DIVERGE && !full {
                    return Err((it, self.not_converged(it, first, increment)));
                }
                if theta > THETA_REFRESH {
                    self.refresh = true;
                }
            }
            previous = increment;
        }
        let it = self.max_iterations;
        Err((it, self.not_converged(it, first, increment)))
    }

    /// The failure of a run of `iterations` whose increments went from
    /// `first` to `last`.
    fn not_converged(&self, iterations: usize, first: f64, last: f64) -> Failure {
        Failure::NotConverged {
            iterations,
            first,
            last,
            tolerance: self.tolerance,
        }
    }
}

/// `max_i |w_i x_i|` (NaN when any term is), in four independent lanes: a
/// single running maximum is a chain of dependent comparisons as long as
/// the vector (measured: 0.7 us of a 10 us Newton iteration at 488
/// unknowns).
fn weighted_max(x: &[f64], w: &[f64]) -> f64 {
    let mut lanes = [0.0_f64; 4];
    let (xc, wc) = (x.chunks_exact(4), w.chunks_exact(4));
    let tail = xc.remainder().iter().zip(wc.remainder());
    for (x4, w4) in xc.zip(wc) {
        for k in 0..4 {
            lanes[k] = nan_max(lanes[k], (x4[k] * w4[k]).abs());
        }
    }
    tail.fold(lanes.into_iter().fold(0.0, nan_max), |m, (x, w)| {
        nan_max(m, (x * w).abs())
    })
}

/// How far an initial state was from the constraints, in the DAE's units:
/// the largest `|Phi|` and `|Phi_q v + Phi_t|` before projection, each
/// with its constraint row.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Projection {
    /// Largest position-level residual before projection, and its row.
    pub position: (f64, usize),
    /// Largest velocity-level residual before projection (after the
    /// positions were projected), and its row.
    pub velocity: (f64, usize),
}

/// `(max |x_r|, r)`; the first NaN and its row when there is one.
fn largest(x: &[f64]) -> (f64, usize) {
    if let Some(r) = x.iter().position(|y| y.is_nan()) {
        return (f64::NAN, r);
    }
    x.iter().enumerate().fold(
        (0.0, 0),
        |m, (r, y)| if y.abs() > m.0 { (y.abs(), r) } else { m },
    )
}

/// Makes `(q, v)` consistent with the constraints at time `t`: positions
/// by the projection iterated to convergence,
///
/// ```text
/// [K_t + c M, Phi_q^T; Phi_q, 0] [dq; mu] = [0; -Phi(q, t)],   q += dq,
/// ```
///
/// (Newton steps until the weighted increment is below the tolerance),
/// then velocities by one solve of the same system with
/// `-(Phi_q v + Phi_t)`. The norm `K_t + c M` with a tiny `c` (`1e-9` of
/// the ratio of the largest diagonals of `K_t` and `M`) makes the correction the least *elastic*
/// one: a beam attached to moving bodies starts moving rigidly with them
/// where it can, instead of being kicked into vibration, and rigid bodies
/// take the correction of least kinetic energy. Returns the
/// residuals it removed; a state consistent to round-off moves by
/// round-off only.
pub fn consistent_initial_state<D: Dae>(
    dae: &mut D,
    newton: &mut Newton,
    t: f64,
    q: &mut [f64],
    v: &mut [f64],
) -> Result<Projection, Error> {
    let at0 = At::step(dae.physical_time(t), 0);
    let (nq, n) = (dae.n_q(), dae.n_q() + dae.n_lambda());
    let mut p = Projection::default();
    if n == nq {
        return Ok(p);
    }
    let fail = |newton: &Newton, dae: &D, q: &[f64], f: Failure| {
        newton.error(
            dae,
            q,
            f,
            at0.clone(),
            "the constraint Jacobian is singular at the initial state",
        )
    };
    let mut phi = vec![0.0; n];
    let zeros = vec![0.0; n];
    for it in 0..=newton.max_iterations {
        // At rest: only the constraint rows are read.
        let x = Unknowns {
            q,
            v: &zeros[..nq],
            a: &zeros[..nq],
            lambda: &zeros[nq..],
        };
        dae.residual(t, &x, 0.0, &mut phi);
        let (violation, row) = largest(&phi[nq..]);
        if it == 0 {
            p.position = (violation, row);
        }
        if violation.is_nan() {
            return Err(Error::NonFinite {
                at: at0,
                what: format!(
                    "constraint residual of row {row} at the initial state (a joint's point or a driver's value)"
                ),
            });
        }
        if violation == 0.0 {
            break;
        }
        if it == newton.max_iterations {
            return Err(Error::Inconsistent {
                violation,
                iterations: it,
            });
        }
        let norm = newton.projection_norm(dae, t, q);
        let s = newton
            .factor_at(dae, t, q, norm)
            .map_err(|f| fail(newton, dae, q, f))?;
        newton.rhs[..nq].fill(0.0);
        for (r, x) in newton.rhs[nq..].iter_mut().zip(&phi[nq..]) {
            *r = -x;
        }
        newton
            .solve_factored(nq, s)
            .map_err(|f| fail(newton, dae, q, f))?;
        let dq = &newton.rhs[..nq];
        for (qi, d) in q.iter_mut().zip(dq) {
            *qi += d;
        }
        if weighted_max(dq, dae.increment_weights()) <= newton.tolerance {
            break;
        }
    }
    dae.constraint_rate(t, q, v, &mut phi[nq..]);
    if !all_finite(&phi[nq..]) {
        return Err(Error::NonFinite {
            at: at0,
            what: "the initial velocity-level constraint residual (a velocity or driver rate)"
                .to_string(),
        });
    }
    p.velocity = largest(&phi[nq..]);
    if p.velocity.0 > 0.0 {
        let norm = newton.projection_norm(dae, t, q);
        let s = newton
            .factor_at(dae, t, q, norm)
            .map_err(|f| fail(newton, dae, q, f))?;
        newton.rhs[..nq].fill(0.0);
        for (r, x) in newton.rhs[nq..].iter_mut().zip(&phi[nq..]) {
            *r = -x;
        }
        newton
            .solve_factored(nq, s)
            .map_err(|f| fail(newton, dae, q, f))?;
        for (vi, dv) in v.iter_mut().zip(&newton.rhs[..nq]) {
            *vi += dv;
        }
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn increment_and_violation_measures_see_nan() {
        let w = [1.0; 7];
        let mut x = [1e-3, -2e-3, 5e-4, 0.0, 1e-9, -3e-3, 2e-3];
        assert_eq!(weighted_max(&x, &w), 3e-3);
        // In a lane and in the tail: f64::max would drop either.
        for k in [1, 6] {
            let keep = x[k];
            x[k] = f64::NAN;
            assert!(weighted_max(&x, &w).is_nan(), "NaN at {k}");
            x[k] = keep;
        }
        assert!(nan_max(f64::NAN, 1.0).is_nan() && nan_max(1.0, f64::NAN).is_nan());
        assert_eq!(largest(&[0.5, -2.0, 1.0]), (2.0, 1));
        let (v, r) = largest(&[0.5, f64::NAN, 3.0]);
        assert!(v.is_nan() && r == 1);
    }
}
