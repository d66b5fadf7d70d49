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
//! r_Phi = Phi(q)
//! J     = [ c_mass M + c_stiff (K_T + sum_e dQ_L,e/dq),  Phi_q^T ;  Phi_q, 0 ]
//! ```
//!
//! `M`, `K_T`, `Phi_q` and `F_ext` are constant: the iteration matrix
//! starts from their pre-assembled values and adds only the axial tangent
//! per element; the residual evaluates `M a + K_T e + Q_L` element by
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
use crate::model::{Model, Point};
use crate::scaling::{Scales, Scaling};

/// One element's place in the global system.
struct ElementSlot {
    beam: usize,
    /// First of its 8 consecutive coordinates.
    dof: usize,
    /// Pattern slots of its 8x8 block, row-major.
    slots: [usize; 64],
}

/// Pattern slots of one pin's Jacobian entries: per coordinate of each
/// point, in [`Point::jacobian`]'s order, `[(row0, dof), (row1, dof),
/// (dof, row0), (dof, row1)]`, and the angle's diagonal slot of a rigid
/// point for the `Phi_qq lambda` term.
struct PinSlots {
    row: usize,
    a: Vec<[usize; 4]>,
    b: Vec<[usize; 4]>,
    a_angle: Option<usize>,
    b_angle: Option<usize>,
}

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
    /// `Phi(q0)` of each constraint row (zero to round-off for valid scenes).
    phi0: Vec<f64>,
    pin_slots: Vec<PinSlots>,
    /// Jacobian entries of one point (reused, never more than three).
    point_jacobian: Vec<(usize, [f64; 2])>,
    elements: Vec<ElementSlot>,
    /// Per pattern slot, the factor of the scaling congruence (empty when dimensional).
    slot_scale: Vec<f64>,
    /// Per equation, the left factor `diag(D/(LF), C)` (empty when dimensional).
    row_scale: Vec<f64>,
    weights: Vec<f64>,
    /// Largest |chord strain| of any element over the checked states.
    max_strain: f64,
    /// Physical work buffers (`q` holds displacements).
    q: Vec<f64>,
    a: Vec<f64>,
    lambda: Vec<f64>,
}

