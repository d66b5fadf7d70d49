//! Assembly from rough placements (`"solver": {"assemble": true}`): a
//! four-bar placed off its joints is moved onto them rigidly and then runs
//! the rigid four-bar's closed-form kinematics; without the flag the same
//! scene is rejected; a loop that cannot close is named; a consistent
//! scene is left alone, bitwise; a beam moved onto its joints stays
//! unstressed.
//!
//! The four-bar: ground pivots `A = (0, 0)` and `D = (1, 0)`, a crank of
//! `a = 0.3 m` driven at `2 pi rad/s` from `theta_0 = 0.5 rad`, a coupler
//! of `b = 1 m`, a rocker of `c = 0.8 m` (a Grashof crank-rocker: `a + b
//! <= c + D`, the crank turns fully). Its reference is the circle
//! intersection: the coupler-rocker pin `C` at distance `b` from the crank
//! pin `B` and `c` from `D`, on the branch of the assembled state.

use std::f64::consts::PI;
use std::process::Command;

use flexmb::scene::Scene;
use flexmb::{Error, Model, simulation};
use serde_json::{Value, json};

const A: [f64; 2] = [0.0, 0.0];
const D: [f64; 2] = [1.0, 0.0];
const CRANK: f64 = 0.3;
const COUPLER: f64 = 1.0;
const ROCKER: f64 = 0.8;
const THETA0: f64 = 0.5;
const OMEGA: f64 = 2.0 * PI;

fn add(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] + b[0], a[1] + b[1]]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn mid(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]
}

fn angle(v: [f64; 2]) -> f64 {
    v[1].atan2(v[0])
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = sub(a, b);
    d[0].hypot(d[1])
}

/// The crank pin at crank angle `theta`.
fn crank_pin(theta: f64) -> [f64; 2] {
    add(A, [CRANK * theta.cos(), CRANK * theta.sin()])
}

/// The coupler-rocker pin: the intersection of the circles of radius `b`
/// about `p` and `c` about `D`, on the side `side` (+1: left of `p -> D`).
fn circle_intersection(p: [f64; 2], b: f64, c: f64, side: f64) -> [f64; 2] {
    let pd = sub(D, p);
    let l = pd[0].hypot(pd[1]);
    let along = (b * b - c * c + l * l) / (2.0 * l);
    let across = (b * b - along * along).sqrt();
    let (u, n) = ([pd[0] / l, pd[1] / l], [-pd[1] / l, pd[0] / l]);
    [
        p[0] + along * u[0] + side * across * n[0],
        p[1] + along * u[1] + side * across * n[1],
    ]
}

/// The four-bar's rocker angle (rad) at crank angle `theta` with a
/// coupler of length `coupler` between its pins, on the upper branch.
fn rocker_angle(theta: f64, coupler: f64) -> f64 {
    let b = crank_pin(theta);
    angle(sub(circle_intersection(b, coupler, ROCKER, 1.0), D))
}

/// A rigid bar of `length` (1 kg/m) from `p` to `q`; `offset` moves it.
fn bar(p: [f64; 2], q: [f64; 2], offset: [f64; 2]) -> Value {
    let length = distance(p, q);
    json!({"type": "rigid", "position": add(mid(p, q), offset), "angle": angle(sub(q, p)),
           "mass": length, "inertia": length.powi(3) / 12.0})
}

/// A steel coupler beam from `p` to `q` (4 elements, 2 cm radius).
fn beam(p: [f64; 2], q: [f64; 2]) -> Value {
    json!({"type": "ancf_beam", "start": p, "end": q, "elements": 4, "density": 7850.0,
           "youngs_modulus": 2e11, "section": {"circle": 0.02}})
}

