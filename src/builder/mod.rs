//! Building scenes in Rust, in the style of rapier's builders and
//! handles: body builders ([`BarBuilder`], [`BeamBuilder`],
//! [`PointMassBuilder`]) go into a [`SceneBuilder`], which returns a
//! handle to each ([`BarHandle`], [`BeamHandle`], [`MassHandle`]); the
//! handles name the bodies' points ([`Point`]: `crank.at(0.0)`,
//! `beam.end()`, `beam.at_s(0.3)`, [`Ground`]`.at([x, y])`) for joints,
//! force elements, loads and sensors.
//!
//! The builder only fills the scene's serde types: [`SceneBuilder::build`]
//! returns the same [`Scene`] a scene file would give, so Rust and JSON
//! never disagree (`scene.to_json()` writes the file). The scene is
//! validated when it is built: the builder's own checks (a name given
//! twice, a bar of zero length, a bar point off the bar, a point that
//! cannot serve where it is used), then the checks a run makes first,
//! [`Model::from_scene`]'s and [`Settings::from_def`]'s (only the step
//! count, which needs the scales, is checked when a run is set up). So
//! `build()` returns `Result<Scene>`, and an error names the scene path
//! of the value (`bodies.crank`, `joints[2]`), as for a file.
//!
//! ```
//! use flexmb::prelude::*;
//!
//! // A rigid pendulum: a 1 m, 1 kg bar pinned to the ground at its start.
//! let mut b = SceneBuilder::new();
//! let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).name("bar"));
//! b.revolute(bar.start(), Ground.at([0.0, 0.0]));
//! b.sensor("tip", bar.end());
//! b.gravity([0.0, -9.81]).end_time(0.1);
//! let run = simulation::run(&b.build()?)?;
//! let tip = run.trajectory.sensor("tip").unwrap().last().unwrap();
//! assert!((tip[0].hypot(tip[1]) - 1.0).abs() < 1e-9); // on its circle
//! # Ok::<(), flexmb::Error>(())
//! ```

mod bodies;
mod connections;
mod handles;

pub use bodies::{
    ALUMINIUM, BarBuilder, BeamBuilder, BodyBuilder, Material, PointMassBuilder, STEEL,
};
pub use connections::Motion;
pub use handles::{BarHandle, BeamHandle, ForceHandle, Ground, JointHandle, MassHandle, Point};

use crate::error::{Error, Result};
use crate::model::Model;
use crate::model::function::TimeLaws;
use crate::scene::{GeneralizedAlphaDef, HhtDef, NewmarkDef, Scene, SolverDef};
use crate::simulation::Settings;

/// A scene under construction: add bodies, connect their points, set the
/// solver, then [`SceneBuilder::build`].
#[derive(Debug, Clone, Default)]
pub struct SceneBuilder {
    scene: Scene,
    /// The first error met while adding; `build` returns it.
    error: Option<Error>,
}

impl SceneBuilder {
    /// An empty scene: no gravity, the default solver settings
    /// ([`SolverDef::default`]: 2 s at h = 1e-3 s, Newmark).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let b = SceneBuilder::new();
    /// assert!(b.build().is_err()); // a scene needs a body
    /// ```
    pub fn new() -> Self {
        Self::default()
    }

    /// Keeps the first error: `build` reports it.
    fn fail(&mut self, error: Error) {
        self.error.get_or_insert(error);
    }

    /// Adds a body and returns its handle. A body without a name gets
    /// the first free one of its kind's stem and a number (`bar1`,
    /// `beam1`, `mass1`, ...); a name already taken is an error at
    /// `build` (the handle is still returned, so the definition goes on).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let first = b.add(PointMassBuilder::new([0.0, 0.0], 1.0).name("m"));
    /// b.add(PointMassBuilder::new([1.0, 0.0], 1.0).name("m"));
    /// let e = b.build().unwrap_err();
    /// assert!(e.to_string().contains("bodies.m"), "{e}");
    /// assert_eq!(first.name(), "m");
    /// ```
    pub fn add<B: BodyBuilder>(&mut self, body: B) -> B::Handle {
        let name = match body.given_name() {
            Some(name) => name.to_string(),
            None => (1..)
                .map(|k| format!("{}{k}", B::STEM))
                .find(|n| !self.scene.bodies.contains_key(n))
                .expect("some number is free"),
        };
        let handle = body.handle(&name);
        let location = format!("bodies.{name}");
        if self.scene.bodies.contains_key(&name) {
            self.fail(Error::invalid(
                location,
                "this name is taken by another body: give each body its own name",
            ));
            return handle;
        }
        match body.def(&location) {
            Ok(def) => {
                self.scene.bodies.insert(name, def);
            }
            Err(e) => self.fail(e),
        }
        handle
    }

