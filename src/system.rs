//! The assembled system the integrator sees: the physical model behind the
//! scaling layer, on a fixed sparse pattern.
//!
//! Its coordinates are the *displacements* `u = q - q0` from the straight
//! reference configuration `q0`, not the absolute nodal coordinates: the
//! element forces then take every difference between small numbers (see
//! [`Deformation`]), which keeps the residual exact to round-off of the
//! deformation on meshes of thousands of elements. The equations are those
//! of `q = q0 + u`:
//!
//! Physical residual and iteration matrix (SI):
//!
//! ```text
//! r_q   = M a + K_T q + sum_e Q_L,e(q) - load F_ext + Phi_q^T lambda
//! r_Phi = Phi(q, t)
//! J     = [ c_mass M + c_stiff (K_T + sum_e dQ_L,e/dq + (Phi_q^T lambda)_q),  Phi_q^T ;  Phi_q, 0 ]
//! ```
//!
//! `M`, `K_T`, `F_ext` and the linear rows of `Phi_q` are constant: the
//! iteration matrix starts from their pre-assembled values and adds the
//! axial tangent per element and the nonlinear joints' Jacobians and
//! curvature `(Phi_q^T lambda)_q` on pattern slots found once; the residual evaluates `M a + K_T e + Q_L` element by
//! element on the 4x4 Kronecker factors (cheaper than a global sparse
//! product, and exact to the round-off of the deformation).
//! In scaled form (see [`crate::scaling`]) the system works on
//! `q* = D^-1 q`, `t* = t / T`, `lambda*`, and returns
//! `r*_q = D r_q / (L F)`, `r*_Phi = C Phi`,
//! `J* = diag(D/(LF), C) J diag(D, C L F)` with physical `c_mass = c*_mass / T^2`.

use crate::error::Violation;
use crate::integrator::Dae;
use crate::linalg::Pattern;
use crate::model::beam::{Deformation, Mat8, Vec8};
use crate::model::joint::Evaluation;
use crate::model::{Model, RigidBody, RowKind};
use crate::scaling::{Scales, Scaling};

/// One element's place in the global system.
struct ElementPlace {
    beam: usize,
    /// First of its 8 consecutive coordinates.
    dof: usize,
}

/// Pattern slots of one nonlinear joint, in the order of its
/// [`Evaluation`]'s entries: per Jacobian entry `(row, dof)` and
/// `(dof, row)`, per curvature entry `(i, j)`.
struct JointSlots {
    /// Its first constraint equation (index among all multipliers).
    row: usize,
    jacobian: Vec<[usize; 2]>,
    curvature: Vec<usize>,
}

/// Matrix entries `(row, column)` of the global system.
type Entries = Vec<(usize, usize)>;

/// The DAE of a [`Model`] under a [`Scaling`].
pub struct System {
    model: Model,
    scaling: Scaling,
    pattern: Pattern,
    /// Physical `M` on the pattern.
    mass_vals: Vec<f64>,
    /// Physical `K_T` on the pattern.
    bending_vals: Vec<f64>,
    /// The constant `Phi_q` and `Phi_q^T` blocks on the pattern.
    constraint_vals: Vec<f64>,
    /// `Phi(q0, 0) + f(0)` of each linear row, i.e. without the driver
    /// motion (zero to round-off for well-assembled scenes).
    phi0: Vec<f64>,
    joint_slots: Vec<JointSlots>,
    /// Buffers of one nonlinear joint's evaluation.
    eval: Evaluation,
    /// Where each element's forces go: read by every residual, so kept
    /// apart from the slots, which only the iteration matrix needs (at
    /// n = 10 000 the residual's stride through both cost 6 % of a run).
    elements: Vec<ElementPlace>,
    /// Pattern slots of each element's 8x8 block, row-major.
    element_slots: Vec<[usize; 64]>,
    /// Per pattern slot, the factor of the scaling congruence (empty when dimensional).
    slot_scale: Vec<f64>,
    /// Per equation, the left factor `diag(D/(LF), C)` (empty when dimensional).
    row_scale: Vec<f64>,
    weights: Vec<f64>,
    /// [`Dae::multiplier_weights`]: per row, the physical multiplier per
    /// solver multiplier, over the model's size (squared for a
    /// dimensionless row).
    multiplier_weights: Vec<f64>,
    /// [`Dae::diagonal_factors`]: `L F / d_i^2` for positions, undoing the
    /// congruence `D A D / (L F)` on the diagonal, 0 for slopes and angles.
    diagonal_factors: Vec<f64>,
    /// Largest |chord strain| of any element over the checked states.
    max_strain: f64,
    /// Physical work buffers (`q` holds displacements).
    q: Vec<f64>,
    a: Vec<f64>,
    lambda: Vec<f64>,
}

