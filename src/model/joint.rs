//! Joints as constraint equations.
//!
//! Every joint of the core (clamp, revolute to ground, revolute between
//! beam nodes) is *linear and scleronomic* in the ANCF coordinates:
//! `Phi_r(q) = sum_k c_k q_{d_k} - target_r`. Its Jacobian `Phi_q` is
//! therefore constant (assembled once), `Phi_qq = 0` adds no tangent term,
//! and the acceleration right-hand side `gamma = -(Phi_q q')_q q'` is zero.

/// Physical dimension of a constraint row, which fixes its scaling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// A position equation (m); its multiplier is a force (N).
    Length,
    /// A slope equation (dimensionless); its multiplier is a moment-like
    /// generalised force (N m).
    Dimensionless,
}

/// One constraint equation `sum_k c_k q_{d_k} - target = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintRow {
    /// `(global coordinate, coefficient)` pairs.
    pub terms: Vec<(usize, f64)>,
    /// Constant right-hand side.
    pub target: f64,
    /// Dimension of the equation.
    pub kind: RowKind,
    /// Index of the scene joint this row belongs to.
    pub joint: usize,
}

impl ConstraintRow {
    /// `Phi_r(q)`.
    pub fn residual(&self, q: &[f64]) -> f64 {
        self.terms.iter().map(|&(d, c)| c * q[d]).sum::<f64>() - self.target
    }
}

/// Rows fixing coordinate `dof` (and `dof + 1`) to `value`: one pair of a
/// clamp or of a revolute joint to ground.
pub(crate) fn fix_pair(
    dof: usize,
    value: [f64; 2],
    kind: RowKind,
    joint: usize,
) -> [ConstraintRow; 2] {
    [0, 1].map(|k| ConstraintRow {
        terms: vec![(dof + k, 1.0)],
        target: value[k],
        kind,
        joint,
    })
}

/// Rows tying node positions `a` and `b` together: `r_a - r_b = 0`.
pub(crate) fn tie_pair(a: usize, b: usize, joint: usize) -> [ConstraintRow; 2] {
    [0, 1].map(|k| ConstraintRow {
        terms: vec![(a + k, 1.0), (b + k, -1.0)],
        target: 0.0,
        kind: RowKind::Length,
        joint,
    })
}

/// A point a nonlinear joint attaches to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Point {
    /// A fixed point of the ground (m).
    Ground([f64; 2]),
    /// A beam node: its position is the coordinates `dof`, `dof + 1`.
    Node(usize),
    /// A point at `local` (m) in the frame of the rigid body whose
    /// coordinates `(x, y, theta)` start at `dof`:
    /// `r = (x, y) + R(theta) local`.
    Rigid {
        /// First coordinate of the body.
        dof: usize,
        /// Local coordinates of the point (m).
        local: [f64; 2],
    },
}

impl Point {
    /// Position (m) given the absolute coordinate `q(i)`.
    pub fn position(&self, q: impl Fn(usize) -> f64) -> [f64; 2] {
        match *self {
            Point::Ground(p) => p,
            Point::Node(d) => [q(d), q(d + 1)],
            Point::Rigid { dof, local } => {
                let (s, c) = q(dof + 2).sin_cos();
                [
                    q(dof) + c * local[0] - s * local[1],
                    q(dof + 1) + s * local[0] + c * local[1],
                ]
            }
        }
    }

    /// Coordinates the position depends on, and `d r / d q` for each as
    /// `(dof, [d rx, d ry])`; at most three.
    pub fn jacobian(&self, q: impl Fn(usize) -> f64, out: &mut Vec<(usize, [f64; 2])>) {
        out.clear();
        match *self {
            Point::Ground(_) => {}
            Point::Node(d) => out.extend([(d, [1.0, 0.0]), (d + 1, [0.0, 1.0])]),
            Point::Rigid { dof, local } => {
                let (s, c) = q(dof + 2).sin_cos();
                let dr = [-s * local[0] - c * local[1], c * local[0] - s * local[1]];
                out.extend([(dof, [1.0, 0.0]), (dof + 1, [0.0, 1.0]), (dof + 2, dr)]);
            }
        }
    }

    /// `d^2 r / d theta^2 = -R(theta) local` for a rigid point (the only
    /// second derivative of any point), with the angle's coordinate.
    pub fn curvature(&self, q: impl Fn(usize) -> f64) -> Option<(usize, [f64; 2])> {
        match *self {
            Point::Rigid { dof, local } => {
                let (s, c) = q(dof + 2).sin_cos();
                Some((
                    dof + 2,
                    [
                        -(c * local[0] - s * local[1]),
                        -(s * local[0] + c * local[1]),
                    ],
                ))
            }
            _ => None,
        }
    }
}

/// A revolute joint involving a rigid-body point: `Phi = r_a(q) - r_b(q)`
/// (2 equations, m), nonlinear in the bodies' angles.
#[derive(Debug, Clone, PartialEq)]
pub struct Pin {
    /// First point.
    pub a: Point,
    /// Second point.
    pub b: Point,
    /// Index of the scene joint.
    pub joint: usize,
}

impl Pin {
    /// `Phi = r_a - r_b` given the absolute coordinate `q(i)`.
    pub fn residual(&self, q: impl Fn(usize) -> f64 + Copy) -> [f64; 2] {
        let (ra, rb) = (self.a.position(q), self.b.position(q));
        [ra[0] - rb[0], ra[1] - rb[1]]
    }
}
