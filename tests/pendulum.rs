//! The paper's flexible pendulum (section 3.2): joint drift, convergence of
//! the tip position under mesh and step refinement, and the clear failure
//! of the one-element model.

use flexmb::{Error, samples, simulation};

fn tip_at(n: usize, h: f64, t: f64) -> [f64; 2] {
    let mut s = samples::pendulum(n);
    s.solver.step = h;
    s.solver.end_time = t;
    let run = simulation::run(&s).unwrap();
    *run.trajectory.sensor("tip").unwrap().last().unwrap()
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[test]
fn joint_does_not_drift() {
    for n in [10, 30] {
        let run = simulation::run(&samples::pendulum(n)).unwrap();
        assert!(
            run.max_constraint_violation < 1e-9,
            "n = {n}: {:e} m",
            run.max_constraint_violation
        );
        // The pendulum really swings: the tip passes below the pivot.
        let tip = run.trajectory.sensor("tip").unwrap();
        assert!(tip.iter().any(|p| p[1] < -0.9));
    }
}

#[test]
fn tip_converges_under_mesh_refinement() {
    let p: Vec<[f64; 2]> = [5, 10, 20, 40]
        .iter()
        .map(|&n| tip_at(n, 1e-3, 1.0))
        .collect();
    let d: Vec<f64> = p.windows(2).map(|w| distance(w[0], w[1])).collect();
    // Successive differences shrink: the mesh sequence converges.
    assert!(d[1] < 0.7 * d[0] && d[2] < 0.7 * d[1], "differences {d:?}");
    assert!(d[2] < 2e-3, "differences {d:?}");
}

#[test]
fn tip_converges_under_step_refinement() {
    let p: Vec<[f64; 2]> = [4e-3, 2e-3, 1e-3, 5e-4]
        .iter()
        .map(|&h| tip_at(10, h, 1.0))
        .collect();
    let d: Vec<f64> = p.windows(2).map(|w| distance(w[0], w[1])).collect();
    // gamma = 0.6 makes Newmark first order: halving h halves the error,
    // so successive differences fall by ~2.
    for w in d.windows(2) {
        let ratio = w[0] / w[1];
        assert!(ratio > 1.6 && ratio < 2.6, "differences {d:?}");
    }
}

#[test]
fn one_element_soft_pendulum_fails_clearly() {
    // The paper reports that the one-element linear model diverges. Here it
    // stretches beyond the model's strain bound and the run stops.
    let err = simulation::run(&samples::pendulum(1)).unwrap_err();
    match &err {
        Error::StrainLimit {
            at,
            body,
            element,
            strain,
            limit,
        } => {
            assert_eq!((body.as_str(), *element), ("beam", 0));
            assert!(at.time > 0.0 && at.time < 2.0 && at.step > 0);
            assert!(strain.abs() > *limit);
        }
        other => panic!("expected a strain-limit error, got {other:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("t = ") && msg.contains("step") && msg.contains("'beam'"),
        "{msg}"
    );
}

/// Tip positions at 0.05, 0.1, ..., 0.5 s of the n = 10 pendulum
/// integrated by generalized-alpha with step `h`.
fn generalized_alpha_tips(h: f64) -> Vec<[f64; 2]> {
    let mut s = samples::pendulum(10);
    s.solver.generalized_alpha = Some(flexmb::scene::GeneralizedAlphaDef { rho_inf: 0.9 });
    s.solver.step = h;
    s.solver.end_time = 0.5;
    let run = simulation::run(&s).unwrap();
    assert!(
        run.max_constraint_violation < 1e-9,
        "h = {h}: joint drift {:e} m",
        run.max_constraint_violation
    );
    (1..=10)
        .map(|k| run.trajectory.position_at("tip", 0.05 * k as f64).unwrap())
        .collect()
}

#[test]
fn generalized_alpha_is_second_order_on_the_constrained_pendulum() {
    // Index-3 DAE with a pin: Arnold and Bruls (2007) prove second order
    // in the positions for this form of the method. The error is the
    // largest tip distance over ten instants to a run at h = 1.25e-4 s;
    // the order the least-squares slope of log(error) over four steps
    // (measured: 6.0e-4 ... 1.0e-5 m, order 1.95; per halving 3.2, 4.0, 4.6).
    let reference = generalized_alpha_tips(1.25e-4);
    let steps = [4e-3, 2e-3, 1e-3, 5e-4];
    let errors: Vec<f64> = steps
        .iter()
        .map(|&h| {
            generalized_alpha_tips(h)
                .iter()
                .zip(&reference)
                .map(|(&a, &b)| distance(a, b))
                .fold(0.0, f64::max)
        })
        .collect();
    let (x, y): (Vec<f64>, Vec<f64>) = steps
        .iter()
        .zip(&errors)
        .map(|(h, e)| (h.ln(), e.ln()))
        .unzip();
    let (mx, my) = (x.iter().sum::<f64>() / 4.0, y.iter().sum::<f64>() / 4.0);
    let order = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - mx) * (b - my))
        .sum::<f64>()
        / x.iter().map(|a| (a - mx).powi(2)).sum::<f64>();
    assert!(
        (order - 2.0).abs() < 0.25,
        "errors {errors:?}: order {order}"
    );
}

