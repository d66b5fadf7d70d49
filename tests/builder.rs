//! The scene builder fills the same serde types a scene file gives: its
//! scenes equal the shipped files' (and so run bit for bit alike), and
//! bad input is a clear error from `build()`, never a panic.

use flexmb::Error;
use flexmb::prelude::*;

/// examples/scenes/pendulum.json (the paper's flexible pendulum), built.
fn pendulum() -> SceneBuilder {
    let mut b = SceneBuilder::new();
    let rod = Material::new(8030.0, 1.93e7);
    let beam = b.add(
        BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 10, rod, SectionDef::circle(0.02)).name("beam"),
    );
    b.revolute(beam.start(), Ground.at([0.0, 0.0]));
    b.sensor("tip", beam.end()).sensor("middle", beam.node(5));
    b.solver(SolverDef {
        step_policy: StepPolicy::Scaled,
        scales: ScalesDef::Paper,
        ..SolverDef::default()
    });
    b.gravity([0.0, -9.8]).newmark(0.3025, 0.6);
    b
}

/// examples/scenes/double_pendulum.json (a rigid link carrying a steel
/// beam), built with the steel preset.
fn double_pendulum() -> SceneBuilder {
    let mut b = SceneBuilder::new();
    let link = b.add(BarBuilder::with_mass([0.0, 0.0], [0.5, 0.0], 1.0).name("link"));
    let beam = b.add(
        BeamBuilder::new([0.5, 0.0], [1.5, 0.0], 8, STEEL, SectionDef::circle(0.02)).name("beam"),
    );
    b.revolute(link.start(), Ground.at([0.0, 0.0]));
    b.revolute(beam.start(), link.end());
    b.sensor("elbow", link.end()).sensor("tip", beam.end());
    b.energy_sensor("energy", EnergyKind::Total);
    b.energy_sensor("kinetic", EnergyKind::Kinetic);
    b.energy_sensor("strain", EnergyKind::Strain);
    b.gravity([0.0, -9.81]).end_time(10.0).step(1e-3).hht(-0.01);
    b
}

/// examples/scenes/spring_mass.json (a block on a spring, on a guide).
fn spring_mass() -> SceneBuilder {
    let mut b = SceneBuilder::new();
    let block = BarBuilder::with_mass([0.9, 0.0], [1.1, 0.0], 2.0).inertia(0.01);
    let block = b.add(block.velocity([0.5, 0.0]).name("block"));
    let spring = b.spring_damper(block.centre(), Ground.at([0.0, 0.0]), 200.0, 2.0);
    b.prismatic(block.centre(), Ground.at([0.0, 0.0]), [1.0, 0.0]);
    b.sensor("block", block.centre());
    b.sensor_of("speed", block.centre(), Quantity::Velocity);
    b.force_sensor("tension", spring);
    b.energy_sensor("energy", EnergyKind::Total);
    b.end_time(2.0).hht(0.0);
    b
}

