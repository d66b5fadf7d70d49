//! Constrained modal analysis: the undamped small-vibration modes of a
//! scene about its static equilibrium (the default) or its initial state.
//!
//! At the state `(q*, lambda*)` the equations of motion
//! `M q'' + Q_int(q) - F_ext(q) + Phi_q^T lambda = 0`, `Phi(q) = 0`
//! linearise to
//!
//! ```text
//! M x'' + K x + Phi_q^T mu = 0,     Phi_q x = 0,
//! K = d(Q_int - F_ext + Phi_q^T lambda) / dq  at (q*, lambda*)
//! ```
//!
//! `K` is the assembly's full tangent: the elements' elastic and geometric
//! stiffness of the prestress, the tangent of loads fixed in space at
//! turning points, and the joints' curvature `(Phi_q^T lambda*)_q`. It is
//! the iteration matrix with the weights (mass 0, damping 0, stiffness 1);
//! `M` is the one with (mass 1, damping 0, stiffness 0) minus the
//! constraint-only matrix (all weights 0). Damping is ignored. With
//! `x = X sin(omega t)` the modes solve the constrained symmetric pencil
//!
//! ```text
//! K_s X = omega^2 M X + Phi_q^T mu,     Phi_q X = 0,     K_s = (K + K^T) / 2,
//! ```
//!
//! in the null space of `Phi_q` without forming a basis of it: shift-invert
//! subspace iteration on the augmented matrix `[K_s - sigma M, Phi_q^T;
//! Phi_q, 0]`, factorised once by the system's [`crate::linalg::Lu`] (see
//! the `subspace` module for the iteration).
//!
//! **Symmetry.** The paper's linear stiffness beam has a tangent that is
//! not symmetric away from the straight state (its axial force
//! `(EA/l) eps k e` differentiated in `e` gives the rank-one term
//! `(EA/l) (k e) (d eps / de)^T`); the modes are those of its symmetric
//! part `K_s`, and [`ModeStats::asymmetry`] reports `|K - K^T|_F / |K|_F` over
//! the coordinate block. Measured (tests/modes.rs): the steel cantilever
//! sagging under gravity 4.6e-6 at 10 elements (1.7e-6 at 16, 3.5e-7 at
//! 32: `|K|` grows with the mesh), and there the symmetric part's
//! `omega_1^2` is 3.5e-8 from the non-symmetric tangent's own (dense);
//! bent by a tip load `P L^2 / (E I) = 2` (tip rotation 0.8 rad) 1.7e-3,
//! and there the symmetric part's `omega^2` of the first four modes are
//! 2.2 % to 1.0 % below the non-symmetric tangent's (real) eigenvalues
//! (1.1 % to 0.5 % in frequency): the skew part couples the bending modes
//! to the stiff axial ones, which the norm does not show. The modes of a
//! strongly bent beam of this model are therefore approximate; a
//! formulation derived from a potential has a symmetric tangent.
//!
//! **Precision of the tangent.** On a fine mesh the lowest `omega^2` is
//! a few hundred `eps s` (`s = max_i |K_ii| / M_ii`, the pencil's largest
//! eigenvalue to a factor): on the steel cantilever of 1000 elements
//! `omega_1^2 = 7.4e3` against `eps s = 56` 1/s^2, the bending diagonal
//! `24 E I / l^3 = 3.6e13` N/m, one unit in its last place 7.8e-3. Every
//! rounding of an entry of `K` to its own precision therefore moves
//! `omega_1^2` at first order, and only a rounding that is the same in
//! every element (the straight, unloaded beam: each element's constant
//! block, rounded alike, so that it still cancels on rigid motions) leaves
//! it alone. The assembled tangent rounds each slot's sum of the constant
//! bending block and the state's part (the axial tangent, `E A / l =
//! 6e10` N/m, turned by the sag into the transverse entries) differently
//! from slot to slot, and its symmetric part rounds once more: measured on
//! the cantilever sagging under gravity, the gravity's shift of `f_1`
//! against the exact weightless 13.717083116930905 Hz came out 2.480e-6 at
//! n = 300, 3.81e-6 at 750, 1.293e-5 at 1000 and 7.17e-5 at 3000 elements
//! (the physical value 2.471e-6, n-converged). The statics was not the
//! cause (tip deflection and the elements' tensions the same at every n to
//! 1e-10, `f_1` unmoved by the state's own round-off), nor the
//! eigensolution (the coarse n = 250 mode, exact in the n = 1000 element
//! space, has the fine tangent's Rayleigh quotient 1.293e-5 too; with the
//! constant and the state's parts summed apart 2.471e-6 at every n).
//! The modal analysis therefore sums the elements' blocks itself in twice
//! the working precision (`compensation`: the assembled values and the
//! sums' exact rounding errors, a low part), takes the symmetric part
//! with its rounding error (TwoSum), and carries the low part into the
//! iteration's exact products: the shift is now 2.4713e-6, 2.4712e-6,
//! 2.4707e-6 and 2.4707e-6 at n = 300, 750, 1000, 3000, the same for the
//! beam turned by 0.3 rad or 45 degrees, the weightless `f_1` unchanged
//! (-5.2e-10 at 1000, -5.8e-10 at 3000), and the joints' curvature
//! (multiplier-dependent, added by the assembly) rounded once where it
//! lies. What remains is each element's own rounding: the linear model's
//! constant block and small axial part are exact enough, but the
//! nonlinear cable's tangent does not annihilate translations exactly at
//! every element length (`|K_e t|` 9.5e-7 N/m at n = 750, 1.5e-5 at 3000,
//! 0 at 300 and 1000; its point terms `(w a_i) a_k` round differently in
//! the pairs a translation cancels): the straight, weightless cable's
//! `f_1` is off by -7.6e-8 at 750 and -4.9e-6 at 3000 elements (with or
//! without the compensation), and the sagging cable's shift is 2.4719e-6
//! at n = 300, 2.414e-6 at 750, 2.421e-6 at 1000 and -1.14e-6 at 3000
//! (uncompensated 2.4736e-6, 2.003e-6, -3.79e-6 and 7.58e-5). For the
//! cable, trust the gravity's share of `f_1` to a few per cent up to 1000
//! elements, not beyond.
//!
//! **Units.** SI throughout, on the dimensional path (the scene's scales
//! are not used): `omega^2` in 1/s^2, frequencies in Hz, shapes in metres
//! per unit of the normalised mode.
//!
//! **Rigid-body modes** (free bodies, mechanisms without restoring forces)
//! have `omega^2 = 0` up to the round-off of the assembled `K`: a mode
//! with `|omega^2|` at most [`RIGID_GAP`] (1e-6) times the lowest
//! certainly elastic `|omega^2|` of the iteration's block (the smallest
//! above the stiffness's round-off `eps max_i |K_ii| / M_ii`; that
//! round-off itself when the block has none) is reported as 0 Hz, see
//! [`ModeStats::rigid_threshold`]. On free steel beams of 3 to 10 000
//! elements the rigid-body values were below 1e-3 1/s^2 in magnitude, the
//! first elastic one 3e5 (87 Hz).
//!
//! **Unstable equilibria** (an inverted pendulum) have `omega^2 < 0`: they
//! are reported with the negative frequency `-sqrt(-omega^2) / (2 pi)`
//! (Hz; its magnitude is the growth rate `sqrt(-omega^2)` over `2 pi`) and
//! a warning.