/// The four-bar at crank angle `THETA0` on the branch above `B -> D`,
/// its rocker moved by `rocker_off` and its coupler (a beam when
/// `flexible`) by `coupler_off`; a 1 s run, assembled when `assemble`.
fn four_bar(flexible: bool, rocker_off: [f64; 2], coupler_off: [f64; 2], assemble: bool) -> Scene {
    let b = crank_pin(THETA0);
    let c = circle_intersection(b, COUPLER, ROCKER, 1.0);
    let coupler = if flexible {
        beam(add(b, coupler_off), add(c, coupler_off))
    } else {
        bar(b, c, coupler_off)
    };
    let (coupler_b, coupler_c) = if flexible {
        (json!({"node": 0}), json!({"node": -1}))
    } else {
        (
            json!({"point": [-COUPLER / 2.0, 0.0]}),
            json!({"point": [COUPLER / 2.0, 0.0]}),
        )
    };
    // A revolute joint of the coupler's end `at` to `to`.
    let pin = |at: &Value, to: Value| {
        let mut j = json!({"type": "revolute", "body": "coupler", "to": to});
        for (k, v) in at.as_object().unwrap() {
            j[k] = v.clone();
        }
        j
    };
    let coupler_to_crank = pin(
        &coupler_b,
        json!({"body": "crank", "point": [CRANK / 2.0, 0.0]}),
    );
    let coupler_to_rocker = pin(
        &coupler_c,
        json!({"body": "rocker", "point": [ROCKER / 2.0, 0.0]}),
    );
    let v = json!({
        "bodies": {
            "crank": bar(A, b, [0.0, 0.0]),
            "coupler": coupler,
            "rocker": bar(D, c, rocker_off),
        },
        "joints": [
            {"type": "revolute", "body": "crank", "point": [-CRANK / 2.0, 0.0], "ground": A},
            {"type": "driver", "body": "crank", "coordinate": "angle", "speed": OMEGA},
            coupler_to_crank,
            coupler_to_rocker,
            {"type": "revolute", "body": "rocker", "point": [-ROCKER / 2.0, 0.0], "ground": D},
        ],
        "sensors": {
            "crank": {"body": "crank", "quantity": "angle"},
            "rocker": {"body": "rocker", "quantity": "angle"},
            "b": {"body": "crank", "point": [CRANK / 2.0, 0.0]},
            "c": {"body": "rocker", "point": [ROCKER / 2.0, 0.0]},
            "strain": {"energy": "strain"},
        },
        "solver": {"end_time": 1.0, "step": 1e-3, "assemble": assemble},
    });
    Scene::from_json(&v.to_string()).unwrap_or_else(|e| panic!("{e}\n{v:#}"))
}

/// The rocker placed 5 cm off its joints: 3 cm right, 4 cm down.
const ROCKER_OFF: [f64; 2] = [0.03, -0.04];

/// The one warning of a run that assembled, and the bodies it names.
fn assembly_warning(run: &simulation::Run) -> &str {
    let w: Vec<&String> = run
        .warnings
        .iter()
        .filter(|w| w.contains("solver.assemble"))
        .collect();
    assert_eq!(w.len(), 1, "one assembly warning: {:?}", run.warnings);
    w[0]
}

