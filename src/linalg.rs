//! Global sparse linear algebra: a fixed compressed-column [`Pattern`] whose
//! values are refilled in place, and a [`SparseLu`] (faer) whose symbolic
//! analysis is done once per pattern and whose numeric factorisation reuses
//! its storage and scratch on every refresh.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::factor::PartialPivLuParams;
use faer::sparse::linalg::lu::{self, LuSymbolicParams, NumericLu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Spec};

/// Square compressed-sparse-column structure, fixed for a whole run.
#[derive(Debug, Clone)]
pub struct Pattern {
    symbolic: SymbolicSparseColMat<usize>,
}

impl Pattern {
    /// Builds the pattern of an `n x n` matrix from (row, col) entries;
    /// duplicates are merged and every diagonal entry is included.
    pub fn new(n: usize, entries: impl IntoIterator<Item = (usize, usize)>) -> Self {
        let mut cols: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for (i, j) in entries {
            assert!(i < n && j < n, "pattern entry ({i}, {j}) outside {n} x {n}");
            cols[j].push(i);
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for mut c in cols {
            c.sort_unstable();
            c.dedup();
            row_idx.extend_from_slice(&c);
            col_ptr.push(row_idx.len());
        }
        Self {
            symbolic: SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx),
        }
    }

    /// Matrix dimension.
    pub fn n(&self) -> usize {
        self.symbolic.nrows()
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    /// Storage slot of entry (row, col), if it is in the pattern.
    pub fn slot(&self, row: usize, col: usize) -> Option<usize> {
        let start = self.symbolic.col_ptr()[col];
        let rows = &self.symbolic.row_idx()[start..self.symbolic.col_ptr()[col + 1]];
        rows.binary_search(&row).ok().map(|k| start + k)
    }

    /// Slots of a dense block `rows x cols` in row-major order.
    ///
    /// # Panics
    /// If an entry of the block is not in the pattern (a setup bug).
    pub fn block_slots(&self, rows: &[usize], cols: &[usize]) -> Vec<usize> {
        rows.iter()
            .flat_map(|&r| cols.iter().map(move |&c| (r, c)))
            .map(|(r, c)| {
                self.slot(r, c)
                    .unwrap_or_else(|| panic!("entry ({r}, {c}) missing from the pattern"))
            })
            .collect()
    }

    /// Iterator over `(row, col, slot)` of every stored entry.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        let cp = self.symbolic.col_ptr();
        let ri = self.symbolic.row_idx();
        (0..self.n()).flat_map(move |j| (cp[j]..cp[j + 1]).map(move |k| (ri[k], j, k)))
    }

    /// `y += A x` for the matrix with values `vals` on this pattern.
    #[cfg(test)]
    fn mul_add(&self, vals: &[f64], x: &[f64], y: &mut [f64]) {
        let cp = self.symbolic.col_ptr();
        let ri = self.symbolic.row_idx();
        for (j, &xj) in x.iter().enumerate() {
            if xj != 0.0 {
                for k in cp[j]..cp[j + 1] {
                    y[ri[k]] += vals[k] * xj;
                }
            }
        }
    }
}

/// Why a factorisation failed.
#[derive(Debug, Clone, PartialEq)]
pub enum LuFailure {
    /// No usable pivot was found (structurally or numerically singular).
    Singular,
    /// Allocation failure inside faer.
    Internal(String),
}

/// Sparse LU with partial pivoting: symbolic analysis once, numeric
/// factorisation on every [`SparseLu::factor`], no allocation after the first.
pub struct SparseLu {
    pattern: Pattern,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    scratch: MemBuffer,
    factored: bool,
    factorizations: usize,
}

impl SparseLu {
    /// Symbolic analysis (column ordering, elimination structure) of `pattern`.
    pub fn new(pattern: &Pattern) -> Result<Self, LuFailure> {
        let symbolic =
            lu::factorize_symbolic_lu(pattern.symbolic.as_ref(), LuSymbolicParams::default())
                .map_err(|e| LuFailure::Internal(format!("{e:?}")))?;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_lu_scratch::<f64>(
                Par::Seq,
                Spec::<PartialPivLuParams, f64>::default(),
            ),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        Ok(Self {
            pattern: pattern.clone(),
            symbolic,
            numeric: NumericLu::new(),
            scratch: MemBuffer::new(req),
            factored: false,
            factorizations: 0,
        })
    }

    /// Numeric factorisation of the matrix with values `vals` (pattern order).
    pub fn factor(&mut self, vals: &[f64]) -> Result<(), LuFailure> {
        self.factored = false;
        if vals.iter().any(|v| !v.is_finite()) {
            return Err(LuFailure::Singular);
        }
        let a = SparseColMatRef::new(self.pattern.symbolic.as_ref(), vals);
        let stack = MemStack::new(&mut self.scratch);
        self.symbolic
            .factorize_numeric_lu(&mut self.numeric, a, Par::Seq, stack, Default::default())
            .map_err(|e| match e {
                faer::sparse::linalg::LuError::SymbolicSingular { .. } => LuFailure::Singular,
                other => LuFailure::Internal(format!("{other:?}")),
            })?;
        self.factored = true;
        self.factorizations += 1;
        Ok(())
    }

    /// Solves `A x = b` in place (`rhs` holds `b` on entry, `x` on exit).
    /// Returns `Err(Singular)` when the solution is not finite (a zero pivot).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LuFailure> {
        assert!(self.factored, "solve before a successful factor");
        let n = rhs.len();
        let lu = lu::LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let stack = MemStack::new(&mut self.scratch);
        let b = MatMut::from_column_major_slice_mut(rhs, n, 1);
        lu.solve_in_place_with_conj(Conj::No, b, Par::Seq, stack);
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LuFailure::Singular)
        }
    }

    /// Numeric factorisations done so far.
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_a_small_unsymmetric_system() {
        // [[4, 1, 0], [2, 5, 1], [0, 3, 6]] x = [1, 2, 3]
        let p = Pattern::new(3, [(0, 1), (1, 0), (1, 2), (2, 1)]);
        let mut vals = vec![0.0; p.nnz()];
        for (i, j, k) in p.entries() {
            vals[k] = [[4.0, 1.0, 0.0], [2.0, 5.0, 1.0], [0.0, 3.0, 6.0]][i][j];
        }
        let mut lu = SparseLu::new(&p).unwrap();
        lu.factor(&vals).unwrap();
        let mut x = vec![1.0, 2.0, 3.0];
        lu.solve_in_place(&mut x).unwrap();
        let mut ax = vec![0.0; 3];
        p.mul_add(&vals, &x, &mut ax);
        for (a, b) in ax.iter().zip([1.0, 2.0, 3.0]) {
            assert!((a - b).abs() < 1e-14);
        }
        assert_eq!(lu.factorizations(), 1);
    }

    #[test]
    fn singular_matrix_is_reported() {
        let p = Pattern::new(2, [(0, 1), (1, 0)]);
        let vals = vec![1.0, 1.0, 1.0, 1.0];
        let mut lu = SparseLu::new(&p).unwrap();
        let failed = lu.factor(&vals).is_err() || {
            let mut x = vec![1.0, 0.0];
            lu.solve_in_place(&mut x).is_err()
        };
        assert!(failed);
    }
}
