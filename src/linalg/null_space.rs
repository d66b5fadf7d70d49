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
//! `A`.
//!
//! A larger matrix without an empty column is analysed by block inverse
//! iteration on the shifted `B + sigma I` (`sigma = SHIFT s_max`, `s_max`
//! from power iteration on `B^T B`), factorised by the crate's own [`Lu`]:
//! [`BLOCK`] vectors, [`ITERATIONS`] solves each, re-orthonormalised after
//! every one, then the combinations of the block of least residual (the
//! SVD of the `n x BLOCK` matrix `B X`). A null vector is one of relative
//! residual `|B x| / s_max <= NULL_TOLERANCE`; otherwise the least residual
//! estimates `s_min / s_max` from above (it is the smallest eigenvalue's
//! modulus, exact for a symmetric `B`). It finds at most [`BLOCK`] null
//! vectors.
//!
//! The null basis is brought to reduced row-echelon form (each vector is 1
//! at a pivot unknown where the others are 0), which keeps a null space of
//! independent parts' motions apart (two free bodies: one vector each, not
//! two mixtures).

use nalgebra::{DMatrix, DVector};

use super::{LinearSolver, Lu, Pattern};

/// Relative singular value `s_k / s_max` of the equilibrated matrix at or
/// below which a direction counts as a null vector: 1e-12. Round-off in
/// an exactly singular matrix's entries and in the SVD leaves `~1e-16 n`
/// (about 1e-13 at [`DENSE_LIMIT`]); a regular model's smallest relative
/// singular value is far above within the dense limit (a beam of 125
/// elements has its bending modes at `~(1/125)^4 = 4e-9` of its
/// stiffest), and on a fine mesh approaches it (a pinned beam of 2500
/// elements: about 1e-12; at 10 000 a bending mode passes for free).
pub const NULL_TOLERANCE: f64 = 1e-12;

/// Largest dimension analysed by a dense SVD: 500 unknowns, 0.4 s (966
/// took 2.6 s, measured on the soft pendulum of 240 elements); beyond,
/// block inverse iteration.
pub const DENSE_LIMIT: usize = 500;

/// The shift of the inverse iteration, relative to `s_max`: 1e-14, above
/// the round-off of an exactly singular matrix (1e-16), and below the
/// smallest singular values of the models that fit in double precision,
/// from which it must separate a null vector: a pinned beam of 2500
/// elements has its softest bending modes near 1e-12 of `s_max`, and a
/// shift of 1e-10 blended them with its free rotation (residual 1.6e-12,
/// "no null space"). A nearly singular shifted matrix does not spoil
/// inverse iteration: its solve's error lies along the sought vector.
pub const SHIFT: f64 = 1e-14;

/// Vectors of the block inverse iteration.
pub const BLOCK: usize = 4;

/// Solves per vector of the block inverse iteration: a component of
/// eigenvalue `mu` decays by `(|lambda| + sigma) / (|mu| + sigma)` per
/// solve against the sought `lambda`, 1e-14 / 1e-12 for a null vector
/// beside a soft mode at 1e-12 of `s_max`.
pub const ITERATIONS: usize = 8;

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
    /// The inverse iteration of a large matrix failed (its shifted matrix
    /// could not be factorised).
    Undetermined,
}

/// One null vector of [`Analysis::NullSpace`].
#[derive(Debug, Clone, PartialEq)]
pub struct NullVector {
    /// `x` with `A x = 0`, in the matrix's units.
    pub x: Vec<f64>,
    /// The same direction equilibrated, `x = D y`, scaled to `max |y_i| = 1`.
    pub y: Vec<f64>,
    /// Its relative singular value `|B y| / (s_max |y|)` (dimensionless):
    /// at most [`ROUND_OFF`] for an exact null vector, up to
    /// [`NULL_TOLERANCE`] for a direction a fine mesh leaves within
    /// round-off of free.
    pub residual: f64,
}

