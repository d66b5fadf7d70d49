//! The DAE the integrator sees: the physical [`Assembly`] behind the
//! scaling layer ([`crate::scaling`]).
//!
//! In scaled form the system works on `q* = D^-1 q`, `v* = T D^-1 v`,
//! `a* = T^2 D^-1 a`, `t* = t / T` and `lambda*`, and returns
//!
//! ```text
//! r*_q = D r_q / (L F),   r*_Phi = C Phi,
//! J*   = diag(D/(LF), C) J diag(D, C L F),
//! ```
//!
//! with the physical matrix's weights `c_m = c*_m / T^2` and
//! `c_d = c*_d / T`. On the dimensional path (every scale 1) it hands its
//! arguments to the assembly unchanged, without copies.

use crate::assembly::Assembly;
use crate::error::Violation;
use crate::integrator::{Dae, Layout, MatrixCoefficients, Unknowns};
use crate::linalg::Pattern;
use crate::model::Model;
use crate::scaling::{Scales, Scaling};

/// The scaled DAE of an [`Assembly`].
pub struct System {
    assembly: Assembly,
    scaling: Scaling,
    /// Per pattern slot, the factor of the scaling congruence (empty when dimensional).
    slot_scale: Vec<f64>,
    /// Per equation, the left factor `diag(D/(LF), C)` (empty when dimensional).
    row_scale: Vec<f64>,
    /// The assembly's Newton weights in scaled units.
    weights: Vec<f64>,
    multiplier_weights: Vec<f64>,
    diagonal_factors: Vec<f64>,
    /// Physical work buffers.
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    lambda: Vec<f64>,
}

impl System {
    /// The model's assembly under `scales`.
    pub fn new(model: Model, scales: Scales) -> Self {
        Self::wrap(Assembly::new(model), scales)
    }

    /// `assembly` under `scales`.
    pub fn wrap(assembly: Assembly, scales: Scales) -> Self {
        let model = assembly.model();
        let scaling = Scaling::new(model, scales);
        let (nq, nl) = (model.n_q(), model.n_constraints());
        let (slot_scale, row_scale) = if scales.is_identity() {
            (Vec::new(), Vec::new())
        } else {
            let (left, right) = congruence(&scaling);
            let slots = assembly
                .pattern()
                .entries()
                .map(|(i, j, _)| left[i] * right[j])
                .collect();
            (slots, left)
        };
        // The assembly's Newton weights in scaled units: a scaled increment
        // is D^-1 times the physical one, a scaled multiplier 1 / (c L F)
        // times it, and a scaled diagonal entry D^2 / (L F) times it.
        let lf = scales.length * scales.force;
        let d = &scaling.d;
        let weights = assembly
            .increment_weights()
            .iter()
            .zip(d)
            .map(|(w, d)| w * d)
            .collect();
        let multiplier_weights = assembly
            .multiplier_weights()
            .iter()
            .enumerate()
            .map(|(r, w)| w * scaling.lambda_factor(r))
            .collect();
        let diagonal_factors = assembly
            .diagonal_factors()
            .iter()
            .zip(d)
            .map(|(f, d)| f * lf / (d * d))
            .collect();
        Self {
            q: vec![0.0; nq],
            v: vec![0.0; nq],
            a: vec![0.0; nq],
            lambda: vec![0.0; nl],
            assembly,
            scaling,
            slot_scale,
            row_scale,
            weights,
            multiplier_weights,
            diagonal_factors,
        }
    }

    /// The physical assembly.
    pub fn assembly(&self) -> &Assembly {
        &self.assembly
    }

    /// The model.
    pub fn model(&self) -> &Model {
        self.assembly.model()
    }

    /// The scaling in use.
    pub fn scaling(&self) -> &Scaling {
        &self.scaling
    }

    /// Largest |chord strain| of any element over the states checked so far
    /// (every accepted step).
    pub fn max_strain(&self) -> f64 {
        self.assembly.health().max_strain
    }

    /// The absolute physical coordinate `i` (m, slope, rad) of its scaled
    /// displacement `x`: `q0_i + d_i x`.
    pub fn absolute_coordinate(&self, i: usize, x: f64) -> f64 {
        self.model().q0[i] + self.scaling.coordinate(i, x)
    }

    /// Initial coordinates in the system's (scaled) units: the reference
    /// configuration, zero displacement.
    pub fn initial_coordinates(&self) -> Vec<f64> {
        vec![0.0; self.model().n_q()]
    }

    /// The model's initial velocities in the system's (scaled) units,
    /// `v* = T D^-1 v0`.
    pub fn initial_velocities(&self) -> Vec<f64> {
        self.scaling.scaled_velocities(&self.model().v0)
    }

    /// True on the dimensional path.
    fn identity(&self) -> bool {
        self.row_scale.is_empty()
    }

