//! Joints between any two attachments (beam nodes, beam points at an arc
//! length `s`, rigid-body points, the ground): prismatic joints on ground
//! lines and on lines carried by rotating bodies, beam-to-rigid welds,
//! drivers `Phi(q, t)`, reactions, the rank check of `Phi_q`, the projection
//! of inconsistent initial states and rigid mass properties from shapes.
//!
//! Every check is against an independent reference: central finite
//! differences of the assembled residual (tangent, `Phi_q v + Phi_t` and
//! `gamma`), closed forms of statics and of prescribed motions, the
//! dimensional path for the scaled one.

use std::f64::consts::{FRAC_PI_2, PI};

use flexmb::integrator::Dae;
use flexmb::scene::{ScalesDef, Scene};
use flexmb::system::System;
use flexmb::{Error, Model, Scales, simulation};
use serde_json::{Value, json};

// ---------------------------------------------------------------------------
// Geometry helpers.

fn rot(theta: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn scale(k: f64, a: [f64; 2]) -> [f64; 2] {
    [k * a[0], k * a[1]]
}

fn unit(a: [f64; 2]) -> [f64; 2] {
    scale(1.0 / a[0].hypot(a[1]), a)
}

/// A beam of `elements` elements from `start` along the angle `psi`.
fn beam(start: [f64; 2], psi: f64, length: f64, elements: usize) -> Value {
    json!({"type": "ancf_beam", "start": start, "end": add(start, rot(psi, [length, 0.0])),
           "elements": elements, "density": 8030.0, "youngs_modulus": 193e7,
           "section": {"circle": 0.02}})
}

/// A rigid body at rest.
fn rigid(position: [f64; 2], angle: f64, mass: f64, inertia: f64) -> Value {
    json!({"type": "rigid", "position": position, "angle": angle, "mass": mass, "inertia": inertia})
}

/// The centre of a rigid body at `angle` whose local point `local` is at `p`.
fn centre_for(p: [f64; 2], angle: f64, local: [f64; 2]) -> [f64; 2] {
    sub(p, rot(angle, local))
}

fn scene(v: &Value) -> Scene {
    Scene::from_json(&v.to_string()).unwrap_or_else(|e| panic!("{e}\n{v:#}"))
}

const CUSTOM: ScalesDef = ScalesDef::Custom {
    length: 0.4,
    force: 3.0,
};

fn system(s: &Scene, scales_def: ScalesDef) -> System {
    let model = Model::from_scene(s).unwrap_or_else(|e| panic!("{e}"));
    let scales = match scales_def {
        ScalesDef::None => Scales::identity(),
        _ => Scales::from_def(&model, scales_def).unwrap(),
    };
    System::new(model, scales)
}

// ---------------------------------------------------------------------------
// The scenes of the Jacobian checks. Each starts assembled (its joints hold
// at the initial state), and each has a rigid point or axis in a nonlinear
// joint, so that the curvature `(Phi_q^T lambda)_q` is non-zero.

/// The rotating arm that carries a prismatic line: pinned to the ground at
/// its local (-0.3, 0), at angle 0.5; its line goes through its local
/// `LINE_ORIGIN` along `LINE_AXIS`.
const ARM_ANGLE: f64 = 0.5;
const LINE_ORIGIN: [f64; 2] = [0.1, 0.02];
const LINE_AXIS: [f64; 2] = [1.0, 0.2];

fn arm() -> Value {
    rigid(rot(ARM_ANGLE, [0.3, 0.0]), ARM_ANGLE, 1.2, 0.036)
}

fn arm_pin() -> Value {
    json!({"type": "revolute", "body": "arm", "point": [-0.3, 0.0], "ground": [0.0, 0.0]})
}

/// The global point at parameter `u` (m) on the arm's line, and the line's
/// global direction.
fn on_arm_line(u: f64) -> ([f64; 2], [f64; 2]) {
    let d = unit(LINE_AXIS);
    let centre = rot(ARM_ANGLE, [0.3, 0.0]);
    (
        add(centre, rot(ARM_ANGLE, add(LINE_ORIGIN, scale(u, d)))),
        rot(ARM_ANGLE, d),
    )
}

/// (a) A rigid slider on a ground line with its rotation locked, pinned to
/// the end of a beam pinned to the ground.
fn slider_on_ground_line() -> Value {
    let end = rot(-0.27, [0.57, 0.0]);
    let (phi, pin, slide) = (0.4, [0.05, -0.03], [-0.04, 0.05]);
    let c = centre_for(end, phi, pin);
    json!({
        "gravity": [0.0, -9.8],
        "bodies": {"rod": beam([0.0, 0.0], -0.27, 0.57, 3), "block": rigid(c, phi, 0.8, 0.004)},
        "joints": [
            {"type": "revolute", "body": "rod", "node": 0, "ground": [0.0, 0.0]},
            {"type": "prismatic", "body": "block", "point": slide, "ground": add(c, rot(phi, slide)),
             "axis": [1.0, 0.3], "lock_rotation": true},
            {"type": "revolute", "body": "rod", "node": -1, "to": {"body": "block", "point": pin}}
        ]
    })
}

/// (b1) A rigid slider on the rotating arm's line, rotation locked to the arm.
fn rigid_slider_on_arm() -> Value {
    let (p, _) = on_arm_line(0.15);
    let (phi, local) = (1.1, [0.03, -0.01]);
    json!({
        "gravity": [0.0, -9.8],
        "bodies": {"arm": arm(), "block": rigid(centre_for(p, phi, local), phi, 0.5, 0.002)},
        "joints": [
            arm_pin(),
            {"type": "prismatic", "body": "block", "point": local,
             "to": {"body": "arm", "point": LINE_ORIGIN}, "axis": LINE_AXIS, "lock_rotation": true}
        ]
    })
}

/// (b2) A beam node sliding on the rotating arm's line, its slope locked
/// along the line (a sleeve).
fn beam_node_slider_on_arm() -> Value {
    let (p, d) = on_arm_line(0.12);
    json!({
        "gravity": [0.0, -9.8],
        "bodies": {"arm": arm(), "rod": beam(p, d[1].atan2(d[0]), 0.5, 2)},
        "joints": [
            arm_pin(),
            {"type": "prismatic", "body": "rod", "node": 0,
             "to": {"body": "arm", "point": LINE_ORIGIN}, "axis": LINE_AXIS, "lock_rotation": true}
        ]
    })
}

/// (b3) A beam point at arc length `s` sliding on the rotating arm's line,
/// free to turn; the beam's first node is pinned to the ground.
fn beam_point_slider_on_arm() -> Value {
    let (p, _) = on_arm_line(0.2);
    let (psi, s) = (-0.9, 0.37);
    let start = sub(p, rot(psi, [s, 0.0]));
    json!({
        "gravity": [0.0, -9.8],
        "bodies": {"arm": arm(), "rod": beam(start, psi, 0.6, 3)},
        "joints": [
            arm_pin(),
            {"type": "revolute", "body": "rod", "node": 0, "ground": start},
            {"type": "prismatic", "body": "rod", "s": s,
             "to": {"body": "arm", "point": LINE_ORIGIN}, "axis": LINE_AXIS, "lock_rotation": false}
        ]
    })
}

/// (c) A beam welded by its first node to a rigid hub pinned to the ground
/// at its centre: the node's slope stays along a hub axis (a cross
/// product), its position on a hub point.
fn beam_welded_to_hub() -> Value {
    let (hub, theta, local) = ([0.1, -0.05], 0.7, [0.2, 0.05]);
    let p = add(hub, rot(theta, local));
    json!({
        "gravity": [0.0, -9.8],
        "bodies": {"hub": rigid(hub, theta, 2.0, 0.05), "rod": beam(p, -0.4, 0.6, 3)},
        "joints": [
            {"type": "revolute", "body": "hub", "ground": hub},
            {"type": "weld", "body": "rod", "node": 0, "to": {"body": "hub", "point": local}}
        ]
    })
}

/// (d) A rigid rod pinned to a beam at an arc length inside its second
/// element (xi = 0.567).
fn rod_pinned_inside_a_beam_element() -> Value {
    let (psi, s) = (-0.2, 0.47);
    let p = rot(psi, [s, 0.0]);
    let (phi, local) = (-1.0, [-0.2, 0.03]);
    json!({
        "gravity": [0.0, -9.8],
        "bodies": {"rod": beam([0.0, 0.0], psi, 0.9, 3),
                   "link": rigid(centre_for(p, phi, local), phi, 0.7, 0.01)},
        "joints": [
            {"type": "revolute", "body": "rod", "node": 0, "ground": [0.0, 0.0]},
            {"type": "revolute", "body": "rod", "s": s, "to": {"body": "link", "point": local}}
        ]
    })
}

/// (e) An arm driven in angle relative to a base that turns freely about
/// its centre, carrying a beam on its tip. `motion` is the driver's
/// `"speed"` or `"polynomial"` entry.
fn relative_driver(motion: (&str, Value)) -> Value {
    let (base_angle, arm_angle) = (0.2, 0.9);
    let pivot = rot(base_angle, [0.15, 0.05]);
    let arm_c = centre_for(pivot, arm_angle, [-0.25, 0.0]);
    let tip = add(arm_c, rot(arm_angle, [0.25, 0.0]));
    let mut driver =
        json!({"type": "driver", "body": "arm", "coordinate": "angle", "relative_to": "base"});
    driver[motion.0] = motion.1;
    json!({
        "gravity": [0.0, -9.8],
        "bodies": {"base": rigid([0.0, 0.0], base_angle, 1.0, 0.02),
                   "arm": rigid(arm_c, arm_angle, 0.6, 0.0125),
                   "rod": beam(tip, -0.3, 0.4, 2)},
        "joints": [
            {"type": "revolute", "body": "base", "ground": [0.0, 0.0]},
            {"type": "revolute", "body": "arm", "point": [-0.25, 0.0], "to": {"body": "base", "point": [0.15, 0.05]}},
            driver,
            {"type": "revolute", "body": "rod", "node": 0, "to": {"body": "arm", "point": [0.25, 0.0]}}
        ]
    })
}

/// The relative driver with a cubic motion starting at the initial relative
/// angle 0.7 rad.
fn polynomial_driver() -> Value {
    relative_driver(("polynomial", json!([0.7, 0.5, 1.5, -0.4])))
}

fn jacobian_scenes() -> Vec<(&'static str, Value)> {
    vec![
        ("(a) slider on a ground line", slider_on_ground_line()),
        (
            "(b1) rigid slider on a rotating line",
            rigid_slider_on_arm(),
        ),
        (
            "(b2) beam node slider on a rotating line",
            beam_node_slider_on_arm(),
        ),
        (
            "(b3) beam point slider on a rotating line",
            beam_point_slider_on_arm(),
        ),
        ("(c) beam welded to a rigid hub", beam_welded_to_hub()),
        (
            "(d) rigid pinned inside a beam element",
            rod_pinned_inside_a_beam_element(),
        ),
        (
            "(e) relative angle driver",
            relative_driver(("speed", json!(2.0))),
        ),
    ]
}

// ---------------------------------------------------------------------------
// 1. The iteration matrix against central differences of the residual.

/// Dense copy of the iteration matrix `[c_m M + K_t, Phi_q^T; Phi_q, 0]`.
fn dense_matrix(sys: &mut System, t: f64, q: &[f64], lambda: &[f64], c_mass: f64) -> Vec<Vec<f64>> {
    let n = sys.pattern().n();
    let mut vals = vec![0.0; sys.pattern().nnz()];
    sys.iteration_matrix(t, q, lambda, c_mass, 1.0, &mut vals);
    let mut m = vec![vec![0.0; n]; n];
    for (i, j, k) in sys.pattern().entries() {
        m[i][j] = vals[k];
    }
    m
}

/// Residual as a function of `x = [q; lambda]` with `a = c_m (q - q_ref)`.
fn residual(sys: &mut System, x: &[f64], q_ref: &[f64], c_mass: f64) -> Vec<f64> {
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

/// A state off the reference configuration by a few per cent of the model
/// (slopes: of their element length; angles: up to a few tenths of a
/// radian), in the system's units.
fn perturbed_state(sys: &System) -> Vec<f64> {
    let w = sys.increment_weights();
    (0..sys.n_q())
        .map(|i| 0.03 * (i as f64 * 1.7).sin() / w[i])
        .collect()
}

/// The largest `|FD - analytic| / row scale` over the whole matrix, with
/// the entry, at a perturbed state with multipliers `0.5 + k`; the analytic
/// matrix is taken with those multipliers, or with zero multipliers when
/// `drop_curvature` (to show that the check sees the curvature terms).
fn tangent_error(
    s: &Scene,
    scales_def: ScalesDef,
    c_mass: f64,
    drop_curvature: bool,
) -> (f64, String) {
    let mut sys = system(s, scales_def);
    let (nq, n) = (sys.n_q(), sys.pattern().n());
    let q_ref = sys.initial_coordinates();
    let w = sys.increment_weights().to_vec();
    let mut x = perturbed_state(&sys);
    x.extend((0..n - nq).map(|k| 0.5 + k as f64));
    let lambda: Vec<f64> = if drop_curvature {
        vec![0.0; n - nq]
    } else {
        x[nq..].to_vec()
    };
    let analytic = dense_matrix(&mut sys, 0.0, &x[..nq], &lambda, c_mass);
    let row_scale: Vec<f64> = analytic
        .iter()
        .map(|r| r.iter().fold(0.0_f64, |a, v| a.max(v.abs())))
        .collect();
    let mut worst = (0.0, String::new());
    for j in 0..n {
        // Step 1e-6 of the model size (w makes a coordinate a length ratio):
        // the constraint rows are evaluated at absolute positions q0 + u, so
        // their round-off is 1e-16 of the model over the step. Multipliers
        // enter linearly.
        let h = 1e-6 * x[j].abs().max(1.0 / w.get(j).copied().unwrap_or(1.0));
        let (mut p, mut m) = (x.clone(), x.clone());
        p[j] += h;
        m[j] -= h;
        let rp = residual(&mut sys, &p, &q_ref, c_mass);
        let rm = residual(&mut sys, &m, &q_ref, c_mass);
        for i in 0..n {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            let e = (fd - analytic[i][j]).abs() / row_scale[i];
            if e > worst.0 {
                worst = (
                    e,
                    format!(
                        "entry ({i}, {j}) of {n} (n_q = {nq}): analytic {} vs FD {fd}",
                        analytic[i][j]
                    ),
                );
            }
        }
    }
    worst
}

/// Tolerance of the row-wise check: FD round-off is ~1e-16 of the row's
/// largest residual term over the step (1e-6 relative), i.e. ~1e-10 of the
/// row scale, and truncation ~h^2 ~ 1e-12 relative (measured worst:
/// 1.6e-10); 1e-8 is far above both
/// and far below a missing or wrong entry (the curvature terms dropped give
/// 1e-3 and more, see `the_tangent_check_sees_the_curvature_terms`).
const TANGENT_TOLERANCE: f64 = 1e-8;

/// `c_mass` = 1e3 (1/(beta h^2) at h = 0.06 s): the mass block, the
/// stiffness and the multipliers' curvature terms all show at the
/// row-wise tolerance (the rigid inertias 2e-3..5e-2 kg m^2 give 2..50,
/// the curvature terms lambda |r| ~ 0.1..5).
const C_MASS: f64 = 1e3;

#[test]
fn joint_tangents_match_finite_differences() {
    let mut report = vec![];
    for (name, v) in jacobian_scenes() {
        let s = scene(&v);
        for scales in [ScalesDef::None, CUSTOM] {
            let (e, at) = tangent_error(&s, scales, C_MASS, false);
            report.push(format!("{name}, {scales:?}: {e:.2e} at {at}"));
            assert!(
                e <= TANGENT_TOLERANCE,
                "{name}, {scales:?}: error {e:e} at {at}"
            );
        }
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn the_tangent_check_sees_the_curvature_terms() {
    // The same check with the analytic matrix taken at lambda = 0 (no
    // curvature term) must fail on every scene: each has a rigid point or
    // axis in a nonlinear joint, whose second derivatives carry lambda.
    for (name, v) in jacobian_scenes() {
        let s = scene(&v);
        for scales in [ScalesDef::None, CUSTOM] {
            let (e, at) = tangent_error(&s, scales, C_MASS, true);
            eprintln!("{name}, {scales:?}: without curvature {e:.2e}");
            assert!(
                e > 1e3 * TANGENT_TOLERANCE,
                "{name}, {scales:?}: {e:e} at {at}"
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 2. `constraint_rate` and `acceleration_rhs` against differences of Phi
// along a path in time.

/// `Phi(q, t)`: the constraint rows of the residual (system units).
fn phi(sys: &mut System, t: f64, q: &[f64]) -> Vec<f64> {
    let (nq, nl) = (sys.n_q(), sys.n_lambda());
    let mut r = vec![0.0; nq + nl];
    sys.residual(t, q, &vec![0.0; nq], &vec![0.0; nl], 1.0, &mut r);
    r[nq..].to_vec()
}

/// `q + e v + e^2 / 2 a`.
fn path(q: &[f64], v: &[f64], a: &[f64], e: f64) -> Vec<f64> {
    (0..q.len())
        .map(|i| q[i] + e * v[i] + 0.5 * e * e * a[i])
        .collect()
}

/// Worst relative errors `(rate, gamma)` at a perturbed state, a velocity
/// and an acceleration of a few per cent of the model per unit time.
fn rate_errors(s: &Scene, scales_def: ScalesDef) -> (f64, f64) {
    let mut sys = system(s, scales_def);
    let (nq, nl) = (sys.n_q(), sys.n_lambda());
    let q = perturbed_state(&sys);
    let w = sys.increment_weights().to_vec();
    let v: Vec<f64> = (0..nq)
        .map(|i| 0.7 * (i as f64 * 2.3 + 0.4).cos() / w[i])
        .collect();
    let a: Vec<f64> = (0..nq)
        .map(|i| 0.9 * (i as f64 * 0.77 + 1.1).sin() / w[i])
        .collect();
    // A time at which every polynomial derivative is non-zero.
    let t = 0.37 / sys.scaling().scales.time;
    let zero = vec![0.0; nq];

    // d/de Phi(q + e v, t + e) at 0 = Phi_q v + Phi_t. Central difference:
    // truncation e^2 Phi''' / 6 ~ 1e-10, round-off 1e-16 |Phi| / e ~ 1e-11
    // of the terms (unit-sized here).
    let mut rate = vec![0.0; nl];
    sys.constraint_rate(t, &q, &v, &mut rate);
    let e = 1e-5;
    let (pp, pm) = (
        phi(&mut sys, t + e, &path(&q, &v, &zero, e)),
        phi(&mut sys, t - e, &path(&q, &v, &zero, -e)),
    );
    let fd_rate: Vec<f64> = (0..nl).map(|r| (pp[r] - pm[r]) / (2.0 * e)).collect();

    // d^2/de^2 Phi(q + e v + e^2 a / 2, t + e) at 0
    //   = Phi_q a + v^T Phi_qq v + 2 Phi_qt v + Phi_tt = Phi_q a - gamma.
    // Second differences at e = 1e-3 and 5e-4, Richardson-extrapolated:
    // truncation O(e^4 Phi^(6)) ~ 1e-12 |v|^6 r ~ 1e-9 (|v| up to ~4 per
    // unit time on the angles), round-off 4e-16 |Phi| / e^2 ~ 2e-9.
    let mut gamma = vec![0.0; nl];
    sys.acceleration_rhs(t, &q, &v, &mut gamma);
    let p0 = phi(&mut sys, t, &q);
    let mut second = |e: f64| -> Vec<f64> {
        let pp = phi(&mut sys, t + e, &path(&q, &v, &a, e));
        let pm = phi(&mut sys, t - e, &path(&q, &v, &a, -e));
        (0..nl).map(|r| (pp[r] - 2.0 * p0[r] + pm[r]) / (e * e)).collect()
    };
    let (coarse, fine) = (second(1e-3), second(5e-4));
    let d2: Vec<f64> = (0..nl).map(|r| (4.0 * fine[r] - coarse[r]) / 3.0).collect();
    // Phi_q a from the iteration matrix's constraint block.
    let lambda0 = vec![0.0; nl];
    let m = dense_matrix(&mut sys, t, &q, &lambda0, 1.0);
    let phi_q_a: Vec<f64> = (0..nl)
        .map(|r| (0..nq).map(|j| m[nq + r][j] * a[j]).sum())
        .collect();
    let fd_gamma: Vec<f64> = (0..nl)
        .map(|r| phi_q_a[r] - d2[r])
        .collect();

    // Errors relative to the size of the row's terms (at least 1e-3 of the
    // largest row, so that a row whose terms cancel is not divided by zero).
    let relative = |x: &[f64], y: &[f64], extra: &[f64]| {
        let big = x.iter().chain(y).fold(0.0_f64, |m, v| m.max(v.abs()));
        (0..x.len())
            .map(|r| {
                let size = x[r]
                    .abs()
                    .max(y[r].abs())
                    .max(extra[r].abs())
                    .max(1e-3 * big);
                (x[r] - y[r]).abs() / size
            })
            .fold(0.0, f64::max)
    };
    let rate_error = relative(&rate, &fd_rate, &rate);
    let gamma_error = relative(&gamma, &fd_gamma, &phi_q_a);
    assert!(
        gamma.iter().any(|g| g.abs() > 1e-2),
        "gamma should be non-trivial: {gamma:?}"
    );
    (rate_error, gamma_error)
}

#[test]
fn constraint_rate_and_gamma_match_differences_along_a_path() {
    // The cubic relative driver (Phi_t, Phi_tt != 0) with its pins on
    // rigid points, the prismatic joints on rotating lines (cross products
    // of two moving vectors) and the beam-to-hub weld.
    let scenes = [
        ("polynomial driver", polynomial_driver()),
        ("rigid slider on a rotating line", rigid_slider_on_arm()),
        (
            "beam node slider on a rotating line",
            beam_node_slider_on_arm(),
        ),
        (
            "beam point slider on a rotating line",
            beam_point_slider_on_arm(),
        ),
        ("beam welded to a hub", beam_welded_to_hub()),
        ("slider on a ground line", slider_on_ground_line()),
    ];
    for (name, v) in scenes {
        let s = scene(&v);
        for scales in [ScalesDef::None, CUSTOM] {
            let (re, ge) = rate_errors(&s, scales);
            eprintln!("{name}, {scales:?}: rate {re:.2e}, gamma {ge:.2e}");
            // 1e-6: four orders above the differences' estimated errors,
            // far below any missing term (a missing Phi_t or curvature
            // term is O(1) relative).
            assert!(
                re < 1e-6,
                "{name}, {scales:?}: constraint_rate error {re:e}"
            );
            assert!(ge < 1e-6, "{name}, {scales:?}: gamma error {ge:e}");
        }
    }
}