/// The relative singular value of an exact null vector: 1e-14, a hundred
/// times double precision's `1e-16` (the entries' and the SVD's
/// round-off). The exact null space alone is brought to echelon form;
/// nearly null directions keep their own (least-residual) vectors.
pub const ROUND_OFF: f64 = 1e-14;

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
    let d: Vec<f64> = scale
        .iter()
        .map(|&s| if s > 0.0 { 1.0 / s.sqrt() } else { 1.0 })
        .collect();
    let basis: Result<Vec<(DVector<f64>, f64)>, Analysis> = if n <= DENSE_LIMIT {
        dense(pattern, vals, &d)
    } else if empty.iter().any(|&e| e) {
        let unit = |j: usize| DVector::from_fn(n, |i, _| if i == j { 1.0 } else { 0.0 });
        Ok((0..n)
            .filter(|&j| empty[j])
            .map(|j| (unit(j), 0.0))
            .collect())
    } else {
        let b: Vec<f64> = pattern
            .entries()
            .map(|(i, j, k)| vals[k] * d[i] * d[j])
            .collect();
        inverse_iteration(pattern, &b)
    };
    let mut basis = match basis {
        Ok(basis) => basis,
        Err(analysis) => return analysis,
    };
    basis.sort_by(|a, b| a.1.total_cmp(&b.1));
    let exact = basis.iter().filter(|b| b.1 <= ROUND_OFF).count();
    let near = basis.split_off(exact);
    let residuals: Vec<f64> = basis.iter().chain(&near).map(|b| b.1).collect();
    let vectors = echelon(basis.into_iter().map(|b| b.0).collect())
        .into_iter()
        .chain(near.into_iter().map(|(y, _)| y.unscale(y.amax())))
        .zip(residuals)
        .map(|(y, residual)| {
            let x = y.iter().zip(&d).map(|(y, d)| y * d).collect();
            NullVector {
                x,
                y: y.iter().copied().collect(),
                residual,
            }
        })
        .collect();
    Analysis::NullSpace(vectors)
}

/// The null basis of the equilibrated `B = D A D` by a dense SVD, or its
/// regular [`Analysis`].
fn dense(pattern: &Pattern, vals: &[f64], d: &[f64]) -> Result<Vec<(DVector<f64>, f64)>, Analysis> {
    let n = pattern.n();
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
        return Err(Analysis::Regular {
            smallest: s.min() / largest,
        });
    }
    let relative = |k: usize| if largest > 0.0 { s[k] / largest } else { 0.0 };
    Ok(null
        .iter()
        .map(|&k| (v_t.row(k).transpose(), relative(k)))
        .collect())
}

/// `y = B x` (`transpose`: `B^T x`) for the values `b` on `pattern`.
fn product(pattern: &Pattern, b: &[f64], x: &DVector<f64>, transpose: bool) -> DVector<f64> {
    let mut y = DVector::zeros(x.len());
    for (i, j, k) in pattern.entries() {
        let (to, from) = if transpose { (j, i) } else { (i, j) };
        y[to] += b[k] * x[from];
    }
    y
}

/// `count` vectors of length `n` with deterministic pseudo-random entries
/// in `[-0.5, 0.5)` (a linear congruential generator): starting vectors
/// with a component along every direction.
fn starting_vectors(n: usize, count: usize) -> Vec<Vec<f64>> {
    let mut seed = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    (0..count)
        .map(|_| (0..n).map(|_| next()).collect())
        .collect()
}

/// The largest singular value of `B` (values `b` on `pattern`), by 50
/// steps of power iteration on `B^T B` (within a few per cent: it only
/// scales the tolerance and the reported figure).
fn largest_singular_value(pattern: &Pattern, b: &[f64]) -> f64 {
    let n = pattern.n();
    let mut x = DVector::from_vec(starting_vectors(n, 1).remove(0));
    let mut sigma = 0.0;
    for _ in 0..50 {
        x /= x.norm();
        let y = product(pattern, b, &x, false);
        sigma = y.norm();
        x = product(pattern, b, &y, true);
        if sigma == 0.0 {
            break;
        }
    }
    sigma
}

