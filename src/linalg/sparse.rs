//! General sparse LU (faer's, with partial pivoting; faer chooses the
//! simplicial or the supernodal factorisation from the pattern): the solver
//! for systems without a narrow band. Symbolic analysis once per pattern;
//! every numeric factorisation reuses its storage and scratch.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::lu::partial_pivoting::factor::PartialPivLuParams;
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::lu::{self, LuSymbolicParams, NumericLu, SymbolicLu};
use faer::{Conj, MatMut, Par, Spec};

use super::{LuFailure, Pattern};

/// Sparse LU with partial pivoting: symbolic analysis once, numeric
/// factorisation on every [`SparseLu::factor`], no allocation after the first.
pub struct SparseLu {
    pattern: Pattern,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    scratch: MemBuffer,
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
        })
    }

    /// Numeric factorisation of the matrix with values `vals` (pattern order).
    pub fn factor(&mut self, vals: &[f64]) -> Result<(), LuFailure> {
        let a = SparseColMatRef::new(self.pattern.symbolic.as_ref(), vals);
        let stack = MemStack::new(&mut self.scratch);
        self.symbolic
            .factorize_numeric_lu(&mut self.numeric, a, Par::Seq, stack, Default::default())
            .map_err(|e| match e {
                faer::sparse::linalg::LuError::SymbolicSingular { .. } => LuFailure::Singular,
                other => LuFailure::Internal(format!("{other:?}")),
            })?;
        Ok(())
    }

    /// Solves `A x = b` in place on the last factorisation (`rhs` holds
    /// `b` on entry, `x` on exit); returns whether `x` is finite.
    #[must_use]
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> bool {
        let n = rhs.len();
        let lu = lu::LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let stack = MemStack::new(&mut self.scratch);
        let b = MatMut::from_column_major_slice_mut(rhs, n, 1);
        lu.solve_in_place_with_conj(Conj::No, b, Par::Seq, stack);
        super::all_finite(rhs)
    }
}
