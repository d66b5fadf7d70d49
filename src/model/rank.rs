//! Rank check of the constraint Jacobian `Phi_q` before a simulation runs.
//!
//! # What a rank deficiency means
//!
//! The `m` constraint equations `Phi(q, t) = 0` enter the index-3 Newmark
//! iteration through the saddle-point matrix
//!
//! ```text
//! [ S      Phi_q^T ] [ dq      ]   [ -r   ]
//! [ Phi_q  0       ] [ dlambda ] = [ -Phi ]
//! ```
//!
//! which is nonsingular only if `Phi_q` (`m x n`) has full row rank `m`
//! (and `S` is positive definite on the null space of `Phi_q`). Row rank
//! `< m` means that some row is a linear combination of the others, i.e.
//! there is a `lambda_0 != 0` with `Phi_q^T lambda_0 = 0`. Physically:
//!
//! * **Redundant** constraint: the dependent equation is already implied (to
//!   first order) by the others, e.g. a pin duplicated between the same two
//!   bodies, or a third parallel crank in a parallelogram linkage. The motion
//!   is well defined and so are the constraint *forces* `Phi_q^T lambda`, but
//!   the multipliers are not: `lambda + s lambda_0` gives the same forces for
//!   every `s` (the system is statically indeterminate). The iteration matrix
//!   is singular, so its factorisation fails or returns huge, meaningless
//!   multipliers.
//! * **Conflicting** constraint: the dependent equation contradicts the
//!   others (two pins that cannot both be closed, a driver on a coordinate
//!   that another joint already fixes at a different value, ...). Then
//!   `lambda_0^T Phi` cannot be driven to zero and Newton has no solution.
//!
//! The Jacobian alone cannot tell the two apart (they have the same `Phi_q`;
//! for an assembled, consistent state `lambda_0^T Phi(q_0) = 0`); both need
//! the user's attention, so both are reported with the joints involved
//! instead of failing later on a singular matrix. A deficiency can also be a
//! property of the *state* rather than of the topology: a four-bar whose
//! four pins are collinear (a change point, where two assembly branches
//! cross) loses rank there only.
//!
//! # Method
//!
//! Rows are scanned in order. Each row `a_i` is normalised to
//! `u_i = a_i / |a_i|` (rows of different physical dimension, lengths versus
//! slopes or angles, and different stiffness scalings then compare on equal
//! terms) and orthogonalised against the orthonormal basis `q_0 .. q_{k-1}`
//! of the previous rows by modified Gram-Schmidt, run twice ("twice is
//! enough"). One pass leaves the new vector orthogonal to the basis only to
//! about `eps / residual` (the cancellation in `v` amplifies round-off), so
//! the basis of nearly dependent rows would drift away from orthonormality
//! and later projections would no longer be orthogonal projections; a
//! second pass restores orthogonality to working precision:
//!
//! ```text
//! v = u_i - sum_k h_k q_k,        residual = |v|   (relative, since |u_i| = 1)
//! ```
//!
//! `residual` is the distance of `u_i` to the span of the earlier rows. If it
//! is below the tolerance the row is dependent; otherwise `q_k = v / |v|`
//! joins the basis.
//!
//! To name the rows a dependent row combines, the factorisation is kept in
//! QR form: with `U_B` the normalised independent rows (as columns),
//! `U_B = Q R` where column `k` of the upper triangular `R` holds the
//! projections `h` of basis row `k` and `R_kk` its residual. (Equivalently
//! `Q = U_B R^{-1}`: the transpose of `R^{-1}` is the lower triangular
//! transform expressing each basis vector through the original rows.
//! Storing `R` costs nothing since the `h` are computed anyway, while
//! updating the transform after every row would cost `O(R^3)` operations,
//! the second pass making every `h_k` non-zero.) A dependent
//! row satisfies `u_i ~ Q h = U_B R^{-1} h`, so one back substitution
//! `R x = h` gives its coefficients `x` on the earlier normalised rows. Rows
//! with `|x_j| > 1e-8 max |x|` are reported. The coefficients refer to the
//! *normalised* rows so that they measure each row's contribution to the
//! direction of `u_i`: with coefficients on the raw rows a row of entries
//! `1e-6` would get a coefficient `1e12` times larger than an equally
//! important row of entries `1e6`, and the relative cut-off would drop the
//! latter.
//!
//! # Cost
//!
//! Only the distinct columns the rows touch are used (sorted and mapped to
//! compact indices), so a few hundred rows of a model with hundreds of
//! thousands of coordinates cost nothing like an `R x n` dense matrix. Each
//! basis vector is stored over its envelope (first to last non-zero compact
//! column) only, and a projection is skipped when the envelopes of the
//! working vector and the basis vector do not overlap (its dot product is
//! then exactly zero, so this is the dense algorithm minus work on zeros).
//! The worst case is `O(R^2 C)` operations for `R` rows touching `C`
//! columns, with `O(R C + R^2)` memory.