mod subspace;

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::element::{self, BlockSink, Kinematics};
use crate::error::{At, Cause, Error, Result, Violation};
use crate::integrator::{
    self, Dae, JacobianPolicy, MatrixCoefficients, Newton, NewtonOptions, Unknowns,
};
use crate::linalg::{Lu, Pattern, nan_max};
use crate::model::{Model, SensorKind, beam};
use crate::scaling::Scales;
use crate::scene::Scene;
use crate::simulation::Settings;
use crate::system::System;

/// Modes computed when [`ModeOptions::count`] is `None` (fewer when the
/// constrained dimension is smaller).
pub const DEFAULT_COUNT: usize = 6;

/// Relative change of the wanted `omega^2` between two subspace
/// iterations at which they are converged.
pub const TOLERANCE: f64 = 1e-10;

pub use subspace::RIGID_GAP;

/// Subspace iterations per block size before the block is doubled.
const ITERATIONS_PER_BLOCK: usize = 60;

/// The largest block the iteration grows to (its dense Rayleigh-Ritz
/// problem is `p x p`).
const MAX_BLOCK: usize = 1024;

/// An initial state whose unbalanced force at rest is at most this
/// fraction of its forces is an equilibrium (statics is not run).
const REST: f64 = 1e-12;

/// The largest unbalanced force at rest, as a fraction of the forces, of
/// a static state the modes may be about (or, when larger,
/// [`TOLERANCE_FORCES`] times the largest diagonal stiffness times the
/// displacement the scene's Newton tolerance allows): a refined
/// equilibrium's is round-off (below 1e-12 of the forces); a state
/// statics stopped at without balancing its loads (the paper's pendulum
/// held horizontal: 0.98 of the forces) is above it, and an error.
const EQUILIBRIUM: f64 = 1e-4;

/// The factor on the forces a state converged to the Newton tolerance may
/// leave, `K_ii tolerance L` (on a fine steel mesh whose refinement does
/// not converge they exceed the loads).
const TOLERANCE_FORCES: f64 = 10.0;

/// The state the modes are computed about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum About {
    /// The static equilibrium under the scene's gravity and loads at
    /// t = 0: the initial state when it already is one at rest (a free
    /// body, a hanging rigid pendulum), else found by
    /// [`integrator::solve_static`] from it (with the scene's Newton
    /// settings, started from the multipliers of the initial acceleration)
    /// and refined by full Newton at the tightest tolerance.
    #[default]
    Static,
    /// The initial state (made consistent with the joints, as a run
    /// does), with the multipliers of its initial acceleration at rest:
    /// initial velocities are ignored (no centrifugal or gyroscopic
    /// terms), drivers are at their t = 0 values. When it is not an
    /// equilibrium the modes are those of its tangent, with a warning.
    Initial,
}

impl About {
    /// `"static"` or `"initial"`.
    pub fn name(self) -> &'static str {
        match self {
            About::Static => "static",
            About::Initial => "initial",
        }
    }

    /// The state named `"static"` or `"initial"`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "static" => Some(About::Static),
            "initial" => Some(About::Initial),
            _ => None,
        }
    }
}

/// What [`modes`] computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ModeOptions {
    /// Number of modes, the lowest; `None` for [`DEFAULT_COUNT`] (or the
    /// constrained dimension when smaller). More than the constrained
    /// dimension is an input error.
    pub count: Option<usize>,
    /// The state to linearise about.
    pub about: About,
}

/// One mode.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Frequency (Hz): `sqrt(omega^2) / (2 pi)`; 0 for a rigid-body mode;
    /// `-sqrt(-omega^2) / (2 pi)` for an unstable one.
    pub frequency_hz: f64,
    /// The eigenvalue `omega^2` (1/s^2) as computed (round-off for a
    /// rigid-body mode).
    pub omega_squared: f64,
    /// True when `|omega^2| <=` [`ModeStats::rigid_threshold`].
    pub rigid_body: bool,
    /// The mode's coordinate displacements (m, slopes, rad), normalised
    /// so that the largest position displacement of any beam node, rigid
    /// body or point mass is 1 (see [`Modes`]); `Phi_q shape = 0`.
    pub shape: Vec<f64>,
    /// The displacement `(d r / d q) shape` of each position sensor (m per
    /// unit of the normalised mode), in sensor order.
    pub sensors: Vec<(String, [f64; 2])>,
}

/// The modes of a scene, ascending in `omega^2`.
///
/// Shapes are normalised so that the largest position displacement of
/// any beam node, rigid body or point mass is 1: for a beam node or point
/// mass `|(dx, dy)|`, for a rigid body `|(dx, dy)| + rho |d theta|` (the
/// largest displacement of a point on its circle of gyration, radius
/// `rho`); a mode moving none of them (only slopes) keeps unit modal mass.
/// The sign makes the largest coordinate (slopes and angles weighted by
/// the element length or radius of gyration) positive.
#[derive(Debug, Clone)]
pub struct Modes {
    /// The state the modes are about.
    pub about: About,
    /// The modes, ascending.
    pub modes: Vec<Mode>,
    /// Absolute coordinates of that state (m, slopes, rad).
    pub q: Vec<f64>,
    /// Its multipliers (N, N m).
    pub lambda: Vec<f64>,
    /// The eigensolution's measures and cost.
    pub stats: ModeStats,
    /// What the user should know: a projection onto the joints, a state
    /// that is not an equilibrium, an unstable mode.
    pub warnings: Vec<String>,
    /// The model, for the figure.
    model: Model,
}