/// The largest difference (rad) between the run's rocker angle and the
/// closed form at the run's crank angle, with the coupler's length at each
/// sample given by `coupler(k)`.
fn closed_form_error(run: &simulation::Run, coupler: impl Fn(usize) -> f64) -> f64 {
    let t = &run.trajectory;
    let (crank, rocker) = (t.channel("crank").unwrap(), t.channel("rocker").unwrap());
    (0..crank.len())
        .map(|k| {
            let d = rocker[k] - rocker_angle(crank[k], coupler(k));
            // The sensor's angle is continuous: compare modulo 2 pi.
            (d - (2.0 * PI) * (d / (2.0 * PI)).round()).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_rocker_placed_5_cm_off_assembles_and_runs_the_closed_form() {
    let run = simulation::run(&four_bar(false, ROCKER_OFF, [0.0; 2], true)).unwrap();
    let w = assembly_warning(&run);
    // The crank is held by its pin and driver and the loop is rigid with
    // it: the rocker goes back to where it belongs, 5 cm, unturned; the
    // coupler, placed right, moves by round-off only, so is not listed.
    assert!(w.contains("'rocker' by 5.000e-2 m"), "{w}");
    assert!(!w.contains("coupler") && !w.contains("crank"), "{w}");
    // Over the 1 s run (one crank turn) the rocker follows the circle
    // intersection: Newton's tolerance of 1e-10 of the model's size (1.3 m)
    // leaves ~1e-10 m in the joints, which the loop turns into the
    // rocker's angle by at most 1 / (c sin mu) = 1.8 /m (transmission
    // angle mu >= 44 deg): 2e-10 rad, within 1e-9.
    assert_eq!(run.trajectory.times.len(), 1001);
    let last = *run.trajectory.channel("crank").unwrap().last().unwrap();
    assert!(
        (last - (THETA0 + OMEGA)).abs() < 1e-9,
        "one crank turn: {last}"
    );
    let error = closed_form_error(&run, |_| COUPLER);
    assert!(
        error < 1e-9,
        "rocker angle off the closed form by {error:.3e} rad"
    );
}

#[test]
fn a_four_bar_with_a_flexible_coupler_assembles_and_runs_near_the_closed_form() {
    let run = simulation::run(&four_bar(true, ROCKER_OFF, [0.0; 2], true)).unwrap();
    let w = assembly_warning(&run);
    assert!(w.contains("'rocker' by 5.000e-2 m"), "{w}");
    assert!(!w.contains("coupler"), "{w}");
    // The steel coupler stretches and bends under the links' inertia: the
    // distance of its pins changes by `stretch`.
    let t = &run.trajectory;
    let (b, c) = (t.sensor("b").unwrap(), t.sensor("c").unwrap());
    let chord = |k: usize| distance(b[k], c[k]);
    let stretch = (0..b.len())
        .map(|k| (chord(k) - COUPLER).abs())
        .fold(0.0, f64::max);
    // EA = 2.5e8 N against forces of ~1e2 N: strains of ~1e-6.
    assert!(
        stretch > 0.0 && stretch < 1e-5,
        "coupler stretch {stretch:.3e} m"
    );
    // With the coupler's length as it is at each sample, the closed form
    // holds as tightly as for rigid bars (the loop closes on the assembled
    // branch; the bound of the rigid test).
    let error = closed_form_error(&run, chord);
    assert!(
        error < 1e-9,
        "rocker angle off the closed form by {error:.3e} rad"
    );
    // Against the rigid closed form, the stretch moves the rocker by at
    // most 1 / (c sin mu) <= 1.8 rad/m of it (first order; mu >= 44 deg).
    let error = closed_form_error(&run, |_| COUPLER);
    let bound = 1e-9 + 1.8 * stretch;
    assert!(
        error < bound,
        "rocker angle off the rigid closed form by {error:.3e} rad, bound {bound:.3e}"
    );
}

#[test]
fn without_the_flag_a_rough_placement_is_rejected_with_a_pointer_to_assemble() {
    let e = Model::from_scene(&four_bar(false, ROCKER_OFF, [0.0; 2], false)).unwrap_err();
    let Error::InvalidScene { location, message } = &e else {
        panic!("{e:?}");
    };
    // The coupler-rocker pin is the first joint violated.
    assert_eq!(location, "joints[3].to", "{e}");
    assert!(message.contains(r#""assemble": true"#), "{e}");
}

#[test]
fn a_loop_that_cannot_close_names_its_joints_and_the_gap() {
    // A coupler of 0.4 m and a rocker of 0.3 m cannot reach across the
    // 0.751 m between the crank pin and D: each is placed pinned at its
    // outer end, pointing at the other, 0.051 m short.
    let b = crank_pin(THETA0);
    let bd = sub(D, b);
    let l = bd[0].hypot(bd[1]);
    let u = [bd[0] / l, bd[1] / l];
    let (coupler, rocker) = (0.4, 0.3);
    let c1 = add(b, [coupler * u[0], coupler * u[1]]);
    let c2 = sub(D, [rocker * u[0], rocker * u[1]]);
    let v = json!({
        "bodies": {
            "crank": bar(A, b, [0.0, 0.0]),
            "coupler": bar(b, c1, [0.0, 0.0]),
            "rocker": bar(D, c2, [0.0, 0.0]),
        },
        "joints": [
            {"type": "revolute", "body": "crank", "point": [-CRANK / 2.0, 0.0], "ground": A},
            {"type": "driver", "body": "crank", "coordinate": "angle", "speed": OMEGA},
            {"type": "revolute", "body": "coupler", "point": [-coupler / 2.0, 0.0],
             "to": {"body": "crank", "point": [CRANK / 2.0, 0.0]}},
            {"type": "revolute", "body": "coupler", "point": [coupler / 2.0, 0.0],
             "to": {"body": "rocker", "point": [-rocker / 2.0, 0.0]}},
            {"type": "revolute", "body": "rocker", "point": [rocker / 2.0, 0.0], "ground": D},
        ],
        "solver": {"assemble": true},
    });
    let gap = l - coupler - rocker;
    assert!((gap - 0.051).abs() < 1e-3);
    let e = Model::from_scene(&Scene::from_json(&v.to_string()).unwrap()).unwrap_err();
    let Error::InvalidScene { location, message } = &e else {
        panic!("{e:?}");
    };
    assert_eq!(location, "joints", "{e}");
    for j in [2, 3, 4] {
        assert!(
            message.contains(&format!("joints[{j}] (revolute)")),
            "joints[{j}] not named: {e}"
        );
    }
    assert!(message.contains("cannot all hold"), "{e}");
    // The joints' gaps at the closest pose add up to about the shortfall
    // (3 % more measured: the crank's pin and driver take their share
    // across the stretched line, not along it).
    let total: f64 = message
        .split("stay ")
        .nth(1)
        .and_then(|rest| rest.split(" m apart").next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("no gap in {e}"));
    assert!(
        (total / gap - 1.0).abs() < 0.1,
        "gap {total} m, short by {gap} m"
    );
}

#[test]
fn a_consistent_scene_is_unchanged_bitwise_with_the_flag() {
    for flexible in [false, true] {
        let on = Model::from_scene(&four_bar(flexible, [0.0; 2], [0.0; 2], true)).unwrap();
        let off = Model::from_scene(&four_bar(flexible, [0.0; 2], [0.0; 2], false)).unwrap();
        assert!(on.moved.is_empty() && on.assembly_warning().is_none());
        let bits = |m: &Model| m.q0.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&on), bits(&off), "flexible {flexible}");
        assert_eq!(on, off);
    }
}

#[test]
fn a_beam_coupler_placed_off_is_moved_rigidly_and_stays_unstressed() {
    // The coupler beam 3 cm right and 2 cm up of its pins, turned by 2 deg
    // about its midpoint.
    let mut v: Value =
        serde_json::from_str(&four_bar(true, [0.0; 2], [0.03, 0.02], true).to_json()).unwrap();
    let ends = ["start", "end"].map(|k| {
        let p = &v["bodies"]["coupler"][k];
        [p[0].as_f64().unwrap(), p[1].as_f64().unwrap()]
    });
    let centre = mid(ends[0], ends[1]);
    let (s, c) = 2f64.to_radians().sin_cos();
    for (k, p) in ["start", "end"].iter().zip(ends) {
        let r = sub(p, centre);
        v["bodies"]["coupler"][k] = json!(add(centre, [c * r[0] - s * r[1], s * r[0] + c * r[1]]));
    }
    let scene = Scene::from_json(&v.to_string()).unwrap();
    let model = Model::from_scene(&scene).unwrap();
    let w = model.assembly_warning().unwrap();
    assert!(
        w.contains("'coupler' by 3.606e-2 m and -2.000e0 deg"),
        "{w}"
    );
    assert!(!w.contains("rocker") && !w.contains("crank"), "{w}");
    // Its nodes, straight and evenly spaced, span the pins again.
    let beam = &model.beams[0];
    let b = crank_pin(THETA0);
    let c = circle_intersection(b, COUPLER, ROCKER, 1.0);
    let n = beam.elements;
    for k in 0..=n {
        let d = beam.node_dof(k);
        let s = k as f64 / n as f64;
        let expected = add(b, [s * (c[0] - b[0]), s * (c[1] - b[1])]);
        let node = [model.q0[d], model.q0[d + 1]];
        assert!(distance(node, expected) < 1e-12, "node {k}: {node:?}");
        let slope = [model.q0[d + 2], model.q0[d + 3]];
        assert!((slope[0].hypot(slope[1]) - 1.0).abs() < 1e-15);
    }
    // Its strain energy at the start of the run: round-off (1e-32 J
    // measured). A strain at the assembly tolerance, 1e-13 of the model's
    // 1.3 m over a 0.25 m element (5e-13), would store EA/2 eps^2 L =
    // 3e-17 J; one pin moved back alone, without the rigid motion, 1e5 J.
    let mut scene = scene;
    scene.solver.end_time = 1e-3;
    let run = simulation::run(&scene).unwrap();
    let energy = run.trajectory.channel("strain").unwrap()[0];
    assert!(energy.abs() < 1e-17, "strain energy {energy:e} J");
}

#[test]
fn a_driver_at_t_0_counts_as_a_joint() {
    // The crank placed at 0.45 rad, its driver starting at 0.5 rad: the
    // crank turns by 0.05 rad about its ground pin, and the rest, placed
    // for 0.5 rad, stays.
    let mut v: Value =
        serde_json::from_str(&four_bar(false, [0.0; 2], [0.0; 2], true).to_json()).unwrap();
    let placed = THETA0 - 0.05;
    v["bodies"]["crank"] = bar(A, crank_pin(placed), [0.0, 0.0]);
    v["joints"][1] = json!({"type": "driver", "body": "crank", "coordinate": "angle",
                            "polynomial": [THETA0, OMEGA]});
    let model = Model::from_scene(&Scene::from_json(&v.to_string()).unwrap()).unwrap();
    let crank = model.moved.iter().find(|m| m.body == "crank").unwrap();
    assert!((crank.rotation - 0.05).abs() < 1e-12, "{crank:?}");
    // Its centre moves along the chord of its 0.15 m radius about A.
    let chord = 2.0 * 0.15 * (0.025_f64).sin();
    assert!((crank.translation - chord).abs() < 1e-12, "{crank:?}");
    assert_eq!(model.moved.len(), 1, "{:?}", model.moved);
}

#[test]
fn the_shipped_rough_four_bar_runs_from_the_command_line_with_the_warning() {
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenes/four_bar_rough.json"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_flexmb"))
        .args(["run", scene, "--json"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    // Placed by hand to two decimals, the rocker 5 cm off: every body
    // moves, the rocker the most.
    let line = stderr
        .lines()
        .find(|l| l.starts_with("flexmb: warning: ") && l.contains("solver.assemble"))
        .unwrap_or_else(|| panic!("no assembly warning: {stderr}"));
    assert!(line.contains("'rocker' by 4."), "{line}");
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    let warnings = report["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("solver.assemble")),
        "{report:#}"
    );
}

#[test]
fn redundant_joints_assemble_and_are_then_rejected_as_redundant() {
    // A parallelogram with a third crank (redundant, but consistent), its
    // coupler placed 3 cm right and 2 cm up: J J^T is singular, the
    // regularised steps still close the loops, and the rank check names
    // the redundant pin as without the flag.
    let up = PI / 2.0;
    let crank = |x: f64| json!({"type": "rigid", "position": [x, 0.25], "angle": up, "mass": 1.0, "inertia": 0.25 / 12.0});
    let ground = |body: &str, x: f64| json!({"type": "revolute", "body": body, "point": [-0.25, 0.0], "ground": [x, 0.0]});
    let pin = |x: f64, to: &str| json!({"type": "revolute", "body": "coupler", "point": [x, 0.0], "to": {"body": to, "point": [0.25, 0.0]}});
    let v = json!({
        "bodies": {"c1": crank(0.0), "c2": crank(1.0), "c3": crank(0.5),
                   "coupler": {"type": "rigid", "position": [0.53, 0.52], "angle": 0.0, "mass": 1.0, "inertia": 1.0 / 12.0}},
        "joints": [ground("c1", 0.0), ground("c2", 1.0), pin(-0.5, "c1"), pin(0.5, "c2"),
                   ground("c3", 0.5), pin(0.0, "c3")],
        "solver": {"assemble": true},
    });
    let e = Model::from_scene(&Scene::from_json(&v.to_string()).unwrap()).unwrap_err();
    let Error::OverConstrained { location, message } = &e else {
        panic!("{e:?}");
    };
    assert_eq!(location, "joints[5]", "{e}");
    assert!(message.contains("redundant"), "{e}");
}
