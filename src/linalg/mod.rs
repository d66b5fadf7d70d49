//! Global sparse linear algebra: a fixed compressed-column [`Pattern`] whose
//! values are refilled in place, and the [`Lu`] factorisation of a matrix
//! on it: banded ([`band`], on a reverse Cuthill-McKee ordering) when the
//! ordering leaves a narrow band, as for beams and chains of bodies, faer's
//! sparse LU ([`sparse`]) otherwise. Either analyses the pattern once and
//! reuses its storage on every refresh: nothing is allocated after
//! [`Lu::new`].

pub mod band;
pub mod null_space;
pub mod sparse;

use faer::sparse::SymbolicSparseColMat;

use band::{Band, BandLu};
use sparse::SparseLu;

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

    /// `y += A x` for the matrix with values `vals` on this pattern; `x`
    /// may be shorter than `n` (its leading columns), `y` has length `n`.
    pub fn mul_add(&self, vals: &[f64], x: &[f64], y: &mut [f64]) {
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
    /// A forced band LU whose band storage would exceed
    /// [`BAND_FORCED_LIMIT`] times the pattern's entries.
    TooWide {
        /// Entries the band storage would take.
        storage: usize,
        /// Entries of the pattern.
        entries: usize,
    },
}

/// True when every entry is finite. `x * 0` is NaN exactly for a
/// non-finite `x`; summed in four independent lanes the check vectorises
/// (a single running sum is a dependent chain, and `all(is_finite)` stops
/// to branch on every entry).
pub(crate) fn all_finite(x: &[f64]) -> bool {
    let mut lanes = [0.0_f64; 4];
    let chunks = x.chunks_exact(4);
    let tail = chunks.remainder().iter().map(|&v| v * 0.0).sum::<f64>();
    for c in chunks {
        for k in 0..4 {
            lanes[k] += c[k] * 0.0;
        }
    }
    lanes.iter().sum::<f64>() + tail == 0.0
}

/// The larger of `a` and `b`, NaN when either is: a measure that a
/// convergence, consistency or error test compares must not drop a NaN
/// the way `f64::max` does.
pub(crate) fn nan_max(a: f64, b: f64) -> f64 {
    if a > b || a.is_nan() { a } else { b }
}

/// Which factorisation [`Lu`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolver {
    /// Banded when its storage is at most [`BAND_STORAGE_LIMIT`] times the
    /// pattern's entries, sparse otherwise.
    #[default]
    Auto,
    /// Banded LU with threshold partial pivoting on a reverse Cuthill-McKee
    /// ordering (refused beyond [`BAND_FORCED_LIMIT`] times the pattern's
    /// storage).
    Band,
    /// faer's sparse LU with partial pivoting.
    Sparse,
}

/// Largest ratio of band storage to pattern entries for which
/// [`LinearSolver::Auto`] takes the band: its dense columns beat index
/// arrays while most of their entries are structurally nonzero (a beam's
/// band is about 1.9 times its pattern).
pub const BAND_STORAGE_LIMIT: usize = 8;

/// Largest ratio of band storage to pattern entries that
/// [`LinearSolver::Band`] accepts: beyond, a wide band (a hub joined to many
/// bodies) would take quadratic memory, so it is an input error.
pub const BAND_FORCED_LIMIT: usize = 64;

// One per run, never moved in the step loop: the variants' sizes do not matter.
#[allow(clippy::large_enum_variant)]
enum Backend {
    Band(BandLu),
    Sparse(SparseLu),
}

/// LU factorisation (with row interchanges) of matrices on one [`Pattern`]:
/// the analysis once, a numeric factorisation on every [`Lu::factor`].
pub struct Lu {
    backend: Backend,
    factored: bool,
    factorizations: usize,
}

impl Lu {
    /// Analyses `pattern` for the chosen solver.
    pub fn new(pattern: &Pattern, solver: LinearSolver) -> Result<Self, LuFailure> {
        let band = (solver != LinearSolver::Sparse).then(|| Band::of(pattern));
        let entries = pattern.nnz();
        let backend = match band {
            Some(b) if b.storage() <= BAND_STORAGE_LIMIT * entries => {
                Backend::Band(BandLu::new(pattern, b))
            }
            Some(b) if solver == LinearSolver::Band => {
                if b.storage() > BAND_FORCED_LIMIT * entries {
                    return Err(LuFailure::TooWide {
                        storage: b.storage(),
                        entries,
                    });
                }
                Backend::Band(BandLu::new(pattern, b))
            }
            _ => Backend::Sparse(SparseLu::new(pattern)?),
        };
        Ok(Self {
            backend,
            factored: false,
            factorizations: 0,
        })
    }