/// What a modal analysis measured and cost (in [`Modes`] and, flattened,
/// in `flexmb modes --json`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ModeStats {
    /// `|K - K^T|_F / |K|_F` over the coordinate block (0 for a symmetric
    /// tangent, and when `K = 0`).
    pub asymmetry: f64,
    /// The final shift `sigma` (1/s^2): `-1e-3` times the lowest certainly
    /// elastic `|omega^2|`, located by iterations from `-1e-8` times the
    /// largest diagonal ratio `|K_ii| / M_ii` and never nearer zero than
    /// `-eps` times it (-1 when nothing is elastic).
    pub shift: f64,
    /// `|omega^2|` at or below which a mode is a rigid-body mode (1/s^2),
    /// see the module documentation.
    pub rigid_threshold: f64,
    /// `n_q - n_lambda`: the number of modes there are.
    pub constrained_dimension: usize,
    /// Subspace iterations.
    pub iterations: usize,
    /// Solves with the shifted matrix.
    pub solves: usize,
    /// Factorisations of the shifted matrix (one per shift tried).
    pub factorizations: usize,
    /// The final block size `p`.
    pub block_size: usize,
    /// Newton iterations of the statics (0 when the initial state was
    /// already an equilibrium, or about the initial state).
    pub static_iterations: usize,
    /// The LU of the shifted matrix: `"band"` or `"sparse"`.
    pub linear_solver: &'static str,
    /// Wall time of model building, statics and the eigensolution (s).
    pub wall_time_s: f64,
}

/// The constraint-row scale Newton uses: the largest |diagonal| of the
/// coordinate block (1 when there is none).
fn diagonal_scale(pattern: &Pattern, nq: usize, vals: &[f64]) -> f64 {
    let s = (0..nq)
        .filter_map(|i| pattern.slot(i, i))
        .map(|k| vals[k].abs())
        .fold(0.0, nan_max);
    if s > 0.0 && s.is_finite() { s } else { 1.0 }
}

/// `max_i |x_i|`.
fn largest(x: &[f64]) -> f64 {
    x.iter().map(|v| v.abs()).fold(0.0, nan_max)
}

/// The state `(u, lambda)` at rest: `zeros` (as long as `u`) for the
/// velocities and accelerations.
fn at_rest<'a>(u: &'a [f64], zeros: &'a [f64], lambda: &'a [f64]) -> Unknowns<'a> {
    Unknowns {
        q: u,
        v: zeros,
        a: zeros,
        lambda,
    }
}

/// The iteration matrix of `system` at rest at `(u, lambda)` under the
/// weights (mass, 0, stiffness).
fn matrix(
    system: &mut System,
    u: &[f64],
    lambda: &[f64],
    (mass, stiffness): (f64, f64),
) -> Vec<f64> {
    let zeros = vec![0.0; u.len()];
    let x = at_rest(u, &zeros, lambda);
    let mut vals = vec![0.0; system.pattern().nnz()];
    let c = MatrixCoefficients {
        mass,
        damping: 0.0,
        stiffness,
    };
    system.iteration_matrix(0.0, &x, 1.0, c, &mut vals);
    vals
}

/// The coordinate rows of the residual `Q_int - F_ext + Phi_q^T lambda`
/// at rest at `(u, lambda)`, t = 0.
fn static_residual(system: &mut System, u: &[f64], lambda: &[f64]) -> Vec<f64> {
    let zeros = vec![0.0; u.len()];
    let x = at_rest(u, &zeros, lambda);
    let mut r = vec![0.0; system.pattern().n()];
    system.residual(0.0, &x, 1.0, &mut r);
    r.truncate(u.len());
    r
}

/// The multipliers of the initial acceleration at rest,
/// `[M, Phi_q^T; Phi_q, 0] [a; lambda] = [F_ext - Q_int; gamma]`, with the
/// unbalanced force `|M a|_inf` (N) and the forces' size (the larger of
/// `|Q_int - F_ext|_inf` and `|Phi_q^T lambda|_inf`).
fn initial_multipliers(
    system: &mut System,
    u: &[f64],
    solver: crate::linalg::LinearSolver,
) -> Result<(Vec<f64>, f64, f64)> {
    let (nq, nl) = (system.n_q(), system.n_lambda());
    let singular = |what: &str| Error::Singular {
        at: At::STATICS,
        reason: format!(
            "{what}: the mass matrix is singular on the joints' admissible motions (a coordinate without mass?)"
        ),
        cause: Cause::Unknown,
    };
    let zero_lambda = vec![0.0; nl];
    if nl == 0 {
        let (unbalanced, forces) = unbalance(system, u, &zero_lambda);
        return Ok((Vec::new(), unbalanced, forces));
    }
    let r0 = static_residual(system, u, &zero_lambda);
    let mut vals = matrix(system, u, &zero_lambda, (1.0, 0.0));
    let pattern = system.pattern().clone();
    let s = diagonal_scale(&pattern, nq, &vals);
    for (i, j, k) in pattern.entries() {
        if i >= nq || j >= nq {
            vals[k] *= s;
        }
    }
    let mut lu = Lu::new(&pattern, solver).map_err(|e| Error::Singular {
        at: At::STATICS,
        reason: format!("symbolic analysis failed: {e:?}"),
        cause: Cause::Unknown,
    })?;
    lu.factor(&vals)
        .map_err(|_| singular("the initial acceleration's matrix"))?;
    let mut rhs = vec![0.0; nq + nl];
    for (r, x) in rhs.iter_mut().zip(&r0) {
        *r = -x;
    }
    system.acceleration_rhs(0.0, u, &vec![0.0; nq], &mut rhs[nq..]);
    rhs[nq..].iter_mut().for_each(|x| *x *= s);
    lu.solve_in_place(&mut rhs)
        .map_err(|_| singular("the initial acceleration's solve"))?;
    let lambda: Vec<f64> = rhs[nq..].iter().map(|x| x * s).collect();
    let (unbalanced, forces) = unbalance(system, u, &lambda);
    Ok((lambda, unbalanced, forces))
}

