//! Messages of failed solves on the cases users tried (issue 13, part 5):
//! a singular iteration matrix names the bodies and coordinates of its
//! null space, statics speaks neither of time nor of steps, and "held by
//! a joint" is said only where a null space exists.

use flexmb::error::{At, Cause};
use flexmb::scene::{BodyDef, FormulationDef, ScalesDef, SensorDef};
use flexmb::{Error, Scene, samples, simulation};

/// A scene of one body `mass` (`body`: its definition's JSON), `joints`,
/// gravity and a sensor at it.
fn one_body(body: &str, joints: &str) -> Scene {
    Scene::from_json(&format!(
        r#"{{"gravity": [0.0, -9.8], "bodies": {{"mass": {body}}}, "joints": {joints},
            "sensors": {{"c": {{"body": "mass"}}}},
            "solver": {{"end_time": 0.1, "step": 1e-3}}}}"#
    ))
    .unwrap()
}

const RIGID: &str = r#"{"type": "rigid", "position": [0.3, 0.2], "mass": 2.0, "inertia": 0.1}"#;
const POINT: &str = r#"{"type": "point_mass", "position": [0.3, 0.2], "mass": 2.0}"#;
const PIN: &str = r#"[{"type": "revolute", "body": "mass", "ground": [0.3, 0.2]}]"#;

/// Statics has no time or step to speak of.
fn assert_static_wording(text: &str) {
    assert!(!text.contains("t = ") && !text.contains("step"), "{text}");
}

#[test]
fn a_free_rigid_body_in_statics_names_its_three_free_coordinates() {
    // No joint and a constant weight: the static tangent is zero, all
    // three coordinates are free.
    let e = simulation::solve_static(&one_body(RIGID, "[]")).unwrap_err();
    let text = e.to_string();
    assert!(
        matches!(&e, Error::Singular { cause: Cause::NullSpace(p), .. } if p.len() == 1),
        "{e:?}"
    );
    assert_eq!(
        text,
        "singular iteration matrix in statics: body 'mass' can translate freely along x, \
         translate freely along y and rotate freely: no joint or force holds it"
    );
    assert_static_wording(&text);
    assert_static_wording(e.hint());
    assert!(e.hint().contains("hold each free motion"), "{}", e.hint());
}

#[test]
fn a_rigid_body_pinned_at_its_centre_has_a_free_angle_in_statics() {
    let e = simulation::solve_static(&one_body(RIGID, PIN)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "singular iteration matrix in statics: body 'mass' can rotate freely: no joint or \
         force holds its angle"
    );
    // Dynamics is well posed: its inertia holds the angle.
    let run = simulation::run(&one_body(RIGID, PIN)).unwrap();
    let c = run
        .trajectory
        .sensor("c")
        .unwrap()
        .last()
        .unwrap()
        .to_owned();
    assert!(
        (c[0] - 0.3).abs() < 1e-12 && (c[1] - 0.2).abs() < 1e-12,
        "{c:?}"
    );
}

#[test]
fn a_point_mass_pinned_at_its_centre_is_an_equilibrium() {
    // A point mass has no angle: the pin holds both of its coordinates,
    // and the weight goes to the pin. Nothing is singular.
    let mut scene = one_body(POINT, PIN);
    scene
        .sensors
        .insert("pin".to_string(), SensorDef::Reaction(0));
    let eq = simulation::solve_static(&scene).unwrap();
    assert_eq!(eq.sensor("c").unwrap(), [0.3, 0.2]);
    // The pin carries the weight m g = 19.6 N upwards.
    let reaction: Vec<f64> = eq
        .values
        .iter()
        .filter(|(k, _)| k.starts_with("pin."))
        .map(|(_, v)| *v)
        .collect();
    assert_eq!(reaction.len(), 2, "{:?}", eq.values);
    assert!(reaction[0].abs() < 1e-12, "{reaction:?}");
    assert!((reaction[1] - 19.6).abs() < 1e-12, "{reaction:?}");
}