/// Default relative tolerance for [`first_dependent`].
///
/// Rows are normalised to unit norm, so a row that is an exact combination
/// of earlier rows leaves a residual of round-off size, about `1e-15`
/// (a small multiple of machine epsilon times the number of terms), while
/// genuinely independent rows of a well-posed mechanism differ at `O(1)` (or
/// at least at the scale of the geometry's angles, far above `1e-6`).
/// `1e-9` sits in between with room on both sides: it still flags Jacobians
/// evaluated at positions known only to about `1e-12` relative, whose
/// dependent rows are off by that much, and it does not mistake a merely
/// ill-conditioned but independent row for a dependent one unless its angle
/// to the span of the others is below `1e-9` rad (the residual is the sine of
/// that angle), which no physical mechanism would be built with. The margin
/// shrinks when earlier rows are themselves nearly dependent (angles of
/// `1e-7` or less between them): a dependent row then carries the
/// cancellation of its large coefficients, and its residual can approach
/// the tolerance.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// Relative size below which a coefficient of a dependent row's
/// combination (on the normalised rows) is round-off, not a contribution.
const COEFFICIENT_CUTOFF: f64 = 1e-8;

/// One constraint row of `Phi_q`: sparse entries `(global coordinate,
/// value)` and the index of the joint it belongs to.
///
/// Entries need not be sorted; repeated coordinates are summed (the usual
/// sparse assembly convention).
#[derive(Debug, Clone, Copy)]
pub struct JacobianRow<'a> {
    /// `(global coordinate, value)` pairs of the row.
    pub entries: &'a [(usize, f64)],
    /// Index of the joint that owns the row.
    pub joint: usize,
}

/// A row that is a linear combination of earlier rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Dependence {
    /// Index (into the input) of the first dependent row.
    pub row: usize,
    /// Indices of the earlier rows whose combination reproduces it (those
    /// with non-negligible coefficients), ascending.
    ///
    /// Coefficients are taken on the normalised rows `a_j / |a_j|`, and a
    /// row is listed when its coefficient exceeds `1e-8` times the largest.
    /// Empty for a zero row, which is dependent on nothing.
    pub with: Vec<usize>,
    /// Relative residual of the row after projection onto the earlier rows
    /// (how close to dependent; `< tolerance`): the distance of `a / |a|` to
    /// the span of the earlier rows. `0.0` for a zero row.
    pub residual: f64,
}

