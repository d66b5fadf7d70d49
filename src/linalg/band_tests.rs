//! Randomised and boundary tests of the band LU against a dense LU with
//! partial pivoting (written in review): random bands in random numberings
//! with zero and tiny diagonals, a single interchange inside long window
//! runs, U columns widened to 16, right-hand sides that are not finite, and
//! the pivots against threshold pivoting on the explicitly equilibrated matrix.

use super::*;

/// xorshift64: deterministic draws.
struct Rng(pub u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn unif(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Dense LU with partial pivoting, solve.
fn dense_solve(n: usize, a: &[f64], b: &[f64]) -> Option<Vec<f64>> {
    let mut m = a.to_vec(); // row-major
    let mut x = b.to_vec();
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| m[i * n + k].abs().total_cmp(&m[j * n + k].abs()))?;
        if m[p * n + k] == 0.0 {
            return None;
        }
        for c in 0..n {
            m.swap(k * n + c, p * n + c);
        }
        x.swap(k, p);
        for i in k + 1..n {
            let f = m[i * n + k] / m[k * n + k];
            for c in k..n {
                m[i * n + c] -= f * m[k * n + c];
            }
            x[i] -= f * x[k];
        }
    }
    for k in (0..n).rev() {
        let mut s = x[k];
        for c in k + 1..n {
            s -= m[k * n + c] * x[c];
        }
        x[k] = s / m[k * n + k];
    }
    Some(x)
}

/// A random matrix on a random band pattern in a random numbering.
/// Returns pattern, values, dense row-major.
fn random_case(
    rng: &mut Rng,
    n: usize,
    kl: usize,
    ku: usize,
    density: f64,
    small_diag: f64,
    scramble: bool,
) -> (Pattern, Vec<f64>, Vec<f64>) {
    let mut perm: Vec<usize> = (0..n).collect();
    if scramble {
        for i in (1..n).rev() {
            let j = rng.below(i + 1);
            perm.swap(i, j);
        }
    }
    let mut dense = vec![0.0; n * n];
    let mut entries = Vec::new();
    for i in 0..n {
        for j in i.saturating_sub(kl)..(i + ku + 1).min(n) {
            let v = if i == j {
                if rng.unif().abs() < small_diag {
                    if rng.unif() > 0.0 {
                        0.0
                    } else {
                        1e-3 * rng.unif()
                    }
                } else {
                    3.0 + rng.unif()
                }
            } else if (rng.unif().abs()) < density {
                rng.unif() * 2.0
            } else {
                0.0
            };
            if v != 0.0 || i == j {
                let (pi, pj) = (perm[i], perm[j]);
                dense[pi * n + pj] = v;
                entries.push((pi, pj));
            }
        }
    }
    let p = Pattern::new(n, entries);
    let mut vals = vec![0.0; p.nnz()];
    for (i, j, k) in p.entries() {
        vals[k] = dense[i * n + j];
    }
    (p, vals, dense)
}

fn check(p: &Pattern, vals: &[f64], dense: &[f64], rng: &mut Rng, what: &str) -> Option<f64> {
    let n = p.n();
    let b: Vec<f64> = (0..n).map(|_| rng.unif()).collect();
    let xd = dense_solve(n, dense, &b)?;
    let xn = xd.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if xn > 1e6 {
        return None; // ill-conditioned, skip
    }
    let mut lu = BandLu::new(p, Band::of(p));
    match lu.factor(vals) {
        Ok(()) => {}
        Err(e) => panic!("{what}: band factor failed {e:?} on a nonsingular matrix"),
    }
    // Solve twice to check work-vector reuse.
    let mut worst: f64 = 0.0;
    for _ in 0..2 {
        let mut x = b.clone();
        assert!(lu.solve_in_place(&mut x));
        for (u, v) in x.iter().zip(&xd) {
            worst = worst.max((u - v).abs() / xn.max(1.0));
        }
    }
    assert!(
        worst < 1e-9,
        "{what}: error {worst:e} (kl {} ku {})",
        lu.band.kl,
        lu.band.ku
    );
    Some(worst)
}

