//! The integrators on toy DAEs with closed-form solutions, without beams
//! (the `Dae` contract): order of accuracy of Newmark and HHT-alpha on a
//! linear oscillator, and Newton's matrix policies agreeing.

use flexmb::error::Violation;
use flexmb::integrator::{Dae, JacobianPolicy, Method, Newton, NewtonOptions, integrate};
use flexmb::linalg::{LinearSolver, Pattern};

/// `m x'' + k x = 0`, `x(0) = 1`, `x'(0) = 0`: `x = cos(omega t)`.
struct Oscillator {
    m: f64,
    k: f64,
    pattern: Pattern,
    weights: Vec<f64>,
}

impl Oscillator {
    fn new(m: f64, k: f64) -> Self {
        Self {
            m,
            k,
            pattern: Pattern::new(1, []),
            weights: vec![1.0],
        }
    }
}

impl Dae for Oscillator {
    fn n_q(&self) -> usize {
        1
    }
    fn n_lambda(&self) -> usize {
        0
    }
    fn pattern(&self) -> &Pattern {
        &self.pattern
    }
    fn increment_weights(&self) -> &[f64] {
        &self.weights
    }
    fn multiplier_weights(&self) -> &[f64] {
        &[]
    }
    fn diagonal_factors(&self) -> &[f64] {
        // x is a position in its own units.
        &[1.0]
    }
    fn residual(&mut self, _t: f64, q: &[f64], a: &[f64], _l: &[f64], _load: f64, r: &mut [f64]) {
        r[0] = self.m * a[0] + self.k * q[0];
    }
    fn iteration_matrix(
        &mut self,
        _t: f64,
        _q: &[f64],
        _l: &[f64],
        c_mass: f64,
        c_stiff: f64,
        vals: &mut [f64],
    ) {
        vals[0] = c_mass * self.m + c_stiff * self.k;
    }
    fn inertia(&mut self, a: &[f64], out: &mut [f64]) {
        out[0] = self.m * a[0];
    }
    // No constraints: nothing to write.
    fn constraint_rate(&mut self, _t: f64, _q: &[f64], _v: &[f64], _out: &mut [f64]) {}
    fn acceleration_rhs(&mut self, _t: f64, _q: &[f64], _v: &[f64], _out: &mut [f64]) {}
    fn check_state(&mut self, _q: &[f64]) -> Result<(), Violation> {
        Ok(())
    }
}

/// Newton on `dae` with `tolerance` and `policy` (10 iterations, auto LU).
fn newton(dae: &Oscillator, tolerance: f64, policy: JacobianPolicy) -> Newton {
    let options = NewtonOptions {
        tolerance,
        max_iterations: 10,
        jacobian: policy,
        linear_solver: LinearSolver::Auto,
    };
    Newton::new(dae, options).unwrap()
}

#[test]
fn newton_rejects_a_zero_iteration_budget_and_a_tolerance_that_is_not_positive() {
    // Through the library, not only a scene: a zero budget would report
    // a failure "from NaN to inf", a NaN tolerance would never stop.
    let dae = Oscillator::new(2.0, 78.0);
    for (tolerance, max_iterations, field) in [
        (1e-10, 0, "solver.max_iterations"),
        (0.0, 10, "solver.tolerance"),
        (f64::NAN, 10, "solver.tolerance"),
        (f64::INFINITY, 10, "solver.tolerance"),
    ] {
        let options = NewtonOptions {
            tolerance,
            max_iterations,
            jacobian: JacobianPolicy::Full,
            linear_solver: LinearSolver::Auto,
        };
        match Newton::new(&dae, options).err() {
            Some(flexmb::Error::InvalidScene { location, .. }) => assert_eq!(location, field),
            other => panic!("{tolerance} / {max_iterations}: expected {field}, got {other:?}"),
        }
    }
}

/// |x(1) - cos(omega)| for step `h`.
fn error_at_one(method: Method, h: f64) -> f64 {
    let mut dae = Oscillator::new(2.0, 2.0 * 39.0);
    let omega = 39.0_f64.sqrt();
    let mut newton = newton(&dae, 1e-13, JacobianPolicy::Reuse);
    let steps = (1.0 / h).round() as usize;
    let mut last = 0.0;
    integrate(
        &mut dae,
        &mut newton,
        method,
        (&[1.0], &[0.0]),
        h,
        steps,
        |s| last = s.q[0],
    )
    .unwrap();
    (last - omega.cos()).abs()
}

/// Observed order from errors at h and h/2.
fn order(method: Method) -> f64 {
    let (e1, e2) = (error_at_one(method, 1e-3), error_at_one(method, 5e-4));
    (e1 / e2).log2()
}

