//! Assembly from rough placements (`"solver": {"assemble": true}`): the
//! initial positions are moved onto the joints, `Phi(q, 0) = 0` with the
//! drivers at `t = 0`, by the least rigid change.
//!
//! # Unknowns and norm
//!
//! Every body moves rigidly: a rigid body by `z = (dx, dy, dtheta)` of its
//! centre of mass and angle, a point mass by `(dx, dy)`, a beam by the
//! translation `(dx, dy)` of its midpoint and a rotation `dtheta` about it,
//! so that it stays straight and unstressed (its reference configuration
//! moves with it). The change is measured by
//!
//! ```text
//! |z|_W^2 = sum over bodies (dx^2 + dy^2 + rho^2 dtheta^2)      (m^2)
//! ```
//!
//! with `rho` the body's radius of gyration about its centre (a beam's
//! `L / sqrt(12)`): to first order, the mean-square displacement of the
//! body's material points, each body counting alike whatever its mass.
//!
//! # Iteration
//!
//! In the weighted unknowns `y = W^(1/2) z` (all in m) and with the rows of
//! `Phi` in m (dimensionless rows, angles and slopes, times the model's
//! size: an angle's error is the displacement it makes across the
//! mechanism), each step is the minimum-norm Gauss-Newton step,
//! regularised as Levenberg-Marquardt's:
//!
//! ```text
//! dy = -J^T (J J^T + mu d I)^-1 Phi,     J = Phi_q (dq/dz) W^(-1/2),
//! ```
//!
//! `d` the largest diagonal entry of `J J^T`. A step that does not reduce
//! `|Phi|` is refused and `mu` grows tenfold; an accepted one lets it
//! shrink tenfold, down to [`MU_MIN`], where the step is Gauss-Newton's to
//! within `1e-12` and converges quadratically. The regularisation keeps
//! the step defined where `J` loses rank: redundant joints, a loop at a
//! change point, or the stretched pose of a loop that cannot close. No
//! body turns by more than [`MAX_TURN`] in one step (the linearisation's
//! range). The iteration stops when every `|Phi_r|` is below
//! [`ASSEMBLY_TOLERANCE`] of the model's size (the consistent projection
//! of [`crate::integrator::consistent_initial_state`] then removes the
//! round-off, without a warning); when `|Phi|` stops decreasing above it,
//! the joints that stay violated cannot all hold, and the error names
//! them.
//!
//! # Cost
//!
//! Once per model build, and only when asked for: dense, `O(m^2 n + m^3)`
//! per iteration for `m` joint equations on `n` rigid unknowns. A chain of
//! 300 rigid links (600 equations, 900 unknowns), each placed off by up to
//! 3 mm and 1 deg, assembles in 0.47 s of `flexmb run`'s 0.47 s (20 ms for
//! 100 links); beyond a thousand joints a sparse factorisation would pay.

use nalgebra::{DMatrix, DVector};

use super::reference_mesh;
use crate::error::{Error, Result};
use crate::model::joint::Evaluation;
use crate::model::{Beam, ConstraintRow, Nonlinear, PointMass, RigidBody, RowKind};
use crate::scene::JointDef;

/// Assembly stops when every constraint residual is below this fraction of
/// the model's size ([`crate::Model::characteristic_length`]): 1e-13, a
/// tenth of the level at which the consistent projection reports a
/// violation (1e-12) and some 500 times double precision's resolution of
/// a coordinate of that size.
pub const ASSEMBLY_TOLERANCE: f64 = 1e-13;

/// A body is listed as moved when it moved by more than this fraction of
/// the model's size (its centre, or a point at its radius of gyration by
/// the rotation): 1e-12, ten times [`ASSEMBLY_TOLERANCE`].
const ROUND_OFF: f64 = 1e-12;

/// The largest rotation of a body in one step (rad): the step is scaled
/// down to it, where the rigid motion's linearisation would no longer hold.
const MAX_TURN: f64 = 0.5;

/// The smallest regularisation `mu` (relative to `J J^T`'s largest
/// diagonal entry).
const MU_MIN: f64 = 1e-12;

/// The regularisation at which a step that still fails to reduce `|Phi|`
/// means a stationary point of `|Phi|^2`: the joints cannot all hold.
const MU_MAX: f64 = 1e8;

/// The regularisation of the first step.
const MU_START: f64 = 1e-8;

