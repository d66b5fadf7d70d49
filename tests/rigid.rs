//! Rigid bodies and revolute joints between any two points: the rigid
//! pendulum's small-amplitude period, a rigid link carrying a flexible beam,
//! the non-dimensional path, and the input checks.

use approx::assert_relative_eq;
use flexmb::scene::Scene;
use flexmb::{Error, Model, simulation};
use serde_json::{Value, json};

const G: f64 = 9.8;
const L: f64 = 1.0;
const MASS: f64 = 2.0;

/// A uniform rod of length L pinned at one end, released at rest at angle
/// `theta0` from the downward vertical. Local x runs along the rod; the pin
/// is at local (-L/2, 0).
fn rod(theta0: f64) -> Value {
    let phi = -std::f64::consts::FRAC_PI_2 + theta0;
    json!({
        "gravity": [0.0, -G],
        "bodies": {"rod": {"type": "rigid", "position": [0.5 * L * phi.cos(), 0.5 * L * phi.sin()],
                           "angle": phi, "mass": MASS, "inertia": MASS * L * L / 12.0}},
        "joints": [{"type": "revolute", "body": "rod", "point": [-0.5 * L, 0.0], "ground": [0.0, 0.0]}],
        "sensors": {"tip": {"body": "rod", "point": [0.5 * L, 0.0]}, "com": {"body": "rod"}},
        "solver": {"end_time": 5.0, "step": 1e-3, "newmark": {"beta": 0.25, "gamma": 0.5}}
    })
}

fn scene(v: &Value) -> Scene {
    Scene::from_json(&v.to_string()).unwrap()
}

/// Mean period of the com's swing (upward zero crossings of its x).
fn period(run: &simulation::Run) -> f64 {
    run.trajectory
        .period("com", 0, 0.0)
        .expect("at least two swings")
}

#[test]
fn rigid_pendulum_has_the_compound_pendulum_period() {
    // 2 pi sqrt(2 L / (3 g)); amplitude 0.01 rad lengthens it by
    // theta0^2 / 16 = 6e-6, the trapezoidal rule by (omega h)^2 / 12 = 1e-6.
    let run = simulation::run(&scene(&rod(0.01))).unwrap();
    let exact = 2.0 * std::f64::consts::PI * (2.0 * L / (3.0 * G)).sqrt();
    let p = period(&run);
    assert!(((p - exact) / exact).abs() < 1e-4, "period {p} vs {exact}");
    assert!(
        run.max_constraint_violation < 1e-9,
        "{:e}",
        run.max_constraint_violation
    );
}

/// Largest |E(t) - E(0)| (J) of the 1 rad rod with HHT-alpha.
fn energy_drift(h: f64) -> f64 {
    let mut v = rod(1.0);
    v["sensors"]["energy"] = json!({"energy": "total"});
    v["solver"]["step"] = json!(h);
    v["solver"]["newmark"] = Value::Null;
    v["solver"]["hht"] = json!({"alpha": -0.05});
    // Full Newton: its quadratic convergence leaves no iteration error, so
    // the drift is the integrator's alone. (Modified Newton stops at
    // |dq| <= 1e-10 L, whose acceleration noise 1e-10 L / (beta h^2) grows
    // as h shrinks: 9e-4 J at h = 5e-4 s, measured.)
    v["solver"]["jacobian"] = json!("full");
    let run = simulation::run(&scene(&v)).unwrap();
    let e = run.trajectory.channel("energy").unwrap();
    e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max)
}

#[test]
fn rigid_pendulum_energy_error_is_second_order_and_bounded() {
    // A rigid body has no non-conservative force, and HHT's energy error on
    // the constrained motion is O(h^2) (measured: 2.3e-5 J at 1e-3 s,
    // 5.7e-6 J at 5e-4 s): halving h divides it by about 4.
    let (e1, e2) = (energy_drift(1e-3), energy_drift(5e-4));
    let scale = MASS * G * L / 2.0;
    assert!(e1 < 1e-3 * scale, "drift {e1} J of {scale} J");
    let ratio = e1 / e2;
    assert!(ratio > 3.5 && ratio < 4.5, "drift {e1} / {e2} = {ratio}");
}

