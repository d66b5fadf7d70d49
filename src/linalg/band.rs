//! Banded LU with threshold partial pivoting on a reverse Cuthill-McKee
//! ordering (or its reversal, see [`Band::of`]): the solver for chain-like
//! systems (beams, chains of bodies and joints), whose matrices have a
//! narrow band once their unknowns are ordered along the chain.
//!
//! With `P A P^T` of lower bandwidth `kl` and upper bandwidth `ku`, the
//! factorisation `P_r D P A P^T D = L U` (`D` a symmetric equilibration,
//! row interchanges `P_r` within the band as in LAPACK's `dgbtrf`) keeps
//! `L` within `kl` sub-diagonals and `U` within `kl + ku` super-diagonals;
//! on a beam, where no row is interchanged, within `ku`.
//! The factors are stored per column, trimmed to their nonzeros and padded
//! to eight, and a solve keeps the eight entries of the right-hand side
//! the next columns update in registers instead of storing and reloading
//! them. Measured against faer's sparse LU on the 488-unknown band of 7 of
//! the cantilever with n = 120 (`cargo bench --bench linear_solver`):
//! solve 3.2 us against 6.5 us, numeric factorisation 42 us against
//! 125 us. (An experiment, not kept, with the solve compiled for fused
//! multiply-adds, which halve the latency of each column's update of the
//! next, was no faster.)

use super::{LuFailure, Pattern};

/// A symmetric ordering of a pattern's unknowns and the band it leaves.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Band {
    /// `order[new] = old`.
    order: Vec<usize>,
    /// Lower bandwidth of the reordered matrix.
    pub kl: usize,
    /// Upper bandwidth of the reordered matrix.
    pub ku: usize,
}

impl Band {
    /// The reverse Cuthill-McKee ordering of `pattern`'s (symmetrised)
    /// graph, each connected component started from a pseudo-peripheral
    /// unknown (George and Liu), and its bandwidths. Unknowns with the same
    /// neighbours and each other (a beam node's four coordinates) are
    /// ordered as one: the chain of nodes then keeps the band of its
    /// natural order (7 for a beam) instead of RCM's wider level sets.
    /// Of RCM and its reversal, the narrower storage, then the ordering
    /// with fewer runs of consecutive unknowns (see below).
    pub fn of(pattern: &Pattern) -> Self {
        let n = pattern.n();
        let mut closed: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
        for (i, j, _) in pattern.entries() {
            closed[i].push(j);
            closed[j].push(i);
        }
        for a in &mut closed {
            a.sort_unstable();
            a.dedup();
        }
        // Groups of indistinguishable unknowns, numbered by first member.
        let mut group_of = vec![0; n];
        let mut members: Vec<Vec<usize>> = Vec::new();
        let mut seen = std::collections::HashMap::new();
        for (i, nb) in closed.iter().enumerate() {
            let g = *seen.entry(nb.as_slice()).or_insert_with(|| {
                members.push(Vec::new());
                members.len() - 1
            });
            group_of[i] = g;
            members[g].push(i);
        }
        let adj: Vec<Vec<usize>> = members
            .iter()
            .enumerate()
            .map(|(g, m)| {
                let mut a: Vec<usize> = closed[m[0]].iter().map(|&j| group_of[j]).collect();
                a.sort_unstable();
                a.dedup();
                a.retain(|&h| h != g);
                a
            })
            .collect();
        // A reversed ordering has the band of the original with kl and ku
        // swapped; of the two, the narrower storage, then the one that keeps
        // more unknowns after their predecessor in the pattern (a beam's
        // nodes ascending rather than descending): the solve's permutation
        // then copies a few long runs instead of gathering entry by entry.
        let rcm = reverse_cuthill_mckee(&adj);
        let cm: Vec<usize> = rcm.iter().rev().copied().collect();
        [rcm, cm]
            .into_iter()
            .map(|groups| {
                let order = groups.iter().flat_map(|&g| members[g].iter().copied());
                Self::with_order(pattern, order.collect())
            })
            .min_by_key(|b| (b.storage(), b.runs().len()))
            .expect("two orientations")
    }

