//! Runs: `Scene -> Model -> Assembly -> System (scaled) -> integrator ->
//! Trajectory`.
//!
//! [`Simulation`] holds the assembled system, its Newton solver and the
//! run's [`Settings`], so a user can build once and run, or inspect, from
//! Rust; [`run`] and [`solve_static`] are the one-call forms the command
//! line uses.

mod settings;

use std::time::Instant;

pub use settings::{MAX_STEPS, Settings};

use crate::assembly::Assembly;
use crate::element::Element;
use crate::element::user::{ForceLaw, UserForce};
use crate::error::{At, Error, Result};
use crate::integrator::{self, Newton, Stats};
use crate::model::function::TimeLaws;
use crate::model::{Model, RowKind};
use crate::output::{
    self, FrameRecorder, Frames, Recorder, RunReport, StaticReport, StaticSensors, Trajectory,
};
use crate::scaling::Scales;
use crate::scene::{ScalesDef, Scene, StepPolicy};
use crate::system::System;

/// A finished dynamic run.
#[derive(Debug, Clone)]
pub struct Run {
    /// Sensor histories (SI).
    pub trajectory: Trajectory,
    /// Solver counters.
    pub stats: Stats,
    /// Wall time of model building, assembly and integration (s).
    pub wall_time_s: f64,
    /// Physical step used (s).
    pub step: f64,
    /// Scales of the run.
    pub scales: Scales,
    /// Largest |Phi| of a position constraint over all samples (m).
    pub max_constraint_violation: f64,
    /// Largest |chord strain| of any element over the run.
    pub max_strain: f64,
    /// What the run changed in the scene's initial state, for the user:
    /// the bodies assembly moved ([`Model::assembly_warning`]), then the
    /// projections onto the joints.
    pub warnings: Vec<String>,
}

impl Run {
    /// The JSON summary of `flexmb run --json`.
    pub fn report(&self) -> RunReport {
        RunReport::new(
            &self.stats,
            self.wall_time_s,
            self.step,
            self.scales,
            self.max_constraint_violation,
            self.max_strain,
            &self.trajectory,
        )
        .with_warnings(&self.warnings)
    }
}

/// A static equilibrium.
#[derive(Debug, Clone)]
pub struct Equilibrium {
    /// Position sensors (m), in sensor order.
    pub sensors: Vec<(String, [f64; 2])>,
    /// Velocity sensors (zero at rest), in sensor order.
    pub velocities: Vec<String>,
    /// Scalar sensors at the equilibrium: energies (J; kinetic energy is
    /// zero), angles (rad), forces (N, N m) and reactions
    /// (`<sensor>.<component>`, N or N m).
    pub values: Vec<(String, f64)>,
    /// Physical coordinates of the equilibrium.
    pub q: Vec<f64>,
    /// Solver counters.
    pub stats: Stats,
    /// Wall time (s).
    pub wall_time_s: f64,
}

impl Equilibrium {
    /// The JSON summary of `flexmb static --json`.
    pub fn report(&self) -> StaticReport {
        StaticReport {
            status: "ok",
            newton_iterations: self.stats.newton_iterations,
            wall_time_s: self.wall_time_s,
            sensors: self
                .sensors
                .iter()
                .map(|(n, p)| (n.clone(), serde_json::json!({ "position": p })))
                .chain(
                    self.velocities
                        .iter()
                        .map(|n| (n.clone(), serde_json::json!({ "velocity": [0.0, 0.0] }))),
                )
                .chain(
                    self.values
                        .iter()
                        .map(|(n, e)| (n.clone(), serde_json::json!({ "value": e }))),
                )
                .collect(),
        }
    }

    /// Position of the sensor called `name`.
    pub fn sensor(&self, name: &str) -> Option<[f64; 2]> {
        self.sensors
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| *p)
    }
}

/// What a simulation takes besides its scene, written in Rust.
#[derive(Default)]
pub struct Extensions {
    /// Force laws ([`crate::element::user::ForceLaw`]).
    pub force_laws: Vec<Box<dyn ForceLaw>>,
    /// Time laws by name, for the scene's `{"custom": name}` drivers and
    /// load factors ([`crate::model::function::TimeLaw`]).
    pub time_laws: TimeLaws,
}

/// An assembled system with its solver, ready to run.
pub struct Simulation {
    system: System,
    newton: Newton,
    settings: Settings,
}

impl Simulation {
    /// Validates the scene, builds the model, applies the scene's scales
    /// and does the symbolic LU analysis.
    pub fn new(scene: &Scene) -> Result<Self> {
        Self::with_force_laws(scene, Vec::new())
    }

