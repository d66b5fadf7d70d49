//! No heap allocation inside the step loop: a counting global allocator
//! watches whole runs (modified Newton refreshing its LU, its full-Newton
//! fallback, HHT and Newmark, position and energy sensors recording; the
//! force elements, loads with time factors, velocity, angle and force
//! sensors, and a user's force law with the engine's finite-difference
//! Jacobians), and a run that keeps the viewer's frames.

use std::alloc::{GlobalAlloc, Layout, System as SystemAlloc};
use std::cell::Cell;

use flexmb::element::user::{Attach, ForceLaw};
use flexmb::scene::JacobianDef;
use flexmb::scene::{
    EnergyKind, GeneralizedAlphaDef, HhtDef, NodeRef, ScalesDef, Scene, SensorDef,
};
use flexmb::{Simulation, samples};
use serde_json::json;

struct Counting;

thread_local! {
    /// This thread's allocations. Per thread, not per process: the test
    /// harness's own thread allocates while a test runs (a process-wide
    /// count once gave the first scene 1308 allocations for 0.5 s and
    /// 1304 for 1 s). A `const` cell without a destructor: on targets
    /// with native thread-locals (Linux, macOS, Windows) reading it never
    /// allocates. The runs are single-threaded (faer's `Par::Seq`), so the
    /// test thread sees all their allocations.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: nothing to count once a thread's locals are gone.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { SystemAlloc.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { SystemAlloc.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { SystemAlloc.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap allocations of one whole run of `scene` with the force laws
/// `laws` (built before the count starts), as `simulation::run` does it.
fn allocations(scene: &Scene, laws: Vec<Box<dyn ForceLaw>>) -> usize {
    let before = ALLOCATIONS.get();
    let run = Simulation::with_force_laws(scene, laws)
        .unwrap()
        .run()
        .unwrap();
    let after = ALLOCATIONS.get();
    assert!(run.stats.steps > 0);
    after - before
}

/// A cubic spring with quadratic drag pulling a point of rigid body
/// "block" towards the origin, with the engine's finite-difference
/// Jacobians (the default `jacobians`).
struct CubicDrag;

impl ForceLaw for CubicDrag {
    fn name(&self) -> &str {
        "cubic drag"
    }

    fn attachments(&self) -> Vec<Attach> {
        vec![Attach::Point(NodeRef {
            body: "block".into(),
            point: Some([0.1, 0.05]),
            ..NodeRef::default()
        })]
    }

    fn forces(&self, _t: f64, y: &[f64], v: &[f64], f: &mut [f64]) {
        let spring = 50.0 + 400.0 * (y[0] * y[0] + y[1] * y[1]);
        let speed = v[0].hypot(v[1]);
        for c in 0..2 {
            f[c] = -spring * y[c] - 2.0 * speed * v[c];
        }
    }
}

fn scene(v: serde_json::Value) -> Scene {
    Scene::from_json(&v.to_string()).unwrap()
}

/// A rigid pendulum pinned off its centre, with `loads`, `forces` and
/// angle, angular-velocity, point-velocity and energy sensors.
fn pendulum_with(loads: serde_json::Value, forces: serde_json::Value) -> Scene {
    scene(json!({
        "gravity": [0.0, -9.81],
        "bodies": {"block": {"type": "rigid", "position": [0.3, 0.0], "mass": 1.0, "inertia": 0.02}},
        "joints": [{"type": "revolute", "body": "block", "point": [-0.3, 0.0], "ground": [0.0, 0.0]}],
        "loads": loads,
        "forces": forces,
        "sensors": {
            "angle": {"body": "block", "quantity": "angle"},
            "rate": {"body": "block", "quantity": "angular_velocity"},
            "corner": {"body": "block", "point": [0.1, 0.05], "quantity": "velocity"},
            "energy": {"energy": "total"}
        },
        "solver": {"step": 1e-3}
    }))
}

/// The force elements', loads' and sensors' scenes, and whether they
/// carry the user's force law.
fn force_scenes() -> Vec<(&'static str, Scene, bool)> {
    let spring = scene(json!({
        "bodies": {"block": {"type": "rigid", "position": [1.0, 0.0], "mass": 2.0, "inertia": 0.01,
                             "velocity": [0.5, 0.0]}},
        "forces": [{"type": "spring_damper", "body": "block", "point": [0.1, 0.05], "ground": [0.0, 0.0],
                    "stiffness": 200.0, "damping": 2.0}],
        "joints": [{"type": "prismatic", "body": "block", "ground": [0.0, 0.0], "axis": [1.0, 0.0]}],
        "sensors": {"block": {"body": "block"}, "speed": {"body": "block", "quantity": "velocity"},
                    "tension": {"force": 0}, "energy": {"energy": "total"}},
        "solver": {"step": 1e-3, "hht": {"alpha": -0.05}}
    }));
    let rotational = pendulum_with(
        json!([]),
        json!([{"type": "rotational_spring_damper", "body": "block", "stiffness": 5.0,
                "damping": 0.1, "rest_angle": 0.4}]),
    );
    let damped_beam = scene(json!({
        "gravity": [0.0, -9.8],
        "bodies": {"beam": {"type": "ancf_beam", "start": [0.0, 0.0], "end": [1.0, 0.0], "elements": 10,
                            "density": 8030.0, "youngs_modulus": 193e9, "section": {"circle": 0.02},
                            "damping": {"axial": 100.0, "bending": 0.35}}},
        "joints": [{"type": "clamp", "body": "beam", "node": 0}],
        "forces": [{"type": "spring_damper", "body": "beam", "s": 0.7, "ground": [0.7, -0.5],
                    "stiffness": 2000.0, "damping": 1.0}],
        "sensors": {"tip": {"body": "beam", "node": -1},
                    "tip_velocity": {"body": "beam", "node": -1, "quantity": "velocity"},
                    "spring": {"force": 0}, "strain": {"energy": "strain"}},
        "solver": {"step": 1e-3, "generalized_alpha": {"rho_inf": 0.9}}
    }));
    let timed = scene(json!({
        "gravity": [0.0, -9.8],
        "bodies": {"beam": {"type": "ancf_beam", "start": [0.0, 0.0], "end": [1.0, 0.0], "elements": 10,
                            "density": 8030.0, "youngs_modulus": 193e9, "section": {"circle": 0.02}}},
        "joints": [{"type": "clamp", "body": "beam", "node": 0}],
        "loads": [
            {"type": "distributed", "body": "beam", "force_per_length": [0.0, -20.0],
             "time": {"table": [[0.0, 0.0], [0.3, 1.0], [0.6, -0.5], [2.0, 0.4]]}},
            {"type": "point", "body": "beam", "s": 0.6, "force": [0.0, -5.0],
             "time": {"sine": {"frequency": 5.0}}},
            {"type": "point", "body": "beam", "node": -1, "force": [2.0, 1.0],
             "time": {"polynomial": [0.5, 1.0, -0.3]}},
            {"type": "point", "body": "beam", "s": 0.3, "force": [0.0, 3.0],
             "time": {"smooth_step": {"t0": 0.1, "t1": 0.4, "from": 0.0, "to": 1.0}}}
        ],
        "sensors": {"tip": {"body": "beam", "node": -1}, "energy": {"energy": "potential"}},
        "solver": {"step": 1e-3}
    }));
    let off_centre = pendulum_with(
        json!([
            {"type": "point", "body": "block", "point": [0.2, 0.1], "force": [3.0, -7.0]},
            {"type": "point", "body": "block", "point": [0.1, -0.05], "force": [-4.0, 2.0],
             "time": {"sine": {"frequency": 2.0, "phase": 0.3}}}
        ]),
        json!([]),
    );
    let sensors = scene(json!({
        "bodies": {
            "hub": {"type": "rigid", "position": [0.0, 0.0], "mass": 1.0, "inertia": 0.00125},
            "arm": {"type": "ancf_beam", "start": [0.05, 0.0], "end": [1.05, 0.0], "elements": 10,
                    "density": 2700.0, "youngs_modulus": 7.0e10, "section": {"circle": 0.02}},
            "payload": {"type": "point_mass", "position": [1.15, 0.0], "mass": 0.5}},
        "joints": [
            {"type": "revolute", "body": "hub", "ground": [0.0, 0.0]},
            {"type": "driver", "body": "hub", "coordinate": "angle",
             "function": {"smooth_step": {"t0": 0.0, "t1": 1.0, "from": 0.0, "to": std::f64::consts::FRAC_PI_2}}},
            {"type": "weld", "body": "arm", "node": 0, "to": {"body": "hub", "point": [0.05, 0.0]}}],
        "forces": [{"type": "spring_damper", "body": "payload", "to": {"body": "arm", "node": -1},
                    "stiffness": 1e4, "damping": 5.0}],
        "sensors": {"payload": {"body": "payload", "quantity": "velocity"},
                    "hub_angle": {"body": "hub", "quantity": "angle"},
                    "hub_rate": {"body": "hub", "quantity": "angular_velocity"},
                    "tension": {"force": 0}, "drive": {"reaction": 1}},
        "solver": {"step": 1e-3, "generalized_alpha": {"rho_inf": 0.9}}
    }));
    let user = pendulum_with(json!([]), json!([]));
    // The nonlinear cable, with its damping, on the pendulum.
    let mut cable = samples::pendulum(20);
    if let Some(flexmb::scene::BodyDef::AncfBeam {
        formulation,
        damping,
        ..
    }) = cable.bodies.get_mut("beam")
    {
        *formulation = flexmb::scene::FormulationDef::Nonlinear;
        *damping = Some(flexmb::scene::BeamDampingDef {
            axial: 1.0,
            bending: 1e-3,
        });
    }
    cable
        .sensors
        .insert("energy".into(), SensorDef::Energy(EnergyKind::Total));
    vec![
        ("nonlinear cable", cable, false),
        ("spring-damper", spring, false),
        ("rotational spring-damper", rotational, false),
        ("damped beam", damped_beam, false),
        ("loads with time factors", timed, false),
        ("rigid off-centre point loads", off_centre, false),
        ("velocity, angle and force sensors", sensors, false),
        ("user force law", user, true),
    ]
}

#[test]
fn the_step_loop_does_not_allocate() {
    // A run twice as long must allocate exactly as often: everything the
    // steps use (Newton's buffers and LU, the recorder's storage) is
    // allocated before the first step, whatever the step count.
    let mut hht = samples::pendulum(20);
    hht.solver.hht = Some(HhtDef { alpha: -0.1 });
    hht.sensors
        .insert("energy".into(), SensorDef::Energy(EnergyKind::Total));
    let mut scaled = samples::cantilever(20);
    scaled.solver.scales = ScalesDef::Paper;
    let mut large_step = samples::cantilever(10);
    // h = 0.02 s: modified Newton fails and falls back to full Newton.
    large_step.solver.step = 0.02;
    let mut full = samples::pendulum(10);
    full.solver.jacobian = JacobianDef::Full;
    let mut generalized = samples::pendulum(20);
    generalized.solver.generalized_alpha = Some(GeneralizedAlphaDef { rho_inf: 0.9 });
    let scenes = [
        ("cantilever", samples::cantilever(20)),
        ("pendulum", samples::pendulum(20)),
        ("hht pendulum with energy", hht),
        ("scaled cantilever", scaled),
        ("large step", large_step),
        ("full Newton", full),
        ("generalized-alpha pendulum", generalized),
    ]
    .into_iter()
    .map(|(name, scene)| (name, scene, false))
    .chain(force_scenes());
    for (name, scene, law) in scenes {
        let (mut short, mut long) = (scene.clone(), scene);
        short.solver.end_time = 0.5;
        long.solver.end_time = 1.0;
        let laws = || -> Vec<Box<dyn ForceLaw>> {
            if law {
                vec![Box::new(CubicDrag)]
            } else {
                Vec::new()
            }
        };
        let a = allocations(&short, laws());
        let b = allocations(&long, laws());
        // The counter is live: the set-up allocates.
        assert!(a > 0, "{name}");
        assert_eq!(a, b, "{name}: {a} allocations for 0.5 s, {b} for 1 s");
    }
}

#[test]
fn recording_frames_does_not_allocate_in_the_step_loop() {
    // The frames' storage is reserved before the first step: a run twice
    // as long, keeping every state (twice the frames), allocates exactly
    // as often (a growing buffer would reallocate once more).
    let count = |end_time: f64| {
        let mut scene = samples::pendulum(10);
        scene.solver.end_time = end_time;
        let sim = Simulation::new(&scene).unwrap();
        let before = ALLOCATIONS.get();
        let (run, frames) = sim.run_with_frames(100_000).unwrap();
        let after = ALLOCATIONS.get();
        assert_eq!(frames.len(), run.stats.steps + 1);
        assert!(run.stats.steps > 0);
        after - before
    };
    let (a, b) = (count(0.5), count(1.0));
    assert!(a > 0);
    assert_eq!(a, b, "{a} allocations for 0.5 s, {b} for 1 s");
}
