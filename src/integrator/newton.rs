//! Newton's method on `(q, lambda)` for one implicit step or one static
//! load level, with the accelerations tied to the coordinates by
//! `a = c_mass (q - q_tilde)` (Newmark; `c_mass = 0` in statics).
//!
//! The iteration matrix `[c_mass M + K_t, Phi_q^T ; Phi_q, 0]` has its
//! constraint rows and columns multiplied by `s` = the largest diagonal
//! entry of the coordinate block, so that its two blocks are of one size
//! whatever the step (for Newmark `s ~ 1/(beta h^2)`); the multiplier
//! unknown is then `lambda / s`. This changes round-off only.

use crate::error::{At, Error};
use crate::integrator::Dae;
use crate::linalg::{LuFailure, SparseLu};

/// Counters every run returns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Accepted time steps (0 in statics).
    pub steps: usize,
    /// Newton iterations (= linear solves) in all steps.
    pub newton_iterations: usize,
    /// Numeric LU factorisations.
    pub factorizations: usize,
    /// Symbolic LU analyses (once per run).
    pub symbolic_analyses: usize,
    /// Largest number of Newton iterations in one step.
    pub max_step_iterations: usize,
}

/// The Newton solver with its buffers and factorisation, allocated once.
pub struct Newton {
    tolerance: f64,
    max_iterations: usize,
    lu: SparseLu,
    vals: Vec<f64>,
    rhs: Vec<f64>,
    a: Vec<f64>,
    /// Slots of the coordinate-block diagonal.
    diag_slots: Vec<usize>,
    /// Slots of the `Phi_q` and `Phi_q^T` blocks.
    constraint_slots: Vec<usize>,
    /// Iterations so far (all calls).
    iterations: usize,
}

/// Outcome of one Newton solve that did not succeed.
#[derive(Debug)]
pub(crate) enum Failure {
    NotConverged { iterations: usize, increment: f64 },
    Singular,
    NonFinite(&'static str),
}

impl Failure {
    /// The user-facing error at `at`.
    pub(crate) fn at(self, at: At, singular_reason: &str) -> Error {
        match self {
            Failure::NotConverged {
                iterations,
                increment,
            } => Error::NewtonFailed {
                at,
                iterations,
                increment,
            },
            Failure::Singular => Error::Singular {
                at,
                reason: singular_reason.to_string(),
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

impl Newton {
    /// Buffers and symbolic LU analysis for `dae`; tolerance on the weighted
    /// increment `max_i |w_i dq_i|` and iteration budget per solve.
    pub fn new(dae: &impl Dae, tolerance: f64, max_iterations: usize) -> Result<Self, Error> {
        let p = dae.pattern();
        let (nq, n) = (dae.n_q(), p.n());
        let lu = SparseLu::new(p).map_err(|e| Error::Singular {
            at: At { time: 0.0, step: 0 },
            reason: format!("symbolic analysis failed: {e:?}"),
        })?;
        Ok(Self {
            tolerance,
            max_iterations,
            lu,
            vals: vec![0.0; p.nnz()],
            rhs: vec![0.0; n],
            a: vec![0.0; nq],
            diag_slots: (0..nq)
                .map(|i| p.slot(i, i).expect("diagonal in pattern"))
                .collect(),
            constraint_slots: p
                .entries()
                .filter(|&(i, j, _)| i >= nq || j >= nq)
                .map(|(_, _, k)| k)
                .collect(),
            iterations: 0,
        })
    }

    /// Statistics of the linear algebra so far (steps left at 0).
    pub fn stats(&self) -> Stats {
        Stats {
            newton_iterations: self.iterations,
            factorizations: self.lu.factorizations(),
            symbolic_analyses: 1,
            ..Stats::default()
        }
    }

    /// Factorises the current `vals` after scaling its constraint blocks;
    /// returns the scale `s`.
    fn factor(&mut self) -> Result<f64, Failure> {
        let s = self
            .diag_slots
            .iter()
            .map(|&k| self.vals[k].abs())
            .fold(0.0, f64::max);
        let s = if s > 0.0 && s.is_finite() { s } else { 1.0 };
        for &k in &self.constraint_slots {
            self.vals[k] *= s;
        }
        self.lu.factor(&self.vals)?;
        Ok(s)
    }

    /// Solves `[M, Phi_q^T; Phi_q, 0] [a; lambda] = [-(Q_int - F_ext); 0]`
    /// for the consistent initial acceleration of a state at rest (where the
    /// acceleration right-hand side of scleronomic constraints vanishes).
    pub(crate) fn initial_acceleration(
        &mut self,
        dae: &mut impl Dae,
        t: f64,
        q: &[f64],
        a: &mut [f64],
        lambda: &mut [f64],
    ) -> Result<(), Failure> {
        let nq = dae.n_q();
        a.fill(0.0);
        lambda.fill(0.0);
        dae.residual(t, q, a, lambda, 1.0, &mut self.rhs);
        dae.iteration_matrix(t, q, lambda, 1.0, 0.0, &mut self.vals);
        let s = self.factor()?;
        self.rhs.iter_mut().for_each(|x| *x = -*x);
        self.rhs[nq..].fill(0.0);
        self.lu.solve_in_place(&mut self.rhs)?;
        a.copy_from_slice(&self.rhs[..nq]);
        for (l, x) in lambda.iter_mut().zip(&self.rhs[nq..]) {
            *l = s * x;
        }
        Ok(())
    }

    /// Newton on `(q, lambda)` from their given values (the predictor) until
    /// the weighted increment is below the tolerance. On success `q`,
    /// `lambda` hold the solution and the accelerations are
    /// `c_mass (q - q_tilde)`; returns the iterations used.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve(
        &mut self,
        dae: &mut impl Dae,
        t: f64,
        c_mass: f64,
        q_tilde: &[f64],
        load: f64,
        q: &mut [f64],
        lambda: &mut [f64],
    ) -> Result<usize, Failure> {
        let nq = dae.n_q();
        let mut increment = f64::INFINITY;
        for it in 1..=self.max_iterations {
            self.iterations += 1;
            for ((a, &qi), &qt) in self.a.iter_mut().zip(q.iter()).zip(q_tilde) {
                *a = c_mass * (qi - qt);
            }
            dae.residual(t, q, &self.a, lambda, load, &mut self.rhs);
            if !self.rhs.iter().all(|x| x.is_finite()) {
                return Err(Failure::NonFinite("residual"));
            }
            dae.iteration_matrix(t, q, lambda, c_mass, 1.0, &mut self.vals);
            let s = self.factor()?;
            self.rhs.iter_mut().for_each(|x| *x = -*x);
            self.rhs[nq..].iter_mut().for_each(|x| *x *= s);
            self.lu.solve_in_place(&mut self.rhs)?;
            increment = 0.0;
            for ((qi, dq), w) in q
                .iter_mut()
                .zip(&self.rhs[..nq])
                .zip(dae.increment_weights())
            {
                *qi += dq;
                increment = f64::max(increment, (w * dq).abs());
            }
            for (l, x) in lambda.iter_mut().zip(&self.rhs[nq..]) {
                *l += s * x;
            }
            if !increment.is_finite() {
                return Err(Failure::NonFinite("Newton increment"));
            }
            if increment <= self.tolerance {
                return Ok(it);
            }
        }
        Err(Failure::NotConverged {
            iterations: self.max_iterations,
            increment,
        })
    }
}