/// Accepted steps at most.
const MAX_ITERATIONS: usize = 200;

/// [`STALLED_STEPS`] accepted steps in a row that each reduce `|Phi|` by
/// less than this fraction mean a stationary point of `|Phi|^2` (the
/// joints cannot all hold).
const STALL: f64 = 1e-9;

/// See [`STALL`].
const STALLED_STEPS: usize = 5;

/// A joint takes part in a loop that cannot close when its residual at the
/// end is above this fraction of the largest joint's.
const INVOLVED: f64 = 1e-3;

/// A body that assembly moved, and how far.
#[derive(Debug, Clone, PartialEq)]
pub struct Moved {
    /// The body's name.
    pub body: String,
    /// How far its centre moved (m): a rigid body's centre of mass, a
    /// point mass, a beam's midpoint; exactly 0 when within round-off
    /// (1e-12 of the model's size).
    pub translation: f64,
    /// How far it turned (rad, counter-clockwise positive); exactly 0 for
    /// a point mass, and when a point at the body's radius of gyration
    /// moved by round-off only.
    pub rotation: f64,
}

/// The warning listing `moved`, or `None` when nothing moved.
pub fn warning(moved: &[Moved]) -> Option<String> {
    if moved.is_empty() {
        return None;
    }
    // Round-off motions are exactly 0 (see `Problem::moved`): say so.
    let figure = |x: f64| {
        if x == 0.0 {
            "0".to_string()
        } else {
            format!("{x:.3e}")
        }
    };
    let list: Vec<String> = moved
        .iter()
        .map(|m| {
            format!(
                "'{}' by {} m and {} deg",
                m.body,
                figure(m.translation),
                figure(m.rotation.to_degrees())
            )
        })
        .collect();
    Some(format!(
        "the initial placement violated the joints: assembled onto them by the least rigid motion (solver.assemble), moving {}",
        list.join(", ")
    ))
}

/// A body's rigid motion: which body, its first unknown in `z` and its
/// radius of gyration (m; 0 for a point mass, which has no rotation).
#[derive(Debug, Clone, Copy)]
struct Mover {
    body: Body,
    column: usize,
    radius: f64,
}

#[derive(Debug, Clone, Copy)]
enum Body {
    Beam(usize),
    Rigid(usize),
    Mass(usize),
}

impl Mover {
    /// Its number of unknowns.
    fn width(&self) -> usize {
        match self.body {
            Body::Mass(_) => 2,
            _ => 3,
        }
    }
}

/// `beam` moved by `d` (m) of its midpoint and turned by `theta` (rad)
/// about it: its new first node and direction. Bitwise the beam's own at
/// `d = 0`, `theta = 0`.
fn moved_beam(beam: &Beam, d: [f64; 2], theta: f64) -> ([f64; 2], [f64; 2]) {
    let (s, c) = theta.sin_cos();
    let u = beam.direction;
    let turned = [c * u[0] - s * u[1], s * u[0] + c * u[1]];
    // The first node is -L/2 u from the midpoint; it goes to -L/2 R u.
    let h = 0.5 * beam.length();
    let start = [
        beam.start[0] + d[0] - h * (turned[0] - u[0]),
        beam.start[1] + d[1] - h * (turned[1] - u[1]),
    ];
    (start, turned)
}

/// The assembly problem: the bodies as placed, their rigid motions and the
/// joints' equations.
struct Problem<'a> {
    beams: &'a [Beam],
    rigids: &'a [RigidBody],
    masses: &'a [PointMass],
    rows: &'a [ConstraintRow],
    nonlinear: &'a [Nonlinear],
    /// The placed coordinates.
    q0: &'a [f64],
    movers: Vec<Mover>,
    /// Per coordinate, the mover it belongs to.
    owner: Vec<usize>,
    /// The model's size (m): the factor of a dimensionless row, and the
    /// reference of the tolerances.
    size: f64,
    /// Number of constraint equations.
    m: usize,
    /// Number of unknowns.
    n: usize,
}