    /// `order` and the bandwidths it leaves `pattern`.
    fn with_order(pattern: &Pattern, order: Vec<usize>) -> Self {
        let mut position = vec![0; order.len()];
        for (new, &old) in order.iter().enumerate() {
            position[old] = new;
        }
        let (mut kl, mut ku) = (0, 0);
        for (i, j, _) in pattern.entries() {
            let (pi, pj) = (position[i], position[j]);
            kl = kl.max(pi.saturating_sub(pj));
            ku = ku.max(pj.saturating_sub(pi));
        }
        Self { order, kl, ku }
    }

    /// The ordering as maximal runs `(new, old, len)`: `order[new + k] =
    /// old + k` for `k < len`.
    fn runs(&self) -> Vec<(usize, usize, usize)> {
        let mut runs: Vec<(usize, usize, usize)> = Vec::new();
        for (new, &old) in self.order.iter().enumerate() {
            match runs.last_mut() {
                Some((_, start, len)) if *start + *len == old => *len += 1,
                _ => runs.push((new, old, 1)),
            }
        }
        runs
    }

    /// Entries of the band storage the factorisation needs, `n (2 kl + ku + 1)`.
    pub fn storage(&self) -> usize {
        self.order.len() * (2 * self.kl + self.ku + 1)
    }
}

/// The reverse Cuthill-McKee order of the graph `adj`, each connected
/// component from a pseudo-peripheral vertex.
fn reverse_cuthill_mckee(adj: &[Vec<usize>]) -> Vec<usize> {
    let n = adj.len();
    let mut order = Vec::with_capacity(n);
    let mut placed = vec![false; n];
    // Breadth-first searches mark what they reach with their own number,
    // so no search clears (or copies) a mark per vertex.
    let mut visit = Visit {
        mark: vec![0; n],
        search: 0,
    };
    for seed in 0..n {
        if !placed[seed] {
            let start = visit.pseudo_peripheral(adj, seed);
            cuthill_mckee(adj, &mut placed, start, &mut order);
        }
    }
    order.reverse();
    order
}

/// Marks of breadth-first searches: vertex `v` was reached by the current
/// search when `mark[v] == search`.
struct Visit {
    mark: Vec<usize>,
    search: usize,
}

impl Visit {
    /// The vertices reachable from `root`, level by level.
    fn levels(&mut self, adj: &[Vec<usize>], root: usize) -> Vec<Vec<usize>> {
        self.search += 1;
        self.mark[root] = self.search;
        let mut levels = vec![vec![root]];
        loop {
            let mut next = Vec::new();
            for &u in levels.last().expect("a level") {
                for &w in &adj[u] {
                    if self.mark[w] != self.search {
                        self.mark[w] = self.search;
                        next.push(w);
                    }
                }
            }
            if next.is_empty() {
                return levels;
            }
            levels.push(next);
        }
    }

    /// A pseudo-peripheral vertex of `seed`'s component (George and Liu):
    /// repeatedly the least-connected vertex of the last level, while the
    /// depth grows.
    fn pseudo_peripheral(&mut self, adj: &[Vec<usize>], seed: usize) -> usize {
        let mut root = seed;
        let mut rooted = self.levels(adj, root);
        loop {
            let candidate = *rooted
                .last()
                .expect("a level")
                .iter()
                .min_by_key(|&&u| adj[u].len())
                .expect("a non-empty level");
            let from_candidate = self.levels(adj, candidate);
            if from_candidate.len() <= rooted.len() {
                return root;
            }
            (root, rooted) = (candidate, from_candidate);
        }
    }
}

/// Appends `start`'s component in Cuthill-McKee order (breadth first,
/// unplaced neighbours of each vertex by increasing degree).
fn cuthill_mckee(adj: &[Vec<usize>], placed: &mut [bool], start: usize, order: &mut Vec<usize>) {
    let mut head = order.len();
    placed[start] = true;
    order.push(start);
    while head < order.len() {
        let u = order[head];
        head += 1;
        let mut next: Vec<usize> = adj[u].iter().copied().filter(|&w| !placed[w]).collect();
        next.sort_by_key(|&w| (adj[w].len(), w));
        for w in next {
            placed[w] = true;
            order.push(w);
        }
    }
}