#[test]
fn random_band_matrices_against_dense() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut done = 0;
    for trial in 0..3000 {
        let n = 1 + rng.below(60);
        let kl = rng.below(13);
        let ku = rng.below(13);
        let density = [0.3, 0.7, 1.0][rng.below(3)];
        let small = [0.0, 0.1, 0.3, 0.6][rng.below(4)];
        let scramble = rng.below(2) == 0;
        let (p, vals, dense) = random_case(&mut rng, n, kl, ku, density, small, scramble);
        let what =
            format!("trial {trial} n {n} kl {kl} ku {ku} d {density} s {small} scr {scramble}");
        if check(&p, &vals, &dense, &mut rng, &what).is_some() {
            done += 1;
        }
    }
    // Most draws are well conditioned: the comparison really ran.
    assert!(done > 1500, "{done} of 3000 cases compared");
}

/// Long fast runs (band 4/4 -> L and U padded to 8) with a single
/// interchange in the middle.
#[test]
fn single_pivot_inside_long_fast_run() {
    let mut rng = Rng(77);
    for n in [9usize, 10, 16, 17, 40, 200] {
        for pivot_at in [0, 1, n / 2, n.saturating_sub(9), n - 2, n - 1] {
            let (kl, ku) = (4, 4);
            let mut dense = vec![0.0; n * n];
            let mut entries = vec![];
            for i in 0..n {
                for j in i.saturating_sub(kl)..(i + ku + 1).min(n) {
                    dense[i * n + j] = if i == j { 10.0 } else { rng.unif() };
                    entries.push((i, j));
                }
            }
            dense[pivot_at * n + pivot_at] = 0.0;
            let p = Pattern::new(n, entries);
            let mut vals = vec![0.0; p.nnz()];
            for (i, j, k) in p.entries() {
                vals[k] = dense[i * n + j];
            }
            let what = format!("n {n} pivot_at {pivot_at}");
            check(&p, &vals, &dense, &mut rng, &what);
        }
    }
}

/// Band 8/8: U after interchanges up to 16 wide (packed 16).
#[test]
fn wide_packed_columns() {
    let mut rng = Rng(99);
    for n in [3usize, 7, 8, 9, 17, 33, 64] {
        for zero_every in [2usize, 3, 5, 1000] {
            let (kl, ku) = (8, 8);
            let mut dense = vec![0.0; n * n];
            let mut entries = vec![];
            for i in 0..n {
                for j in i.saturating_sub(kl)..(i + ku + 1).min(n) {
                    dense[i * n + j] = if i == j {
                        if i % zero_every == 0 { 0.0 } else { 5.0 }
                    } else {
                        rng.unif()
                    };
                    entries.push((i, j));
                }
            }
            let p = Pattern::new(n, entries);
            let mut vals = vec![0.0; p.nnz()];
            for (i, j, k) in p.entries() {
                vals[k] = dense[i * n + j];
            }
            check(
                &p,
                &vals,
                &dense,
                &mut rng,
                &format!("n {n} z {zero_every}"),
            );
        }
    }
}

#[test]
fn nan_in_work_does_not_poison_next_solve() {
    // A solve with inf rhs, then a normal one on the same factorisation.
    let n = 30;
    let mut entries = vec![];
    for i in 1..n {
        entries.push((i - 1, i));
        entries.push((i, i - 1));
    }
    let p = Pattern::new(n, entries);
    let vals: Vec<f64> = p
        .entries()
        .map(|(i, j, _)| if i == j { 4.0 } else { 1.0 })
        .collect();
    let mut lu = BandLu::new(&p, Band::of(&p));
    lu.factor(&vals).unwrap();
    let mut x = vec![f64::INFINITY; n];
    assert!(
        !lu.solve_in_place(&mut x),
        "an infinite solution is reported"
    );
    let b = vec![1.0; n];
    let mut x = b.clone();
    assert!(lu.solve_in_place(&mut x));
    let mut y = vec![0.0; n];
    p.mul_add(&vals, &x, &mut y);
    for (k, yk) in y.iter().enumerate() {
        assert!((yk - 1.0).abs() < 1e-12, "{k}: {yk}");
    }
}

