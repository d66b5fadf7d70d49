//! # flexmb: flexible multibody dynamics with planar ANCF beams
//!
//! flexmb simulates planar mechanisms of large-deformation beams, rigid
//! bodies and point masses, joined by revolute, weld, prismatic and driver
//! joints between any two points (see [`scene::JointDef`]), with
//! spring-dampers, beam material damping, time-varying loads and drivers
//! ([`scene::ForceDef`], [`scene::LoadDef`], [`scene::FunctionDef`]) and
//! force laws written in Rust ([`element::user::ForceLaw`]). Beams use
//! the absolute nodal coordinate formulation (ANCF, gradient-deficient
//! cubic cable element) with the linear stiffness model of Berzeri &
//! Shabana (2000), as in Kim et al. (2017), *Non-dimensional analysis of a
//! two-dimensional beam using a linear stiffness matrix in ANCF*.
//!
//! Scenes come from JSON files ([`scene`]) or from Rust through the
//! [`builder`] (`use flexmb::prelude::*;`), which fills the same types.
//!
//! ## Equations
//! Every body, force element and load is an [`element::Element`]; with the
//! joints they assemble the augmented index-3 DAE
//!
//! ```text
//! M q'' + Q_int(q, q', t) + Phi_q^T lambda = F_ext(q, t),     Phi(q, t) = 0
//! ```
//!
//! from an initial state made consistent with the constraints
//! ([`integrator::consistent_initial_state`]), solved by Newmark's, HHT-alpha's or generalized-alpha's implicit method with (modified)
//! Newton iterations on the consistent tangent and an LU ([`linalg`]: banded
//! for beams and chains, faer's sparse one otherwise) whose analysis is done
//! once. The unknowns are displacements from the
//! straight reference configuration. An optional non-dimensional layer ([`scaling`]) rescales the whole
//! system by length, force and time scales; bodies and joints never see it.
//!
//! ## Modal analysis
//! [`modes::modes`] (`flexmb modes`) linearises the DAE about the static
//! equilibrium or the initial state and finds the lowest constrained
//! modes, `K x = omega^2 M x + Phi_q^T mu` with `Phi_q x = 0`, by
//! shift-invert subspace iteration on the system's own LU: frequencies,
//! mode shapes at the sensors, and an SVG of them (feature `report`).
//!
//! ## Units
//! Scenes, models and every output are SI (m, kg, s, N, Pa). ANCF slopes are
//! dimensionless. Scaled quantities exist only between [`system`] and
//! [`integrator`].
//!
//! ## Data flow
//! ```text
//! Scene (serde) -> Model (validated) -> Assembly (physical DAE over the elements)
//!     -> System (the scaling layer) -> integrator (Newmark / HHT-alpha /
//!     generalized-alpha / statics, Newton) -> Lu (band or sparse) -> Recorder
//!     -> Trajectory (SI) -> CSV / JSON
//! ```
//!
//! ## Example
//! The paper's cantilever with 10 elements: static tip deflection against
//! the closed form `q L^4 / (8 E I)`, then 0.1 s of dynamics.
//!
//! ```
//! use flexmb::{samples, simulation};
//!
//! let scene = samples::cantilever(10);
//! let eq = simulation::solve_static(&scene)?;
//! let tip = eq.sensor("tip").unwrap()[1];
//! let exact = samples::cantilever_exact_tip();
//! assert!(((tip - exact) / exact).abs() < 1e-5);
//!
//! let mut scene = samples::cantilever(10);
//! scene.solver.end_time = 0.1;
//! let run = simulation::run(&scene)?;
//! assert_eq!(run.stats.steps, 100);
//! let y = run.trajectory.sensor("tip").unwrap().last().unwrap()[1];
//! assert!(y < 0.0 && y > 2.0 * exact);
//! # Ok::<(), flexmb::Error>(())
//! ```

#![deny(missing_docs)]

pub mod assembly;
pub mod builder;
pub mod element;
pub mod error;
pub mod integrator;
pub mod linalg;
pub mod model;
pub mod modes;
pub mod output;
pub mod prelude;
#[cfg(feature = "report")]
pub mod report;
pub mod samples;
pub mod scaling;
pub mod scene;
pub mod simulation;
pub mod system;

pub use error::{Error, Result};
pub use model::Model;
pub use scaling::Scales;
pub use scene::Scene;
pub use simulation::{Run, Simulation};