    /// The factorisation in use: `"band"` or `"sparse"`.
    pub fn kind(&self) -> &'static str {
        match self.backend {
            Backend::Band(_) => "band",
            Backend::Sparse(_) => "sparse",
        }
    }

    /// Numeric factorisation of the matrix with values `vals` (pattern
    /// order); `Singular` for non-finite values or no usable pivot.
    pub fn factor(&mut self, vals: &[f64]) -> Result<(), LuFailure> {
        self.factored = false;
        if !all_finite(vals) {
            return Err(LuFailure::Singular);
        }
        match &mut self.backend {
            Backend::Band(lu) => lu.factor(vals)?,
            Backend::Sparse(lu) => lu.factor(vals)?,
        }
        self.factored = true;
        self.factorizations += 1;
        Ok(())
    }

    /// Solves `A x = b` in place (`rhs` holds `b` on entry, `x` on exit).
    /// Returns `Err(Singular)` when the solution is not finite (a pivot
    /// too small for the right-hand side).
    ///
    /// # Panics
    /// Before a successful [`Lu::factor`].
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), LuFailure> {
        assert!(self.factored, "solve before a successful factor");
        let finite = match &mut self.backend {
            Backend::Band(lu) => lu.solve_in_place(rhs),
            Backend::Sparse(lu) => lu.solve_in_place(rhs),
        };
        if finite {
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

    const SOLVERS: [LinearSolver; 3] =
        [LinearSolver::Auto, LinearSolver::Band, LinearSolver::Sparse];

    #[test]
    fn every_solver_solves_a_small_unsymmetric_system() {
        // [[4, 1, 0], [2, 5, 1], [0, 3, 6]] x = [1, 2, 3]
        let p = Pattern::new(3, [(0, 1), (1, 0), (1, 2), (2, 1)]);
        let mut vals = vec![0.0; p.nnz()];
        for (i, j, k) in p.entries() {
            vals[k] = [[4.0, 1.0, 0.0], [2.0, 5.0, 1.0], [0.0, 3.0, 6.0]][i][j];
        }
        for solver in SOLVERS {
            let mut lu = Lu::new(&p, solver).unwrap();
            lu.factor(&vals).unwrap();
            let mut x = vec![1.0, 2.0, 3.0];
            lu.solve_in_place(&mut x).unwrap();
            let mut ax = vec![0.0; 3];
            p.mul_add(&vals, &x, &mut ax);
            for (a, b) in ax.iter().zip([1.0, 2.0, 3.0]) {
                assert!((a - b).abs() < 1e-14, "{solver:?}");
            }
            assert_eq!(lu.factorizations(), 1);
        }
    }

    #[test]
    fn auto_takes_the_band_of_a_chain_and_sparse_for_a_star() {
        let chain = Pattern::new(100, (1..100).flat_map(|i| [(i - 1, i), (i, i - 1)]));
        assert_eq!(Lu::new(&chain, LinearSolver::Auto).unwrap().kind(), "band");
        // A hub coupled to 40 unknowns: any ordering leaves a band of ~20.
        let star = Pattern::new(41, (1..41).flat_map(|i| [(0, i), (i, 0)]));
        assert_eq!(Lu::new(&star, LinearSolver::Auto).unwrap().kind(), "sparse");
        assert_eq!(Lu::new(&star, LinearSolver::Band).unwrap().kind(), "band");
        // A hub with 2000 unknowns: forcing the band would take 1000 times
        // the pattern's memory.
        let hub = Pattern::new(2001, (1..2001).flat_map(|i| [(0, i), (i, 0)]));
        assert!(matches!(
            Lu::new(&hub, LinearSolver::Band),
            Err(LuFailure::TooWide { .. })
        ));
        assert_eq!(Lu::new(&hub, LinearSolver::Auto).unwrap().kind(), "sparse");
    }

    #[test]
    fn singular_and_non_finite_matrices_are_reported() {
        let p = Pattern::new(2, [(0, 1), (1, 0)]);
        for solver in SOLVERS {
            let mut lu = Lu::new(&p, solver).unwrap();
            let failed = lu.factor(&[1.0; 4]).is_err() || {
                let mut x = vec![1.0, 0.0];
                lu.solve_in_place(&mut x).is_err()
            };
            assert!(failed, "{solver:?}");
            assert_eq!(
                lu.factor(&[1.0, f64::NAN, 0.0, 1.0]),
                Err(LuFailure::Singular)
            );
        }
    }
}