/// Banded LU factorisation with threshold partial pivoting of a matrix given on a
/// [`Pattern`], in the [`Band`] ordering; storage and buffers allocated once.
pub struct BandLu {
    band: Band,
    /// Band storage position of every pattern slot.
    position: Vec<usize>,
    /// Column-major band: entry `(i, j)` of the reordered matrix at
    /// `j * ld + kl + ku + i - j`; after factoring, `U` in offsets
    /// `0 ..= kl + ku` and `L`'s multipliers below.
    ab: Vec<f64>,
    ld: usize,
    /// Row interchanged with row `j` at step `j`.
    pivot: Vec<usize>,
    /// `1 / U_jj`.
    inverse_diagonal: Vec<f64>,
    /// The symmetric equilibration `D` (band order): `D A D` is factored.
    scale: Vec<f64>,
    /// The factors packed for the solves, column by column, each column
    /// trimmed to its nonzeros and padded with zeros to a multiple of
    /// [`LANES`]: `L`'s multipliers below the diagonal in `lower`, `U`'s
    /// entries above it in `upper` (apart, so each pass streams only its
    /// own factor).
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Per column, `(start, padded length)` in `lower` and in `upper`.
    columns: Vec<[(usize, usize); 2]>,
    /// The forward and the backward pass as runs of columns (in their
    /// order of processing).
    forward: Vec<Segment>,
    backward: Vec<Segment>,
    /// The band ordering as runs `(new, old, len)` of consecutive unknowns:
    /// the solve's permutation, slice by slice.
    runs: Vec<(usize, usize, usize)>,
    /// The right-hand side in the band ordering, behind `front` entries and
    /// followed by as many as the padded columns and windows touch.
    work: Vec<f64>,
    front: usize,
}

/// Smallest ratio of a diagonal pivot to its column's largest entry (of
/// the equilibrated matrix) that is kept without a row interchange. The
/// customary 0.1 of threshold pivoting (UMFPACK's default): element growth
/// stays bounded by 11 per elimination step (so by 11^(2 kl) in all, a
/// worst case far from beams, whose definite blocks grow not at all);
/// Newton's iterations on the exact residual and its refresh test absorb
/// the rest.
const PIVOT_THRESHOLD: f64 = 0.1;

/// Padding of the packed columns, and the width of the solves' register
/// window: a beam's band (7) fits one.
const LANES: usize = 8;

/// A stretch of one triangular pass.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Segment {
    /// Columns `first..end`, none interchanged (forward), each with exactly
    /// [`LANES`] packed entries, column `j`'s from `start + (j - first)
    /// LANES` on: the register-window kernel, without per-column
    /// bookkeeping.
    Window {
        first: usize,
        end: usize,
        start: usize,
    },
    /// One column by the general kernel.
    Column(usize),
}

/// `x -= c m`, both of a length that is a multiple of [`LANES`].
fn subtract_multiple(x: &mut [f64], m: &[f64], c: f64) {
    for (x, m) in x.chunks_exact_mut(LANES).zip(m.chunks_exact(LANES)) {
        for k in 0..LANES {
            x[k] -= m[k] * c;
        }
    }
}

impl BandLu {
    /// Band storage for `pattern` in the ordering `band`.
    pub fn new(pattern: &Pattern, band: Band) -> Self {
        let n = pattern.n();
        let (kl, ku) = (band.kl, band.ku);
        let ld = 2 * kl + ku + 1;
        let mut new_of = vec![0; n];
        for (new, &old) in band.order.iter().enumerate() {
            new_of[old] = new;
        }
        let mut position = vec![0; pattern.nnz()];
        for (i, j, k) in pattern.entries() {
            let (i, j) = (new_of[i], new_of[j]);
            position[k] = j * ld + kl + ku + i - j;
        }
        let padded = |w: usize| w.div_ceil(LANES) * LANES;
        // The window of a solve reaches one entry beyond a padded column.
        let front = padded(kl + ku) + LANES + 1;
        Self {
            ab: vec![0.0; n * ld],
            position,
            ld,
            pivot: vec![0; n],
            inverse_diagonal: vec![0.0; n],
            scale: vec![1.0; n],
            lower: Vec::with_capacity(n * padded(kl)),
            upper: Vec::with_capacity(n * padded(kl + ku)),
            columns: vec![[(0, 0); 2]; n],
            forward: Vec::with_capacity(n),
            backward: Vec::with_capacity(n),
            work: vec![0.0; front + n + padded(kl) + LANES + 1],
            front,
            runs: band.runs(),
            band,
        }
    }