fn shipped(name: &str) -> Scene {
    Scene::from_file(&format!(
        "{}/examples/scenes/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// The two scenes' runs, shortened to `end_time`, are bitwise equal.
fn runs_alike(built: &Scene, file: &Scene, end_time: f64) {
    let (mut a, mut b) = (built.clone(), file.clone());
    a.solver.end_time = end_time;
    b.solver.end_time = end_time;
    let (a, b) = (simulation::run(&a).unwrap(), simulation::run(&b).unwrap());
    assert!(a.stats.steps > 100);
    let (a, b) = (&a.trajectory, &b.trajectory);
    assert_eq!(
        (&a.times, &a.positions, &a.velocities),
        (&b.times, &b.positions, &b.velocities)
    );
    let bits = |v: &Vec<Vec<f64>>| -> Vec<Vec<u64>> {
        v.iter()
            .map(|c| c.iter().map(|x| x.to_bits()).collect())
            .collect()
    };
    assert_eq!(bits(&a.values), bits(&b.values));
}

#[test]
fn the_built_pendulum_is_the_shipped_scene_and_runs_alike() {
    let built = pendulum().build().unwrap();
    let file = shipped("pendulum");
    assert_eq!(built, file);
    runs_alike(&built, &file, 0.2);
}

#[test]
fn the_built_double_pendulum_is_the_shipped_scene_and_runs_alike() {
    let built = double_pendulum().build().unwrap();
    let file = shipped("double_pendulum");
    assert_eq!(built, file);
    assert_eq!(built.to_json(), file.to_json());
    runs_alike(&built, &file, 0.2);
}

#[test]
fn the_built_spring_mass_is_the_shipped_scene() {
    assert_eq!(spring_mass().build().unwrap(), shipped("spring_mass"));
}

/// The `InvalidScene` error's location and message.
fn invalid(b: &SceneBuilder) -> (String, String) {
    match b.build() {
        Err(Error::InvalidScene { location, message }) => (location, message),
        other => panic!("expected an invalid-scene error, got {other:?}"),
    }
}

fn bar(b: &mut SceneBuilder, name: &str) -> BarHandle {
    b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).name(name))
}

#[test]
fn a_handle_of_another_builder_is_an_unknown_body() {
    let mut other = SceneBuilder::new();
    let stranger = bar(&mut other, "stranger");
    let mut b = SceneBuilder::new();
    bar(&mut b, "bar");
    b.revolute(stranger.start(), Ground.at([0.0, 0.0]));
    let (location, message) = invalid(&b);
    assert_eq!(location, "joints[0].body");
    assert!(message.contains("stranger"), "{message}");
}

#[test]
fn a_name_given_twice_is_an_error() {
    let mut b = SceneBuilder::new();
    bar(&mut b, "link");
    bar(&mut b, "link");
    let (location, message) = invalid(&b);
    assert_eq!(location, "bodies.link");
    assert!(message.contains("taken"), "{message}");
}

#[test]
fn generated_names_skip_given_ones() {
    let mut b = SceneBuilder::new();
    bar(&mut b, "bar1");
    let second = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0));
    assert_eq!(second.name(), "bar2");
    assert!(b.build().is_ok());
}

#[test]
fn a_zero_length_bar_is_an_error() {
    let mut b = SceneBuilder::new();
    b.add(BarBuilder::with_mass([1.0, 2.0], [1.0, 2.0], 1.0).name("stub"));
    let (location, message) = invalid(&b);
    assert_eq!(location, "bodies.stub");
    assert!(message.contains("two distinct finite points"), "{message}");
}

#[test]
fn a_nan_is_an_error_where_it_is() {
    let mut b = SceneBuilder::new();
    b.add(BarBuilder::with_mass([0.0, 0.0], [f64::NAN, 0.0], 1.0).name("bar"));
    assert_eq!(invalid(&b).0, "bodies.bar");

    let mut b = SceneBuilder::new();
    let link = bar(&mut b, "bar");
    b.revolute(link.start(), Ground.at([0.0, f64::NAN]));
    assert_eq!(invalid(&b).0, "joints[0].ground[1]");

    let mut b = SceneBuilder::new();
    let beam = b.add(BeamBuilder::new(
        [0.0, 0.0],
        [1.0, 0.0],
        2,
        STEEL,
        SectionDef::circle(0.01),
    ));
    b.clamp(beam.start());
    b.sensor("p", beam.at_s(f64::NAN));
    assert_eq!(invalid(&b).0, "sensors.p.s");

    let mut b = SceneBuilder::new();
    b.add(PointMassBuilder::new([0.0, 0.0], f64::NAN).name("ball"));
    assert_eq!(invalid(&b).0, "bodies.ball.mass");
}

#[test]
fn non_positive_lengths_and_values_are_errors() {
    // A beam of zero length (the model's check).
    let mut b = SceneBuilder::new();
    b.add(BeamBuilder::new([1.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(0.01)).name("rod"));
    assert_eq!(invalid(&b).0, "bodies.rod.end");
    // A section of negative size, a bar's negative density.
    let mut b = SceneBuilder::new();
    b.add(
        BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(-0.01)).name("rod"),
    );
    assert_eq!(invalid(&b).0, "bodies.rod.section.circle");
    let mut b = SceneBuilder::new();
    b.add(BarBuilder::solid([0.0, 0.0], [1.0, 0.0], -1.0, SectionDef::circle(0.01)).name("bar"));
    assert_eq!(invalid(&b).0, "bodies.bar.density");
    // A rectangle of two negative sizes (whose product would be positive).
    let mut b = SceneBuilder::new();
    let section = SectionDef::rectangle(-0.01, -0.02);
    b.add(BarBuilder::solid([0.0, 0.0], [1.0, 0.0], 7850.0, section).name("bar"));
    let (location, message) = invalid(&b);
    assert!(location.starts_with("bodies.bar"), "{location}: {message}");
    // A point before a bar's start or past its end.
    for d in [-0.1, 1.1] {
        let mut b = SceneBuilder::new();
        let link = bar(&mut b, "bar");
        b.revolute(link.at(d), Ground.at([0.0, 0.0]));
        let (location, message) = invalid(&b);
        assert_eq!(location, "joints[0]");
        assert!(
            message.contains("not on the bar") && message.contains("local("),
            "{message}"
        );
    }
    // A beam point past the beam's end (the model's check).
    let mut b = SceneBuilder::new();
    let beam = b.add(
        BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(0.01)).name("rod"),
    );
    b.clamp(beam.start());
    b.sensor("p", beam.at_s(1.5));
    assert_eq!(invalid(&b).0, "sensors.p.s");
}