#[test]
fn a_soft_pinned_beam_in_statics_is_a_null_space_not_ill_conditioning() {
    // The paper's pendulum (E = 193e5 Pa, itself the cantilever's steel
    // x 1e-4) at E x 1e-4 again, pinned at (0, 0) and held horizontal:
    // its rotation about the pin has no stiffness, so the tangent is
    // singular to round-off (Newton's first increment ~1e14 of the
    // model's size), whatever the stiffness. Both scalings.
    for scales in [ScalesDef::None, ScalesDef::Paper] {
        let mut scene = samples::pendulum(10);
        for body in scene.bodies.values_mut() {
            if let BodyDef::AncfBeam { youngs_modulus, .. } = body {
                *youngs_modulus *= 1e-4;
            }
        }
        scene.solver.scales = scales;
        let e = simulation::solve_static(&scene).unwrap_err();
        let text = e.to_string();
        assert!(
            matches!(
                &e,
                Error::NoEquilibrium {
                    cause: Cause::NullSpace(_),
                    ..
                }
            ),
            "{scales:?}: {e:?}"
        );
        assert!(
            text.ends_with(
                "; the tangent at load factor 0 is singular: body 'beam' can rotate freely \
                 about (0, 0): no joint or force holds it"
            ),
            "{scales:?}: {text}"
        );
        assert_static_wording(&text);
        assert_static_wording(e.hint());
        assert!(e.hint().contains("held by a joint"), "{}", e.hint());
    }
}

#[test]
fn a_finely_meshed_soft_pendulum_names_its_free_rotation_too() {
    // 2500 elements, 10 004 unknowns: beyond the dense SVD, by inverse
    // iteration, whose bending modes near 1e-12 of the stiffest must not
    // hide the free rotation (1.2 s here, most of it statics' own).
    let mut scene = samples::pendulum(2500);
    for body in scene.bodies.values_mut() {
        if let BodyDef::AncfBeam { youngs_modulus, .. } = body {
            *youngs_modulus *= 1e-4;
        }
    }
    let text = simulation::solve_static(&scene).unwrap_err().to_string();
    assert!(
        text.ends_with(
            "is singular: body 'beam' can rotate freely about (0, 0): no joint or force holds it"
        ),
        "{text}"
    );
}

#[test]
fn a_double_pendulum_in_statics_is_a_mechanism_of_two_bodies() {
    let scene = Scene::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenes/double_pendulum.json"
    ))
    .unwrap();
    let e = simulation::solve_static(&scene).unwrap_err();
    let text = e.to_string();
    assert!(
        text.contains(
            "is singular: bodies 'beam', 'link' can move freely together in 2 independent ways \
             (a mechanism; one: "
        ),
        "{text}"
    );
    assert_static_wording(&text);
    assert!(e.hint().contains("held by a joint"), "{}", e.hint());
}

#[test]
fn a_soft_cantilever_in_statics_converges() {
    // The cantilever at E x 1e-4 (q L^3 / EI = 163) is not singular: its
    // clamp holds every rigid motion. It hangs nearly vertical; the
    // linear stiffness model and the nonlinear cable agree on its tip.
    let tip = |model: FormulationDef| {
        let mut scene = samples::cantilever(30);
        for body in scene.bodies.values_mut() {
            if let BodyDef::AncfBeam {
                youngs_modulus,
                formulation,
                ..
            } = body
            {
                *youngs_modulus *= 1e-4;
                *formulation = model;
            }
        }
        simulation::solve_static(&scene)
            .unwrap()
            .sensor("tip")
            .unwrap()
    };
    let (linear, cable) = (
        tip(FormulationDef::LinearStiffness),
        tip(FormulationDef::Nonlinear),
    );
    assert!(linear[1] < -0.9, "{linear:?}");
    assert!(
        (linear[0] - cable[0]).abs() < 2e-3 && (linear[1] - cable[1]).abs() < 2e-3,
        "{linear:?} against {cable:?}"
    );
}

#[test]
fn conditioning_messages_give_the_figure_and_no_joint_hint() {
    let e = Error::Singular {
        at: At::STATICS,
        reason: String::new(),
        cause: Cause::Conditioning { smallest: 2.5e-14 },
    };
    assert_eq!(
        e.to_string(),
        "singular iteration matrix in statics: no null space, ill-conditioned: smallest \
         relative singular value 2.5e-14 (condition number ~4.0e13)"
    );
    assert!(e.hint().contains("\"scales\""), "{}", e.hint());
    assert!(!e.hint().contains("joint"), "{}", e.hint());
    assert_static_wording(e.hint());
    let dynamic = Error::Singular {
        at: At::step(0.25, 250),
        reason: String::new(),
        cause: Cause::Conditioning { smallest: 2.5e-14 },
    };
    assert!(
        dynamic.hint().contains("a smaller step"),
        "{}",
        dynamic.hint()
    );
    let e = Error::NoEquilibrium {
        load_factor: 0.5,
        reason: "Newton did not converge".to_string(),
        cause: Cause::Conditioning { smallest: 1e-3 },
    };
    assert!(e.to_string().ends_with(
        "; the tangent at load factor 0.5: no null space, well-conditioned: smallest relative \
         singular value 1.0e-3 (condition number ~1.0e3)"
    ));
    assert!(!e.hint().contains("joint"), "{}", e.hint());
}