impl System {
    /// Builds the pattern, constant matrices and scaling factors.
    pub fn new(model: Model, scales: Scales) -> Self {
        let scaling = Scaling::new(&model, scales);
        let (nq, nl) = (model.n_q(), model.n_constraints());
        let nr = model.rows.len();
        // The coordinates each pin point touches (their set does not depend
        // on the state).
        let mut jac = Vec::with_capacity(3);
        let pin_dofs: Vec<[Vec<usize>; 2]> = model
            .pins
            .iter()
            .map(|p| {
                [p.a, p.b].map(|pt| {
                    pt.jacobian(|i| model.q0[i], &mut jac);
                    jac.iter().map(|&(d, _)| d).collect()
                })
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
        for (p, dofs) in pin_dofs.iter().enumerate() {
            for &d in dofs.iter().flatten() {
                for row in [nq + nr + 2 * p, nq + nr + 2 * p + 1] {
                    entries.push((row, d));
                    entries.push((d, row));
                }
            }
        }
        let pattern = Pattern::new(nq + nl, entries);
        let slot = |i, j| pattern.slot(i, j).expect("entry in the pattern");
        let pin_slots = model
            .pins
            .iter()
            .zip(&pin_dofs)
            .enumerate()
            .map(|(p, (pin, [da, db]))| {
                let row = nq + nr + 2 * p;
                let slots = |ds: &Vec<usize>| -> Vec<[usize; 4]> {
                    ds.iter()
                        .map(|&d| {
                            [
                                slot(row, d),
                                slot(row + 1, d),
                                slot(d, row),
                                slot(d, row + 1),
                            ]
                        })
                        .collect()
                };
                let angle = |pt: &Point| pt.curvature(|i| model.q0[i]).map(|(d, _)| slot(d, d));
                PinSlots {
                    row: nr + 2 * p,
                    a: slots(da),
                    b: slots(db),
                    a_angle: angle(&pin.a),
                    b_angle: angle(&pin.b),
                }
            })
            .collect();
        let elements: Vec<ElementSlot> = elements
            .into_iter()
            .map(|(beam, dof)| {
                let idx: Vec<usize> = (dof..dof + 8).collect();
                let slots = pattern
                    .block_slots(&idx, &idx)
                    .try_into()
                    .expect("8x8 block");
                ElementSlot { beam, dof, slots }
            })
            .collect();
        let bending: Vec<Mat8> = model
            .beams
            .iter()
            .map(|b| b.element.bending_stiffness())
            .collect();
        let mut mass_vals = vec![0.0; pattern.nnz()];
        let mut bending_vals = vec![0.0; pattern.nnz()];
        let mut constraint_vals = vec![0.0; pattern.nnz()];
        for e in &elements {
            let m = model.beams[e.beam].element.mass();
            for (k, &s) in e.slots.iter().enumerate() {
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
        Self {
            pattern,
            mass_vals,
            bending_vals,
            constraint_vals,
            phi0: model.rows.iter().map(|r| r.residual(&model.q0)).collect(),
            pin_slots,
            point_jacobian: jac,
            elements,
            slot_scale,
            row_scale,
            weights,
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

    /// Loads scaled accelerations and multipliers into the physical buffers.
    fn unscale_rates(&mut self, a: &[f64], lambda: &[f64]) {
        let t2 = self.scaling.scales.time.powi(2);
        for ((p, x), d) in self.a.iter_mut().zip(a).zip(&self.scaling.d) {
            *p = x * d / t2;
        }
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

    fn residual(
        &mut self,
        _t: f64,
        q: &[f64],
        a: &[f64],
        lambda: &[f64],
        load: f64,
        r: &mut [f64],
    ) {
        self.unscale_coordinates(q);
        self.unscale_rates(a, lambda);
        let nq = self.n_q();
        r.fill(0.0);
        for e in &self.elements {
            let el = &self.model.beams[e.beam].element;
            let d = self.deformation(&self.q, e.beam, e.dof);
            let acc = Vec8::from_column_slice(&self.a[e.dof..e.dof + 8]);
            let (f, _) = el.force(&d, &acc);
            for i in 0..8 {
                r[e.dof + i] += f[i];
            }
        }
        if let Some(f) = &self.model.external_force {
            for (ri, fi) in r.iter_mut().zip(f) {
                *ri -= load * fi;
            }
        }
        for (k, row) in self.model.rows.iter().enumerate() {
            for &(d, c) in &row.terms {
                r[d] += c * self.lambda[k];
            }
            // Phi(q0 + u) = Phi(q0) + Phi_q u: the rows are linear.
            r[nq + k] = self.phi0[k] + row.terms.iter().map(|&(d, c)| c * self.q[d]).sum::<f64>();
        }
        for b in &self.model.rigids {
            let o = b.offset;
            r[o] += b.mass * self.a[o];
            r[o + 1] += b.mass * self.a[o + 1];
            r[o + 2] += b.inertia * self.a[o + 2];
        }
        // Pins: Phi = r_a - r_b at q = q0 + u, and Phi_q^T lambda.
        let (q0, u) = (&self.model.q0, &self.q);
        let at = |i: usize| q0[i] + u[i];
        for (pin, s) in self.model.pins.iter().zip(&self.pin_slots) {
            let phi = pin.residual(at);
            let l = [self.lambda[s.row], self.lambda[s.row + 1]];
            r[nq + s.row] = phi[0];
            r[nq + s.row + 1] = phi[1];
            for (point, sign) in [(&pin.a, 1.0), (&pin.b, -1.0)] {
                point.jacobian(at, &mut self.point_jacobian);
                for &(d, dr) in &self.point_jacobian {
                    r[d] += sign * (dr[0] * l[0] + dr[1] * l[1]);
                }
            }
        }
        if !self.row_scale.is_empty() {
            for (ri, f) in r.iter_mut().zip(&self.row_scale) {
                *ri *= f;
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
        // Linear rows: Phi_qq = 0; pins add their Jacobian and, through the
        // rigid angles, Phi_qq lambda.
        self.unscale_coordinates(q);
        for (r, l) in lambda.iter().enumerate() {
            self.lambda[r] = l * self.scaling.lambda_factor(r);
        }
        let c_mass = c_mass / self.scaling.scales.time.powi(2);
        for (k, v) in vals.iter_mut().enumerate() {
            *v = c_mass * self.mass_vals[k]
                + c_stiff * self.bending_vals[k]
                + self.constraint_vals[k];
        }
        if c_stiff != 0.0 {
            for e in &self.elements {
                let el = &self.model.beams[e.beam].element;
                let d = self.deformation(&self.q, e.beam, e.dof);
                let t = el.axial_tangent(&el.axial_state(&d));
                for (k, &s) in e.slots.iter().enumerate() {
                    vals[s] += c_stiff * t[(k / 8, k % 8)];
                }
            }
        }
        let (q0, u) = (&self.model.q0, &self.q);
        let at = |i: usize| q0[i] + u[i];
        for (pin, s) in self.model.pins.iter().zip(&self.pin_slots) {
            let l = [self.lambda[s.row], self.lambda[s.row + 1]];
            for (point, sign, slots, angle) in [
                (&pin.a, 1.0, &s.a, s.a_angle),
                (&pin.b, -1.0, &s.b, s.b_angle),
            ] {
                point.jacobian(at, &mut self.point_jacobian);
                for (&(_, dr), sl) in self.point_jacobian.iter().zip(slots) {
                    vals[sl[0]] += sign * dr[0];
                    vals[sl[1]] += sign * dr[1];
                    vals[sl[2]] += sign * dr[0];
                    vals[sl[3]] += sign * dr[1];
                }
                if let (Some(slot), Some((_, c))) = (angle, point.curvature(at)) {
                    vals[slot] += c_stiff * sign * (c[0] * l[0] + c[1] * l[1]);
                }
            }
        }
        for (v, s) in vals.iter_mut().zip(&self.slot_scale) {
            *v *= s;
        }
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