/// The largest unbalanced force at rest `|Q_int - F_ext + Phi_q^T
/// lambda|_inf` at `(u, lambda)` (N or N m), and the size of the forces it
/// is measured against, the larger of `|Q_int - F_ext|_inf` and `|Phi_q^T
/// lambda|_inf`.
fn unbalance(system: &mut System, u: &[f64], lambda: &[f64]) -> (f64, f64) {
    let r0 = static_residual(system, u, &vec![0.0; lambda.len()]);
    let r1 = static_residual(system, u, lambda);
    let reaction: Vec<f64> = r1.iter().zip(&r0).map(|(a, b)| a - b).collect();
    (largest(&r1), nan_max(largest(&r0), largest(&reaction)))
}

/// A [`Dae`] whose multipliers are offsets `mu` from `lambda0`: statics
/// on it starts from the multipliers `lambda0` instead of zero, so that
/// the joints' curvature `(Phi_q^T lambda)_q` is in Newton's first matrix
/// (a rigid pendulum's only restoring stiffness).
struct Shifted<'a> {
    system: &'a mut System,
    lambda0: Vec<f64>,
    lambda: Vec<f64>,
}

impl Shifted<'_> {
    /// `lambda0 + mu` into the buffer.
    fn load(&mut self, mu: &[f64]) {
        for ((l, a), b) in self.lambda.iter_mut().zip(&self.lambda0).zip(mu) {
            *l = a + b;
        }
    }
}

impl Dae for Shifted<'_> {
    fn n_q(&self) -> usize {
        self.system.n_q()
    }
    fn layout(&self) -> Option<crate::integrator::Layout<'_>> {
        self.system.layout()
    }
    fn n_lambda(&self) -> usize {
        self.system.n_lambda()
    }
    fn pattern(&self) -> &Pattern {
        self.system.pattern()
    }
    fn increment_weights(&self) -> &[f64] {
        self.system.increment_weights()
    }
    fn multiplier_weights(&self) -> &[f64] {
        self.system.multiplier_weights()
    }
    fn diagonal_factors(&self) -> &[f64] {
        self.system.diagonal_factors()
    }
    fn velocity_dependent(&self) -> bool {
        self.system.velocity_dependent()
    }
    fn residual(&mut self, t: f64, x: &Unknowns, load: f64, r: &mut [f64]) {
        self.load(x.lambda);
        let x = Unknowns {
            lambda: &self.lambda,
            ..*x
        };
        self.system.residual(t, &x, load, r);
    }
    fn inertia(&mut self, a: &[f64], out: &mut [f64]) {
        self.system.inertia(a, out);
    }
    fn iteration_matrix(
        &mut self,
        t: f64,
        x: &Unknowns,
        load: f64,
        c: MatrixCoefficients,
        vals: &mut [f64],
    ) {
        self.load(x.lambda);
        let x = Unknowns {
            lambda: &self.lambda,
            ..*x
        };
        self.system.iteration_matrix(t, &x, load, c, vals);
    }
    fn constraint_rate(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        self.system.constraint_rate(t, q, v, out);
    }
    fn acceleration_rhs(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        self.system.acceleration_rhs(t, q, v, out);
    }
    fn check_state(&mut self, t: f64, q: &[f64]) -> std::result::Result<(), Violation> {
        self.system.check_state(t, q)
    }
}

/// The state the modes are about: displacements `u`, multipliers, the
/// statics' Newton iterations, warnings.
struct Linearisation {
    u: Vec<f64>,
    lambda: Vec<f64>,
    static_iterations: usize,
    warnings: Vec<String>,
}

/// Finds the state: the initial state projected onto the joints, then
/// (about the static equilibrium, unless it already is one) statics from
/// there, started from the initial multipliers.
fn linearisation(
    system: &mut System,
    newton: &mut Newton,
    about: About,
    settings: &Settings,
) -> Result<Linearisation> {
    let mut warnings: Vec<String> = system.model().assembly_warning().into_iter().collect();
    let mut u = system.initial_coordinates();
    let mut v = system.initial_velocities();
    let projection = integrator::consistent_initial_state(system, newton, 0.0, &mut u, &mut v)?;
    let size = system.model().characteristic_length();
    if projection.position.0 > 1e-12 * size {
        warnings.push(format!(
            "the initial state violated its joints by up to {:.3e} (constraint row {}): projected onto them first",
            projection.position.0, projection.position.1
        ));
    }
    let solver = settings.newton.linear_solver;
    let (lambda0, unbalanced, forces) = initial_multipliers(system, &u, solver)?;
    let at_rest = unbalanced <= REST * forces;
    match about {
        About::Initial => {
            if !at_rest {
                warnings.push(format!(
                    "the initial state is not an equilibrium (largest unbalanced force at rest \
                     {unbalanced:.3e} N or N m): the modes are those of the tangent there"
                ));
            }
            Ok(Linearisation {
                u,
                lambda: lambda0,
                static_iterations: 0,
                warnings,
            })
        }
        About::Static if at_rest => Ok(Linearisation {
            u,
            lambda: lambda0,
            static_iterations: 0,
            warnings,
        }),
        About::Static => {
            let mut shifted = Shifted {
                lambda: lambda0.clone(),
                lambda0,
                system,
            };
            let (u, mu, stats) =
                integrator::solve_static(&mut shifted, newton, &u).map_err(without_equilibrium)?;
            for (l, m) in shifted.lambda0.iter_mut().zip(&mu) {
                *l += m;
            }
            let (u, refined) = polish(&mut shifted, &settings.newton, u);
            // What a state converged to the scene's tolerance may leave:
            // the stiffness times the tolerance's displacement (stiff
            // fine meshes), else a fraction of the forces.
            let (unbalanced, forces) = unbalance(shifted.system, &u, &shifted.lambda0);
            let k = matrix(shifted.system, &u, &shifted.lambda0, (0.0, 1.0));
            let converged = diagonal_scale(shifted.system.pattern(), shifted.system.n_q(), &k)
                * settings.newton.tolerance
                * shifted.system.model().characteristic_length();
            let allowed = nan_max(EQUILIBRIUM * forces, TOLERANCE_FORCES * converged);
            // NaN-aware: an unbalanced force that is not a number fails.
            if unbalanced.is_nan() || unbalanced > allowed {
                return Err(without_equilibrium(Error::NoEquilibrium {
                    load_factor: 1.0,
                    reason: format!(
                        "statics stopped at a state whose largest unbalanced force at rest is \
                         {unbalanced:.3e} N or N m ({:.1e} of the forces): not an equilibrium",
                        unbalanced / forces
                    ),
                    cause: Cause::Unknown,
                }));
            }
            if refined.is_none() {
                warnings.push(format!(
                    "the equilibrium could not be refined beyond the scene's Newton tolerance \
                     ({:.0e}): the prestress, and the frequencies it sets, carry that error",
                    settings.newton.tolerance
                ));
            }
            Ok(Linearisation {
                u,
                lambda: shifted.lambda0,
                static_iterations: stats.newton_iterations + refined.unwrap_or(0),
                warnings,
            })
        }
    }
}