    /// Gravity (m/s^2); none by default.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// b.gravity([0.0, -9.81]);
    /// assert_eq!(b.build()?.gravity, Some([0.0, -9.81]));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn gravity(&mut self, gravity: [f64; 2]) -> &mut Self {
        self.scene.gravity = Some(gravity);
        self
    }

    /// All solver settings at once (replacing any set before).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// b.solver(SolverDef { strain_limit: 1.0, ..SolverDef::default() });
    /// assert_eq!(b.build()?.solver.strain_limit, 1.0);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn solver(&mut self, solver: SolverDef) -> &mut Self {
        self.scene.solver = solver;
        self
    }

    /// The run's end time (s); default 2.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// b.end_time(0.05).step(0.01);
    /// let run = simulation::run(&b.build()?)?;
    /// assert_eq!(run.stats.steps, 5);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn end_time(&mut self, end_time: f64) -> &mut Self {
        self.scene.solver.end_time = end_time;
        self
    }

    /// Assembly from rough placements (`"solver": {"assemble": true}`):
    /// bodies placed off their joints are moved onto them by the least
    /// rigid motion before the run, beams staying unstressed, and the
    /// run's warnings list what moved and how far; default off, when an
    /// offset beyond 1 % of the largest body is an error.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// // A 1 m bar whose start is meant to be pinned at the origin, placed 5 cm off.
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.05, 0.0], [1.05, 0.0], 1.0).name("bar"));
    /// b.revolute(bar.start(), Ground.at([0.0, 0.0]));
    /// b.sensor("start", bar.start()).end_time(0.01);
    /// assert!(b.build().is_err()); // rejected as a misplaced point
    /// b.assemble(true);
    /// let run = simulation::run(&b.build()?)?;
    /// assert!(run.warnings[0].contains("'bar' by 5.000e-2 m"));
    /// let start = run.trajectory.sensor("start").unwrap()[0];
    /// assert!(start[0].hypot(start[1]) < 1e-12);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn assemble(&mut self, assemble: bool) -> &mut Self {
        self.scene.solver.assemble = assemble;
        self
    }

    /// The time step (s, or the non-dimensional step with the scaled step
    /// policy); default 1e-3.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// b.step(-1.0);
    /// assert!(b.build().unwrap_err().to_string().contains("solver.step"));
    /// ```
    pub fn step(&mut self, step: f64) -> &mut Self {
        self.scene.solver.step = step;
        self
    }

    /// Newmark's method with `beta` and `gamma` (the default integrator,
    /// at beta = 0.3025, gamma = 0.6).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// b.hht(-0.1).newmark(0.25, 0.5);
    /// let solver = b.build()?.solver;
    /// assert_eq!((solver.newmark, solver.hht), (Some(NewmarkDef::new(0.25, 0.5)), None));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn newmark(&mut self, beta: f64, gamma: f64) -> &mut Self {
        self.integrator(Some(NewmarkDef::new(beta, gamma)), None, None)
    }

    /// HHT-alpha with `alpha` in `[-1/3, 0]`.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// b.hht(-0.1);
    /// assert_eq!(b.build()?.solver.hht, Some(HhtDef::new(-0.1)));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn hht(&mut self, alpha: f64) -> &mut Self {
        self.integrator(None, Some(HhtDef::new(alpha)), None)
    }

    /// Generalized-alpha with the spectral radius `rho_inf` in `[0, 1]`.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// b.generalized_alpha(0.9);
    /// assert_eq!(b.build()?.solver.generalized_alpha, Some(GeneralizedAlphaDef::new(0.9)));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn generalized_alpha(&mut self, rho_inf: f64) -> &mut Self {
        self.integrator(None, None, Some(GeneralizedAlphaDef::new(rho_inf)))
    }

    /// One integrator: the others' settings cleared.
    fn integrator(
        &mut self,
        newmark: Option<NewmarkDef>,
        hht: Option<HhtDef>,
        generalized_alpha: Option<GeneralizedAlphaDef>,
    ) -> &mut Self {
        let s = &mut self.scene.solver;
        (s.newmark, s.hht, s.generalized_alpha) = (newmark, hht, generalized_alpha);
        self
    }

    /// The scene, validated (see the module's documentation): the first
    /// error met is returned. A scene whose
    /// functions name time laws written in Rust is built with
    /// [`SceneBuilder::build_with`].
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, 0.0], 1.0).name("ball"));
    /// b.sensor("ball", ball.point());
    /// let scene = b.build()?;
    /// assert_eq!(Scene::from_json(&scene.to_json())?, scene); // as a file would give it
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn build(&self) -> Result<Scene> {
        self.build_with(&TimeLaws::new())
    }

    /// As [`SceneBuilder::build`], with the time laws that the scene's
    /// `{"custom": name}` functions name (the same the run is given in
    /// [`crate::simulation::Extensions::time_laws`]).
    ///
    /// ```
    /// use std::sync::Arc;
    /// use flexmb::model::function::{TimeLaw, TimeLaws};
    /// use flexmb::prelude::*;
    ///
    /// struct Ramp;
    /// impl TimeLaw for Ramp {
    ///     fn eval(&self, t: f64) -> [f64; 3] {
    ///         [t, 1.0, 0.0]
    ///     }
    /// }
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0));
    /// b.revolute(bar.start(), Ground.at([0.0, 0.0]));
    /// b.drive_angle(&bar, Motion::Function(FunctionDef::Custom("ramp".into())));
    /// assert!(b.build().is_err()); // the law is not known
    /// let laws = TimeLaws::from([("ramp".to_string(), Arc::new(Ramp) as Arc<dyn TimeLaw>)]);
    /// assert!(b.build_with(&laws).is_ok());
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn build_with(&self, time_laws: &TimeLaws) -> Result<Scene> {
        if let Some(e) = &self.error {
            return Err(e.clone());
        }
        Model::from_scene_with(&self.scene, time_laws)?;
        Settings::from_def(&self.scene.solver)?;
        Ok(self.scene.clone())
    }
}
