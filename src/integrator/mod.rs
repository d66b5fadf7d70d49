//! Time integration and statics of an index-3 DAE
//!
//! ```text
//! M q'' + Q(q, t) + Phi_q^T lambda = 0,     Phi(q, t) = 0
//! ```
//!
//! from a consistent initial state (see [`consistent_initial_state`]).
//!
//! (external forces are part of `Q`). The integrators only see the [`Dae`]
//! contract, so they run the same on a scaled beam system and on a toy
//! problem (see the tests).

mod newmark;
mod newton;
mod statics;

pub use newmark::{Coefficients, Method, State, integrate};
pub use newton::{
    EVIDENCE_ITERATIONS, JacobianPolicy, Newton, NewtonOptions, REFRESH_COST, Stats, THETA_REFRESH,
};
pub use newton::{Projection, consistent_initial_state};
pub use statics::solve_static;

use crate::error::Violation;
use crate::linalg::Pattern;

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
    /// Residual `r = [M a + Q_int(q) - load F_ext + Phi_q^T lambda ; Phi(q, t)]`
    /// written to `r` (length `n_q + n_lambda`). `load` scales the external
    /// force (1 in dynamics; the load factor in statics).
    fn residual(&mut self, t: f64, q: &[f64], a: &[f64], lambda: &[f64], load: f64, r: &mut [f64]);
    /// The inertial force `M a` (length `n_q`): the coordinate rows of
    /// the residual's `M a` term alone.
    fn inertia(&mut self, a: &[f64], out: &mut [f64]);
    /// Values of the iteration matrix
    /// `[c_mass M + c_stiff K_t(q, lambda), Phi_q^T ; Phi_q, 0]` on [`Dae::pattern`].
    fn iteration_matrix(
        &mut self,
        t: f64,
        q: &[f64],
        lambda: &[f64],
        c_mass: f64,
        c_stiff: f64,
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
    /// Checks that an accepted state is physical (e.g. strain bounds).
    fn check_state(&mut self, q: &[f64]) -> Result<(), Violation>;
    /// Physical time (s) of the DAE's time `t` (for messages).
    fn physical_time(&self, t: f64) -> f64 {
        t
    }
}