/// Finds the first row of `Phi_q` that depends linearly on the rows before
/// it.
///
/// Scans rows in order; returns the first row whose component orthogonal to
/// the span of the rows before it is below `tolerance` relative to its own
/// norm (rows are compared after normalising each to unit Euclidean norm),
/// with the earlier rows involved. A zero row (no entries, or all zeros) is
/// reported with an empty `with` and a residual of `0.0`. `None` when
/// `Phi_q` has full row rank.
///
/// `tolerance` is meant to lie in `(0, 1)`; [`RANK_TOLERANCE`] is the
/// default. Since every earlier row is independent when a dependence is
/// found, `with` is a combination of linearly independent rows, and it is
/// unique up to the tolerance.
///
/// # Panics
///
/// If an entry is not finite (a NaN Jacobian would otherwise pass as full
/// rank).
pub fn first_dependent(rows: &[JacobianRow], tolerance: f64) -> Option<Dependence> {
    let columns = distinct_columns(rows);
    // The working vector v over the compact columns; zero outside [lo, hi).
    let mut work = vec![0.0; columns.len()];
    let mut basis: Vec<BasisVector> = Vec::new();

    for (index, row) in rows.iter().enumerate() {
        let zero_row = Dependence {
            row: index,
            with: Vec::new(),
            residual: 0.0,
        };
        let Some(mut span) = scatter(row, index, &columns, &mut work) else {
            return Some(zero_row);
        };

        // Normalise: divide by the largest entry first, so that the sum of
        // squares can neither overflow nor underflow.
        let scale = work[span.lo..span.hi]
            .iter()
            .fold(0.0_f64, |m, x| m.max(x.abs()));
        if scale == 0.0 {
            return Some(zero_row);
        }
        let length = scale * norm(&work[span.lo..span.hi], 1.0 / scale);
        scale_in_place(&mut work[span.lo..span.hi], 1.0 / length);

        // Two passes of modified Gram-Schmidt; h accumulates the projections.
        let mut h = vec![0.0; basis.len()];
        for _ in 0..2 {
            span = orthogonalise(&mut work, span, &basis, &mut h);
        }
        let residual = norm(&work[span.lo..span.hi], 1.0);

        if residual < tolerance {
            return Some(Dependence {
                row: index,
                with: combination(&basis, h),
                residual,
            });
        }

        basis.push(BasisVector::new(&work, span, residual, index, h));
        work[span.lo..span.hi].fill(0.0);
    }
    None
}

/// The joints involved in a [`Dependence`]: the joint of the dependent row,
/// and the sorted, deduplicated joints of the rows it combines.
///
/// The second list includes the dependent row's own joint when one of its
/// other rows takes part, so that a joint redundant with itself shows up.
///
/// # Panics
///
/// If `dep` refers to rows outside `rows` (it came from other rows).
pub fn describe(dep: &Dependence, rows: &[JacobianRow]) -> (usize, Vec<usize>) {
    let mut joints: Vec<usize> = dep.with.iter().map(|&r| rows[r].joint).collect();
    joints.sort_unstable();
    joints.dedup();
    (rows[dep.row].joint, joints)
}

/// A half-open range `[lo, hi)` of compact columns outside which a vector is
/// zero.
#[derive(Debug, Clone, Copy)]
struct Span {
    lo: usize,
    hi: usize,
}

/// An orthonormal basis vector `q_k`, and column `k` of the `R` factor.
struct BasisVector {
    /// Compact column of `values[0]`.
    lo: usize,
    /// `q_k` over the compact columns `lo .. lo + values.len()` (its
    /// envelope); zero elsewhere.
    values: Vec<f64>,
    /// Index of the input row that produced it.
    row: usize,
    /// `R_kk`: the row's residual after orthogonalisation.
    diagonal: f64,
    /// `R_lk` for `l < k`: the row's projections on the earlier `q_l`.
    above: Vec<f64>,
}

impl BasisVector {
    /// `q = v / residual` over `span` trimmed to its non-zero envelope.
    fn new(work: &[f64], span: Span, residual: f64, row: usize, above: Vec<f64>) -> Self {
        let slice = &work[span.lo..span.hi];
        let first = slice.iter().position(|&x| x != 0.0).unwrap_or(0);
        let last = slice.iter().rposition(|&x| x != 0.0).map_or(0, |p| p + 1);
        let inverse = 1.0 / residual;
        Self {
            lo: span.lo + first,
            values: slice[first..last.max(first)]
                .iter()
                .map(|x| x * inverse)
                .collect(),
            row,
            diagonal: residual,
            above,
        }
    }

