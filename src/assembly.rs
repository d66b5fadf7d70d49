//! The physical assembly: the DAE of a [`Model`] in SI units, summed over
//! its [`Element`]s and its constraints, on a fixed sparse pattern. It
//! knows nothing of scales; [`crate::system::System`] wraps it in the
//! non-dimensional layer.
//!
//! Its coordinates are the *displacements* `u = q - q0` from the reference
//! configuration `q0`, not the absolute nodal coordinates: the beam
//! elements then take every difference between small numbers (see
//! [`crate::model::beam::Deformation`]), which keeps the residual exact to
//! round-off of the deformation on meshes of thousands of elements. The
//! equations are those of `q = q0 + u`:
//!
//! ```text
//! r_q   = sum_e [M a + Q(q, v, t) - load F(q, t)]_e - load F_const + Phi_q^T lambda
//! r_Phi = Phi(q, t)
//! J     = [ c_m M + c_d C + c_k (K + (Phi_q^T lambda)_q),  Phi_q^T ;  Phi_q, 0 ]
//! ```
//!
//! What is constant is assembled once: the elements' constant `M`, `C`
//! and `K` blocks, their constant external force `F_const` (gravity, fixed
//! loads), and the linear rows of `Phi_q`. The iteration matrix starts
//! from those values and adds each element's state-dependent part and the
//! nonlinear joints' Jacobians and curvature on pattern slots found once.
//! What a scene does not use is not assembled: no damping matrix without
//! dampers, no force vector without gravity or fixed loads, no velocity
//! pass without an element that reads velocities.

use crate::element::{self, BlockSink, Element, Energies, Health, Kinematics};
use crate::error::Violation;
use crate::integrator::{Dae, Layout, MatrixCoefficients, Unknowns};
use crate::linalg::Pattern;
use crate::model::joint::Evaluation;
use crate::model::{Model, RowKind};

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

/// One element with the pattern slots of its blocks' entries.
struct Placed {
    element: Box<dyn Element>,
    slots: Vec<usize>,
}

/// The physical DAE of a model (see the module documentation).
pub struct Assembly {
    model: Model,
    /// Every element, in registration order ([`element::register`]).
    elements: Vec<Placed>,
    /// The index in `elements` of the scene's `forces[0]`.
    first_force: usize,
    /// Indices into `elements` of those with a state-dependent matrix.
    varying: Vec<usize>,
    pattern: Pattern,
    /// Constant `M`, `K` and (when an element has one) `C` on the pattern.
    mass_vals: Vec<f64>,
    stiffness_vals: Vec<f64>,
    damping_vals: Option<Vec<f64>>,
    /// The constant `Phi_q` and `Phi_q^T` blocks on the pattern.
    constraint_vals: Vec<f64>,
    /// The constant external force `F_const`, or `None` when it is zero.
    external: Option<Vec<f64>>,
    /// `Phi(q0, 0) + f(0)` of each linear row, i.e. without the driver
    /// motion (zero to round-off for well-assembled scenes).
    phi0: Vec<f64>,
    joint_slots: Vec<JointSlots>,
    /// Buffers of one nonlinear joint's evaluation.
    eval: Evaluation,
    velocity_dependent: bool,
    /// [`Dae::increment_weights`]: each coordinate's length factor over
    /// the model's size.
    weights: Vec<f64>,
    /// [`Dae::multiplier_weights`]: one over the model's size (squared for
    /// a dimensionless row).
    multiplier_weights: Vec<f64>,
    /// [`Dae::diagonal_factors`]: 1 for positions, 0 for slopes and angles.
    diagonal_factors: Vec<f64>,
    /// What the checks of accepted states measured.
    health: Health,
}

/// `q0 + u`, the absolute coordinate `i`.
fn absolute<'a>(q0: &'a [f64], u: &'a [f64]) -> impl Fn(usize) -> f64 + Copy + 'a {
    move |i| q0[i] + u[i]
}

