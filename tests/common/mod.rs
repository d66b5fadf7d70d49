//! Helpers shared by the finite-difference tests (`tangent.rs`,
//! `joints.rs`).

use flexmb::integrator::Dae;
use flexmb::system::System;

/// Dense copy of the iteration matrix `[c_m M + K_t, Phi_q^T; Phi_q, 0]`
/// at time `t`.
pub fn dense_matrix(
    sys: &mut System,
    t: f64,
    q: &[f64],
    lambda: &[f64],
    c_mass: f64,
) -> Vec<Vec<f64>> {
    let n = sys.pattern().n();
    let mut vals = vec![0.0; sys.pattern().nnz()];
    sys.iteration_matrix(t, q, lambda, c_mass, 1.0, &mut vals);
    let mut m = vec![vec![0.0; n]; n];
    for (i, j, k) in sys.pattern().entries() {
        m[i][j] = vals[k];
    }
    m
}

/// Residual at t = 0 as a function of `x = [q; lambda]` with
/// `a = c_m (q - q_ref)`.
pub fn residual(sys: &mut System, x: &[f64], q_ref: &[f64], c_mass: f64) -> Vec<f64> {
    let nq = sys.n_q();
    let a: Vec<f64> = x[..nq]
        .iter()
        .zip(q_ref)
        .map(|(q, r)| c_mass * (q - r))
        .collect();
    let mut r = vec![0.0; x.len()];
    sys.residual(0.0, &x[..nq], &a, &x[nq..], 1.0, &mut r);
    r
}