    /// Factorises the matrix with values `vals` (pattern order); `Singular`
    /// at a zero pivot.
    ///
    /// The matrix is first equilibrated, `D A D` with `D_ii = |A_ii|^-1/2`
    /// (for a zero diagonal, a multiplier's row, the inverse of its largest
    /// scaled entry), so that an elastic block has a unit diagonal and
    /// off-diagonal entries below one whatever the units of its
    /// coordinates. Rows are then interchanged only when the diagonal pivot
    /// is below 0.1 of its column's largest entry (threshold partial
    /// pivoting): a beam's positive definite blocks keep their band,
    /// multipliers' zero diagonals are pivoted away. (Choosing the pivots
    /// on row-scaled entries of the unscaled `A` instead, which saves the
    /// scaling pass, was tried and dropped: `A`'s own factors overflow
    /// where `D A D`'s do not, as for a diagonal of 1e-310.)
    pub fn factor(&mut self, vals: &[f64]) -> Result<(), LuFailure> {
        let n = self.pivot.len();
        let (kl, ku, ld) = (self.band.kl, self.band.ku, self.ld);
        let kv = kl + ku;
        self.ab.fill(0.0);
        for (&p, &v) in self.position.iter().zip(vals) {
            self.ab[p] += v;
        }
        // Each row's largest entry, column by column: consecutive rows of
        // a column are independent maxima (a row's own entries, a stride
        // apart, would make one dependent chain per row).
        let row_max = &mut self.scale;
        row_max.fill(0.0);
        for j in 0..n {
            let first = j.saturating_sub(ku);
            let column = &self.ab[j * ld + kv + first - j..j * ld + kv + 1 + kl.min(n - 1 - j)];
            for (m, x) in row_max[first..].iter_mut().zip(column) {
                // An unconditional store of a select (a conditional
                // store kept the loop branchy): the same NaN behaviour,
                // 4 % off the factorisation at n = 30.
                *m = if x.abs() > *m { x.abs() } else { *m };
            }
        }
        let ab = &mut self.ab;
        let at = |i: usize, j: usize| j * ld + kv + i - j;
        // The scales, in place of the row maxima.
        let d = row_max;
        for (i, d) in d.iter_mut().enumerate() {
            // A diagonal far below its row (1e-8 of its largest entry) is
            // scaled as if it were that: `1 / sqrt` of a subnormal would
            // overflow the scaled entries.
            let (a, largest) = (ab[at(i, i)].abs(), *d);
            *d = if a > 0.0 {
                1.0 / a.max(1e-8 * largest).sqrt()
            } else {
                0.0
            };
        }
        // Zero diagonals (multipliers' rows) last, from their rows' scaled
        // entries: the inverse of the largest, so that they are of one.
        // (A multiplier column meets other multipliers' rows with scale 0:
        // constraints do not couple multipliers directly.)
        let row = |i: usize| i.saturating_sub(kl)..(i + ku + 1).min(n);
        for i in 0..n {
            if d[i] == 0.0 {
                let largest = row(i)
                    .map(|c| ab[at(i, c)].abs() * d[c])
                    .fold(0.0, f64::max);
                d[i] = if largest > 0.0 && largest.is_finite() {
                    1.0 / largest
                } else {
                    1.0
                };
            }
        }
        for (j, &dj) in d.iter().enumerate() {
            let first = j.saturating_sub(ku);
            let column = &mut ab[at(first, j)..=at((j + kl).min(n - 1), j)];
            for (x, di) in column.iter_mut().zip(&d[first..]) {
                // Entry first: the two factors' product may overflow.
                *x = *x * di * dj;
            }
        }
        self.lower.clear();
        self.upper.clear();
        // Last column reached by the interchanges so far.
        let mut reach = 0;
        for j in 0..n {
            let rows = kl.min(n - 1 - j);
            let diag = j * ld + kv;
            // The column's largest entry, in two independent lanes (a
            // single running maximum is a chain of dependent comparisons);
            // NaN on the diagonal stays NaN.
            let kept = ab[diag].abs();
            let mut lanes = [kept, 0.0];
            for (i, x) in ab[diag + 1..=diag + rows].iter().enumerate() {
                let lane = &mut lanes[i & 1];
                if x.abs() > *lane {
                    *lane = x.abs();
                }
            }
            let best = if lanes[1] > lanes[0] {
                lanes[1]
            } else {
                lanes[0]
            };
            if best == 0.0 || !best.is_finite() {
                return Err(LuFailure::Singular);
            }
            // The first largest entry when the diagonal is below threshold
            // (then one below it is the largest).
            let p = if kept >= PIVOT_THRESHOLD * best {
                0
            } else {
                (1..=rows)
                    .find(|&i| ab[diag + i].abs() == best)
                    .expect("the largest entry is below the diagonal")
            };
            self.pivot[j] = j + p;
            reach = reach.max((j + self.band.ku + p).min(n - 1));
            if p != 0 {
                // Rows j and j + p, columns j ..= reach.
                for c in j..=reach {
                    ab.swap(c * ld + kv + j - c, c * ld + kv + j + p - c);
                }
            }
            let inv = 1.0 / ab[diag];
            self.inverse_diagonal[j] = inv;
            ab[diag + 1..diag + 1 + rows]
                .iter_mut()
                .for_each(|m| *m *= inv);
            // Rank-one update of rows j+1 ..= j+rows, columns j+1 ..= reach.
            for c in j + 1..=reach {
                let top = c * ld + kv + j - c;
                let u = ab[top];
                if u != 0.0 {
                    let (left, right) = ab.split_at_mut(top + 1);
                    let l = &left[diag + 1..diag + 1 + rows];
                    for (x, m) in right[..rows].iter_mut().zip(l) {
                        *x -= m * u;
                    }
                }
            }
            // Column j is final (later interchanges start at column j + 1):
            // pack it while it is in cache.
            let band = &ab[j * ld..j * ld + kv + 1 + rows];
            let (u, l) = (&band[kv - kv.min(j)..kv], &band[kv + 1..]);
            let above = u.len() - u.iter().position(|&x| x != 0.0).unwrap_or(u.len());
            let below = l.iter().rposition(|&x| x != 0.0).map_or(0, |r| r + 1);
            let (up, lp) = (above.div_ceil(LANES) * LANES, below.div_ceil(LANES) * LANES);
            self.columns[j] = [(self.lower.len(), lp), (self.upper.len(), up)];
            self.lower.extend_from_slice(&l[..below]);
            self.lower.extend(std::iter::repeat_n(0.0, lp - below));
            self.upper.extend(std::iter::repeat_n(0.0, up - above));
            self.upper.extend_from_slice(&u[u.len() - above..]);
        }
        // Runs of window columns, in increasing column order (the
        // backward pass takes its list from the end).
        for (side, out) in [(0, &mut self.forward), (1, &mut self.backward)] {
            out.clear();
            for (j, column) in self.columns.iter().enumerate() {
                let (start, length) = column[side];
                let fast = length == LANES && (side == 1 || self.pivot[j] == j);
                match out.last_mut() {
                    Some(Segment::Window { end, .. }) if fast && *end == j => *end = j + 1,
                    _ if fast => out.push(Segment::Window {
                        first: j,
                        end: j + 1,
                        start,
                    }),
                    _ => out.push(Segment::Column(j)),
                }
            }
        }
        Ok(())
    }