#[test]
fn non_dimensional_path_equals_the_dimensional_one_for_a_rigid_pendulum() {
    // Full Newton, as the paths' modified-Newton refresh decisions could
    // differ by round-off (see the energy test).
    let mut base = rod(0.5);
    base["solver"]["jacobian"] = json!("full");
    let dim = simulation::run(&scene(&base)).unwrap();
    let mut v = base.clone();
    v["solver"]["scales"] = json!({"length": 0.7, "force": 13.0});
    let nd = simulation::run(&scene(&v)).unwrap();
    let (a, b) = (
        dim.trajectory.sensor("tip").unwrap(),
        nd.trajectory.sensor("tip").unwrap(),
    );
    let diff = a
        .iter()
        .zip(b)
        .map(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(0.0, f64::max);
    assert!(diff < 1e-9, "{diff:e}");
}

#[test]
fn rigid_link_carries_a_flexible_beam() {
    // A stiff steel beam hanging from the tip of a swinging rigid link:
    // the pins hold, the run stays finite.
    let mut v = rod(0.3);
    v["bodies"]["beam"] = json!({"type": "ancf_beam", "start": [0.5 * 0.3_f64.sin() * 2.0, -(0.3_f64.cos())],
        "end": [0.5 * 0.3_f64.sin() * 2.0, -(0.3_f64.cos()) - 0.5], "elements": 4, "density": 8030.0,
        "youngs_modulus": 193e9, "section": {"circle": 0.02}});
    v["joints"].as_array_mut().unwrap().push(json!(
        {"type": "revolute", "body": "beam", "node": 0, "to": {"body": "rod", "point": [0.5, 0.0]}}));
    v["solver"] = json!({"end_time": 1.0, "step": 1e-3});
    let run = simulation::run(&scene(&v)).unwrap();
    assert!(
        run.max_constraint_violation < 1e-9,
        "{:e}",
        run.max_constraint_violation
    );
    let tip = run.trajectory.sensor("tip").unwrap();
    assert!(tip.iter().flatten().all(|x| x.is_finite()));
    // It swings: the link's tip moves by centimetres.
    let dx = tip
        .iter()
        .map(|p| (p[0] - tip[0][0]).abs())
        .fold(0.0, f64::max);
    assert!(dx > 0.05, "{dx}");
}

/// A horizontal chain of `links` rods of length `l`, pinned end to end
/// and to the ground at the origin.
fn chain(links: usize, l: f64) -> Value {
    let name = |k: usize| format!("link{k:02}");
    let mut bodies = serde_json::Map::new();
    let mut joints = vec![
        json!({"type": "revolute", "body": name(0), "point": [-l / 2.0, 0.0], "ground": [0.0, 0.0]}),
    ];
    for k in 0..links {
        bodies.insert(
            name(k),
            json!({"type": "rigid", "position": [l * (k as f64 + 0.5), 0.0],
            "mass": 0.1, "inertia": 0.1 * l * l / 12.0}),
        );
        if k > 0 {
            joints.push(
                json!({"type": "revolute", "body": name(k), "point": [-l / 2.0, 0.0],
                "to": {"body": name(k - 1), "point": [l / 2.0, 0.0]}}),
            );
        }
    }
    json!({"gravity": [0.0, -G], "bodies": bodies, "joints": joints,
           "solver": {"end_time": 0.2, "step": 1e-3, "hht": {"alpha": -0.05}}})
}

#[test]
fn the_convergence_test_measures_a_mechanism_by_its_extent() {
    // Newton's tolerance is relative to the model's size: for a chain of
    // rigid links, the span of their centres (4.9 m for 50 links of 0.1
    // m), not one link's radius of gyration (0.029 m), which made the
    // test 170 times stricter (5.64 iterations per step over 1 s against
    // 4.20 with the span).
    let l = 0.1;
    let size = |v: &Value| {
        Model::from_scene(&scene(v))
            .unwrap()
            .characteristic_length()
    };
    assert_relative_eq!(size(&chain(50, l)), 49.0 * l, max_relative = 1e-12);
    // A lone body: its radius of gyration.
    let lone = size(&chain(1, l));
    assert_relative_eq!(lone, l / 12f64.sqrt(), max_relative = 1e-12);
    // A beam: its length, along any direction.
    let mut v = rod(0.3);
    v["bodies"] = json!({"beam": {"type": "ancf_beam", "start": [1.0, 2.0], "end": [1.6, 2.8],
        "elements": 4, "density": 8030.0, "youngs_modulus": 193e9, "section": {"circle": 0.02}}});
    v["joints"] = json!([{"type": "clamp", "body": "beam", "node": 0}]);
    v["sensors"] = json!({});
    assert_relative_eq!(size(&v), 1.0, max_relative = 1e-12);
    // The chain swings with its pins held.
    let run = simulation::run(&scene(&chain(50, l))).unwrap();
    assert!(run.max_constraint_violation < 1e-9 * 49.0 * l);
}

#[track_caller]
fn invalid(v: &Value) -> (String, String) {
    match Model::from_scene(&scene(v)) {
        Err(Error::InvalidScene { location, message }) => (location, message),
        other => panic!("expected an invalid-scene error, got {other:?}"),
    }
}

#[test]
fn rigid_body_input_is_checked() {
    let mut v = rod(0.1);
    v["bodies"]["rod"]["mass"] = json!(0.0);
    assert_eq!(invalid(&v).0, "bodies.rod.mass");
    let mut v = rod(0.1);
    v["bodies"]["rod"]["inertia"] = json!(-1.0);
    assert_eq!(invalid(&v).0, "bodies.rod.inertia");
    let mut v = rod(0.1);
    v["joints"][0]["node"] = json!(0);
    let (loc, m) = invalid(&v);
    assert_eq!(loc, "joints[0].node");
    assert!(m.contains("rigid body"), "{m}");
    let mut v = rod(0.1);
    v["joints"][0]["point"] = json!([0.5, 0.0]);
    let (loc, m) = invalid(&v);
    assert_eq!(loc, "joints[0].ground");
    assert!(m.contains("violated"), "{m}");
    let mut v = rod(0.1);
    v["joints"] = json!([{"type": "clamp", "body": "rod", "node": 0}]);
    assert!(invalid(&v).1.contains("beam nodes only"));
    let mut v = rod(0.1);
    v["loads"] = json!([{"type": "point", "body": "rod", "node": 0, "force": [1.0, 0.0]}]);
    assert!(invalid(&v).1.contains("rigid body"));
    let mut v = rod(0.1);
    v["loads"] = json!([{"type": "torque", "body": "nobody", "torque": 1.0}]);
    assert_eq!(invalid(&v).0, "loads[0].body");
    let mut v = rod(0.1);
    v["joints"].as_array_mut().unwrap().push(json!(
        {"type": "revolute", "body": "rod", "point": [-0.5, 0.0], "ground": [0.0, 0.0]}));
    match Model::from_scene(&scene(&v)) {
        Err(Error::OverConstrained { location, .. }) => assert_eq!(location, "joints[1]"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn free_rigid_body_under_force_and_torque_follows_the_closed_form() {
    // No joints, no gravity: x = F t^2 / (2 m), theta = tau t^2 / (2 J);
    // the trapezoidal rule is exact for constant accelerations.
    let (f, tau, m, j) = (3.0, 0.5, 2.0, 0.25);
    let v = json!({
        "bodies": {"block": {"type": "rigid", "position": [0.0, 0.0], "mass": m, "inertia": j}},
        "loads": [{"type": "point", "body": "block", "force": [f, 0.0]},
                  {"type": "torque", "body": "block", "torque": tau}],
        "sensors": {"c": {"body": "block"}, "p": {"body": "block", "point": [0.1, 0.0]}},
        "solver": {"end_time": 1.0, "step": 1e-2, "newmark": {"beta": 0.25, "gamma": 0.5}}
    });
    let s = scene(&v);
    assert!(Model::from_scene(&s).unwrap().rows.is_empty());
    let run = simulation::run(&s).unwrap();
    let t = 1.0;
    let (x, th) = (f * t * t / (2.0 * m), tau * t * t / (2.0 * j));
    let c = run.trajectory.sensor("c").unwrap().last().copied().unwrap();
    let p = run.trajectory.sensor("p").unwrap().last().copied().unwrap();
    assert!(
        (c[0] - x).abs() < 1e-9 && c[1].abs() < 1e-12,
        "{c:?} vs {x}"
    );
    assert!(
        (p[0] - (x + 0.1 * th.cos())).abs() < 1e-9 && (p[1] - 0.1 * th.sin()).abs() < 1e-9,
        "{p:?}"
    );
}

/// Two rods of length `l / 2` and mass `mass / 2` welded end to end,
/// pinned at the origin, released at rest `theta0` from the downward
/// vertical; sensor `com` at the weld (the whole rod's centre of mass).
fn welded_rods(l: f64, mass: f64, theta0: f64) -> Value {
    let phi = -std::f64::consts::FRAC_PI_2 + theta0;
    let (c, s) = (phi.cos(), phi.sin());
    let half = |k: f64| [k * 0.25 * l * c, k * 0.25 * l * s];
    let (m, j) = (mass / 2.0, mass / 2.0 * (l / 2.0).powi(2) / 12.0);
    json!({
        "gravity": [0.0, -G],
        "bodies": {
            "upper": {"type": "rigid", "position": half(1.0), "angle": phi, "mass": m, "inertia": j},
            "lower": {"type": "rigid", "position": half(3.0), "angle": phi, "mass": m, "inertia": j}
        },
        "joints": [
            {"type": "revolute", "body": "upper", "point": [-0.25 * l, 0.0], "ground": [0.0, 0.0]},
            {"type": "weld", "body": "lower", "point": [-0.25 * l, 0.0], "to": {"body": "upper", "point": [0.25 * l, 0.0]}}
        ],
        "sensors": {"com": {"body": "upper", "point": [0.25 * l, 0.0]}}
    })
}

#[test]
fn two_welded_half_rods_swing_as_one_rod() {
    // Two rods of L/2 welded end to end: one rod of length L, so the
    // compound pendulum's period.
    let mut v = welded_rods(L, MASS, 0.01);
    v["solver"] = json!({"end_time": 5.0, "step": 1e-3, "newmark": {"beta": 0.25, "gamma": 0.5}});
    let run = simulation::run(&scene(&v)).unwrap();
    let exact = 2.0 * std::f64::consts::PI * (2.0 * L / (3.0 * G)).sqrt();
    let p = period(&run);
    assert!(((p - exact) / exact).abs() < 1e-4, "period {p} vs {exact}");
    assert!(run.max_constraint_violation < 1e-9);
}

#[test]
fn welded_rods_iterate_alike_at_every_scale() {
    // The welded rods of the test above, released at 0.5 rad, at 1 mm, 1 m
    // and 1 km (k = 2^-10, 1, 2^10; masses as k^3, time as sqrt(k)): the same dimensionless
    // problem. The weld's angle row has a moment as its multiplier; the
    // convergence test measures it over the position stiffness and the
    // model's size squared, so it is a pure number. (Over the size once,
    // it grew with k: at 1 km Newton stopped early, 2740 iterations
    // against 4900, and the centre of mass left the others by 1.1e-4 of
    // L.)
    let mut reference: Option<(usize, [f64; 2])> = None;
    // Powers of two: every input scales exactly.
    for k in [2f64.powi(-10), 1.0, 2f64.powi(10)] {
        let l = L * k;
        let mut v = welded_rods(l, MASS * k.powi(3), 0.5);
        v["solver"] = json!({"end_time": 2.0 * k.sqrt(), "step": 1e-3 * k.sqrt()});
        let run = simulation::run(&scene(&v)).unwrap();
        let last = *run.trajectory.sensor("com").unwrap().last().unwrap();
        let relative = [last[0] / l, last[1] / l];
        match reference {
            None => reference = Some((run.stats.newton_iterations, relative)),
            Some((its, r)) => {
                assert_eq!(run.stats.newton_iterations, its, "k = {k}");
                let diff = (r[0] - relative[0]).hypot(r[1] - relative[1]);
                assert!(diff < 1e-10, "k = {k}: {diff:e} of L");
            }
        }
    }
}

#[test]
fn a_rigid_body_welded_to_the_ground_stays_put() {
    let mut v = rod(0.3);
    v["joints"][0]["type"] = json!("weld");
    let run = simulation::run(&scene(&v)).unwrap();
    let tip = run.trajectory.sensor("tip").unwrap();
    let moved = tip
        .iter()
        .map(|p| (p[0] - tip[0][0]).hypot(p[1] - tip[0][1]))
        .fold(0.0, f64::max);
    assert!(moved < 1e-12, "{moved:e}");
    // A second weld of the same body is redundant.
    v["joints"]
        .as_array_mut()
        .unwrap()
        .push(json!({"type": "weld", "body": "rod", "point": [0.5, 0.0], "ground": tip[0]}));
    match Model::from_scene(&scene(&v)) {
        Err(Error::OverConstrained { location, message }) => {
            assert_eq!(location, "joints[1]");
            assert!(message.contains("orientation"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn beams_welded_end_to_end_deflect_as_one_cantilever() {
    // Two 0.5 m beams, clamped and welded: the static tip of a 1 m
    // cantilever, q L^4 / (8 E I).
    let beam = |x0: f64| {
        json!({"type": "ancf_beam", "start": [x0, 0.0], "end": [x0 + 0.5, 0.0], "elements": 5,
        "density": 8030.0, "youngs_modulus": 193e9, "section": {"circle": 0.02}})
    };
    let v = json!({
        "gravity": [0.0, -9.8],
        "bodies": {"a": beam(0.0), "b": beam(0.5)},
        "joints": [{"type": "clamp", "body": "a", "node": 0},
                   {"type": "weld", "body": "b", "node": 0, "to": {"body": "a", "node": -1}}],
        "sensors": {"tip": {"body": "b", "node": -1}}
    });
    let eq = simulation::solve_static(&scene(&v)).unwrap();
    let exact = flexmb::samples::cantilever_exact_tip();
    let tip = eq.sensor("tip").unwrap()[1];
    assert!(((tip - exact) / exact).abs() < 1e-5, "{tip:e} vs {exact:e}");
}