#[test]
fn extreme_but_well_conditioned_scalings_are_solved() {
    // Found in review: a subnormal diagonal and entries of 1e+-200 made
    // the equilibration overflow into a false `Singular`; the second
    // review's cases overflow the factors of the unscaled matrix (1 / 1e-310,
    // a multiplier 5 sqrt(1.7e308 / 3e-308)) though `D A D` is tame.
    let coupled = |d: [f64; 3]| {
        let c = |i: usize, j: usize| 0.5 * (d[i] * d[j]).sqrt();
        vec![
            d[0],
            c(0, 1),
            0.0,
            c(1, 0),
            d[1],
            c(1, 2),
            0.0,
            c(2, 1),
            d[2],
        ]
    };
    let (big, tiny) = (1.7e308, 3e-308);
    let cases: Vec<(usize, Vec<f64>)> = vec![
        (2, vec![1e-310, 1.0, 1.0, 1.0]),
        (2, vec![1e-200, 1e200, 1e200, 1e-200]),
        (2, vec![1e-310, 1e-311, 1e-311, 1.0]),
        (3, coupled([1e-310, 1.0, 2.0])),
        (1, vec![1e-310]),
        (2, vec![tiny, 1e-301, 5.0 * (tiny * big).sqrt(), big]),
    ];
    for (n, dense) in cases {
        let entries = (0..n).flat_map(|i| (0..n).map(move |j| (i, j)));
        let p = Pattern::new(n, entries.filter(|&(i, j)| dense[i * n + j] != 0.0));
        let mut vals = vec![0.0; p.nnz()];
        for (i, j, k) in p.entries() {
            vals[k] = dense[i * n + j];
        }
        let mut lu = BandLu::new(&p, Band::of(&p));
        lu.factor(&vals)
            .unwrap_or_else(|e| panic!("{dense:?}: {e:?}"));
        // Of one in the equilibrated unknowns: x_i = y_i / sqrt(|a_ii|).
        let x: Vec<f64> = [0.5, -0.25, 0.125][..n]
            .iter()
            .enumerate()
            .map(|(i, y)| match dense[i * n + i].abs() {
                0.0 => *y,
                a => y / a.sqrt(),
            })
            .collect();
        let mut b = vec![0.0; n];
        p.mul_add(&vals, &x, &mut b);
        assert!(lu.solve_in_place(&mut b));
        for (u, v) in b.iter().zip(&x) {
            // Subnormal right-hand sides carry ~1e-13 relative round-off.
            assert!((u - v).abs() < 1e-12 * v.abs(), "{dense:?}: {u} vs {v}");
        }
    }
}