    /// Solves `A x = b` in place on the last factorisation (`rhs` holds `b`
    /// in the pattern's ordering on entry, `x` on exit); returns whether
    /// `x` is finite (checked while it is written back).
    #[must_use]
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> bool {
        let o = self.front;
        let b = &mut self.work;
        for &(new, old, len) in &self.runs {
            let (x, d) = (&mut b[o + new..o + new + len], &self.scale[new..new + len]);
            for ((x, r), d) in x.iter_mut().zip(&rhs[old..old + len]).zip(d) {
                *x = r * d;
            }
        }
        // L: interchanges and eliminations, column by column; runs of
        // columns without interchange and with one window of multipliers
        // keep the window of b in registers (the solve is bound by the
        // latency of each column's update of the next).
        for segment in &self.forward {
            match *segment {
                Segment::Window { first, end, start } => {
                    let mut cur = b[o + first];
                    let mut w: [f64; LANES] = b[o + first + 1..o + first + 1 + LANES]
                        .try_into()
                        .expect("window");
                    for (j, l) in (first..end).zip(self.lower[start..].chunks_exact(LANES)) {
                        b[o + j] = cur;
                        let next = b[o + j + 1 + LANES];
                        let x = cur;
                        cur = w[0] - l[0] * x;
                        w = std::array::from_fn(|k| {
                            if k + 1 < LANES {
                                w[k + 1] - l[k + 1] * x
                            } else {
                                next
                            }
                        });
                    }
                    b[o + end] = cur;
                    b[o + end + 1..o + end + 1 + LANES].copy_from_slice(&w);
                }
                Segment::Column(j) => {
                    b.swap(o + j, o + self.pivot[j]);
                    let bj = b[o + j];
                    let (start, below) = self.columns[j][0];
                    let l = &self.lower[start..start + below];
                    subtract_multiple(&mut b[o + j + 1..o + j + 1 + below], l, bj);
                }
            }
        }
        // U: back substitution, column by column, likewise from the last.
        for segment in self.backward.iter().rev() {
            match *segment {
                Segment::Window { first, end, start } => {
                    let mut cur = b[o + end - 1];
                    let mut w: [f64; LANES] = b[o + end - 1 - LANES..o + end - 1]
                        .try_into()
                        .expect("window");
                    let columns =
                        self.upper[start..start + (end - first) * LANES].chunks_exact(LANES);
                    for (j, u) in (first..end).zip(columns).rev() {
                        let x = cur * self.inverse_diagonal[j];
                        b[o + j] = x;
                        let next = b[o + j - 1 - LANES];
                        cur = w[LANES - 1] - u[LANES - 1] * x;
                        w = std::array::from_fn(|k| {
                            if k == 0 {
                                next
                            } else {
                                w[k - 1] - u[k - 1] * x
                            }
                        });
                    }
                    b[o + first - 1] = cur;
                    b[o + first - 1 - LANES..o + first - 1].copy_from_slice(&w);
                }
                Segment::Column(j) => {
                    let xj = b[o + j] * self.inverse_diagonal[j];
                    b[o + j] = xj;
                    let (start, above) = self.columns[j][1];
                    let u = &self.upper[start..start + above];
                    subtract_multiple(&mut b[o + j - above..o + j], u, xj);
                }
            }
        }
        // A logical and, not a floating-point sum: no chain of dependent
        // additions.
        let mut finite = true;
        for &(new, old, len) in &self.runs {
            let (x, d) = (&b[o + new..o + new + len], &self.scale[new..new + len]);
            for ((r, x), d) in rhs[old..old + len].iter_mut().zip(x).zip(d) {
                *r = x * d;
                finite &= r.is_finite();
            }
        }
        finite
    }
}

