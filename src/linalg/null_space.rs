//! The null space of a matrix on a [`Pattern`], for error messages: what a
//! singular iteration matrix lets move or repeat, or, when it has no null
//! space, how close to singular it is. Only ever run after a failed
//! factorisation or solve, so it may allocate and cost a dense SVD.
//!
//! # Method
//! Columns whose entries are all zero are exact null vectors `e_j` (a
//! coordinate that nothing holds); they are found at any size. A matrix of
//! at most [`DENSE_LIMIT`] unknowns is then equilibrated, `B = D A D` with
//! `D_ii = max(max_j |a_ij|, max_j |a_ji|)^-1/2` (1 for an empty row and
//! column), so that coordinates of different units and a saddle point's
//! multiplier rows compare on equal terms, and decomposed by nalgebra's SVD
//! `B = U S V^T`. Right singular vectors with `s_k <= NULL_TOLERANCE
//! s_max` span the (numerical) null space of `B`, and `x = D y` that of
//! `A`. The null basis is brought to reduced row-echelon form (each vector
//! is 1 at a pivot unknown where the others are 0), which keeps a null
//! space of independent parts' motions apart (two free bodies: one vector
//! each, not two mixtures).

use nalgebra::{DMatrix, DVector};

use super::Pattern;

/// Relative singular value `s_k / s_max` of the equilibrated matrix at or
/// below which a direction counts as a null vector: 1e-12. Round-off in
/// an exactly singular matrix's entries and in the SVD leaves `~1e-16 n`
/// (about 1e-13 at [`DENSE_LIMIT`]); a regular model's smallest relative
/// singular value is far above (the stiffest case within the dense limit,
/// a beam of 250 elements, has its bending modes at `~(1/250)^4 = 4e-10`
/// of its stiffest).
pub const NULL_TOLERANCE: f64 = 1e-12;

/// Largest dimension analysed by a dense SVD (1000 unknowns: about a
/// second); beyond, only structurally empty columns are found.
pub const DENSE_LIMIT: usize = 1000;

/// What [`analyse`] found.
#[derive(Debug, Clone, PartialEq)]
pub enum Analysis {
    /// Null vectors `x` of `A` (`A x = 0`), each also given equilibrated
    /// (`y` with `x = D y`, largest `|y_i|` = 1) so that its components
    /// compare across units.
    NullSpace(Vec<NullVector>),
    /// No null space: the smallest relative singular value `s_min / s_max`
    /// of the equilibrated matrix (its inverse estimates the condition
    /// number).
    Regular {
        /// `s_min / s_max` (dimensionless).
        smallest: f64,
    },
    /// An entry is NaN or infinite, in this column.
    NonFinite {
        /// The column (unknown) of the first non-finite entry.
        column: usize,
    },
    /// Too large for the dense analysis, and no column is empty.
    Undetermined,
}

/// One null vector of [`Analysis::NullSpace`].
#[derive(Debug, Clone, PartialEq)]
pub struct NullVector {
    /// `x` with `A x = 0`, in the matrix's units.
    pub x: Vec<f64>,
    /// The same direction equilibrated, `x = D y`, scaled to `max |y_i| = 1`.
    pub y: Vec<f64>,
}

/// The null space of the `n x n` matrix with values `vals` on `pattern`.
pub fn analyse(pattern: &Pattern, vals: &[f64]) -> Analysis {
    let n = pattern.n();
    if let Some((_, column, _)) = pattern.entries().find(|&(_, _, k)| !vals[k].is_finite()) {
        return Analysis::NonFinite { column };
    }
    let mut empty = vec![true; n];
    let mut scale = vec![0.0_f64; n];
    for (i, j, k) in pattern.entries() {
        let a = vals[k].abs();
        if a != 0.0 {
            empty[j] = false;
        }
        scale[i] = scale[i].max(a);
        scale[j] = scale[j].max(a);
    }
    let structural: Vec<usize> = (0..n).filter(|&j| empty[j]).collect();
    if n > DENSE_LIMIT {
        return if structural.is_empty() {
            Analysis::Undetermined
        } else {
            let unit = |j: usize| {
                let mut x = vec![0.0; n];
                x[j] = 1.0;
                NullVector { x: x.clone(), y: x }
            };
            Analysis::NullSpace(structural.into_iter().map(unit).collect())
        };
    }
    let d: Vec<f64> = scale
        .iter()
        .map(|&s| if s > 0.0 { 1.0 / s.sqrt() } else { 1.0 })
        .collect();
    let mut b = DMatrix::<f64>::zeros(n, n);
    for (i, j, k) in pattern.entries() {
        b[(i, j)] += vals[k] * d[i] * d[j];
    }
    let svd = b.svd(false, true);
    let v_t = svd.v_t.expect("the SVD was asked for V^T");
    let s = &svd.singular_values;
    let largest = s.max();
    let null: Vec<usize> = (0..s.len())
        .filter(|&k| largest == 0.0 || s[k] <= NULL_TOLERANCE * largest)
        .collect();
    if null.is_empty() {
        return Analysis::Regular {
            smallest: s.min() / largest,
        };
    }
    let basis: Vec<DVector<f64>> = null.iter().map(|&k| v_t.row(k).transpose()).collect();
    let vectors = echelon(basis)
        .into_iter()
        .map(|y| {
            let x = y.iter().zip(&d).map(|(y, d)| y * d).collect();
            NullVector {
                x,
                y: y.iter().copied().collect(),
            }
        })
        .collect();
    Analysis::NullSpace(vectors)
}