/// A failed statics, with what the modal analysis can do instead.
fn without_equilibrium(e: Error) -> Error {
    const INSTEAD: &str = "; modes about the initial state (--about initial, About::Initial) \
                           need no equilibrium";
    match e {
        Error::NoEquilibrium {
            load_factor,
            reason,
            cause,
        } => Error::NoEquilibrium {
            load_factor,
            reason: reason + INSTEAD,
            cause,
        },
        Error::Singular { at, reason, cause } => Error::Singular {
            at,
            reason: reason + INSTEAD,
            cause,
        },
        other => other,
    }
}

/// Refines a static equilibrium `u` of `shifted` (its `lambda0` the
/// equilibrium's multipliers) by full Newton at the tightest tolerance
/// ([`integrator::MIN_TOLERANCE`]); the refined state and its Newton
/// iterations, or `u` and `None` when that does not converge in
/// [`POLISH_ITERATIONS`]
/// (round-off on a very fine mesh). The scene's tolerance bounds the
/// increments relative to the model's size, 1e-10 by default: a
/// cantilever of steel stretched by its weight has strains of 1e-7, whose
/// prestress (the pendulum's only stiffness) that leaves uncertain by
/// 1e-3; refined, the hanging steel beam's pendulum `omega^2` moved by
/// 2e-6 of itself.
fn polish(
    shifted: &mut Shifted,
    options: &NewtonOptions,
    u: Vec<f64>,
) -> (Vec<f64>, Option<usize>) {
    let tight = NewtonOptions {
        tolerance: integrator::MIN_TOLERANCE,
        jacobian: JacobianPolicy::Full,
        max_iterations: POLISH_ITERATIONS,
        ..*options
    };
    let Ok(mut newton) = Newton::new(shifted, tight) else {
        return (u, None);
    };
    match integrator::solve_static(shifted, &mut newton, &u) {
        Ok((refined, mu, stats)) => {
            for (l, m) in shifted.lambda0.iter_mut().zip(&mu) {
                *l += m;
            }
            (refined, Some(stats.newton_iterations))
        }
        Err(_) => (u, None),
    }
}

/// Full Newton iterations allowed to refine an equilibrium (it converges
/// quadratically from there: 2 on the hanging beam at 10 to 3000
/// elements).
const POLISH_ITERATIONS: usize = 8;

/// `K`, `M` (coordinate block) and `Phi_q` (constraint blocks) on the
/// pattern at `(u, lambda)`, with `K` unsymmetrised.
struct Matrices {
    stiffness: Vec<f64>,
    mass: Vec<f64>,
    constraints: Vec<f64>,
}

fn matrices(system: &mut System, u: &[f64], lambda: &[f64]) -> Matrices {
    let nq = system.n_q();
    let k = matrix(system, u, lambda, (0.0, 1.0));
    let m1 = matrix(system, u, lambda, (1.0, 0.0));
    let c = matrix(system, u, lambda, (0.0, 0.0));
    let nnz = k.len();
    let mut out = Matrices {
        stiffness: vec![0.0; nnz],
        mass: vec![0.0; nnz],
        constraints: vec![0.0; nnz],
    };
    for (i, j, s) in system.pattern().entries() {
        if i < nq && j < nq {
            out.stiffness[s] = k[s];
            out.mass[s] = m1[s] - c[s];
        } else {
            out.constraints[s] = c[s];
        }
    }
    out
}

/// The symmetric part `(A + A^T) / 2` of a coordinate-block matrix and its
/// asymmetry `|A - A^T|_F / |A|_F` (0 when `A = 0`). The pattern is
/// structurally symmetric (element blocks and joint entries come in
/// pairs); an entry without a transposed slot counts as facing a zero.
fn symmetric_part(pattern: &Pattern, nq: usize, a: &[f64]) -> (Vec<f64>, f64) {
    let mut sym = vec![0.0; a.len()];
    let (mut skew, mut norm) = (0.0, 0.0);
    for (i, j, s) in pattern.entries() {
        if i < nq && j < nq {
            let t = pattern.slot(j, i).map_or(0.0, |t| a[t]);
            sym[s] = 0.5 * (a[s] + t);
            skew += (a[s] - t).powi(2);
            norm += a[s] * a[s];
        }
    }
    let asymmetry = if norm > 0.0 {
        (skew / norm).sqrt()
    } else {
        0.0
    };
    (sym, asymmetry)
}