/// Modified Newton's refresh rule (`integrator::THETA_REFRESH`) keeps a
/// matrix that stays good and renews one that goes stale, without moving
/// the result off full Newton's by more than the tolerance allows.
#[test]
fn modified_newton_keeps_a_good_matrix_and_renews_a_stale_one() {
    use flexmb::integrator::REFRESH_COST;
    use flexmb::scene::JacobianDef;
    // The steel cantilever at tol 1e-8 converges in one or two iterations
    // a step all along: 3 LUs in 2000 steps at n = 10 (measured, the
    // initial acceleration's included), where a rule that counted its
    // two-iteration steps as staleness took 41 at n = 120.
    let mut s = samples::cantilever(10);
    s.solver.tolerance = 1e-8;
    let run = simulation::run(&s).unwrap();
    assert!(run.stats.factorizations <= 5, "{:?}", run.stats);
    // The swinging n = 10 pendulum's matrix goes stale within tens of
    // steps: iterations + REFRESH_COST LUs per step measured 4.11 (3.52,
    // 124 LUs), against 4.65 (4.39, 54 LUs) when refreshing only at a
    // contraction rate of 0.3.
    let reuse = simulation::run(&samples::pendulum(10)).unwrap();
    let stats = reuse.stats;
    let cost = (stats.newton_iterations as f64 + REFRESH_COST * stats.factorizations as f64)
        / stats.steps as f64;
    assert!(cost < 4.4, "{cost}: {stats:?}");
    let mut full = samples::pendulum(10);
    full.solver.jacobian = JacobianDef::Full;
    let full = simulation::run(&full).unwrap();
    // Both stop at increments below 1e-10 of the 1 m beam; the 2000
    // steps' remaining errors are of that order each.
    for t in [1.0, 2.0] {
        let (a, b) = (
            reuse.trajectory.position_at("tip", t).unwrap(),
            full.trajectory.position_at("tip", t).unwrap(),
        );
        assert!(distance(a, b) < 1e-7, "t = {t}: {a:?} against {b:?}");
    }
}

#[test]
fn statics_of_the_horizontal_pendulum_is_an_error_not_its_initial_state() {
    // A pinned rod held horizontal has no static equilibrium near its
    // initial state: full load diverges (the free rotation), and the
    // halved load must start from a fresh matrix. Reusing the one
    // factorised at the diverged iterate gave an increment of 3e-9 below
    // the tolerance 1e-8 in one iteration: "converged" at the horizontal
    // rod, tip at -9.5e-9 m.
    let scene = flexmb::Scene::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenes/pendulum_generalized_alpha.json"
    ))
    .unwrap();
    match simulation::solve_static(&scene) {
        Err(e @ Error::NoEquilibrium { load_factor, .. }) => {
            assert!(load_factor < 1.0);
            // Statics has no time or step to speak of.
            let text = e.to_string();
            assert!(
                text.contains("in statics") && !text.contains("t = ") && !text.contains("step"),
                "{text}"
            );
        }
        Err(e) => panic!("expected no equilibrium, got {e}"),
        Ok(e) => panic!(
            "statics claims an equilibrium in {} iterations",
            e.stats.newton_iterations
        ),
    }
}

/// A rigid pendulum started off its hanging equilibrium has one, and
/// statics finds it: statics starts from the multipliers that hold the
/// load at rest, so the pin's reaction, through the joint's curvature,
/// gives the first tangent the weight's restoring stiffness (from zero
/// multipliers that tangent was singular, and every rigid pendulum failed
/// statics). Against closed forms: the bar hangs straight down and the
/// pin carries its weight `m g`. A beam pinned by a node has a linear
/// joint (no curvature): its restoring stiffness is the tension's, zero
/// in the unstressed start, so statics finds it hanging only from near
/// its equilibrium: started straight down, its tip is stretched by its own
/// weight, `rho g L^2 / (2 E)` (1.8e-7 m for steel), in both formulations.
#[test]
fn statics_finds_a_pendulum_hanging() {
    use flexmb::prelude::*;
    let (g, theta) = (9.81, 0.3_f64);
    let off = [theta.sin(), -theta.cos()]; // 1 m from the pin, 0.3 rad off hanging
    let mut b = SceneBuilder::new();
    let bar = b.add(BarBuilder::with_mass([0.0, 0.0], off, 2.0).name("bar"));
    let pin = b.revolute(bar.start(), Ground.at([0.0, 0.0]));
    b.sensor("tip", bar.end()).reaction_sensor("pin", pin);
    b.gravity([0.0, -g]);
    let eq = simulation::solve_static(&b.build().unwrap()).unwrap();
    let tip = eq.sensor("tip").unwrap();
    assert!(distance(tip, [0.0, -1.0]) < 1e-9, "rigid tip {tip:?}");
    let fy = eq.values.iter().find(|(n, _)| n == "pin.fy").unwrap().1;
    assert!(
        (fy.abs() - 2.0 * g).abs() < 1e-9 * 2.0 * g,
        "pin reaction {fy}"
    );

    for formulation in [FormulationDef::LinearStiffness, FormulationDef::Nonlinear] {
        let mut b = SceneBuilder::new();
        let beam = BeamBuilder::new([0.0, 0.0], [0.0, -1.0], 10, STEEL, SectionDef::circle(0.02));
        let beam = b.add(beam.formulation(formulation).name("beam"));
        b.revolute(beam.start(), Ground.at([0.0, 0.0]));
        b.sensor("tip", beam.end()).gravity([0.0, -g]);
        let eq = simulation::solve_static(&b.build().unwrap()).unwrap();
        let tip = eq.sensor("tip").unwrap();
        let stretch = STEEL.density * g / (2.0 * STEEL.youngs_modulus);
        // The stretch to 1e-3 of itself (a bar under its own weight is
        // exact at the nodes), the direction to round-off.
        assert!(tip[0].abs() < 1e-12, "{formulation:?}: tip {tip:?}");
        assert!(
            (-tip[1] - 1.0 - stretch).abs() < 1e-3 * stretch,
            "{formulation:?}: tip {tip:?}, stretch {stretch:e}"
        );
    }
}