    /// As [`Simulation::new`], with force laws written in Rust acting
    /// besides the scene's elements (see [`crate::element::user`]).
    pub fn with_force_laws(scene: &Scene, laws: Vec<Box<dyn ForceLaw>>) -> Result<Self> {
        let extensions = Extensions {
            force_laws: laws,
            ..Extensions::default()
        };
        Self::with_extensions(scene, extensions)
    }

    /// As [`Simulation::new`], with the parts written in Rust: force laws
    /// acting besides the scene's elements, and the time laws its
    /// `{"custom": name}` functions name.
    pub fn with_extensions(scene: &Scene, extensions: Extensions) -> Result<Self> {
        let model = Model::from_scene_with(scene, &extensions.time_laws)?;
        let settings = Settings::from_def(&scene.solver)?;
        let more = extensions
            .force_laws
            .into_iter()
            .map(|law| Ok(Box::new(UserForce::new(law, &model)?) as Box<dyn Element>))
            .collect::<Result<Vec<_>>>()?;
        Self::assemble(Assembly::with_elements(model, more), settings)
    }

    /// As [`Simulation::new`], from a built model and settings.
    pub fn from_model(model: Model, settings: Settings) -> Result<Self> {
        Self::assemble(Assembly::new(model), settings)
    }

    fn assemble(assembly: Assembly, settings: Settings) -> Result<Self> {
        let scales = Scales::from_def(assembly.model(), settings.scales)?;
        settings.checked_step_plan(scales)?;
        let system = System::wrap(assembly, scales);
        let newton = Newton::new(&system, settings.newton)?;
        Ok(Self {
            system,
            newton,
            settings,
        })
    }

    /// The assembled system.
    pub fn system(&self) -> &System {
        &self.system
    }

    /// The run's settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Physical step (s) and step count for the scene's `end_time`, `step`
    /// and `step_policy`.
    pub fn step_plan(&self) -> (f64, usize) {
        self.settings.step_plan(self.system.scaling().scales)
    }

    /// The warning for a projected residual `value` of scaled constraint
    /// row `row`, `order` 0 for positions and 1 for velocities; `None`
    /// when it is round-off.
    fn projection_warning(&self, (value, row): (f64, usize), order: i32) -> Option<String> {
        let model = self.system.model();
        let scaling = self.system.scaling();
        let kind = model.row_kinds().nth(row)?;
        let (joint, label) = model.row_labels().nth(row)?;
        let physical = scaling.physical_constraint(row, value, order);
        let (size, unit) = match kind {
            RowKind::Length => (model.characteristic_length(), "m"),
            RowKind::Dimensionless => (1.0, ""),
        };
        let (what, unit, limit) = match order {
            0 => ("state", unit.to_string(), 1e-12 * size),
            _ => ("velocities", format!("{unit}/s"), 1e-9 * size),
        };
        (physical > limit).then(|| {
            format!(
                "the initial {what} violated joints[{joint}] (equation '{label}') by {physical:.3e} {unit}: projected onto the constraints (least elastic change, see integrator::consistent_initial_state)"
            )
        })
    }

    /// Integrates the scene's dynamics from its initial state, made
    /// consistent with the constraints first (see
    /// [`integrator::consistent_initial_state`]; [`Run::warnings`] says
    /// what that changed).
    pub fn run(self) -> Result<Run> {
        self.run_observed(None).map(|(run, _)| run)
    }

    /// As [`Simulation::run`], also keeping every coordinate at up to
    /// `max_frames` steps evenly spaced over the run, the first and the
    /// last included (see [`Frames`]): what the viewer draws. Their
    /// storage is reserved before the first step.
    pub fn run_with_frames(self, max_frames: usize) -> Result<(Run, Frames)> {
        self.run_observed(Some(max_frames))
            .map(|(run, frames)| (run, frames.expect("asked for frames")))
    }