impl Assembly {
    /// Registers the model's elements and builds the pattern, the constant
    /// matrices and the constant force.
    pub fn new(model: Model) -> Self {
        Self::with_elements(model, Vec::new())
    }

    /// As [`Assembly::new`], with `more` elements after the model's (a
    /// user's force laws, see [`crate::element::user`]).
    pub fn with_elements(model: Model, more: Vec<Box<dyn Element>>) -> Self {
        let element::Registered {
            mut elements,
            first_force,
        } = element::register(&model);
        elements.extend(more);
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
        let blocks: Vec<Vec<Vec<usize>>> = elements.iter().map(|e| e.blocks()).collect();
        let mut entries = Vec::new();
        for block in blocks.iter().flatten() {
            for &j in block {
                entries.extend(block.iter().map(|&i| (i, j)));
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
        // Column by column within each block, as BlockSink documents.
        let elements: Vec<Placed> = elements
            .into_iter()
            .zip(&blocks)
            .map(|(element, blocks)| {
                let slots = blocks
                    .iter()
                    .flat_map(|b| b.iter().flat_map(|&j| b.iter().map(move |&i| slot(i, j))))
                    .collect();
                Placed { element, slots }
            })
            .collect();
        let nnz = pattern.nnz();
        let (mut mass_vals, mut stiffness_vals, mut damping) =
            (vec![0.0; nnz], vec![0.0; nnz], vec![0.0; nnz]);
        let mut external = vec![0.0; nq];
        for e in &elements {
            let mut m = BlockSink::new(&mut mass_vals, &e.slots);
            let mut c = BlockSink::new(&mut damping, &e.slots);
            let mut k = BlockSink::new(&mut stiffness_vals, &e.slots);
            e.element.constant_matrices(&mut m, &mut c, &mut k);
            e.element.constant_force(model.gravity, &mut external);
        }
        let mut constraint_vals = vec![0.0; nnz];
        for (r, row) in model.rows.iter().enumerate() {
            for &(d, c) in &row.terms {
                constraint_vals[slot(nq + r, d)] += c;
                constraint_vals[slot(d, nq + r)] += c;
            }
        }
        let lc = model.characteristic_length();
        let weights = model.length_factor.iter().map(|f| f / lc).collect();
        // A length row's multiplier (N) over a position's stiffness (N/m)
        // is a length, relative to lc; a dimensionless row's (N m, conjugate
        // to a slope or angle) is a length times lc.
        let multiplier_weights = row_sizes(&model).map(|size| 1.0 / size).collect();
        let mut diagonal_factors = vec![0.0; nq];
        for i in model.position_coordinates() {
            diagonal_factors[i] = 1.0;
        }
        let varying = (0..elements.len())
            .filter(|&k| elements[k].element.has_varying_matrix())
            .collect();
        let velocity_dependent = elements.iter().any(|e| e.element.uses_velocities());
        Self {
            pattern,
            mass_vals,
            stiffness_vals,
            damping_vals: damping.iter().any(|&c| c != 0.0).then_some(damping),
            constraint_vals,
            external: external.iter().any(|&f| f != 0.0).then_some(external),
            phi0: model
                .rows
                .iter()
                .map(|r| r.residual(|i| model.q0[i], 0.0) + r.motion_at(0.0)[0])
                .collect(),
            joint_slots,
            eval,
            elements,
            first_force,
            varying,
            velocity_dependent,
            weights,
            multiplier_weights,
            diagonal_factors,
            health: Health::default(),
            model,
        }
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// What the checks of the accepted states so far measured (the
    /// largest beam strain).
    pub fn health(&self) -> Health {
        self.health
    }

    /// The constant external force `F_const` (gravity and fixed loads),
    /// or `None` when the scene has neither.
    pub fn external_force(&self) -> Option<&[f64]> {
        self.external.as_deref()
    }

    /// The kinematics an element reads, at physical time `t`.
    fn kinematics<'a>(&'a self, t: f64, u: &'a [f64], v: &'a [f64]) -> Kinematics<'a> {
        Kinematics {
            t,
            q0: &self.model.q0,
            u,
            v,
        }
    }

    /// Energies of the physical state with displacements `u` and
    /// velocities `v` (both of length `n_q`) at time `t`.
    pub fn energies(&self, t: f64, u: &[f64], v: &[f64]) -> Energies {
        let x = self.kinematics(t, u, v);
        let mut e = Energies::default();
        for p in &self.elements {
            p.element.add_energy(&x, &mut e);
        }
        if let Some(f) = &self.external {
            e.potential -= f.iter().zip(u).map(|(f, u)| f * u).sum::<f64>();
        }
        e
    }

    /// The tension or torque ([`Element::output`]) of the scene's
    /// `forces[i]` at the physical state `(u, v)` at time `t`.
    pub fn force_output(&self, i: usize, t: f64, u: &[f64], v: &[f64]) -> Option<f64> {
        let e = self.elements.get(self.first_force + i)?;
        e.element.output(&self.kinematics(t, u, v))
    }
}

/// Per constraint row, the size a multiplier increment is measured
/// against: the model's size `lc` for a length row, `lc^2` for a
/// dimensionless one.
fn row_sizes(model: &Model) -> impl Iterator<Item = f64> + '_ {
    let lc = model.characteristic_length();
    model.row_kinds().map(move |kind| match kind {
        RowKind::Length => lc,
        RowKind::Dimensionless => lc * lc,
    })
}