impl Problem<'_> {
    /// The coordinates of the rigid motions `z`, and each beam's first
    /// node and direction.
    fn place(&self, z: &[f64], q: &mut [f64], placed: &mut [([f64; 2], [f64; 2])]) {
        for m in &self.movers {
            let z = &z[m.column..m.column + m.width()];
            let offset = match m.body {
                Body::Beam(k) => {
                    placed[k] = moved_beam(&self.beams[k], [z[0], z[1]], z[2]);
                    let (start, direction) = placed[k];
                    let moved = Beam {
                        start,
                        direction,
                        ..self.beams[k].clone()
                    };
                    reference_mesh(&moved, q);
                    continue;
                }
                Body::Rigid(k) => self.rigids[k].offset,
                Body::Mass(k) => self.masses[k].offset,
            };
            for (i, dz) in z.iter().enumerate() {
                q[offset + i] = self.q0[offset + i] + dz;
            }
        }
    }

    /// The factor of a row of dimension `kind`, turning it into m.
    fn weight(&self, kind: RowKind) -> f64 {
        match kind {
            RowKind::Length => 1.0,
            RowKind::Dimensionless => self.size,
        }
    }

    /// `Phi(q, 0)` in m, linear rows then the nonlinear equations.
    fn residual(&self, q: &[f64], phi: &mut DVector<f64>) {
        let at = |i: usize| q[i];
        for (r, row) in self.rows.iter().enumerate() {
            phi[r] = row.residual(at, 0.0) * self.weight(row.kind);
        }
        let mut r = self.rows.len();
        for j in self.nonlinear {
            let value = j.residual(at);
            for v in &value[..j.rows()] {
                phi[r] = v * self.weight(j.kind());
                r += 1;
            }
        }
    }

    /// `d q_dof / d z` at the current beam directions: up to two
    /// `(unknown, derivative)` pairs (a zero derivative fills the second).
    fn partials(&self, dof: usize, placed: &[([f64; 2], [f64; 2])]) -> [(usize, f64); 2] {
        let m = self.movers[self.owner[dof]];
        let c = m.column;
        let (k, offset) = match m.body {
            Body::Beam(k) => (k, self.beams[k].offset),
            Body::Rigid(k) => return [(c + dof - self.rigids[k].offset, 1.0), (c, 0.0)],
            Body::Mass(k) => return [(c + dof - self.masses[k].offset, 1.0), (c, 0.0)],
        };
        let beam = &self.beams[k];
        let (node, component) = ((dof - offset) / 4, (dof - offset) % 4);
        let u = placed[k].1;
        let normal = [-u[1], u[0]];
        // A node at arc length s is s - L/2 from the midpoint along u.
        let arm = node as f64 * beam.element.length - 0.5 * beam.length();
        match component {
            0 | 1 => [(c + component, 1.0), (c + 2, arm * normal[component])],
            _ => [(c + 2, normal[component - 2]), (c, 0.0)],
        }
    }

    /// `J = Phi_q (dq/dz) W^(-1/2)`, rows in m as [`Problem::residual`].
    fn jacobian(
        &self,
        q: &[f64],
        placed: &[([f64; 2], [f64; 2])],
        eval: &mut Evaluation,
        jac: &mut DMatrix<f64>,
    ) {
        jac.fill(0.0);
        let add = |jac: &mut DMatrix<f64>, r: usize, dof: usize, value: f64| {
            for (column, derivative) in self.partials(dof, placed) {
                jac[(r, column)] += value * derivative;
            }
        };
        for (r, row) in self.rows.iter().enumerate() {
            let w = self.weight(row.kind);
            for &(dof, c) in &row.terms {
                add(jac, r, dof, w * c);
            }
        }
        let mut first = self.rows.len();
        for j in self.nonlinear {
            j.evaluate(|i| q[i], None, eval);
            let w = self.weight(j.kind());
            for &(r, dof, value) in &eval.jacobian {
                add(jac, first + r, dof, w * value);
            }
            first += j.rows();
        }
        for m in &self.movers {
            if m.width() == 3 {
                let mut column = jac.column_mut(m.column + 2);
                column /= m.radius;
            }
        }
    }

    /// `dz = W^(-1/2) dy`, scaled down so that no body turns by more than
    /// [`MAX_TURN`].
    fn unknowns(&self, dy: &DVector<f64>) -> DVector<f64> {
        let mut dz = dy.clone();
        for m in self.movers.iter().filter(|m| m.width() == 3) {
            dz[m.column + 2] /= m.radius;
        }
        let turn = self
            .movers
            .iter()
            .filter(|m| m.width() == 3)
            .map(|m| dz[m.column + 2].abs())
            .fold(0.0, f64::max);
        if turn > MAX_TURN {
            dz *= MAX_TURN / turn;
        }
        dz
    }

    /// The bodies that moved by more than round-off under `z`.
    fn moved(&self, z: &[f64]) -> Vec<Moved> {
        self.movers
            .iter()
            .filter_map(|m| {
                let z = &z[m.column..m.column + m.width()];
                let small = ROUND_OFF * self.size;
                let translation = Some(z[0].hypot(z[1])).filter(|&d| d > small);
                let rotation = z.get(2).copied().filter(|&a| m.radius * a.abs() > small);
                let name = match m.body {
                    Body::Beam(k) => &self.beams[k].name,
                    Body::Rigid(k) => &self.rigids[k].name,
                    Body::Mass(k) => &self.masses[k].name,
                };
                (translation.is_some() || rotation.is_some()).then(|| Moved {
                    body: name.clone(),
                    translation: translation.unwrap_or(0.0),
                    rotation: rotation.unwrap_or(0.0),
                })
            })
            .collect()
    }

    /// The error for the stationary residual `phi` above the tolerance:
    /// the joints that stay violated cannot all hold.
    fn cannot_close(&self, joints: &[JointDef], phi: &DVector<f64>) -> Error {
        let mut gap = vec![0.0; joints.len()];
        let owners = self
            .rows
            .iter()
            .map(|r| r.joint)
            .chain(self.nonlinear.iter().flat_map(|j| vec![j.joint; j.rows()]));
        for (joint, value) in owners.zip(phi.iter()) {
            gap[joint] += value * value;
        }
        let gap: Vec<f64> = gap.into_iter().map(f64::sqrt).collect();
        let largest = gap.iter().copied().fold(0.0, f64::max);
        let involved: Vec<usize> = (0..gap.len())
            .filter(|&j| gap[j] > INVOLVED * largest)
            .collect();
        let total: f64 = involved.iter().map(|&j| gap[j]).sum();
        let names: Vec<String> = involved
            .iter()
            .map(|&j| format!("joints[{j}] ({})", kind(&joints[j])))
            .collect();
        let (list, verb) = match names.as_slice() {
            [one] => (one.clone(), "cannot hold"),
            [first, second] => (format!("{first} and {second}"), "cannot both hold"),
            [rest @ .., last] => (format!("{} and {last}", rest.join(", ")), "cannot all hold"),
            [] => ("the joints".to_string(), "cannot all hold"),
        };
        Error::invalid(
            "joints",
            format!(
                "{list} {verb}: the loop cannot close by rigid motions of its bodies (beams unstressed); at the closest pose found the joints stay {total:.3e} m apart in total (angles counted at the model's size {:.3e} m), so its links are short or long by ~{total:.1e} m: check the bodies' lengths and the joints' points (solver.assemble)",
                self.size
            ),
        )
    }
}