/// Adds the rigid bodies' `diag(m, m, J) a` (physical) to `out`.
fn add_rigid_inertia(rigids: &[RigidBody], a: &[f64], out: &mut [f64]) {
    for b in rigids {
        let o = b.offset;
        out[o] += b.mass * a[o];
        out[o + 1] += b.mass * a[o + 1];
        out[o + 2] += b.inertia * a[o + 2];
    }
}

/// `q0 + u`, the absolute coordinate `i`.
fn absolute<'a>(q0: &'a [f64], u: &'a [f64]) -> impl Fn(usize) -> f64 + Copy + 'a {
    move |i| q0[i] + u[i]
}

impl System {
    /// Builds the pattern, constant matrices and scaling factors.
    pub fn new(model: Model, scales: Scales) -> Self {
        let scaling = Scaling::new(&model, scales);
        let (nq, nl) = (model.n_q(), model.n_constraints());
        let nr = model.rows.len();
        // Each nonlinear joint's entries, from one evaluation (their
        // coordinates do not depend on the state).
        let mut eval = Evaluation::new();
        let unit = [1.0; 2];
        let mut first = nr;
        let joint_entries: Vec<(usize, Entries, Entries)> = model
            .nonlinear
            .iter()
            .map(|j| {
                j.evaluate(|i| model.q0[i], Some(&unit), &mut eval);
                let row = first;
                first += j.rows();
                let jac = eval
                    .jacobian
                    .iter()
                    .map(|&(k, d, _)| (nq + row + k, d))
                    .collect();
                let curv = eval.curvature.iter().map(|&(a, b, _)| (a, b)).collect();
                (row, jac, curv)
            })
            .collect();
        let mut elements = Vec::new();
        let mut entries = Vec::new();
        for (bi, b) in model.beams.iter().enumerate() {
            for k in 0..b.elements {
                let dof = b.node_dof(k);
                for i in 0..8 {
                    for j in 0..8 {
                        entries.push((dof + i, dof + j));
                    }
                }
                elements.push((bi, dof));
            }
        }
        for (r, row) in model.rows.iter().enumerate() {
            for &(d, _) in &row.terms {
                entries.push((nq + r, d));
                entries.push((d, nq + r));
            }
        }
        for (_, jac, curv) in &joint_entries {
            for &(r, d) in jac {
                entries.push((r, d));
                entries.push((d, r));
            }
            entries.extend(curv);
        }
        let pattern = Pattern::new(nq + nl, entries);
        let slot = |i, j| pattern.slot(i, j).expect("entry in the pattern");
        let joint_slots = joint_entries
            .iter()
            .map(|(row, jac, curv)| JointSlots {
                row: *row,
                jacobian: jac.iter().map(|&(r, d)| [slot(r, d), slot(d, r)]).collect(),
                curvature: curv.iter().map(|&(a, b)| slot(a, b)).collect(),
            })
            .collect();
        let element_slots: Vec<[usize; 64]> = elements
            .iter()
            .map(|&(_, dof)| {
                let idx: Vec<usize> = (dof..dof + 8).collect();
                pattern
                    .block_slots(&idx, &idx)
                    .try_into()
                    .expect("8x8 block")
            })
            .collect();
        let elements: Vec<ElementPlace> = elements
            .into_iter()
            .map(|(beam, dof)| ElementPlace { beam, dof })
            .collect();
        let bending: Vec<Mat8> = model
            .beams
            .iter()
            .map(|b| b.element.bending_stiffness())
            .collect();
        let mut mass_vals = vec![0.0; pattern.nnz()];
        let mut bending_vals = vec![0.0; pattern.nnz()];
        let mut constraint_vals = vec![0.0; pattern.nnz()];
        for (e, slots) in elements.iter().zip(&element_slots) {
            let m = model.beams[e.beam].element.mass();
            for (k, &s) in slots.iter().enumerate() {
                mass_vals[s] += m[(k / 8, k % 8)];
                bending_vals[s] += bending[e.beam][(k / 8, k % 8)];
            }
        }
        for (r, row) in model.rows.iter().enumerate() {
            for &(d, c) in &row.terms {
                constraint_vals[slot(nq + r, d)] += c;
                constraint_vals[slot(d, nq + r)] += c;
            }
        }
        for b in &model.rigids {
            let o = b.offset;
            for (i, m) in [(o, b.mass), (o + 1, b.mass), (o + 2, b.inertia)] {
                mass_vals[slot(i, i)] += m;
            }
        }
        let (slot_scale, row_scale) = if scales.is_identity() {
            (Vec::new(), Vec::new())
        } else {
            let (left, right) = Self::congruence(&scaling);
            let slots = pattern
                .entries()
                .map(|(i, j, _)| left[i] * right[j])
                .collect();
            (slots, left)
        };
        let lc = model.characteristic_length();
        let weights = (0..nq)
            .map(|i| model.length_factor[i] * scaling.d[i] / lc)
            .collect();
        // A length row's multiplier (N) over a position's stiffness (N/m)
        // is a length, relative to lc; a dimensionless row's (N m, conjugate
        // to a slope or angle) is a length times lc.
        let multiplier_weights = model
            .row_kinds()
            .enumerate()
            .map(|(r, kind)| {
                let size = match kind {
                    RowKind::Length => lc,
                    RowKind::Dimensionless => lc * lc,
                };
                scaling.lambda_factor(r) / size
            })
            .collect();
        // Positions only (a node's or a body's x and y): the stiffness in
        // N/m that turns a force into a length.
        let lf = scaling.scales.length * scaling.scales.force;
        let mut diagonal_factors = vec![0.0; nq];
        for i in model.position_coordinates() {
            diagonal_factors[i] = lf / (scaling.d[i] * scaling.d[i]);
        }
        Self {
            pattern,
            mass_vals,
            bending_vals,
            constraint_vals,
            phi0: model
                .rows
                .iter()
                .map(|r| r.residual(|i| model.q0[i], 0.0) + r.motion_at(0.0)[0])
                .collect(),
            joint_slots,
            eval,
            elements,
            element_slots,
            slot_scale,
            row_scale,
            weights,
            multiplier_weights,
            diagonal_factors,
            max_strain: 0.0,
            q: vec![0.0; nq],
            a: vec![0.0; nq],
            lambda: vec![0.0; nl],
            model,
            scaling,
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

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Largest |chord strain| of any element over the states checked so far
    /// (every accepted step).
    pub fn max_strain(&self) -> f64 {
        self.max_strain
    }

    /// The scaling in use.
    pub fn scaling(&self) -> &Scaling {
        &self.scaling
    }

    /// Initial coordinates in the system's (scaled) units: the reference
    /// configuration, zero displacement.
    pub fn initial_coordinates(&self) -> Vec<f64> {
        vec![0.0; self.model.n_q()]
    }

    /// The model's initial velocities in the system's (scaled) units,
    /// `v* = T D^-1 v0`.
    pub fn initial_velocities(&self) -> Vec<f64> {
        let t = self.scaling.scales.time;
        self.model
            .v0
            .iter()
            .zip(&self.scaling.d)
            .map(|(v, d)| v * t / d)
            .collect()
    }

    /// Deformation of element `e` from the physical displacements `u`.
    fn deformation(&self, u: &[f64], beam: usize, dof: usize) -> Deformation {
        let b = &self.model.beams[beam];
        Deformation::of_displacement(
            &Vec8::from_column_slice(&u[dof..dof + 8]),
            b.element.length,
            b.direction,
        )
    }

    /// Loads scaled coordinates into the physical buffer.
    fn unscale_coordinates(&mut self, q: &[f64]) {
        for ((p, x), d) in self.q.iter_mut().zip(q).zip(&self.scaling.d) {
            *p = x * d;
        }
    }

    /// Loads scaled coordinates and velocities into the physical buffers
    /// (velocities, `v = D v* / T`, into the acceleration buffer: used
    /// outside the residual only); returns the time scale `T`.
    fn unscale_state(&mut self, q: &[f64], v: &[f64]) -> f64 {
        self.unscale_coordinates(q);
        let t = self.scaling.scales.time;
        for ((p, x), d) in self.a.iter_mut().zip(v).zip(&self.scaling.d) {
            *p = x * d / t;
        }
        t
    }

    /// A physical constraint rate of time order `order` (1: `dPhi/dt`, 2:
    /// `gamma`) in scaled units: `C T^order` times it.
    fn scale_constraint_rates(&self, out: &mut [f64], order: i32) {
        let f = self.scaling.scales.time.powi(order);
        for (o, c) in out.iter_mut().zip(&self.scaling.c) {
            *o *= c * f;
        }
    }

    /// Loads scaled accelerations and multipliers into the physical buffers.
    fn unscale_rates(&mut self, a: &[f64], lambda: &[f64]) {
        self.unscale_accelerations(a);
        self.unscale_multipliers(lambda);
    }

    /// Loads scaled accelerations into the physical buffer (`a = D a* / T^2`).
    fn unscale_accelerations(&mut self, a: &[f64]) {
        let t2 = self.scaling.scales.time.powi(2);
        for ((p, x), d) in self.a.iter_mut().zip(a).zip(&self.scaling.d) {
            *p = x * d / t2;
        }
    }

    /// Loads scaled multipliers into the physical buffer.
    fn unscale_multipliers(&mut self, lambda: &[f64]) {
        for (r, l) in lambda.iter().enumerate() {
            self.lambda[r] = l * self.scaling.lambda_factor(r);
        }
    }
}

impl Dae for System {
    fn n_q(&self) -> usize {
        self.model.n_q()
    }

    fn n_lambda(&self) -> usize {
        self.model.n_constraints()
    }

    fn pattern(&self) -> &Pattern {
        &self.pattern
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

    fn residual(&mut self, t: f64, q: &[f64], a: &[f64], lambda: &[f64], load: f64, r: &mut [f64]) {
        // The dimensional path reads its arguments in place: unscaling
        // would copy them unchanged (three passes over the unknowns, a
        // tenth of a residual's memory traffic at n = 10 000).
        let scaled = !self.row_scale.is_empty();
        if scaled {
            self.unscale_coordinates(q);
            self.unscale_rates(a, lambda);
        }
        let (q, a, lambda): (&[f64], &[f64], &[f64]) = if scaled {
            (&self.q, &self.a, &self.lambda)
        } else {
            (q, a, lambda)
        };
        let nq = self.model.n_q();
        // r starts as the external force, -load F_ext, or zero.
        match &self.model.external_force {
            Some(f) => {
                for (ri, fi) in r.iter_mut().zip(f) {
                    *ri = -load * fi;
                }
            }
            None => r[..nq].fill(0.0),
        }
        for e in &self.elements {
            let el = &self.model.beams[e.beam].element;
            let d = self.deformation(q, e.beam, e.dof);
            let acc = Vec8::from_column_slice(&a[e.dof..e.dof + 8]);
            let (f, _) = el.force(&d, &acc);
            for i in 0..8 {
                r[e.dof + i] += f[i];
            }
        }
        let time = t * self.scaling.scales.time;
        for (k, row) in self.model.rows.iter().enumerate() {
            for &(d, c) in &row.terms {
                r[d] += c * lambda[k];
            }
            // Phi(q0 + u, t) = Phi(q0, 0) + f(0) + Phi_q u - f(t): the rows
            // are linear.
            let linear = row.terms.iter().map(|&(d, c)| c * q[d]).sum::<f64>();
            r[nq + k] = self.phi0[k] + linear - row.motion_at(time)[0];
        }
        add_rigid_inertia(&self.model.rigids, a, r);
        // Nonlinear joints: Phi at q = q0 + u, and Phi_q^T lambda.
        let at = absolute(&self.model.q0, q);
        for (joint, s) in self.model.nonlinear.iter().zip(&self.joint_slots) {
            let l = &lambda[s.row..s.row + joint.rows()];
            joint.evaluate(at, None, &mut self.eval);
            r[nq + s.row..nq + s.row + joint.rows()]
                .copy_from_slice(&self.eval.phi[..joint.rows()]);
            for &(k, d, v) in &self.eval.jacobian {
                r[d] += v * l[k];
            }
        }
        if scaled {
            for (ri, f) in r.iter_mut().zip(&self.row_scale) {
                *ri *= f;
            }
        }
    }

    fn inertia(&mut self, a: &[f64], out: &mut [f64]) {
        self.unscale_accelerations(a);
        out.fill(0.0);
        for e in &self.elements {
            let el = &self.model.beams[e.beam].element;
            let f = el.inertia(&Vec8::from_column_slice(&self.a[e.dof..e.dof + 8]));
            for i in 0..8 {
                out[e.dof + i] += f[i];
            }
        }
        add_rigid_inertia(&self.model.rigids, &self.a, out);
        if !self.row_scale.is_empty() {
            for (o, f) in out.iter_mut().zip(&self.row_scale) {
                *o *= f;
            }
        }
    }

    fn iteration_matrix(
        &mut self,
        _t: f64,
        q: &[f64],
        lambda: &[f64],
        c_mass: f64,
        c_stiff: f64,
        vals: &mut [f64],
    ) {
        // Linear rows: Phi_qq = 0; nonlinear joints add their Jacobian and
        // the curvature (Phi_q^T lambda)_q.
        self.unscale_coordinates(q);
        self.unscale_multipliers(lambda);
        let c_mass = c_mass / self.scaling.scales.time.powi(2);
        for (k, v) in vals.iter_mut().enumerate() {
            *v = c_mass * self.mass_vals[k]
                + c_stiff * self.bending_vals[k]
                + self.constraint_vals[k];
        }
        if c_stiff != 0.0 {
            for (e, slots) in self.elements.iter().zip(&self.element_slots) {
                let el = &self.model.beams[e.beam].element;
                let d = self.deformation(&self.q, e.beam, e.dof);
                let t = el.axial_tangent(&el.axial_state(&d));
                for (k, &s) in slots.iter().enumerate() {
                    vals[s] += c_stiff * t[(k / 8, k % 8)];
                }
            }
        }
        let at = absolute(&self.model.q0, &self.q);
        for (joint, s) in self.model.nonlinear.iter().zip(&self.joint_slots) {
            let l = &self.lambda[s.row..s.row + joint.rows()];
            joint.evaluate(at, (c_stiff != 0.0).then_some(l), &mut self.eval);
            for (&(_, _, v), sl) in self.eval.jacobian.iter().zip(&s.jacobian) {
                vals[sl[0]] += v;
                vals[sl[1]] += v;
            }
            for (&(_, _, v), &sl) in self.eval.curvature.iter().zip(&s.curvature) {
                vals[sl] += c_stiff * v;
            }
        }
        for (v, s) in vals.iter_mut().zip(&self.slot_scale) {
            *v *= s;
        }
    }

    fn constraint_rate(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        // Physical: Phi_q v - f'(t); scaled: C T (Phi_q v + Phi_t) with
        // v = D v* / T.
        let time = self.unscale_state(q, v);
        let v = &self.a;
        for (k, row) in self.model.rows.iter().enumerate() {
            let rate = row.terms.iter().map(|&(d, c)| c * v[d]).sum::<f64>();
            out[k] = rate - row.motion_at(t * time)[1];
        }
        let at = absolute(&self.model.q0, &self.q);
        for (joint, s) in self.model.nonlinear.iter().zip(&self.joint_slots) {
            joint.evaluate(at, None, &mut self.eval);
            out[s.row..s.row + joint.rows()].fill(0.0);
            for &(k, d, x) in &self.eval.jacobian {
                out[s.row + k] += x * v[d];
            }
        }
        self.scale_constraint_rates(out, 1);
    }

    fn acceleration_rhs(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        // Physical: f''(t) for a linear row, -v^T Phi_r,qq v for a nonlinear
        // one (its curvature with lambda = e_r); scaled: C T^2 gamma.
        let time = self.unscale_state(q, v);
        let v = &self.a;
        for (k, row) in self.model.rows.iter().enumerate() {
            out[k] = row.motion_at(t * time)[2];
        }
        let at = absolute(&self.model.q0, &self.q);
        for (joint, s) in self.model.nonlinear.iter().zip(&self.joint_slots) {
            for k in 0..joint.rows() {
                let mut e = [0.0; 2];
                e[k] = 1.0;
                joint.evaluate(at, Some(&e), &mut self.eval);
                out[s.row + k] = -self
                    .eval
                    .curvature
                    .iter()
                    .map(|&(i, j, h)| h * v[i] * v[j])
                    .sum::<f64>();
            }
        }
        self.scale_constraint_rates(out, 2);
    }

    fn check_state(&mut self, q: &[f64]) -> Result<(), Violation> {
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return Err(Violation::NonFinite {
                what: format!("coordinate {i}"),
            });
        }
        let limit = self.model.solver.strain_limit;
        self.unscale_coordinates(q);
        for (bi, b) in self.model.beams.iter().enumerate() {
            for k in 0..b.elements {
                let d = self.deformation(&self.q, bi, b.node_dof(k));
                let strain = b.element.strain(&d);
                self.max_strain = self.max_strain.max(strain.abs());
                if strain.is_nan() || strain.abs() > limit {
                    return Err(Violation::Strain {
                        body: self.model.beams[bi].name.clone(),
                        element: k,
                        strain,
                        limit,
                    });
                }
            }
        }
        Ok(())
    }

    fn physical_time(&self, t: f64) -> f64 {
        t * self.scaling.scales.time
    }
}