#[test]
fn damped_newmark_is_first_order() {
    let p = order(Method::Newmark {
        beta: 0.3025,
        gamma: 0.6,
    });
    assert!((p - 1.0).abs() < 0.1, "order {p}");
}

#[test]
fn trapezoidal_and_hht_are_second_order() {
    for m in [
        Method::Newmark {
            beta: 0.25,
            gamma: 0.5,
        },
        Method::Hht { alpha: 0.0 },
        Method::Hht { alpha: -0.1 },
        Method::Hht { alpha: -0.3 },
    ] {
        let p = order(m);
        assert!((p - 2.0).abs() < 0.1, "{m:?}: order {p}");
    }
}

#[test]
fn generalized_alpha_is_second_order() {
    for rho_inf in [0.0, 0.5, 0.9, 1.0] {
        // rho_inf = 0 measures 2.11 at these steps: its error constant is
        // the largest, so the next order shows most.
        let p = order(Method::GeneralizedAlpha { rho_inf });
        assert!((p - 2.0).abs() < 0.15, "rho_inf = {rho_inf}: order {p}");
    }
}

/// Newmark's trapezoidal rule (beta = 1/4, gamma = 1/2).
const TRAPEZOIDAL: Method = Method::Newmark {
    beta: 0.25,
    gamma: 0.5,
};

#[test]
fn generalized_alpha_without_damping_is_the_trapezoidal_rule() {
    // rho_inf = 1: alpha_m = alpha_f = 1/2, beta = 1/4, gamma = 1/2, and
    // a_0 = q''_0 keeps the algorithmic acceleration equal to q'' at every
    // step, so the steps are the trapezoidal rule's.
    let a = error_at_one(Method::GeneralizedAlpha { rho_inf: 1.0 }, 1e-3);
    let b = error_at_one(TRAPEZOIDAL, 1e-3);
    assert!((a - b).abs() < 1e-12, "{a} vs {b}");
}

/// The per-step amplification `|x_400 / x_200|^(1/200)` with
/// `omega h = 1e6`: a mode far beyond the step's resolution.
fn high_frequency_amplification(method: Method) -> f64 {
    let mut dae = Oscillator::new(1.0, 1e12);
    let mut newton = newton(&dae, 1e-13, JacobianPolicy::Full);
    let mut x = Vec::new();
    let steps = 400;
    integrate(
        &mut dae,
        &mut newton,
        method,
        (&[1.0], &[0.0]),
        1.0,
        steps,
        |s| x.push(s.q[0]),
    )
    .unwrap();
    // At infinity generalized-alpha's three eigenvalues coincide at
    // -rho_inf (x_n ~ n^2 rho^n): over steps 200..400 that raises the
    // measured rate by 4^(1/200) = 1.007.
    (x[steps].abs() / x[steps / 2].abs()).powf(2.0 / steps as f64)
}

#[test]
fn generalized_alpha_damps_the_highest_frequencies_to_rho_inf() {
    for rho_inf in [0.3, 0.6, 0.9] {
        let r = high_frequency_amplification(Method::GeneralizedAlpha { rho_inf });
        // At omega h = 1e6 the spectral radius is rho_inf to O(1/(omega h)).
        assert!((r / rho_inf - 1.0).abs() < 1e-2, "rho_inf = {rho_inf}: {r}");
    }
    // HHT's alpha = (rho - 1) / (rho + 1) reaches the same rho at infinity.
    let r = high_frequency_amplification(Method::Hht {
        alpha: (0.6 - 1.0) / 1.6,
    });
    assert!((r / 0.6 - 1.0).abs() < 1e-2, "HHT: {r}");
}

#[test]
fn hht_with_zero_alpha_is_the_trapezoidal_rule() {
    let a = error_at_one(Method::Hht { alpha: 0.0 }, 1e-3);
    let b = error_at_one(TRAPEZOIDAL, 1e-3);
    assert!((a - b).abs() < 1e-14, "{a} vs {b}");
}

#[test]
fn out_of_range_method_parameters_are_errors_not_nan() {
    let mut dae = Oscillator::new(1.0, 1.0);
    for method in [
        Method::GeneralizedAlpha { rho_inf: -1.0 },
        Method::Hht { alpha: 0.5 },
        Method::Newmark {
            beta: 0.1,
            gamma: 0.5,
        },
    ] {
        let mut newton = newton(&dae, 1e-12, JacobianPolicy::Reuse);
        let err = integrate(
            &mut dae,
            &mut newton,
            method,
            (&[1.0], &[0.0]),
            1e-2,
            10,
            |_| {},
        )
        .unwrap_err();
        assert!(
            matches!(&err, flexmb::Error::InvalidScene { location, .. } if location.starts_with("method ")),
            "{method:?}: {err}"
        );
    }
}