    fn span(&self) -> Span {
        Span {
            lo: self.lo,
            hi: self.lo + self.values.len(),
        }
    }
}

/// Sorted distinct global coordinates touched by `rows`.
fn distinct_columns(rows: &[JacobianRow]) -> Vec<usize> {
    let mut columns: Vec<usize> = rows
        .iter()
        .flat_map(|row| row.entries.iter().map(|&(c, _)| c))
        .collect();
    columns.sort_unstable();
    columns.dedup();
    columns
}

/// Adds `row` into the (zero) working vector over compact columns; returns
/// the span it occupies, or `None` for a row without entries.
fn scatter(row: &JacobianRow, index: usize, columns: &[usize], work: &mut [f64]) -> Option<Span> {
    let mut span: Option<Span> = None;
    for &(column, value) in row.entries {
        assert!(
            value.is_finite(),
            "rank check: row {index} (joint {}) has a non-finite entry {value} at coordinate {column}",
            row.joint
        );
        // Every column of every row is in `columns` by construction.
        let c = columns
            .binary_search(&column)
            .unwrap_or_else(|_| unreachable!());
        work[c] += value;
        span = Some(match span {
            None => Span { lo: c, hi: c + 1 },
            Some(s) => Span {
                lo: s.lo.min(c),
                hi: s.hi.max(c + 1),
            },
        });
    }
    span
}

/// One modified Gram-Schmidt pass of `work` (zero outside `span`) against
/// `basis`; adds the projections to `h` and returns the grown span.
fn orthogonalise(work: &mut [f64], mut span: Span, basis: &[BasisVector], h: &mut [f64]) -> Span {
    for (q, hk) in basis.iter().zip(h.iter_mut()) {
        let qs = q.span();
        let lo = qs.lo.max(span.lo);
        let hi = qs.hi.min(span.hi);
        if lo >= hi {
            continue; // disjoint envelopes: the projection is exactly zero
        }
        let d = dot(&work[lo..hi], &q.values[lo - qs.lo..hi - qs.lo]);
        if d == 0.0 {
            continue;
        }
        for (w, &qv) in work[qs.lo..qs.hi].iter_mut().zip(&q.values) {
            *w -= d * qv;
        }
        *hk += d;
        span = Span {
            lo: span.lo.min(qs.lo),
            hi: span.hi.max(qs.hi),
        };
    }
    span
}

/// Rows (ascending) with a non-negligible coefficient in `u ~ Q h`, i.e.
/// in the solution `x` of `R x = h` (back substitution, column by column).
fn combination(basis: &[BasisVector], mut x: Vec<f64>) -> Vec<usize> {
    for (k, q) in basis.iter().enumerate().rev() {
        x[k] /= q.diagonal;
        let xk = x[k];
        for (xl, &rlk) in x.iter_mut().zip(&q.above) {
            *xl -= rlk * xk;
        }
    }
    let largest = x.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    basis
        .iter()
        .zip(&x)
        .filter(|&(_, c)| largest > 0.0 && c.abs() > COEFFICIENT_CUTOFF * largest)
        .map(|(q, _)| q.row)
        .collect()
}

/// `a . b` with four partial sums (lets the compiler vectorise it).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut partial = [0.0; 4];
    for (x, y) in a4.zip(b4) {
        for j in 0..4 {
            partial[j] += x[j] * y[j];
        }
    }
    (partial[0] + partial[1]) + (partial[2] + partial[3]) + tail
}

/// Euclidean norm of `factor * a`.
fn norm(a: &[f64], factor: f64) -> f64 {
    a.iter().map(|x| (x * factor).powi(2)).sum::<f64>().sqrt()
}