/// The elements' share of the tangent `K` at rest at `u` summed in twice
/// the working precision, as the correction to the assembled matrix: the
/// pattern values `low` with `K = K_assembled + low` (coordinate block;
/// zero elsewhere) to the rounding of `low`. See the module
/// documentation (**Precision of the tangent**) for why.
///
/// Each element's constant and state-dependent blocks are summed slot by
/// slot with error-free additions (TwoSum), constant blocks first, as the
/// assembly does: the high parts are then the assembled values, and
/// `low` the accumulated errors. What the elements do not give (the
/// joints' curvature `(Phi_q^T lambda)_q`, added last by the assembly) is
/// left as assembled, rounded once in the few slots it touches. When the
/// high parts differ from the assembled `K` (without the multipliers) by
/// more than rounding (a contribution the elements do not account for),
/// the correction is zero: the assembled `K` as it is.
fn compensation(system: &mut System, u: &[f64]) -> Vec<f64> {
    let nq = system.n_q();
    let assembled = matrix(system, u, &vec![0.0; system.n_lambda()], (0.0, 1.0));
    let (model, pattern) = (system.model(), system.pattern());
    let nnz = pattern.nnz();
    let zeros = vec![0.0; nq];
    let x = Kinematics {
        t: 0.0,
        q0: &model.q0,
        u,
        v: &zeros,
    };
    let weights = MatrixCoefficients {
        mass: 0.0,
        damping: 0.0,
        stiffness: 1.0,
    };
    let none = vec![0.0; nnz];
    let registered = element::register(model);
    // Each element's block entries in the assembly's order (column by
    // column within a block) and their slots.
    let mut placed = Vec::with_capacity(registered.elements.len());
    for e in &registered.elements {
        let slots: Option<Vec<usize>> = e
            .blocks()
            .iter()
            .flat_map(|b| b.iter().flat_map(|&j| b.iter().map(move |&i| (i, j))))
            .map(|(i, j)| pattern.slot(i, j))
            .collect();
        match slots {
            Some(slots) => placed.push((e, slots)),
            None => return none,
        }
    }
    let (mut hi, mut lo, mut size) = (vec![0.0; nnz], vec![0.0; nnz], vec![0.0; nnz]);
    let mut add = |slots: &[usize], values: &[f64]| {
        for (&s, &v) in slots.iter().zip(values) {
            let (h, e) = subspace::two_sum(hi[s], v);
            hi[s] = h;
            lo[s] += e;
            size[s] += v.abs();
        }
    };
    for varying in [false, true] {
        for (e, slots) in &placed {
            if varying && !e.has_varying_matrix() {
                continue;
            }
            let local: Vec<usize> = (0..slots.len()).collect();
            let mut k = vec![0.0; slots.len()];
            if varying {
                e.add_matrix(&x, 1.0, weights, &mut BlockSink::new(&mut k, &local));
            } else {
                let (mut m, mut c) = (vec![0.0; slots.len()], vec![0.0; slots.len()]);
                e.constant_matrices(
                    &mut BlockSink::new(&mut m, &local),
                    &mut BlockSink::new(&mut c, &local),
                    &mut BlockSink::new(&mut k, &local),
                );
            }
            add(slots, &k);
        }
    }
    let mut low = vec![0.0; nnz];
    for (i, j, s) in pattern.entries() {
        if i < nq && j < nq {
            let off = hi[s] - assembled[s];
            if off.is_nan() || off.abs() > 16.0 * f64::EPSILON * size[s] {
                return none;
            }
            low[s] = off + lo[s];
        }
    }
    low
}

/// The symmetric part `(K + K^T) / 2` of `K = high + low` (coordinate
/// block) as a high and a low part, the high part the rounded symmetric
/// part of `high` ([`symmetric_part`]'s), the low part its rounding
/// error (exact, by TwoSum) and the low parts' mean.
fn symmetric_pair(pattern: &Pattern, nq: usize, high: &[f64], low: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (mut sh, mut sl) = (vec![0.0; high.len()], vec![0.0; high.len()]);
    for (i, j, s) in pattern.entries() {
        if i < nq && j < nq {
            let (h, l) = pattern.slot(j, i).map_or((0.0, 0.0), |t| (high[t], low[t]));
            let (sum, error) = subspace::two_sum(high[s], h);
            sh[s] = 0.5 * sum;
            sl[s] = 0.5 * error + 0.5 * (low[s] + l);
        }
    }
    (sh, sl)
}

/// The problem's scale `max_i |K_ii| / M_ii` (1/s^2) over the
/// coordinates with mass; 0 when nothing is elastic.
fn diagonal_ratio(pattern: &Pattern, nq: usize, k: &[f64], m: &[f64]) -> f64 {
    let ratio = (0..nq)
        .filter_map(|i| pattern.slot(i, i))
        .filter(|&s| m[s] > 0.0)
        .map(|s| k[s].abs() / m[s])
        .fold(0.0, nan_max);
    if ratio.is_finite() { ratio } else { 0.0 }
}

/// The count asked for, checked against the constrained dimension.
fn checked_count(count: Option<usize>, nq: usize, nl: usize) -> Result<usize> {
    let free = nq.saturating_sub(nl);
    match count {
        None if free == 0 => Err(Error::invalid(
            "joints",
            "the joints fix every coordinate: the scene has no modes",
        )),
        None => Ok(DEFAULT_COUNT.min(free)),
        Some(0) => Err(Error::invalid("--count", "must be at least 1")),
        Some(c) if c > free => Err(Error::invalid(
            "--count",
            format!(
                "{c} modes asked for, but the scene has only {free} (its {nq} coordinates less \
                 {nl} joint equations)"
            ),
        )),
        Some(c) => Ok(c),
    }
}

/// The largest position displacement of the mode `x` (see [`Modes`]).
fn position_measure(model: &Model, x: &[f64]) -> f64 {
    let nodes = model
        .beams
        .iter()
        .flat_map(|b| (0..=b.elements).map(|k| b.node_dof(k)))
        .chain(model.point_masses.iter().map(|p| p.offset))
        .map(|d| x[d].hypot(x[d + 1]));
    let rigid = model
        .rigids
        .iter()
        .map(|r| x[r.offset].hypot(x[r.offset + 1]) + r.radius() * x[r.offset + 2].abs());
    nodes.chain(rigid).fold(0.0, f64::max)
}

/// Scales the M-orthonormal `x` to unit [`position_measure`] with its
/// largest length-weighted coordinate positive.
fn normalise(model: &Model, x: &mut [f64]) {
    let measure = position_measure(model, x);
    let scale = if measure > 0.0 { 1.0 / measure } else { 1.0 };
    let weight = |i: usize| {
        if model.angles.contains(&i) {
            model
                .rigids
                .iter()
                .find(|r| r.offset + 2 == i)
                .map_or(1.0, |r| r.radius())
        } else {
            model.length_factor[i]
        }
    };
    let sign = (0..x.len())
        .map(|i| x[i] * weight(i))
        .fold(0.0_f64, |m, v| if v.abs() > m.abs() { v } else { m })
        .signum();
    let f = if sign < 0.0 { -scale } else { scale };
    x.iter_mut().for_each(|v| *v *= f);
}

/// Each position sensor's displacement `(d r / d q) x` at the absolute
/// coordinates `q`.
fn sensor_shapes(model: &Model, q: &[f64], x: &[f64]) -> Vec<(String, [f64; 2])> {
    model
        .sensors
        .iter()
        .filter_map(|s| match &s.kind {
            SensorKind::Position(p) => {
                let d = p
                    .partials(|i| q[i])
                    .as_slice()
                    .iter()
                    .fold([0.0; 2], |w, &(d, dr)| {
                        [w[0] + dr[0] * x[d], w[1] + dr[1] * x[d]]
                    });
                Some((s.name.clone(), d))
            }
            _ => None,
        })
        .collect()
}

/// `sqrt(omega^2) / (2 pi)`, signed for `omega^2 < 0`, 0 for a rigid-body
/// mode.
fn frequency(omega_squared: f64, rigid: bool) -> f64 {
    if rigid {
        0.0
    } else {
        omega_squared.signum() * omega_squared.abs().sqrt() / std::f64::consts::TAU
    }
}