    /// The run, with its frames when `max_frames` is given.
    fn run_observed(mut self, max_frames: Option<usize>) -> Result<(Run, Option<Frames>)> {
        let start = Instant::now();
        let (h, steps) = self.step_plan();
        let mut q = self.system.initial_coordinates();
        let mut v = self.system.initial_velocities();
        let projection = integrator::consistent_initial_state(
            &mut self.system,
            &mut self.newton,
            0.0,
            &mut q,
            &mut v,
        )?;
        let assembly = self.system.model().assembly_warning();
        let projections = [(projection.position, 0), (projection.velocity, 1)]
            .into_iter()
            .filter_map(|(p, order)| self.projection_warning(p, order));
        let warnings = assembly.into_iter().chain(projections).collect();
        let scales = self.system.scaling().scales;
        let mut recorder = Recorder::new(&self.system, steps + 1);
        let mut frames = max_frames.map(|n| FrameRecorder::new(&self.system, steps, n));
        let stats = integrator::integrate(
            &mut self.system,
            &mut self.newton,
            self.settings.method,
            (&q, &v),
            h / scales.time,
            steps,
            |system, s| {
                recorder.record(system, s);
                if let Some(f) = frames.as_mut() {
                    f.record(system, s);
                }
            },
        )?;
        // Finite coordinates can still overflow what a sensor computes
        // from them (an energy, a far point of a body): no report then.
        if let Some((what, at)) = recorder.first_non_finite() {
            return Err(Error::NonFinite {
                at: at.clone(),
                what: what.clone(),
            });
        }
        let max_strain = self.system.max_strain();
        if !max_strain.is_finite() {
            return Err(Error::NonFinite {
                at: At::step(h * steps as f64, steps),
                what: format!("largest chord strain {max_strain}"),
            });
        }
        let (trajectory, max_constraint_violation) = recorder.finish();
        let run = Run {
            trajectory,
            stats,
            wall_time_s: start.elapsed().as_secs_f64(),
            step: h,
            scales,
            max_constraint_violation,
            max_strain,
            warnings,
        };
        Ok((run, frames.map(FrameRecorder::finish)))
    }

    /// Solves for the static equilibrium under the full loads (at t = 0:
    /// time factors at their initial values, no damping).
    pub fn solve_static(mut self) -> Result<Equilibrium> {
        let start = Instant::now();
        let q0 = self.system.initial_coordinates();
        let (q, lambda, stats) = integrator::solve_static(&mut self.system, &mut self.newton, &q0)?;
        let StaticSensors {
            positions,
            velocities,
            values,
        } = output::static_sensors(&self.system, &q, &lambda);
        let at = At::STATICS;
        if let Some((n, p)) = positions
            .iter()
            .find(|(_, p)| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(Error::NonFinite {
                at,
                what: format!("value {p:?} of sensor '{n}' at the equilibrium"),
            });
        }
        if let Some((n, x)) = values.iter().find(|(_, x)| !x.is_finite()) {
            return Err(Error::NonFinite {
                at,
                what: format!("value {x} of sensor '{n}' at the equilibrium"),
            });
        }
        let q = (0..q.len())
            .map(|i| self.system.absolute_coordinate(i, q[i]))
            .collect();
        Ok(Equilibrium {
            sensors: positions,
            velocities,
            values,
            q,
            stats,
            wall_time_s: start.elapsed().as_secs_f64(),
        })
    }
}

/// `scene` through the non-dimensional layer with `scales` and its step
/// given as `h* = h / T`: the run that must equal the dimensional one to
/// round-off (the invariant of [`crate::scaling`]).
pub fn non_dimensional(scene: &Scene, scales: ScalesDef) -> Result<Scene> {
    let model = Model::from_scene(scene)?;
    let settings = Settings::from_def(&scene.solver)?;
    let (h, _) = settings.step_plan(Scales::from_def(&model, scene.solver.scales)?);
    let time = Scales::from_def(&model, scales)?.time;
    let mut nd = scene.clone();
    nd.solver.scales = scales;
    nd.solver.step_policy = StepPolicy::Scaled;
    nd.solver.step = h / time;
    Ok(nd)
}

/// Builds and integrates `scene` (wall time includes the build).
pub fn run(scene: &Scene) -> Result<Run> {
    let start = Instant::now();
    let mut r = Simulation::new(scene)?.run()?;
    r.wall_time_s = start.elapsed().as_secs_f64();
    Ok(r)
}

/// Builds `scene` and solves for its static equilibrium.
pub fn solve_static(scene: &Scene) -> Result<Equilibrium> {
    let start = Instant::now();
    let mut e = Simulation::new(scene)?.solve_static()?;
    e.wall_time_s = start.elapsed().as_secs_f64();
    Ok(e)
}

/// Runs `scene` `repeats` times (at least once) and returns the run whose
/// wall time is the median: a steadier figure on a shared machine.
pub fn median_run(scene: &Scene, repeats: usize) -> Result<Run> {
    let mut runs = (0..repeats.max(1))
        .map(|_| run(scene))
        .collect::<Result<Vec<_>>>()?;
    runs.sort_by(|a, b| a.wall_time_s.total_cmp(&b.wall_time_s));
    let mid = runs.len() / 2;
    Ok(runs.swap_remove(mid))
}