/// The pivots of threshold partial pivoting (0.1) on the explicitly
/// equilibrated dense `D A D` of `a` (row-major, band order), candidates
/// within `kl` rows below the diagonal: the rule [`BandLu::factor`] states,
/// which it applies with row scales that move with the interchanged rows.
/// `None` where round-off decides a pivot.
fn equilibrated_pivots(a: &[f64], n: usize, kl: usize) -> Option<Vec<usize>> {
    let mut m = a.to_vec();
    let row_max = |m: &[f64], i: usize| (0..n).map(|c| m[i * n + c].abs()).fold(0.0, f64::max);
    let mut d: Vec<f64> = (0..n)
        .map(|i| {
            let a = m[i * n + i].abs();
            if a > 0.0 {
                1.0 / a.max(1e-8 * row_max(&m, i)).sqrt()
            } else {
                0.0
            }
        })
        .collect();
    for i in 0..n {
        if d[i] == 0.0 {
            let largest = (0..n)
                .map(|c| m[i * n + c].abs() * d[c])
                .fold(0.0, f64::max);
            d[i] = if largest > 0.0 { 1.0 / largest } else { 1.0 };
        }
    }
    for i in 0..n {
        for c in 0..n {
            m[i * n + c] *= d[i] * d[c];
        }
    }
    let mut pivots = Vec::with_capacity(n);
    for j in 0..n {
        let rows = j..(j + kl + 1).min(n);
        let best = rows.clone().map(|i| m[i * n + j].abs()).fold(0.0, f64::max);
        // Near-singular columns, near-ties with the threshold and between
        // candidates (a multiplier row's largest scaled entry is one) are
        // decided by round-off (the equilibrated entries are of one).
        let ratio = m[j * n + j].abs() / best;
        let close = rows
            .clone()
            .filter(|&i| m[i * n + j].abs() > best * (1.0 - 1e-9))
            .count();
        if best < 1e-9 || (ratio - 0.1).abs() < 1e-9 || (ratio < 0.1 && close > 1) {
            return None;
        }
        let p = if m[j * n + j].abs() >= 0.1 * best {
            j
        } else {
            rows.clone().find(|&i| m[i * n + j].abs() == best)?
        };
        pivots.push(p);
        for c in 0..n {
            m.swap(j * n + c, p * n + c);
        }
        for i in j + 1..n {
            let f = m[i * n + j] / m[j * n + j];
            for c in j..n {
                m[i * n + c] -= f * m[j * n + c];
            }
        }
    }
    Some(pivots)
}

/// On random bands with zero diagonals (interchanges) and rows and columns
/// scaled by 1e-2..1e2 (so that the scales decide pivots), the band LU
/// picks exactly the pivots of threshold pivoting on the explicitly
/// equilibrated dense matrix. (Written for an implicit, row-scaled pivot
/// choice, which it checked, since dropped: see `BandLu::factor`.)
#[test]
fn pivots_are_those_of_the_explicitly_equilibrated_matrix() {
    let mut rng = Rng(0x05ee_d0f5_ca1e);
    let mut compared = 0;
    let mut interchanged = 0;
    for _ in 0..1500 {
        let n = 2 + rng.below(40);
        let (kl, ku) = (1 + rng.below(8), 1 + rng.below(8));
        let scramble = rng.below(2) == 0;
        let (p, mut vals, _) = random_case(&mut rng, n, kl, ku, 0.8, 0.4, scramble);
        let r: Vec<f64> = (0..n).map(|_| 10f64.powf(2.0 * rng.unif())).collect();
        let c: Vec<f64> = (0..n).map(|_| 10f64.powf(2.0 * rng.unif())).collect();
        for (i, j, k) in p.entries() {
            vals[k] *= r[i] * c[j];
        }
        let mut lu = BandLu::new(&p, Band::of(&p));
        let factored = lu.factor(&vals);
        // The matrix in band order, dense.
        let order = &lu.band.order;
        let mut new_of = vec![0; n];
        for (new, &old) in order.iter().enumerate() {
            new_of[old] = new;
        }
        let mut dense = vec![0.0; n * n];
        for (i, j, k) in p.entries() {
            dense[new_of[i] * n + new_of[j]] = vals[k];
        }
        let expected = equilibrated_pivots(&dense, n, lu.band.kl);
        // A failed factorisation only where round-off decides a pivot.
        if factored.is_err() {
            assert!(expected.is_none(), "n {n} kl {kl} ku {ku}: {factored:?}");
            continue;
        }
        let Some(expected) = expected else {
            continue;
        };
        assert_eq!(lu.pivot, expected, "n {n} kl {kl} ku {ku}");
        compared += 1;
        interchanged += usize::from(expected.iter().enumerate().any(|(j, &q)| q != j));
    }
    assert!(
        compared > 1000 && interchanged > 300,
        "{compared} compared, {interchanged} with interchanges"
    );
}