/// The subspace iteration's failure as the crate's error.
fn eigen_error(f: subspace::Failure, count: usize) -> Error {
    let at = At::STATICS;
    match f {
        subspace::Failure::Singular => Error::Singular {
            at,
            reason: "the shifted matrix [K - sigma M, Phi_q^T; Phi_q, 0] of the modal analysis \
                     could not be factorised (an eigenvalue at the shift, or a joint redundant at \
                     this state)"
                .into(),
            cause: Cause::Unknown,
        },
        subspace::Failure::MassNotDefinite => Error::Singular {
            at,
            reason: "the mass matrix is not positive definite on the joints' admissible motions \
                     (a coordinate without mass?): the modal problem has infinite frequencies"
                .into(),
            cause: Cause::Unknown,
        },
        subspace::Failure::NotConverged {
            iterations,
            block,
            change,
        } => Error::invalid(
            "--count",
            format!(
                "the {count} lowest modes did not converge in {iterations} subspace iterations \
                 (block of {block} vectors, relative change {change:.1e} > {TOLERANCE:.0e}): \
                 eigenvalues clustered at the cut; ask for fewer or more modes"
            ),
        ),
    }
}

/// The constrained modes of `scene` about the state `options.about` (see
/// the module documentation).
///
/// Errors: the scene's (an invalid scene, its statics' failure: a
/// mechanism without equilibrium, Newton, strain); a count of 0 or above
/// the constrained dimension (input errors at `--count`); a singular
/// shifted matrix or mass.
pub fn modes(scene: &Scene, options: &ModeOptions) -> Result<Modes> {
    let start = Instant::now();
    let model = Model::from_scene(scene)?;
    let settings = Settings::from_def(&scene.solver)?;
    let mut system = System::new(model, Scales::identity());
    let (nq, nl) = (system.n_q(), system.n_lambda());
    let free = nq.saturating_sub(nl);
    let count = checked_count(options.count, nq, nl)?;
    let mut newton = Newton::new(&system, settings.newton)?;
    let state = linearisation(&mut system, &mut newton, options.about, &settings)?;
    let Matrices {
        stiffness,
        mass,
        constraints,
    } = matrices(&mut system, &state.u, &state.lambda);
    let low = compensation(&mut system, &state.u);
    let pattern = system.pattern().clone();
    let (_, asymmetry) = symmetric_part(&pattern, nq, &stiffness);
    let (stiffness, stiffness_low) = symmetric_pair(&pattern, nq, &stiffness, &low);
    let (mass, _) = symmetric_part(&pattern, nq, &mass);
    let pencil = subspace::Pencil {
        pattern: &pattern,
        nq,
        stiffness: &stiffness,
        stiffness_low: &stiffness_low,
        mass: &mass,
        constraints: &constraints,
    };
    let request = subspace::Request {
        count,
        block: (count + 8).min(free),
        scale: diagonal_ratio(&pattern, nq, &stiffness, &mass),
        tolerance: TOLERANCE,
        iterations_per_block: ITERATIONS_PER_BLOCK,
        max_block: MAX_BLOCK,
        solver: settings.newton.linear_solver,
    };
    let eigen = subspace::lowest(&pencil, &request).map_err(|f| eigen_error(f, count))?;
    let model = system.model().clone();
    let q: Vec<f64> = (0..nq)
        .map(|i| system.absolute_coordinate(i, state.u[i]))
        .collect();
    let mut warnings = state.warnings;
    let modes: Vec<Mode> = eigen
        .values
        .iter()
        .zip(eigen.vectors)
        .enumerate()
        .map(|(k, (&w2, mut x))| {
            let rigid = w2.abs() <= eigen.zero;
            if !rigid && w2 < 0.0 {
                warnings.push(format!(
                    "mode {} has omega^2 = {w2:.6e} 1/s^2 < 0: the equilibrium is unstable (reported \
                     as the negative frequency -sqrt(-omega^2) / (2 pi); the motion grows as \
                     exp(sqrt(-omega^2) t))",
                    k + 1
                ));
            }
            normalise(&model, &mut x);
            Mode {
                frequency_hz: frequency(w2, rigid),
                omega_squared: w2,
                rigid_body: rigid,
                sensors: sensor_shapes(&model, &q, &x),
                shape: x,
            }
        })
        .collect();
    Ok(Modes {
        about: options.about,
        modes,
        q,
        lambda: state.lambda,
        stats: ModeStats {
            asymmetry,
            shift: eigen.shift,
            rigid_threshold: eigen.zero,
            constrained_dimension: free,
            iterations: eigen.iterations,
            solves: eigen.solves,
            factorizations: eigen.factorizations,
            block_size: eigen.block,
            static_iterations: state.static_iterations,
            linear_solver: eigen.linear_solver,
            wall_time_s: start.elapsed().as_secs_f64(),
        },
        warnings,
        model,
    })
}

/// What `flexmb modes --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct ModesReport {
    /// `"ok"`.
    pub status: &'static str,
    /// `"static"` or `"initial"`.
    pub about: About,
    /// The frequencies (Hz), ascending.
    pub frequencies_hz: Vec<f64>,
    /// Per mode: `frequency_hz`, `omega_squared` (1/s^2), `rigid_body`,
    /// and `shapes`, each position sensor's `[dx, dy]` (m per unit mode).
    pub modes: Vec<serde_json::Value>,
    /// The eigensolution's measures and cost.
    #[serde(flatten)]
    pub stats: ModeStats,
    /// Warnings; omitted when empty.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