/// The joint's type as the scene names it.
fn kind(def: &JointDef) -> &'static str {
    match def {
        JointDef::Clamp { .. } => "clamp",
        JointDef::Revolute(_) => "revolute",
        JointDef::Weld(_) => "weld",
        JointDef::Prismatic(_) => "prismatic",
        JointDef::Driver(_) => "driver",
    }
}

/// The bodies as placed, the joints' equations and sizes, for [`assemble`].
pub(super) struct Placement<'a> {
    /// The beams; assembly moves their reference configurations.
    pub beams: &'a mut [Beam],
    /// The rigid bodies.
    pub rigids: &'a [RigidBody],
    /// The point masses.
    pub masses: &'a [PointMass],
    /// The joints' linear equations.
    pub rows: &'a [ConstraintRow],
    /// The joints' nonlinear equations.
    pub nonlinear: &'a [Nonlinear],
    /// The scene's joints, for the names in errors.
    pub joints: &'a [JointDef],
    /// The model's size (m, [`crate::Model::characteristic_length`]): the
    /// length of an angle's row, and the reference of the tolerances.
    pub size: f64,
}

/// Where [`Problem::solve`] put the bodies: the rigid motions `z`, the
/// coordinates and each beam's first node and direction.
struct Solution {
    z: DVector<f64>,
    q: Vec<f64>,
    placed: Vec<([f64; 2], [f64; 2])>,
}