impl Dae for Assembly {
    fn n_q(&self) -> usize {
        self.model.n_q()
    }

    fn layout(&self) -> Option<Layout<'_>> {
        Some(Layout {
            model: &self.model,
            scaling: None,
        })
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

    fn velocity_dependent(&self) -> bool {
        self.velocity_dependent
    }

    fn residual(&mut self, t: f64, x: &Unknowns, load: f64, r: &mut [f64]) {
        let Unknowns { q, v, a, lambda } = *x;
        let nq = self.model.n_q();
        // r starts as the constant external force, -load F_const, or zero.
        match &self.external {
            Some(f) => {
                for (ri, fi) in r.iter_mut().zip(f) {
                    *ri = -load * fi;
                }
            }
            None => r[..nq].fill(0.0),
        }
        let k = Kinematics {
            t,
            q0: &self.model.q0,
            u: q,
            v,
        };
        for p in &self.elements {
            p.element.add_residual(&k, a, load, r);
        }
        for (k, row) in self.model.rows.iter().enumerate() {
            for &(d, c) in &row.terms {
                r[d] += c * lambda[k];
            }
            // Phi(q0 + u, t) = Phi(q0, 0) + f(0) + Phi_q u - f(t): the rows
            // are linear.
            let linear = row.terms.iter().map(|&(d, c)| c * q[d]).sum::<f64>();
            r[nq + k] = self.phi0[k] + linear - row.motion_at(t)[0];
        }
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
    }

