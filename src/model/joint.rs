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