impl<'a> Problem<'a> {
    /// The problem of `p`'s bodies placed at `q0`: one mover per body, in
    /// the model's body order.
    fn new(p: &'a Placement, q0: &'a [f64]) -> Self {
        let beams = (0..p.beams.len()).map(|k| {
            let b = &p.beams[k];
            (Body::Beam(k), b.offset, b.ndof(), b.length() / 12f64.sqrt())
        });
        let rigids =
            (p.rigids.iter().enumerate()).map(|(k, r)| (Body::Rigid(k), r.offset, 3, r.radius()));
        let masses = (p.masses.iter().enumerate()).map(|(k, m)| (Body::Mass(k), m.offset, 2, 0.0));
        let (mut movers, mut owner, mut column) = (Vec::new(), vec![0; q0.len()], 0);
        for (body, offset, ndof, radius) in beams.chain(rigids).chain(masses) {
            owner[offset..offset + ndof].fill(movers.len());
            let mover = Mover {
                body,
                column,
                radius,
            };
            column += mover.width();
            movers.push(mover);
        }
        Self {
            beams: p.beams,
            rigids: p.rigids,
            masses: p.masses,
            rows: p.rows,
            nonlinear: p.nonlinear,
            q0,
            movers,
            owner,
            size: p.size,
            m: p.rows.len() + p.nonlinear.iter().map(Nonlinear::rows).sum::<usize>(),
            n: column,
        }
    }

    /// The iteration of the module's documentation from the placement;
    /// `None` when it is on the joints already.
    fn solve(&self, joints: &[JointDef]) -> Result<Option<Solution>> {
        let tolerance = ASSEMBLY_TOLERANCE * self.size;
        let mut phi = DVector::zeros(self.m);
        self.residual(self.q0, &mut phi);
        if !phi.iter().all(|x| x.is_finite()) {
            return Err(Error::invalid(
                "joints",
                "a joint's residual is not finite at the initial placement: are the bodies' positions within range?",
            ));
        }
        if phi.amax() <= tolerance {
            return Ok(None);
        }
        let placed: Vec<_> = self.beams.iter().map(|b| (b.start, b.direction)).collect();
        let mut at = Solution {
            z: DVector::zeros(self.n),
            q: self.q0.to_vec(),
            placed,
        };
        let mut trial = Solution {
            z: at.z.clone(),
            q: at.q.clone(),
            placed: at.placed.clone(),
        };
        let mut trial_phi = phi.clone();
        let mut jac = DMatrix::zeros(self.m, self.n);
        let mut eval = Evaluation::new();
        let (mut mu, mut stalled) = (MU_START, 0);
        for _ in 0..MAX_ITERATIONS {
            self.jacobian(&at.q, &at.placed, &mut eval, &mut jac);
            let normal = &jac * jac.transpose();
            let diagonal = normal.diagonal().amax();
            let norm = phi.norm();
            loop {
                if mu > MU_MAX || diagonal == 0.0 {
                    return Err(self.cannot_close(joints, &phi));
                }
                let mut regularised = normal.clone();
                for i in 0..self.m {
                    regularised[(i, i)] += mu * diagonal;
                }
                let Some(cholesky) = regularised.cholesky() else {
                    mu *= 10.0;
                    continue;
                };
                let dy = -(jac.transpose() * cholesky.solve(&phi));
                trial.z = &at.z + self.unknowns(&dy);
                self.place(trial.z.as_slice(), &mut trial.q, &mut trial.placed);
                self.residual(&trial.q, &mut trial_phi);
                if trial_phi.norm() < norm {
                    std::mem::swap(&mut at, &mut trial);
                    std::mem::swap(&mut phi, &mut trial_phi);
                    mu = (mu / 10.0).max(MU_MIN);
                    break;
                }
                mu *= 10.0;
            }
            if phi.amax() <= tolerance {
                return Ok(Some(at));
            }
            stalled = if phi.norm() > (1.0 - STALL) * norm {
                stalled + 1
            } else {
                0
            };
            if stalled == STALLED_STEPS {
                break;
            }
        }
        Err(self.cannot_close(joints, &phi))
    }
}

