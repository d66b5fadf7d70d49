//! Time integration and statics of an index-3 DAE
//!
//! ```text
//! M q'' + Q(q, q', t) + Phi_q^T lambda = 0,     Phi(q, t) = 0
//! ```
//!
//! from a consistent initial state (see [`consistent_initial_state`]);
//! external forces are part of `Q`, dampers make it depend on `q'`. The
//! integrators only see the [`Dae`] contract, so they run the same on a
//! scaled beam system and on a toy problem (see the tests).

mod diagnose;
mod newmark;
mod newton;
mod statics;

pub use diagnose::{INVOLVED, Layout, MOTION_SHARE};
pub use newmark::{Coefficients, Method, State, integrate};
pub use newton::{
    EVIDENCE_ITERATIONS, JacobianPolicy, MAX_ITERATIONS, MIN_TOLERANCE, Newton, NewtonOptions,
    REFRESH_COST, Stats, THETA_REFRESH,
};
pub use newton::{Projection, consistent_initial_state};
pub use statics::solve_static;

use crate::error::Violation;
use crate::linalg::Pattern;

/// The unknowns at which a [`Dae`] is evaluated, in its own units:
/// coordinates `q`, velocities `v`, accelerations `a` and multipliers
/// `lambda`.
///
/// `v` is only read by a DAE whose forces depend on velocities
/// ([`Dae::velocity_dependent`]); for one that does not, it may be empty.
#[derive(Debug, Clone, Copy)]
pub struct Unknowns<'a> {
    /// Coordinates (length `n_q`).
    pub q: &'a [f64],
    /// Velocities (length `n_q`, or empty for a velocity-independent DAE).
    pub v: &'a [f64],
    /// Accelerations (length `n_q`).
    pub a: &'a [f64],
    /// Multipliers (length `n_lambda`).
    pub lambda: &'a [f64],
}

/// The weights of an iteration matrix `c_m M + c_d C + c_k K_t`: for
/// Newmark `c_m = 1 / (beta h^2)` (the step equation's `d a / d q`, 1/s^2
/// in physical units) and `c_d = gamma / (beta h)` (its `d v / d q`, 1/s);
/// `c_k` is dimensionless; in statics `c_m` and `c_d` are 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatrixCoefficients {
    /// Weight of the mass matrix `M`.
    pub mass: f64,
    /// Weight of the damping matrix `C = -dF / dv`.
    pub damping: f64,
    /// Weight of the tangent stiffness `K_t = d(Q_int - F_ext + Phi_q^T lambda) / dq`.
    pub stiffness: f64,
}

/// The system an integrator solves, in its own (possibly scaled) units.
///
/// Unknowns are `n_q` coordinates and `n_lambda` multipliers; the iteration
/// matrix is `(n_q + n_lambda)` square on a fixed [`Pattern`], ordered
/// coordinates first.
pub trait Dae {
    /// Number of coordinates.
    fn n_q(&self) -> usize;
    /// Number of constraint equations (multipliers).
    fn n_lambda(&self) -> usize;
    /// The fixed sparsity pattern of the iteration matrix.
    fn pattern(&self) -> &Pattern;
    /// Weights `w` (length `n_q`) such that `max_i |w_i dq_i|` is a
    /// dimensionless, unit-independent size of an increment `dq` (relative
    /// to the model).
    fn increment_weights(&self) -> &[f64];
    /// Per constraint row (length `n_lambda`), weights `w` such that `max_r |w_r d lambda_r| / s`
    /// is a dimensionless, unit-independent size of a multiplier increment
    /// `d lambda`, where `s` is the largest position stiffness on the
    /// iteration matrix's diagonal in physical units (entries times
    /// [`Dae::diagonal_factors`]): the coordinate change the force change
    /// would cause, relative to the model. The same on every path.
    fn multiplier_weights(&self) -> &[f64];
    /// Per coordinate (length `n_q`), the factor turning a diagonal entry of the
    /// iteration matrix into the physical stiffness `s` of
    /// [`Dae::multiplier_weights`] is measured in (1 for an unscaled
    /// position; 0 leaves a coordinate out, as one of other units).
    fn diagonal_factors(&self) -> &[f64];
    /// True when the forces depend on the velocities (dampers): the
    /// integrators then pass `v` consistent with `q` to
    /// [`Dae::residual`] and a damping weight to [`Dae::iteration_matrix`].
    /// False leaves `v` out of the Newton iterations (no pass over it).
    fn velocity_dependent(&self) -> bool {
        false
    }
    /// Residual `r = [M a + Q_int(q, v, t) - load F_ext(q, t) + Phi_q^T lambda ; Phi(q, t)]`
    /// written to `r` (length `n_q + n_lambda`). `load` scales the external
    /// force (1 in dynamics; the load factor in statics).
    fn residual(&mut self, t: f64, x: &Unknowns, load: f64, r: &mut [f64]);
    /// The inertial force `M a` (length `n_q`): the coordinate rows of
    /// the residual's `M a` term alone.
    fn inertia(&mut self, a: &[f64], out: &mut [f64]);
    /// Values of the iteration matrix
    /// `[c_m M + c_d C(q, v) + c_k K_t(q, v, lambda), Phi_q^T ; Phi_q, 0]`
    /// at `x` (its accelerations are not read) on [`Dae::pattern`], with
    /// the external force scaled by `load` as in [`Dae::residual`] (a
    /// force fixed in space at a rotating point has a tangent).
    fn iteration_matrix(
        &mut self,
        t: f64,
        x: &Unknowns,
        load: f64,
        c: MatrixCoefficients,
        vals: &mut [f64],
    );
    /// The velocity-level constraint residual `Phi_q(q) v + Phi_t(t)`
    /// (length `n_lambda`): zero for velocities consistent with the
    /// constraints.
    fn constraint_rate(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]);
    /// The right-hand side `gamma` of the acceleration-level constraints
    /// `Phi_q a = gamma = -(Phi_q v)_q v - 2 Phi_qt v - Phi_tt` (length
    /// `n_lambda`).
    fn acceleration_rhs(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]);
    /// Checks that an accepted state is physical (e.g. strain bounds, a
    /// spring's length).
    fn check_state(&mut self, t: f64, q: &[f64]) -> Result<(), Violation>;
    /// Physical time (s) of the DAE's time `t` (for messages).
    fn physical_time(&self, t: f64) -> f64 {
        t
    }
    /// How the unknowns map to a model's bodies and joints, so that a
    /// failed matrix's null space is named by them (`None`: by index).
    fn layout(&self) -> Option<Layout<'_>> {
        None
    }
}