    fn inertia(&mut self, a: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for p in &self.elements {
            p.element.add_inertia(a, out);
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
        let Unknowns { q, v, lambda, .. } = *x;
        match &self.damping_vals {
            None => {
                for (k, v) in vals.iter_mut().enumerate() {
                    *v = c.mass * self.mass_vals[k]
                        + c.stiffness * self.stiffness_vals[k]
                        + self.constraint_vals[k];
                }
            }
            Some(d) => {
                for (k, v) in vals.iter_mut().enumerate() {
                    *v = c.mass * self.mass_vals[k]
                        + c.stiffness * self.stiffness_vals[k]
                        + c.damping * d[k]
                        + self.constraint_vals[k];
                }
            }
        }
        let kin = Kinematics {
            t,
            q0: &self.model.q0,
            u: q,
            v,
        };
        for &k in &self.varying {
            let p = &self.elements[k];
            p.element
                .add_matrix(&kin, load, c, &mut BlockSink::new(vals, &p.slots));
        }
        // Linear rows: Phi_qq = 0; nonlinear joints add their Jacobian and
        // the curvature (Phi_q^T lambda)_q.
        let at = absolute(&self.model.q0, q);
        for (joint, s) in self.model.nonlinear.iter().zip(&self.joint_slots) {
            let l = &lambda[s.row..s.row + joint.rows()];
            joint.evaluate(at, (c.stiffness != 0.0).then_some(l), &mut self.eval);
            for (&(_, _, v), sl) in self.eval.jacobian.iter().zip(&s.jacobian) {
                vals[sl[0]] += v;
                vals[sl[1]] += v;
            }
            for (&(_, _, v), &sl) in self.eval.curvature.iter().zip(&s.curvature) {
                vals[sl] += c.stiffness * v;
            }
        }
    }

    fn constraint_rate(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        // Phi_q v - f'(t).
        for (k, row) in self.model.rows.iter().enumerate() {
            let rate = row.terms.iter().map(|&(d, c)| c * v[d]).sum::<f64>();
            out[k] = rate - row.motion_at(t)[1];
        }
        let at = absolute(&self.model.q0, q);
        for (joint, s) in self.model.nonlinear.iter().zip(&self.joint_slots) {
            joint.evaluate(at, None, &mut self.eval);
            out[s.row..s.row + joint.rows()].fill(0.0);
            for &(k, d, x) in &self.eval.jacobian {
                out[s.row + k] += x * v[d];
            }
        }
    }

    fn acceleration_rhs(&mut self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        // f''(t) for a linear row, -v^T Phi_r,qq v for a nonlinear one (its
        // curvature with lambda = e_r).
        for (k, row) in self.model.rows.iter().enumerate() {
            out[k] = row.motion_at(t)[2];
        }
        let at = absolute(&self.model.q0, q);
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
    }

    fn check_state(&mut self, t: f64, q: &[f64]) -> Result<(), Violation> {
        if let Some(i) = q.iter().position(|x| !x.is_finite()) {
            return Err(Violation::NonFinite {
                what: format!("coordinate {i}"),
            });
        }
        let x = Kinematics {
            t,
            q0: &self.model.q0,
            u: q,
            v: &[],
        };
        for p in &mut self.elements {
            p.element.check(&x, &mut self.health)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples;
    use crate::scene::{ForceDef, RotationalSpringDamperDef, Scene};

    fn assembly(scene: &Scene) -> Assembly {
        Assembly::new(Model::from_scene(scene).unwrap())
    }

    #[test]
    fn what_a_scene_does_not_use_is_not_assembled() {
        // The paper's cantilever: no damping matrix, no velocity pass; nor
        // with a beam damping of zero.
        let mut s = samples::cantilever(4);
        let a = assembly(&s);
        assert!(a.damping_vals.is_none() && !a.velocity_dependent);
        assert!(a.external_force().is_some());
        if let Some(crate::scene::BodyDef::AncfBeam { damping, .. }) = s.bodies.get_mut("beam") {
            *damping = Some(crate::scene::BeamDampingDef::default());
        }
        assert!(!assembly(&s).velocity_dependent);
        // A rotational damper brings both; a spring alone neither.
        let mut s = samples::pendulum(4);
        s.gravity = None;
        s.bodies.insert(
            "hub".into(),
            crate::scene::BodyDef::rigid([-0.5, 0.0], 0.0, 1.0, 0.1),
        );
        for (damping, dampers) in [(0.0, false), (0.3, true)] {
            s.forces = vec![ForceDef::RotationalSpringDamper(
                RotationalSpringDamperDef {
                    body: "hub".into(),
                    stiffness: 2.0,
                    damping,
                    ..RotationalSpringDamperDef::default()
                },
            )];
            let a = assembly(&s);
            assert_eq!(a.damping_vals.is_some(), dampers, "c = {damping}");
            assert_eq!(a.velocity_dependent, dampers, "c = {damping}");
            // Neither gravity nor loads: no constant force vector.
            assert!(a.external_force().is_none());
        }
    }
}