/// Moves the bodies placed at `q0` onto the joints by the least rigid
/// change (see the module's documentation): `q0` and the beams' reference
/// configurations are updated; the bodies that moved are returned. A
/// placement already on the joints to [`ASSEMBLY_TOLERANCE`] is left
/// unchanged, bitwise.
pub(super) fn assemble(p: Placement, q0: &mut [f64]) -> Result<Vec<Moved>> {
    let placed = q0.to_vec();
    let problem = Problem::new(&p, &placed);
    let Some(solution) = problem.solve(p.joints)? else {
        return Ok(Vec::new());
    };
    let moved = problem.moved(solution.z.as_slice());
    for (b, &(start, direction)) in p.beams.iter_mut().zip(&solution.placed) {
        b.start = start;
        b.direction = direction;
    }
    q0.copy_from_slice(&solution.q);
    Ok(moved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Model;
    use crate::scene::Scene;

    /// A crank, a two-element beam pinned to it at node 0 and welded to a
    /// rocker at its last node (a slope-along-axis cross product), a point
    /// mass pinned at `s = 0.3` inside the beam and sliding on a ground
    /// line, and an angle driver: every kind of equation and mover.
    fn model() -> Model {
        let text = r#"{
          "bodies": {
            "crank": {"type": "rigid", "position": [0.1, 0.0], "angle": 0.0, "mass": 1.0, "inertia": 0.01},
            "beam": {"type": "ancf_beam", "start": [0.2, 0.0], "end": [1.0, 0.6], "elements": 2,
                     "density": 7850.0, "youngs_modulus": 2e11, "section": {"circle": 0.01}},
            "rocker": {"type": "rigid", "position": [1.3, 0.6], "angle": 1.5707963267948966, "mass": 1.0, "inertia": 0.03},
            "ball": {"type": "point_mass", "position": [0.44, 0.18], "mass": 0.5}
          },
          "joints": [
            {"type": "revolute", "body": "crank", "point": [-0.1, 0.0], "ground": [0.0, 0.0]},
            {"type": "driver", "body": "crank", "coordinate": "angle", "speed": 1.0},
            {"type": "revolute", "body": "beam", "node": 0, "to": {"body": "crank", "point": [0.1, 0.0]}},
            {"type": "weld", "body": "beam", "node": -1, "to": {"body": "rocker", "point": [0.0, 0.3]}},
            {"type": "revolute", "body": "ball", "to": {"body": "beam", "s": 0.3}},
            {"type": "prismatic", "body": "ball", "ground": [0.0, 0.18], "axis": [1.0, 0.0]}
          ]
        }"#;
        Model::from_scene(&Scene::from_json(text).unwrap()).unwrap()
    }

    #[test]
    fn the_jacobian_is_the_residuals_derivative() {
        let mut model = model();
        let (rows, nonlinear) = (model.rows.clone(), model.nonlinear.clone());
        let q0 = model.q0.clone();
        let size = model.characteristic_length();
        let p = Placement {
            beams: &mut model.beams,
            rigids: &model.rigids,
            masses: &model.point_masses,
            rows: &rows,
            nonlinear: &nonlinear,
            joints: &[],
            size,
        };
        let problem = Problem::new(&p, &q0);
        assert_eq!(
            (problem.m, problem.n),
            (2 + 1 + 2 + 3 + 2 + 1, 3 + 3 + 3 + 2)
        );
        // Away from the placement, every body moved and turned.
        let z: Vec<f64> = (0..problem.n)
            .map(|k| 0.01 * (k as f64 + 1.0).sin())
            .collect();
        let mut q = q0.clone();
        let mut placed = vec![([0.0; 2], [0.0; 2]); 1];
        problem.place(&z, &mut q, &mut placed);
        let mut jac = DMatrix::zeros(problem.m, problem.n);
        problem.jacobian(&q, &placed, &mut Evaluation::new(), &mut jac);
        // Central differences in the weighted unknowns y = W^(1/2) z:
        // truncation h^2 |Phi'''| ~ 1e-10, round-off eps / h ~ 1e-11.
        let h = 1e-5;
        let (mut plus, mut minus) = (DVector::zeros(problem.m), DVector::zeros(problem.m));
        for m in &problem.movers {
            for k in 0..m.width() {
                let column = m.column + k;
                let dz = if k == 2 { h / m.radius } else { h };
                for (sign, phi) in [(1.0, &mut plus), (-1.0, &mut minus)] {
                    let mut zk = z.clone();
                    zk[column] += sign * dz;
                    problem.place(&zk, &mut q, &mut placed);
                    problem.residual(&q, phi);
                }
                let fd = (&plus - &minus) / (2.0 * h);
                let error = (fd - jac.column(column)).amax();
                assert!(error < 1e-8, "column {column}: {error:e}");
            }
        }
    }
}