fn scale_in_place(a: &mut [f64], factor: f64) {
    for x in a {
        *x *= factor;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    /// Rows with joint `i` for row `i`.
    fn rows(data: &[Vec<(usize, f64)>]) -> Vec<JacobianRow<'_>> {
        data.iter()
            .enumerate()
            .map(|(joint, entries)| JacobianRow { entries, joint })
            .collect()
    }

    /// A row's entries and its joint.
    type OwnedRow = (Vec<(usize, f64)>, usize);

    /// Rows with their joints given.
    fn joint_rows(data: &[OwnedRow]) -> Vec<JacobianRow<'_>> {
        data.iter()
            .map(|(entries, joint)| JacobianRow {
                entries,
                joint: *joint,
            })
            .collect()
    }

    fn dense(values: &[f64]) -> Vec<(usize, f64)> {
        values.iter().copied().enumerate().collect()
    }

    fn combine(terms: &[(f64, &[f64])]) -> Vec<f64> {
        let mut out = vec![0.0; terms[0].1.len()];
        for (c, row) in terms {
            for (o, v) in out.iter_mut().zip(row.iter()) {
                *o += c * v;
            }
        }
        out
    }

    #[test]
    fn identity_rows_have_full_rank() {
        let data: Vec<_> = (0..6).map(|i| vec![(10 * i, 1.0)]).collect();
        assert_eq!(first_dependent(&rows(&data), RANK_TOLERANCE), None);
        assert_eq!(first_dependent(&[], RANK_TOLERANCE), None);
    }

    #[test]
    fn duplicate_row_is_found_with_its_original() {
        let r0 = vec![(3, 1.0), (7, -2.0), (40, 0.5)];
        let r1 = vec![(7, 1.0), (8, 4.0)];
        let r2 = vec![(40, 0.25), (3, 1.0)];
        // The duplicate with entries in another order.
        let dup = vec![(40, 0.5), (3, 1.0), (7, -2.0)];
        let data = vec![r0, r1, r2, dup];
        let dep = first_dependent(&rows(&data), RANK_TOLERANCE).expect("dependent");
        assert_eq!(dep.row, 3);
        assert_eq!(dep.with, vec![0]);
        assert!(dep.residual < 1e-14, "{}", dep.residual);
    }

    #[test]
    fn repeated_coordinates_are_summed() {
        // r1 = 2 e_0 + (1 + 3) e_1 = 2 r0, but only if its two entries at
        // coordinate 1 are summed.
        let data = vec![vec![(0, 1.0), (1, 2.0)], vec![(1, 1.0), (0, 2.0), (1, 3.0)]];
        let dep = first_dependent(&rows(&data), RANK_TOLERANCE).expect("dependent");
        assert_eq!((dep.row, dep.with), (1, vec![0]));
    }

    #[test]
    fn combination_of_two_rows_names_exactly_those() {
        let r0 = [1.0, 2.0, 0.0, -1.0, 0.5];
        let r1 = [0.3, -1.0, 2.0, 0.0, 1.0];
        let r2 = [0.0, 0.7, 1.0, 3.0, -2.0];
        let r3 = combine(&[(2.0, &r0), (-3.0, &r2)]);
        let data = vec![dense(&r0), dense(&r1), dense(&r2), dense(&r3)];
        let dep = first_dependent(&rows(&data), RANK_TOLERANCE).expect("dependent");
        assert_eq!(dep.row, 3);
        assert_eq!(dep.with, vec![0, 2]);
        assert!(dep.residual < 1e-12, "{}", dep.residual);
    }

    #[test]
    fn the_first_dependent_row_is_reported() {
        let a = vec![(0, 1.0), (1, 1.0)];
        let b = vec![(1, 1.0), (2, -1.0)];
        let data = vec![a.clone(), b.clone(), a.clone(), b, a];
        let dep = first_dependent(&rows(&data), RANK_TOLERANCE).expect("dependent");
        assert_eq!((dep.row, dep.with), (2, vec![0]));
    }

    #[test]
    fn nearly_dependent_row_is_independent_at_the_default_tolerance() {
        let r0 = [1.0, 2.0, 0.0, 1.0];
        let r1 = [0.0, 1.0, 1.0, -1.0];
        let mut r2 = combine(&[(1.0, &r0), (1.0, &r1)]);
        r2[2] += 1e-3;
        let data = vec![dense(&r0), dense(&r1), dense(&r2)];
        assert_eq!(first_dependent(&rows(&data), RANK_TOLERANCE), None);
        // The residual is O(1e-4): a coarse tolerance does flag it, which
        // shows that the tolerance, not luck, decides.
        let dep = first_dependent(&rows(&data), 1e-2).expect("dependent at 1e-2");
        assert_eq!((dep.row, dep.with.clone()), (2, vec![0, 1]));
        assert!(
            dep.residual > 1e-5 && dep.residual < 1e-2,
            "{}",
            dep.residual
        );
    }

    #[test]
    fn very_different_scales_are_compared_after_normalising() {
        let small = [1e-6, 2e-6, 0.0];
        let large = [0.0, 1e6, 3e6];
        // Equal contributions of both directions: 1e6 small + 1e-6 large.
        let both = combine(&[(1e6, &small), (1e-6, &large)]);
        let data = vec![dense(&small), dense(&large), dense(&both)];
        let dep = first_dependent(&rows(&data), RANK_TOLERANCE).expect("dependent");
        assert_eq!(dep.row, 2);
        assert_eq!(dep.with, vec![0, 1]);
        assert!(dep.residual < 1e-12, "{}", dep.residual);

        // A tiny but independent row is not mistaken for a zero one.
        let tiny = [0.0, 0.0, 1e-6];
        let data = vec![dense(&large), dense(&tiny)];
        assert_eq!(first_dependent(&rows(&data), RANK_TOLERANCE), None);
        // ... and a huge multiple of a tiny row is still its duplicate.
        let data = vec![
            dense(&small),
            dense(&[0.0, 0.0, 1.0]),
            dense(&[1e6, 2e6, 0.0]),
        ];
        let dep = first_dependent(&rows(&data), RANK_TOLERANCE).expect("dependent");
        assert_eq!((dep.row, dep.with), (2, vec![0]));
    }

    #[test]
    fn zero_rows_depend_on_nothing() {
        let data = vec![vec![(0, 1.0)], vec![], vec![(1, 1.0)]];
        let expected = Dependence {
            row: 1,
            with: vec![],
            residual: 0.0,
        };
        assert_eq!(
            first_dependent(&rows(&data), RANK_TOLERANCE),
            Some(expected)
        );

        let data = vec![vec![(5, 0.0), (9, 0.0)], vec![(1, 1.0)]];
        let dep = first_dependent(&rows(&data), RANK_TOLERANCE).expect("zero row");
        assert_eq!((dep.row, dep.with.clone(), dep.residual), (0, vec![], 0.0));
        assert_eq!(describe(&dep, &rows(&data)), (0, vec![]));
    }

    #[test]
    #[should_panic(expected = "non-finite")]
    fn non_finite_entries_panic() {
        let data = vec![vec![(0, 1.0)], vec![(1, f64::NAN)]];
        let _ = first_dependent(&rows(&data), RANK_TOLERANCE);
    }

    #[test]
    fn a_joint_redundant_with_itself_names_itself() {
        let data = vec![
            (vec![(0, 1.0)], 0),
            (vec![(1, 1.0), (2, 1.0)], 1),
            (vec![(1, 2.0), (2, 2.0)], 1),
        ];
        let rows = joint_rows(&data);
        let dep = first_dependent(&rows, RANK_TOLERANCE).expect("dependent");
        assert_eq!((dep.row, dep.with.clone()), (2, vec![1]));
        assert_eq!(describe(&dep, &rows), (1, vec![1]));
    }

    /// A planar rigid link between two points with coordinates
    /// `(x, y, theta)` at `offset`: reference at the midpoint, `theta` the
    /// direction from `start` to `end`.
    #[derive(Clone, Copy)]
    struct Link {
        offset: usize,
        centre: [f64; 2],
        theta: f64,
    }

    impl Link {
        fn between(body: usize, start: [f64; 2], end: [f64; 2]) -> Self {
            Self {
                offset: 3 * body,
                centre: [(start[0] + end[0]) / 2.0, (start[1] + end[1]) / 2.0],
                theta: (end[1] - start[1]).atan2(end[0] - start[0]),
            }
        }

        /// Body-fixed coordinates `A^T (p - r)` of the global point `p`.
        fn local(&self, p: [f64; 2]) -> [f64; 2] {
            let (s, c) = self.theta.sin_cos();
            let d = [p[0] - self.centre[0], p[1] - self.centre[1]];
            [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
        }
    }

    /// The two rows of the revolute `r_a + A_a s_a - r_b - A_b s_b = 0` at
    /// the global point `p`, `b = None` for the ground. The columns of a
    /// link are `[I, dA/dtheta s]`, negated for `b`.
    fn revolute(a: Link, b: Option<Link>, p: [f64; 2], joint: usize) -> [OwnedRow; 2] {
        let mut rows = [(Vec::new(), joint), (Vec::new(), joint)];
        for (link, sign) in [(Some(a), 1.0), (b, -1.0)] {
            let Some(link) = link else { continue };
            let s = link.local(p);
            let (sin, cos) = link.theta.sin_cos();
            let ds = [-sin * s[0] - cos * s[1], cos * s[0] - sin * s[1]];
            for (d, (row, _)) in rows.iter_mut().enumerate() {
                row.push((link.offset + d, sign));
                row.push((link.offset + 2, sign * ds[d]));
            }
        }
        rows
    }

    /// Closed four-bar: crank O_A-B, coupler B-C, rocker C-O_D; joints 0..4
    /// are the pins at O_A, B, C, O_D. 9 coordinates, 8 equations, 1 DOF.
    /// Also returns the pin at B (crank, coupler, point) for duplication.
    /// A four-bar linkage O_A - B - C - O_D pinned at its four corners.
    fn four_bar_through(
        [o_a, b, c, o_d]: [[f64; 2]; 4],
    ) -> (Vec<OwnedRow>, (Link, Link, [f64; 2])) {
        let crank = Link::between(0, o_a, b);
        let coupler = Link::between(1, b, c);
        let rocker = Link::between(2, c, o_d);
        let rows = [
            revolute(crank, None, o_a, 0),
            revolute(crank, Some(coupler), b, 1),
            revolute(coupler, Some(rocker), c, 2),
            revolute(rocker, None, o_d, 3),
        ]
        .into_iter()
        .flatten()
        .collect();
        (rows, (crank, coupler, b))
    }

    fn four_bar() -> (Vec<OwnedRow>, (Link, Link, [f64; 2])) {
        four_bar_through([
            [0.0, 0.0],
            [1.0_f64.cos(), 1.0_f64.sin()],
            [3.0, 1.8],
            [4.0, 0.0],
        ])
    }

    #[test]
    fn four_bar_has_full_rank_and_a_duplicated_pin_does_not() {
        let (mut data, (crank, coupler, b)) = four_bar();
        assert_eq!(data.len(), 8);
        assert_eq!(first_dependent(&joint_rows(&data), RANK_TOLERANCE), None);

        // A second pin between crank and coupler at B (joint 4).
        data.extend(revolute(crank, Some(coupler), b, 4));
        let rows = joint_rows(&data);
        let dep = first_dependent(&rows, RANK_TOLERANCE).expect("redundant pin");
        assert_eq!(dep.row, 8);
        assert_eq!(dep.with, vec![2]);
        assert!(dep.residual < 1e-14, "{}", dep.residual);
        assert_eq!(describe(&dep, &rows), (4, vec![1]));
    }

    #[test]
    fn flattened_four_bar_loses_rank() {
        // All four pins on one line (a change point, where the two assembly
        // branches cross): the *state*, not the topology, is singular. The
        // self-stress is an equal axial force in the three links, so the x
        // row of the pin at O_D combines the x rows of the other pins.
        let (data, _) = four_bar_through([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [4.0, 0.0]]);
        let rows = joint_rows(&data);
        let dep = first_dependent(&rows, RANK_TOLERANCE).expect("change point");
        assert_eq!(dep.row, 6);
        assert_eq!(dep.with, vec![0, 2, 4]);
        assert!(dep.residual < 1e-14, "{}", dep.residual);
        assert_eq!(describe(&dep, &rows), (3, vec![0, 1, 2]));
    }

    #[test]
    fn third_crank_of_a_parallelogram_is_redundant() {
        // Cranks k = 0, 1, 2 from (k, 0) to (k, 1.5), coupler (0, 1.5)-(2, 1.5).
        // Joints 0..3: ground pins; 3..6: coupler pins. 12 coordinates and 12
        // equations, yet 1 DOF: the self-stress f = (1, -2, 1) in the cranks
        // (the y rows of all six pins) is the left null vector.
        let h = 1.5;
        let coupler = Link::between(3, [0.0, h], [2.0, h]);
        let mut data = Vec::new();
        for k in 0..3 {
            let crank = Link::between(k, [k as f64, 0.0], [k as f64, h]);
            data.extend(revolute(crank, None, [k as f64, 0.0], k));
        }
        for k in 0..3 {
            let crank = Link::between(k, [k as f64, 0.0], [k as f64, h]);
            data.extend(revolute(crank, Some(coupler), [k as f64, h], 3 + k));
        }
        let rows = joint_rows(&data);
        let dep = first_dependent(&rows, RANK_TOLERANCE).expect("redundant crank");
        assert_eq!(dep.row, 11);
        assert_eq!(dep.with, vec![1, 3, 5, 7, 9]);
        assert!(dep.residual < 1e-14, "{}", dep.residual);
        assert_eq!(describe(&dep, &rows), (5, vec![0, 1, 2, 3, 4]));

        // Without the third crank's top pin the linkage is fine.
        assert_eq!(first_dependent(&rows[..10], RANK_TOLERANCE), None);
    }

    #[test]
    fn long_sparse_chain_is_cheap() {
        // 999 rows a_i (e_{c_i} - e_{c_{i+1}}) over coordinates spread across
        // 200 000, closed by e_{c_0} - e_{c_999} = sum_i row_i / a_i.
        let column = |i: usize| 200 * i;
        let mut data: Vec<Vec<(usize, f64)>> = (0..999)
            .map(|i| {
                let a = 1.0 + 0.5 * (i % 7) as f64;
                vec![(column(i), a), (column(i + 1), -a)]
            })
            .collect();
        data.push(vec![(column(999), -1.0), (column(0), 1.0)]);
        assert!(data.iter().flatten().all(|&(c, _)| c < 200_000));

        let rows = rows(&data);
        assert_eq!(first_dependent(&rows[..999], RANK_TOLERANCE), None);
        let start = Instant::now();
        let dep = first_dependent(&rows, RANK_TOLERANCE).expect("closed chain");
        let elapsed = start.elapsed();
        assert_eq!(dep.row, 999);
        assert_eq!(dep.with, (0..999).collect::<Vec<_>>());
        assert!(dep.residual < 1e-12, "{}", dep.residual);
        // About 0.07 s optimised, 5 s unoptimised: Gram-Schmidt fills a
        // chain in, so this is the O(R^2 C) worst case, with C = 1000. A
        // dense R x 200 000 matrix (1.6 GB) and its O(R^2 n) sweep would
        // take minutes even optimised.
        assert!(elapsed.as_secs_f64() < 60.0, "{elapsed:?}");
    }
}