/// The reduced row-echelon form of a basis (Gauss-Jordan with complete
/// pivoting on the largest remaining entry): each vector is 1 at its own
/// pivot and 0 at the others' pivots, its largest entry 1 in modulus.
fn echelon(mut basis: Vec<DVector<f64>>) -> Vec<DVector<f64>> {
    let k = basis.len();
    let mut used = vec![false; basis.first().map_or(0, |v| v.len())];
    for r in 0..k {
        // The largest entry of the vectors not yet pivoted on.
        let (mut best, mut at) = (0.0, (r, 0));
        for (v, vec) in basis.iter().enumerate().skip(r) {
            for (i, x) in vec.iter().enumerate() {
                if !used[i] && x.abs() > best {
                    (best, at) = (x.abs(), (v, i));
                }
            }
        }
        if best == 0.0 {
            break;
        }
        basis.swap(r, at.0);
        let pivot = at.1;
        used[pivot] = true;
        let p = basis[r][pivot];
        basis[r] /= p;
        let row = basis[r].clone();
        for (v, vec) in basis.iter_mut().enumerate() {
            if v != r {
                let f = vec[pivot];
                vec.axpy(-f, &row, 1.0);
            }
        }
    }
    for v in &mut basis {
        let m = v.amax();
        if m > 0.0 {
            *v /= m;
        }
    }
    basis
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The matrix of the dense rows `a` on a full pattern.
    fn dense(a: &[&[f64]]) -> (Pattern, Vec<f64>) {
        let n = a.len();
        let p = Pattern::new(n, (0..n).flat_map(|i| (0..n).map(move |j| (i, j))));
        let mut vals = vec![0.0; p.nnz()];
        for (i, j, k) in p.entries() {
            vals[k] = a[i][j];
        }
        (p, vals)
    }

    fn residual(p: &Pattern, vals: &[f64], x: &[f64]) -> f64 {
        let mut ax = vec![0.0; p.n()];
        p.mul_add(vals, x, &mut ax);
        ax.iter().map(|v| v.abs()).fold(0.0, f64::max)
    }

    #[test]
    fn a_known_null_space_is_found_in_echelon_form() {
        // Rows 3 = 1 + 2 and column 3 = column 1 + column 2 (1e6 times
        // the others' units in column 0): the null space is spanned by
        // (0, 1, 1, -1); the rank is 3 of 4.
        let (p, vals) = dense(&[
            &[2e6, 1.0, 0.0, 1.0],
            &[1e6, 2.0, 1.0, 3.0],
            &[0.0, 1.0, 3.0, 4.0],
            &[1e6, 3.0, 4.0, 7.0],
        ]);
        let Analysis::NullSpace(v) = analyse(&p, &vals) else {
            panic!("no null space found");
        };
        assert_eq!(v.len(), 1);
        let x = &v[0].x;
        assert!(residual(&p, &vals, x) < 1e-12, "{x:?}");
        // Proportional to (0, 1, 1, -1).
        let r = x[1];
        for (xi, e) in x.iter().zip([0.0, 1.0, 1.0, -1.0]) {
            assert!((xi - r * e).abs() < 1e-12 * r.abs(), "{x:?}");
        }
    }

    #[test]
    fn two_free_blocks_give_one_vector_each() {
        // Unknowns 0 and 2 are held by nothing (empty rows and columns),
        // 1 is.
        let (p, vals) = dense(&[&[0.0, 0.0, 0.0], &[0.0, 5.0, 0.0], &[0.0, 0.0, 0.0]]);
        let Analysis::NullSpace(v) = analyse(&p, &vals) else {
            panic!("no null space found");
        };
        let mut pivots: Vec<usize> = v
            .iter()
            .map(|n| n.y.iter().position(|y| y.abs() == 1.0).unwrap())
            .collect();
        pivots.sort_unstable();
        assert_eq!(pivots, [0, 2]);
        for n in &v {
            assert_eq!(n.y.iter().filter(|y| **y != 0.0).count(), 1, "{:?}", n.y);
        }
    }

    #[test]
    fn a_regular_matrix_reports_its_conditioning() {
        // diag(1, 1e-9) after equilibration is the identity: regular,
        // condition 1; [[1, 1], [1, 1 + 1e-9]] is not rescaled away.
        let (p, vals) = dense(&[&[1.0, 0.0], &[0.0, 1e-9]]);
        let Analysis::Regular { smallest } = analyse(&p, &vals) else {
            panic!("singular");
        };
        assert!((smallest - 1.0).abs() < 1e-14, "{smallest}");
        let (p, vals) = dense(&[&[1.0, 1.0], &[1.0, 1.0 + 1e-9]]);
        let Analysis::Regular { smallest } = analyse(&p, &vals) else {
            panic!("singular");
        };
        // s_min / s_max = (1e-9 / 2) / 2 to first order.
        assert!((smallest / 2.5e-10 - 1.0).abs() < 1e-4, "{smallest}");
        let (p, mut vals) = dense(&[&[1.0, 0.0], &[0.0, 1.0]]);
        vals[2] = f64::NAN;
        assert!(matches!(analyse(&p, &vals), Analysis::NonFinite { .. }));
    }

    #[test]
    fn an_empty_column_is_found_beyond_the_dense_limit() {
        let n = DENSE_LIMIT + 1;
        let p = Pattern::new(n, (1..n).map(|i| (i - 1, i)));
        let mut vals = vec![1.0; p.nnz()];
        // Column 7: its diagonal and its entry in row 6.
        for (i, j, k) in p.entries() {
            if j == 7 {
                vals[k] = 0.0;
                assert!(i == 6 || i == 7);
            }
        }
        let Analysis::NullSpace(v) = analyse(&p, &vals) else {
            panic!("no null space found");
        };
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].x.iter().position(|x| *x == 1.0), Some(7));
        vals.iter_mut().for_each(|v| *v = 1.0);
        assert_eq!(analyse(&p, &vals), Analysis::Undetermined);
    }
}
