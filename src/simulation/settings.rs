//! The run's settings: a scene's `solver` section, validated and converted
//! to the types of the stages that use them (the integration method and
//! Newton's options of [`crate::integrator`], the LU of
//! [`crate::linalg`], the step plan).

use crate::error::{Error, Result, positive};
use crate::integrator::{JacobianPolicy, Method, NewtonOptions};
use crate::linalg::LinearSolver;
use crate::scaling::Scales;
use crate::scene::{
    GeneralizedAlphaDef, HhtDef, JacobianDef, LinearSolverDef, NewmarkDef, ScalesDef, SolverDef,
    StepPolicy,
};

/// Upper bound on the steps of one run (the recorder stores every step).
pub const MAX_STEPS: usize = 10_000_000;

/// Validated solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// End time (s).
    pub end_time: f64,
    /// The step as given: physical (s) or scaled, per `step_policy`.
    pub step: f64,
    /// How `step` is read.
    pub step_policy: StepPolicy,
    /// The scales asked for.
    pub scales: ScalesDef,
    /// The integration method.
    pub method: Method,
    /// Newton's settings.
    pub newton: NewtonOptions,
}

impl From<JacobianDef> for JacobianPolicy {
    fn from(d: JacobianDef) -> Self {
        match d {
            JacobianDef::Full => JacobianPolicy::Full,
            JacobianDef::Reuse => JacobianPolicy::Reuse,
        }
    }
}

impl From<LinearSolverDef> for LinearSolver {
    fn from(d: LinearSolverDef) -> Self {
        match d {
            LinearSolverDef::Auto => LinearSolver::Auto,
            LinearSolverDef::Band => LinearSolver::Band,
            LinearSolverDef::Sparse => LinearSolver::Sparse,
        }
    }
}

/// The method a solver section selects (Newmark by default).
fn method(s: &SolverDef) -> Result<Method> {
    let given = [
        s.newmark.is_some(),
        s.hht.is_some(),
        s.generalized_alpha.is_some(),
    ];
    if given.iter().filter(|&&g| g).count() > 1 {
        return Err(Error::invalid(
            "solver",
            r#"give one of "newmark", "hht" and "generalized_alpha", not several"#,
        ));
    }
    let m = match (s.generalized_alpha, s.hht, s.newmark) {
        (Some(GeneralizedAlphaDef { rho_inf }), _, _) => Method::GeneralizedAlpha { rho_inf },
        (None, Some(HhtDef { alpha }), _) => Method::Hht { alpha },
        (None, None, n) => {
            let NewmarkDef { beta, gamma } = n.unwrap_or_default();
            Method::Newmark { beta, gamma }
        }
    };
    m.check()
        .map_err(|(field, message)| Error::invalid(format!("solver.{field}"), message))?;
    Ok(m)
}

impl Settings {
    /// Validates a scene's solver section (every field, with its path in
    /// the errors) and converts it. Its `strain_limit` and `assemble` are
    /// the model's, read by [`crate::Model::from_scene`]: the bound on its
    /// states, and the assembly of its initial placement.
    pub fn from_def(s: &SolverDef) -> Result<Self> {
        positive("solver.end_time", s.end_time)?;
        positive("solver.step", s.step)?;
        let method = method(s)?;
        let newton = NewtonOptions {
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            jacobian: s.jacobian.into(),
            linear_solver: s.linear_solver.into(),
        };
        newton.check()?;
        if let ScalesDef::Custom { length, force } = s.scales {
            positive("solver.scales.length", length)?;
            positive("solver.scales.force", force)?;
        }
        Ok(Self {
            end_time: s.end_time,
            step: s.step,
            step_policy: s.step_policy,
            scales: s.scales,
            method,
            newton,
        })
    }

    /// Physical step (s) and the number of whole steps reaching `end_time`
    /// under `scales`.
    pub fn step_plan(&self, scales: Scales) -> (f64, usize) {
        let h = match self.step_policy {
            StepPolicy::Physical => self.step,
            StepPolicy::Scaled => self.step * scales.time,
        };
        // Saturating float-to-int conversion: absurd ratios become usize::MAX.
        (h, (self.end_time / h - 1e-9).ceil().max(1.0) as usize)
    }

    /// [`Settings::step_plan`], or an input error beyond [`MAX_STEPS`].
    pub fn checked_step_plan(&self, scales: Scales) -> Result<(f64, usize)> {
        let (h, steps) = self.step_plan(scales);
        // The physical step and the solver's step h / T must both be
        // positive numbers: an extreme step over an extreme time scale
        // can overflow or underflow one of them.
        let solver_step = h / scales.time;
        for (what, x) in [("physical step", h), ("solver's step h / T", solver_step)] {
            if !(x.is_finite() && x > 0.0) {
                return Err(Error::invalid(
                    "solver.step",
                    format!(
                        "the {what} is {x:e} (step {:e} with time scale T = {:e} s): take a step nearer the time scale",
                        self.step, scales.time
                    ),
                ));
            }
        }
        if steps > MAX_STEPS {
            return Err(Error::invalid(
                "solver.step",
                format!(
                    "end_time / step asks for {steps:.3e} steps, more than {MAX_STEPS:.0e}: take a larger step"
                ),
            ));
        }
        Ok((h, steps))
    }
}