    /// Loads the scaled unknowns into the physical buffers (velocities
    /// only when given).
    fn unscale(&mut self, x: &Unknowns) {
        self.scaling.coordinates(x.q, &mut self.q);
        self.scaling.velocities(x.v, &mut self.v);
        self.scaling.accelerations(x.a, &mut self.a);
        self.scaling.multipliers(x.lambda, &mut self.lambda);
    }
}

/// Left and right diagonal factors `diag(D/(LF), C)`, `diag(D, C L F)`.
fn congruence(s: &Scaling) -> (Vec<f64>, Vec<f64>) {
    let lf = s.scales.length * s.scales.force;
    let left =
        s.d.iter()
            .map(|d| d / lf)
            .chain(s.c.iter().copied())
            .collect();
    let right =
        s.d.iter()
            .copied()
            .chain(s.c.iter().map(|c| c * lf))
            .collect();
    (left, right)
}

impl Dae for System {
    fn n_q(&self) -> usize {
        self.assembly.n_q()
    }

    fn n_lambda(&self) -> usize {
        self.assembly.n_lambda()
    }

    fn pattern(&self) -> &Pattern {
        self.assembly.pattern()
    }

    fn increment_weights(&self) -> &[f64] {
        &self.weights
    }

    fn multiplier_weights(&self) -> &[f64] {
        &self.multiplier_weights
    }

    fn diagonal_factors(&self) -> &[f64] {
        &self.diagonal_factors
    }

    fn velocity_dependent(&self) -> bool {
        self.assembly.velocity_dependent()
    }

    fn residual(&mut self, t: f64, x: &Unknowns, load: f64, r: &mut [f64]) {
        // The dimensional path reads its arguments in place: unscaling
        // would copy them unchanged (three passes over the unknowns, a
        // tenth of a residual's memory traffic at n = 10 000).
        if self.identity() {
            return self.assembly.residual(t, x, load, r);
        }
        self.unscale(x);
        let time = self.scaling.time(t);
        let physical = Unknowns {
            q: &self.q,
            v: &self.v[..x.v.len()],
            a: &self.a,
            lambda: &self.lambda,
        };
        self.assembly.residual(time, &physical, load, r);
        for (ri, f) in r.iter_mut().zip(&self.row_scale) {
            *ri *= f;
        }
    }

    fn inertia(&mut self, a: &[f64], out: &mut [f64]) {
        if self.identity() {
            return self.assembly.inertia(a, out);
        }
        self.scaling.accelerations(a, &mut self.a);
        self.assembly.inertia(&self.a, out);
        for (o, f) in out.iter_mut().zip(&self.row_scale) {
            *o *= f;
        }
    }

    fn iteration_matrix(
        &mut self,
        t: f64,
        x: &Unknowns,
        load: f64,
        c: MatrixCoefficients,
        vals: &mut [f64],
    ) {
        if self.identity() {
            return self.assembly.iteration_matrix(t, x, load, c, vals);
        }
        self.unscale(x);
        let time = self.scaling.scales.time;
        let physical = MatrixCoefficients {
            mass: c.mass / time.powi(2),
            damping: c.damping / time,
            stiffness: c.stiffness,
        };
        let state = Unknowns {
            q: &self.q,
            v: &self.v[..x.v.len()],
            a: &self.a,
            lambda: &self.lambda,
        };
        self.assembly
            .iteration_matrix(t * time, &state, load, physical, vals);
        for (v, s) in vals.iter_mut().zip(&self.slot_scale) {
            *v *= s;
        }
    }

    fn constraint_rate(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        // Physical: Phi_q v - f'(t); scaled: C T (Phi_q v + Phi_t).
        self.scaling.coordinates(q, &mut self.q);
        self.scaling.velocities(v, &mut self.v);
        let time = self.scaling.time(t);
        self.assembly.constraint_rate(time, &self.q, &self.v, out);
        self.scaling.scale_constraint_rates(out, 1);
    }

    fn acceleration_rhs(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        // Scaled: C T^2 gamma.
        self.scaling.coordinates(q, &mut self.q);
        self.scaling.velocities(v, &mut self.v);
        let time = self.scaling.time(t);
        self.assembly.acceleration_rhs(time, &self.q, &self.v, out);
        self.scaling.scale_constraint_rates(out, 2);
    }

    fn check_state(&mut self, t: f64, q: &[f64]) -> Result<(), Violation> {
        self.scaling.coordinates(q, &mut self.q);
        let time = self.scaling.time(t);
        self.assembly.check_state(time, &self.q)
    }

    fn physical_time(&self, t: f64) -> f64 {
        self.scaling.time(t)
    }

    fn layout(&self) -> Option<Layout<'_>> {
        Some(Layout {
            model: self.model(),
            scaling: Some(&self.scaling),
        })
    }
}