#[test]
fn a_point_that_cannot_serve_is_an_error() {
    let mut b = SceneBuilder::new();
    let link = bar(&mut b, "bar");
    b.revolute(Ground.at([0.0, 0.0]), link.start());
    let (location, message) = invalid(&b);
    assert_eq!(location, "joints[0]");
    assert!(
        message.contains("first point needs a body's point"),
        "{message}"
    );

    let mut b = SceneBuilder::new();
    let link = bar(&mut b, "bar");
    b.clamp(link.start());
    assert!(invalid(&b).1.contains("a clamp holds a beam node"));

    let mut b = SceneBuilder::new();
    let link = bar(&mut b, "bar");
    b.drive(link.end(), Coordinate::X, Motion::Speed(1.0));
    assert!(invalid(&b).1.contains("a driver moves"));
}

#[test]
fn only_the_first_error_is_reported_and_building_goes_on() {
    let mut b = SceneBuilder::new();
    b.add(BarBuilder::with_mass([0.0, 0.0], [0.0, 0.0], 1.0).name("first"));
    let second = b.add(BarBuilder::with_mass([0.0, 0.0], [0.0, 0.0], 1.0).name("second"));
    b.revolute(second.start(), Ground.at([0.0, 0.0]));
    assert_eq!(invalid(&b).0, "bodies.first");
}

/// Every scene struct has `Default`: a hand-built definition can fill
/// what it needs and take the rest with `..Def::default()`, and the
/// neutral values of the required fields are caught where they matter
/// (an empty body is an unknown body).
#[test]
fn scene_structs_default_to_their_documented_values() {
    use flexmb::scene::*;
    assert_eq!(SineDef::default(), SineDef::new(1.0));
    assert_eq!(SineDef::default().amplitude, 1.0);
    assert_eq!(
        SmoothStepDef::default(),
        SmoothStepDef::new(0.0, 1.0, 0.0, 1.0)
    );
    assert_eq!(HhtDef::default().alpha, -0.1);
    assert_eq!(GeneralizedAlphaDef::default().rho_inf, 0.9);
    let slider = PrismaticJoint::default();
    assert!(slider.lock_rotation && slider.axis == [1.0, 0.0]);
    assert_eq!(DriverDef::default().coordinate, Coordinate::Angle);

    // The README's four-bar complaint: a driver by struct update.
    let mut b = SceneBuilder::new();
    let crank = b.add(BarBuilder::with_mass([0.0, 0.0], [0.2, 0.0], 1.0).name("crank"));
    b.revolute(crank.start(), Ground.at([0.0, 0.0]));
    b.joint(JointDef::Driver(DriverDef {
        body: "crank".into(),
        speed: Some(1.0),
        ..DriverDef::default()
    }));
    b.end_time(0.5)
        .sensor_of("angle", crank.centre(), Quantity::Angle);
    let run = simulation::run(&b.build().unwrap()).unwrap();
    let angle = run.trajectory.channel("angle").unwrap();
    assert!((angle.last().unwrap() - 0.5).abs() < 1e-12, "{angle:?}");

    // Left empty, the body is reported, not silently used.
    let mut b = SceneBuilder::new();
    b.add(BarBuilder::with_mass([0.0, 0.0], [0.2, 0.0], 1.0).name("crank"));
    b.joint(JointDef::Driver(DriverDef {
        speed: Some(1.0),
        ..DriverDef::default()
    }));
    let e = b.build().unwrap_err().to_string();
    assert!(e.contains("joints[0]") && e.contains("''"), "{e}");
}