#[cfg(test)]
#[path = "band_tests.rs"]
mod randomised;

#[cfg(test)]
mod tests {
    use super::*;

    /// `A x` of pattern values.
    fn apply(p: &Pattern, vals: &[f64], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; p.n()];
        p.mul_add(vals, x, &mut y);
        y
    }

    /// A pseudo-random value in [-1, 1) (deterministic).
    fn noise(k: usize) -> f64 {
        let x = (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// A chain of `nodes` blocks of 2 unknowns, neighbours coupled, given
    /// in a scrambled numbering; a zero diagonal (a multiplier) every
    /// third block, coupled to one unknown of its neighbour.
    fn scrambled_chain(nodes: usize) -> (Pattern, Vec<f64>) {
        let n = 2 * nodes;
        let name = |k: usize| (k * 7) % n; // 7 is prime to every even n used
        let mut entries = Vec::new();
        for b in 0..nodes {
            for r in 0..2 {
                for c in 0..4 {
                    let (i, j) = (2 * b + r, 2 * b + c);
                    if j < n {
                        entries.push((name(i), name(j)));
                        entries.push((name(j), name(i)));
                    }
                }
            }
        }
        let p = Pattern::new(n, entries);
        let mut vals = vec![0.0; p.nnz()];
        for (i, j, k) in p.entries() {
            vals[k] = if i == j { 4.0 } else { noise(k) };
        }
        for (i, j, k) in p.entries() {
            if i == j && (i / 2) % 3 == 1 {
                vals[k] = 0.0;
            }
        }
        (p, vals)
    }

    #[test]
    fn ordering_recovers_the_band_of_a_scrambled_chain() {
        let (p, _) = scrambled_chain(50);
        let band = Band::of(&p);
        // Natural order has bandwidth 3; the scrambled one about n.
        assert!(band.kl <= 4 && band.ku <= 4, "{band:?}");
        let mut seen = band.order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..100).collect::<Vec<_>>());
    }

    /// A beam's pattern as the model numbers it: `nodes` blocks of four
    /// coordinates, neighbours coupled, and four multipliers at the end
    /// that clamp the first block.
    fn clamped_beam(nodes: usize) -> Pattern {
        let nq = 4 * nodes;
        let mut entries = Vec::new();
        for e in 0..nodes - 1 {
            for i in 4 * e..4 * e + 8 {
                for j in 4 * e..4 * e + 8 {
                    entries.push((i, j));
                }
            }
        }
        for r in 0..4 {
            entries.push((nq + r, r));
            entries.push((r, nq + r));
        }
        Pattern::new(nq + 4, entries)
    }

    #[test]
    fn a_beam_keeps_its_nodes_in_ascending_runs() {
        let p = clamped_beam(50);
        let band = Band::of(&p);
        assert_eq!((band.kl, band.ku), (7, 7), "{band:?}");
        // RCM numbers the nodes from the free end; its reversal keeps the
        // model's order: the clamped node's coordinates and multipliers one
        // by one, then all the other nodes in one run.
        let runs = band.runs();
        assert!(runs.iter().any(|r| r.2 == 4 * 49), "{runs:?}");
        let mut seen = band.order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..p.n()).collect::<Vec<_>>());
        // The runs cover the ordering exactly.
        let mut covered = vec![usize::MAX; p.n()];
        for &(new, old, len) in &runs {
            for k in 0..len {
                covered[new + k] = old + k;
            }
        }
        assert_eq!(covered, band.order);
    }

    #[test]
    fn solves_with_interchanges_to_round_off() {
        let (p, vals) = scrambled_chain(50);
        let mut lu = BandLu::new(&p, Band::of(&p));
        lu.factor(&vals).unwrap();
        assert!(lu.pivot.iter().enumerate().any(|(j, &q)| q != j));
        let x: Vec<f64> = (0..p.n()).map(|k| noise(1000 + k)).collect();
        let mut b = apply(&p, &vals, &x);
        assert!(lu.solve_in_place(&mut b));
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-12, "{u} vs {v}");
        }
        // A second factorisation on the same storage.
        let scaled: Vec<f64> = vals.iter().map(|v| 3.0 * v).collect();
        lu.factor(&scaled).unwrap();
        let mut b = apply(&p, &scaled, &x);
        assert!(lu.solve_in_place(&mut b));
        for (u, v) in b.iter().zip(&x) {
            assert!((u - v).abs() < 1e-12, "{u} vs {v}");
        }
    }

    #[test]
    fn a_badly_scaled_definite_chain_needs_no_interchange() {
        // A beam-like chain: unknowns alternate between a "position" of
        // stiffness ~1e9 and a "slope" of ~1e-1 coupled to its neighbour
        // positions by ~1e3 (larger than its own diagonal, as a fine
        // beam's slope-position coupling 6EI/l^2 exceeds 4EI/l), positive
        // definite: partial pivoting would interchange rows, equilibrated
        // threshold pivoting does not, and the solve stays accurate.
        let n = 200;
        let mut entries = Vec::new();
        for i in 1..n {
            entries.push((i - 1, i));
            entries.push((i, i - 1));
        }
        let p = Pattern::new(n, entries);
        let stiffness = |i: usize| if i % 2 == 0 { 1e9_f64 } else { 1e-1 };
        let mut vals = vec![0.0; p.nnz()];
        for (i, j, k) in p.entries() {
            vals[k] = if i == j {
                stiffness(i)
            } else {
                // |a_ij| = 0.4 sqrt(a_ii a_jj): diagonally dominant once scaled.
                0.4 * (stiffness(i) * stiffness(j)).sqrt() * (1.0 + 0.5 * noise(k))
            };
        }
        for (i, j, k) in p.entries() {
            if i < j {
                let kt = p.slot(j, i).unwrap();
                vals[kt] = vals[k];
            }
        }
        let mut lu = BandLu::new(&p, Band::of(&p));
        lu.factor(&vals).unwrap();
        assert!(lu.pivot.iter().enumerate().all(|(j, &q)| q == j));
        let x: Vec<f64> = (0..n)
            .map(|k| noise(500 + k) / stiffness(k).sqrt())
            .collect();
        let mut b = apply(&p, &vals, &x);
        assert!(lu.solve_in_place(&mut b));
        for (k, (u, v)) in b.iter().zip(&x).enumerate() {
            // Relative to the unknown's own scale 1/sqrt(stiffness).
            assert!(
                (u - v).abs() * stiffness(k).sqrt() < 1e-12,
                "{k}: {u} vs {v}"
            );
        }
    }

    #[test]
    fn a_beam_like_band_with_interchanges_mid_chain() {
        // Band 7 as a beam's, 300 unknowns, and multiplier-like unknowns
        // at 0, 150 and 299 (zero diagonal, coupled to one neighbour only):
        // window runs broken by interchanged columns and by U columns
        // widened around them, in both passes.
        let n: usize = 300;
        let multiplier = |i: usize| [0, 150, 299].contains(&i);
        let mut entries = Vec::new();
        for i in 0..n {
            for j in i.saturating_sub(7)..(i + 8).min(n) {
                if !multiplier(i) && !multiplier(j) {
                    entries.push((i, j));
                }
            }
        }
        for (m, neighbour) in [(0, 1), (150, 151), (299, 298)] {
            entries.push((m, neighbour));
            entries.push((neighbour, m));
        }
        let p = Pattern::new(n, entries);
        let mut vals = vec![0.0; p.nnz()];
        for (i, j, k) in p.entries() {
            vals[k] = match (i == j, multiplier(i)) {
                (true, true) => 0.0,
                (true, false) => 20.0,
                _ => noise(k),
            };
        }
        // In the natural order (RCM would place the middle multiplier after
        // its neighbour, where it needs no interchange).
        let mut lu = BandLu::new(&p, Band::with_order(&p, (0..n).collect()));
        lu.factor(&vals).unwrap();
        let windows = |s: &[Segment]| {
            s.iter()
                .filter(|g| matches!(g, Segment::Window { .. }))
                .count()
        };
        let columns = |s: &[Segment]| s.iter().filter(|g| matches!(g, Segment::Column(_))).count();
        assert!(
            windows(&lu.forward) >= 2 && columns(&lu.forward) >= 2,
            "{:?}",
            lu.forward
        );
        assert!(windows(&lu.backward) >= 2 && columns(&lu.backward) >= 2);
        let x: Vec<f64> = (0..n).map(|k| noise(3000 + k)).collect();
        let mut b = apply(&p, &vals, &x);
        assert!(lu.solve_in_place(&mut b));
        for (k, (u, v)) in b.iter().zip(&x).enumerate() {
            assert!((u - v).abs() < 1e-12, "{k}: {u} vs {v}");
        }
    }

    #[test]
    fn disconnected_unknowns_and_singularity() {
        // Two independent 1x1 blocks and a 2x2 one.
        let p = Pattern::new(4, [(1, 2), (2, 1)]);
        let mut vals = vec![0.0; p.nnz()];
        for (i, j, k) in p.entries() {
            vals[k] = if i == j { (i + 1) as f64 } else { 1.0 };
        }
        let mut lu = BandLu::new(&p, Band::of(&p));
        lu.factor(&vals).unwrap();
        let mut b = apply(&p, &vals, &[1.0, 2.0, 3.0, 4.0]);
        assert!(lu.solve_in_place(&mut b));
        for (u, v) in b.iter().zip([1.0, 2.0, 3.0, 4.0]) {
            assert!((u - v).abs() < 1e-14);
        }
        vals.fill(0.0);
        assert_eq!(lu.factor(&vals), Err(LuFailure::Singular));
    }
}