impl Modes {
    /// The model the shapes' coordinates belong to (global indices as in
    /// [`Model::beams`], [`Model::rigids`], [`Model::point_masses`]).
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The frequencies (Hz), ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.modes.iter().map(|m| m.frequency_hz).collect()
    }

    /// The JSON summary of `flexmb modes --json`.
    pub fn report(&self) -> ModesReport {
        let modes = self
            .modes
            .iter()
            .map(|m| {
                let shapes: serde_json::Map<String, serde_json::Value> = m
                    .sensors
                    .iter()
                    .map(|(n, d)| (n.clone(), serde_json::json!(d)))
                    .collect();
                serde_json::json!({
                    "frequency_hz": m.frequency_hz,
                    "omega_squared": m.omega_squared,
                    "rigid_body": m.rigid_body,
                    "shapes": shapes,
                })
            })
            .collect();
        ModesReport {
            status: "ok",
            about: self.about,
            frequencies_hz: self.frequencies_hz(),
            modes,
            stats: self.stats,
            warnings: self.warnings.clone(),
        }
    }

    /// CSV text: a header `mode,frequency_hz,<sensor>.dx,<sensor>.dy,...`
    /// (position sensors in name order) and one row per mode, numbered
    /// from 1: frequencies in Hz, displacements in m per unit mode, each
    /// the shortest decimal that reads back to the same double (in
    /// exponent form below 1e-4 and from 1e15 on: a mode's round-off
    /// components, 1e-44, would otherwise print 44 zeros).
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::from("mode,frequency_hz");
        for (n, _) in self.modes.first().map_or(&[][..], |m| &m.sensors[..]) {
            write!(out, ",{n}.dx,{n}.dy").expect("writing to a String");
        }
        out.push('\n');
        for (k, m) in self.modes.iter().enumerate() {
            write!(out, "{},{}", k + 1, decimal(m.frequency_hz)).expect("writing to a String");
            for (_, d) in &m.sensors {
                write!(out, ",{},{}", decimal(d[0]), decimal(d[1])).expect("writing to a String");
            }
            out.push('\n');
        }
        out
    }

    /// The geometry of the mode-shape figure: one panel per mode (the
    /// first [`FIGURE_MODES`]), each with the state's configuration and
    /// the mode added at a visible amplitude.
    #[cfg_attr(not(feature = "report"), allow(dead_code))]
    pub(crate) fn figure(&self) -> Figure {
        let amplitude = FIGURE_AMPLITUDE * self.model.characteristic_length();
        let at_rest = vec![0.0; self.q.len()];
        let panels = self
            .modes
            .iter()
            .take(FIGURE_MODES)
            .enumerate()
            .map(|(k, m)| {
                let kind = if m.rigid_body {
                    " (rigid body)".to_string()
                } else if m.frequency_hz < 0.0 {
                    " (unstable)".to_string()
                } else {
                    String::new()
                };
                FigurePanel {
                    title: format!("mode {}: {:.6} Hz{kind}", k + 1, m.frequency_hz),
                    rest: self.configuration(&at_rest, 0.0),
                    moved: self.configuration(&m.shape, amplitude),
                }
            })
            .collect();
        let rest = match self.about {
            About::Static => "equilibrium",
            About::Initial => "initial state",
        };
        Figure { rest, panels }
    }

    /// The bodies at `q + a x`: beams sampled through their shape
    /// functions, rigid bodies' centres and point masses.
    #[cfg_attr(not(feature = "report"), allow(dead_code))]
    fn configuration(&self, x: &[f64], a: f64) -> Configuration {
        let model = &self.model;
        let at = |i: usize| self.q[i] + a * x[i];
        let beams =
            model
                .beams
                .iter()
                .map(|b| {
                    let per = (FIGURE_POINTS.div_ceil(b.elements)).clamp(1, 8);
                    let l = b.element.length;
                    let mut line = Vec::with_capacity(b.elements * per + 1);
                    for e in 0..b.elements {
                        let d = b.node_dof(e);
                        for s in 0..per {
                            let w = beam::shape(s as f64 / per as f64);
                            let weights = [w[0], l * w[1], w[2], l * w[3]];
                            line.push([0, 1].map(|c| {
                                (0..4).map(|k| weights[k] * at(d + 2 * k + c)).sum::<f64>()
                            }));
                        }
                    }
                    let end = b.node_dof(b.elements);
                    line.push([at(end), at(end + 1)]);
                    line
                })
                .collect();
        Configuration {
            beams,
            rigid_bodies: model
                .rigids
                .iter()
                .map(|r| [at(r.offset), at(r.offset + 1)])
                .collect(),
            point_masses: model
                .point_masses
                .iter()
                .map(|p| [at(p.offset), at(p.offset + 1)])
                .collect(),
        }
    }

    /// Writes the SVG of the first (up to [`FIGURE_MODES`]) mode shapes
    /// to `path`: beams drawn through their shape functions, the state
    /// about which they vibrate faint, each mode added with its largest
    /// position displacement [`FIGURE_AMPLITUDE`] times the model's size,
    /// rigid bodies and point masses as markers, equal axes (m). Needs the
    /// `report` feature (plotters); without it, [`Error::Unavailable`].
    pub fn write_svg(&self, path: &Path) -> Result<()> {
        #[cfg(feature = "report")]
        {
            self.figure().write_svg(path)
        }
        #[cfg(not(feature = "report"))]
        {
            let _ = path;
            Err(Error::Unavailable {
                what: "flexmb modes --svg (the mode-shape figure)".into(),
                feature: "report",
            })
        }
    }
}

/// `v` as the shortest decimal that reads back to it: plain, or in
/// exponent form for `0 < |v| < 1e-4` and `|v| >= 1e15` (and non-finite
/// values as Rust writes them).
fn decimal(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) || !a.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Modes drawn in the figure.
pub const FIGURE_MODES: usize = 4;
/// The drawn amplitude of a mode's largest position displacement,
/// relative to the model's size.
pub const FIGURE_AMPLITUDE: f64 = 0.1;
/// Points per beam drawn at least (each element sampled at 1 to 8
/// points of its shape functions).
const FIGURE_POINTS: usize = 160;

/// The bodies in one configuration (m).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(not(feature = "report"), allow(dead_code))]
pub(crate) struct Configuration {
    /// Each beam as a polyline through its shape functions.
    pub beams: Vec<Vec<[f64; 2]>>,
    /// Rigid bodies' centres of mass.
    pub rigid_bodies: Vec<[f64; 2]>,
    /// Point masses.
    pub point_masses: Vec<[f64; 2]>,
}

/// One mode of the figure.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(not(feature = "report"), allow(dead_code))]
pub(crate) struct FigurePanel {
    /// `mode k: f Hz`.
    pub title: String,
    /// The state the mode is about.
    pub rest: Configuration,
    /// That state plus the scaled mode.
    pub moved: Configuration,
}

/// The mode-shape figure's geometry; drawn by `crate::report::plot`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(not(feature = "report"), allow(dead_code))]
pub(crate) struct Figure {
    /// What the faint configuration is: `"equilibrium"` or `"initial state"`.
    pub rest: &'static str,
    /// One panel per mode.
    pub panels: Vec<FigurePanel>,
}