/// The null basis of `B` (values `b` on `pattern`) by block inverse
/// iteration on `B + sigma I` (see the module's header), or its regular
/// or undetermined [`Analysis`].
fn inverse_iteration(pattern: &Pattern, b: &[f64]) -> Result<Vec<(DVector<f64>, f64)>, Analysis> {
    let n = pattern.n();
    let largest = largest_singular_value(pattern, b);
    let mut shifted = b.to_vec();
    for j in 0..n {
        let k = pattern
            .slot(j, j)
            .expect("every diagonal is in the pattern");
        shifted[k] += SHIFT * largest;
    }
    let mut lu = Lu::new(pattern, LinearSolver::Auto).map_err(|_| Analysis::Undetermined)?;
    lu.factor(&shifted).map_err(|_| Analysis::Undetermined)?;
    let mut block = starting_vectors(n, BLOCK);
    for _ in 0..ITERATIONS {
        for x in &mut block {
            lu.solve_in_place(x).map_err(|_| Analysis::Undetermined)?;
        }
        orthonormalise(&mut block);
    }
    let x = DMatrix::from_fn(n, block.len(), |i, c| block[c][i]);
    let bx = DMatrix::from_columns(
        &(0..x.ncols())
            .map(|c| product(pattern, b, &x.column(c).into_owned(), false))
            .collect::<Vec<_>>(),
    );
    let svd = bx.svd(false, true);
    let v_t = svd.v_t.expect("the SVD was asked for V^T");
    let s = &svd.singular_values;
    let null: Vec<usize> = (0..s.len())
        .filter(|&k| s[k] <= NULL_TOLERANCE * largest)
        .collect();
    if null.is_empty() {
        return Err(Analysis::Regular {
            smallest: s.min() / largest,
        });
    }
    Ok(null
        .iter()
        .map(|&k| (&x * v_t.row(k).transpose(), s[k] / largest))
        .collect())
}

/// Modified Gram-Schmidt, twice, on the vectors of `block`.
fn orthonormalise(block: &mut [Vec<f64>]) {
    for _ in 0..2 {
        for c in 0..block.len() {
            let (done, rest) = block.split_at_mut(c);
            let v = &mut rest[0];
            for u in done.iter() {
                let h: f64 = u.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(u).for_each(|(x, u)| *x -= h * u);
            }
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 0.0 {
                v.iter_mut().for_each(|x| *x /= norm);
            }
        }
    }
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

    /// The `n x n` second-difference matrix `tridiag(-1, 2, -1)`, with
    /// `1` in its corners when `free` (then singular, of null vector
    /// `(1, ..., 1)`).
    fn laplacian(n: usize, free: bool) -> (Pattern, Vec<f64>) {
        let p = Pattern::new(n, (1..n).flat_map(|i| [(i - 1, i), (i, i - 1)]));
        let vals = p
            .entries()
            .map(|(i, j, _)| match (i == j, free && (i == 0 || i == n - 1)) {
                (true, true) => 1.0,
                (true, false) => 2.0,
                _ => -1.0,
            })
            .collect();
        (p, vals)
    }

    #[test]
    fn beyond_the_dense_limit_inverse_iteration_finds_the_null_space() {
        let n = 4 * DENSE_LIMIT;
        let (p, vals) = laplacian(n, true);
        let Analysis::NullSpace(v) = analyse(&p, &vals) else {
            panic!("no null space found");
        };
        assert_eq!(v.len(), 1);
        // (1, ..., 1), to the iteration's accuracy.
        let x = &v[0].x;
        assert!(
            x.iter().all(|xi| (xi - x[0]).abs() < 1e-10),
            "{:?}",
            &x[..4]
        );
        // Without the free ends: regular, s_min / s_max =
        // sin^2(pi / (2 (n + 1))) / cos^2(pi / (2 (n + 1))) = 1.5e-7 (the
        // power iteration's s_max is within a few per cent).
        let (p, vals) = laplacian(n, false);
        let Analysis::Regular { smallest } = analyse(&p, &vals) else {
            panic!("not regular");
        };
        let exact = (std::f64::consts::PI / (2.0 * (n + 1) as f64))
            .tan()
            .powi(2);
        assert!(
            (smallest / exact - 1.0).abs() < 0.1,
            "{smallest} against {exact}"
        );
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
    }
}
