//! Scene files: serde types only, in SI units, exactly as the user writes
//! them. Unknown keys are rejected. Validation (ranges, names, node indices)
//! happens when a [`crate::Model`] is built from a scene, and the solver
//! section's when the run's settings are ([`crate::simulation::Settings`]).
//!
//! This module is a leaf: it imports none of the engine's stages, which
//! convert these plain types to their own.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, positive};

/// A whole scene: bodies, joints, loads, sensors and solver settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Gravity vector (m/s^2); none when omitted.
    #[serde(default)]
    pub gravity: Option<[f64; 2]>,
    /// Bodies by name.
    pub bodies: BTreeMap<String, BodyDef>,
    /// Joints (constraints).
    #[serde(default)]
    pub joints: Vec<JointDef>,
    /// Applied loads besides gravity.
    #[serde(default)]
    pub loads: Vec<LoadDef>,
    /// Force elements (springs and dampers).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub forces: Vec<ForceDef>,
    /// Recorded points, by name.
    #[serde(default)]
    pub sensors: BTreeMap<String, SensorDef>,
    /// Integrator and scaling settings.
    #[serde(default)]
    pub solver: SolverDef,
    /// What to measure the run's error against (reported by `run --json`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceDef>,
}

/// A reference for a run's error: exact values of one position sensor, or
/// a reference trajectory file. Give `sensor` with `mean` and/or `final`,
/// or `trajectory`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceDef {
    /// The position sensor that `mean` and `final` refer to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensor: Option<String>,
    /// Exact mean position over the run (m), e.g. a static deflection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<[f64; 2]>,
    /// Exact position at the end time (m).
    #[serde(default, rename = "final", skip_serializing_if = "Option::is_none")]
    pub final_: Option<[f64; 2]>,
    /// A CSV file as `run --csv` writes it (path relative to the scene
    /// file): every position sensor present in both is compared over time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<String>,
}

impl Scene {
    /// Parses a scene from JSON text.
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| Error::SceneParse {
            message: e.to_string(),
        })
    }

    /// Reads and parses a scene file.
    pub fn from_file(path: &str) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            path: path.to_string(),
            message: e.to_string(),
        })?;
        Self::from_json(&text)
    }

    /// The scene as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scene always serialises")
    }
}

/// A body definition, tagged by `"type"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum BodyDef {
    /// A planar ANCF beam meshed into equal elements between two points.
    AncfBeam {
        /// First node position (m).
        start: [f64; 2],
        /// Last node position (m).
        end: [f64; 2],
        /// Number of elements, >= 1.
        elements: usize,
        /// Density (kg/m^3), > 0.
        density: f64,
        /// Young's modulus (Pa), > 0.
        youngs_modulus: f64,
        /// Cross-section.
        section: SectionDef,
        /// Material damping of the strain and curvature rates; none when
        /// omitted.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        damping: Option<BeamDampingDef>,
        /// The beam model: the paper's linear stiffness model (default) or
        /// the fully nonlinear cable.
        #[serde(default, skip_serializing_if = "FormulationDef::is_default")]
        formulation: FormulationDef,
        /// The nonlinear cable with 4 axial and 2 bending Gauss points
        /// instead of 5 and 3; default false.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        reduced_integration: bool,
        /// Initial velocity of the first node (m/s), default 0: with
        /// `angular_velocity` the beam starts in a rigid motion.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<[f64; 2]>,
        /// Initial angular velocity (rad/s) of the rigid motion about the
        /// first node, default 0: a point at `r` moves at `velocity + w k x
        /// (r - start)`, each slope `r'` at `w k x r'`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        angular_velocity: Option<f64>,
    },
    /// A planar rigid body: centre of mass position and angle, constant
    /// mass matrix `diag(m, m, J)`. Give `mass` and `inertia`, or a `shape`
    /// and a `density` (needs the `rapier` feature, on by default).
    Rigid {
        /// Initial position of the centre of mass (m).
        position: [f64; 2],
        /// Initial angle of its local x axis from the global x axis (rad).
        #[serde(default)]
        angle: f64,
        /// Mass (kg), > 0.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        mass: Option<f64>,
        /// Moment of inertia about the centre of mass (kg m^2), > 0.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        inertia: Option<f64>,
        /// Shape in the body frame (origin at the centre of mass), for the
        /// mass and inertia with `density`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        shape: Option<ShapeDef>,
        /// Density of the shape (kg/m^2: mass per area of the plane).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        density: Option<f64>,
        /// Initial velocity of the centre of mass (m/s), default 0.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<[f64; 2]>,
        /// Initial angular velocity (rad/s), default 0.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        angular_velocity: Option<f64>,
    },
    /// A point mass: two coordinates, the position (m), and a mass (kg);
    /// joints, forces, loads and sensors attach to it by its name alone.
    PointMass {
        /// Initial position (m).
        position: [f64; 2],
        /// Mass (kg), > 0.
        mass: f64,
        /// Initial velocity (m/s), default 0.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<[f64; 2]>,
    },
}

/// The model of an ANCF beam's elastic forces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FormulationDef {
    /// The paper's linear stiffness model (Berzeri & Shabana 2000): the
    /// chord strain's axial force and the constant transverse stiffness.
    #[default]
    LinearStiffness,
    /// The fully nonlinear cable (as Exudyn's ObjectANCFCable2D): the
    /// energy `1/2 int (EA eps^2 + EI kappa^2) dx` with `eps = |r'| - 1`
    /// and `kappa = (r' x r'') / |r'|^2`.
    Nonlinear,
}

impl FormulationDef {
    fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

/// Material damping of an ANCF beam: the axial force gains `axial` times
/// the strain rate (N s), the bending moment `bending` times the curvature
/// rate (N m^2 s). Both are objective: a rigid motion is not damped.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BeamDampingDef {
    /// Axial damping `d_a` (N s), >= 0; default 0.
    pub axial: f64,
    /// Bending damping `d_b` (N m^2 s), >= 0; default 0. Mode `i` of a
    /// straight beam then has the damping ratio `omega_i d_b / (2 E I)`.
    pub bending: f64,
}

impl BeamDampingDef {
    /// Axial damping `axial` (N s) and bending damping `bending` (N m^2 s).
    pub fn new(axial: f64, bending: f64) -> Self {
        Self { axial, bending }
    }
}

impl BodyDef {
    /// A beam of the paper's linear stiffness model between `start` and
    /// `end` (m), of `elements` equal elements, `density` (kg/m^3),
    /// Young's modulus (Pa) and `section`, undamped.
    pub fn ancf_beam(
        start: [f64; 2],
        end: [f64; 2],
        elements: usize,
        density: f64,
        youngs_modulus: f64,
        section: SectionDef,
    ) -> Self {
        BodyDef::AncfBeam {
            start,
            end,
            elements,
            density,
            youngs_modulus,
            section,
            damping: None,
            formulation: FormulationDef::LinearStiffness,
            reduced_integration: false,
            velocity: None,
            angular_velocity: None,
        }
    }

    /// A point mass at rest at `position` (m) of `mass` (kg).
    pub fn point_mass(position: [f64; 2], mass: f64) -> Self {
        BodyDef::PointMass {
            position,
            mass,
            velocity: None,
        }
    }

    /// A rigid body at rest with given mass (kg) and inertia (kg m^2).
    pub fn rigid(position: [f64; 2], angle: f64, mass: f64, inertia: f64) -> Self {
        BodyDef::Rigid {
            position,
            angle,
            mass: Some(mass),
            inertia: Some(inertia),
            shape: None,
            density: None,
            velocity: None,
            angular_velocity: None,
        }
    }
}

/// A cross-section: `{"circle": d}` or `{"area": A, "second_moment": I}`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionDef {
    /// Diameter of a solid circle (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub circle: Option<f64>,
    /// Area (m^2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area: Option<f64>,
    /// Second moment of area about the bending axis (m^4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_moment: Option<f64>,
}

impl SectionDef {
    /// A solid circle of diameter `d` (m).
    pub fn circle(d: f64) -> Self {
        Self {
            circle: Some(d),
            ..Self::default()
        }
    }

    /// A solid rectangle `width` (m, out of the plane) by `height` (m, in
    /// the plane, across the beam): `A = w h`, `I = w h^3 / 12`. A size
    /// that is not positive gives a NaN area, which validation reports
    /// (two negative sizes would otherwise multiply to a positive one).
    pub fn rectangle(width: f64, height: f64) -> Self {
        if !(width > 0.0 && height > 0.0) {
            return Self::given(f64::NAN, f64::NAN);
        }
        Self::given(width * height, width * height.powi(3) / 12.0)
    }

    /// A section of given area `area` (m^2) and second moment of area
    /// `second_moment` (m^4) about the axis normal to the plane.
    pub fn given(area: f64, second_moment: f64) -> Self {
        Self {
            area: Some(area),
            second_moment: Some(second_moment),
            ..Self::default()
        }
    }

    /// `(A, I)` (m^2, m^4), checked: one of the two forms, with finite
    /// positive values; `location` (the section's scene path) names it in
    /// errors.
    pub fn constants(&self, location: &str) -> Result<(f64, f64)> {
        match *self {
            SectionDef {
                circle: Some(d),
                area: None,
                second_moment: None,
            } => {
                let d = positive(&format!("{location}.circle"), d)?;
                let pi = std::f64::consts::PI;
                Ok((pi * d * d / 4.0, pi * d.powi(4) / 64.0))
            }
            SectionDef {
                circle: None,
                area: Some(a),
                second_moment: Some(i),
            } => Ok((
                positive(&format!("{location}.area"), a)?,
                positive(&format!("{location}.second_moment"), i)?,
            )),
            _ => Err(Error::invalid(
                location,
                r#"give either {"circle": diameter} or {"area": A, "second_moment": I}"#,
            )),
        }
    }
}

/// A point of a named body: a beam node (`node` runs `0..=n`, `-1` is the
/// last node), a beam point at arc length `s` (m, from the beam's start,
/// through the element's shape functions), or a point of a rigid body in
/// its local coordinates (`point`, m; the centre of mass when omitted).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeRef {
    /// Body name.
    pub body: String,
    /// Node index (beams).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<i64>,
    /// Arc length along the beam (m), `0..=length`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s: Option<f64>,
    /// Local point (rigid bodies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 2]>,
}

impl NodeRef {
    /// The body `body` itself: a rigid body's centre of mass, a point
    /// mass (a beam needs `node` or `s` besides).
    pub fn new(body: impl Into<String>) -> Self {
        Self {
            body: body.into(),
            ..Self::default()
        }
    }
}

/// A joint definition, tagged by `"type"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum JointDef {
    /// Node position and slope fixed at their initial values (4 equations).
    Clamp {
        /// Body name.
        body: String,
        /// Node index.
        node: i64,
    },
    /// A point (beam node or point, or rigid-body point) pinned to a ground
    /// point or to a point of another body (2 equations).
    Revolute(PointJoint),
    /// A revolute joint that also locks the relative orientation at its
    /// initial value: a rigid body's angle (to the ground or to another
    /// rigid body), a beam node's slope (to the ground, i.e. a clamp, or to
    /// another beam node), or a beam node's slope direction to a rigid
    /// body's axis.
    Weld(PointJoint),
    /// A point moving on a line fixed in the ground or in a rigid body.
    Prismatic(PrismaticJoint),
    /// A prescribed coordinate or relative angle as a function of time.
    Driver(DriverDef),
}

/// The fields of a joint between two points: `body` with its `node` or
/// `s` (beams) or local `point` (rigid bodies; default the centre of
/// mass), and exactly one of `ground` and `to`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointJoint {
    /// Body name.
    pub body: String,
    /// Node index (beams).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<i64>,
    /// Arc length along the beam (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s: Option<f64>,
    /// Local point (rigid bodies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 2]>,
    /// Ground point (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<[f64; 2]>,
    /// The other body's point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<NodeRef>,
}

impl PointJoint {
    /// A joint at `body`'s centre of mass (rigid) or point mass; set
    /// `node`, `s` or `point` for another point, and `ground` or `to`.
    pub fn new(body: impl Into<String>) -> Self {
        Self {
            body: body.into(),
            ..Self::default()
        }
    }
}

/// A prismatic joint (slider): the point of `body` (`node`, `s` or
/// `point`, as in [`PointJoint`]) stays on the line through `ground` (a
/// ground point) or through the point `to` of a rigid body, along `axis`
/// (global for the ground, in the `to` body's frame otherwise). With
/// `lock_rotation` (default) a rigid `body` keeps its angle relative to the
/// line's body, and a beam node keeps its slope's initial direction
/// relative to it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrismaticJoint {
    /// Body name of the sliding point.
    pub body: String,
    /// Node index (beams).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<i64>,
    /// Arc length along the beam (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s: Option<f64>,
    /// Local point (rigid bodies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 2]>,
    /// A ground point of the line (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<[f64; 2]>,
    /// A rigid-body point of the line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<NodeRef>,
    /// Direction of the line (any non-zero length).
    pub axis: [f64; 2],
    /// Lock the sliding body's rotation to the line's (default true).
    #[serde(default = "yes")]
    pub lock_rotation: bool,
}

fn yes() -> bool {
    true
}

impl PrismaticJoint {
    /// `body`'s centre of mass (rigid) or point mass sliding along `axis`
    /// (any non-zero length), its rotation locked; set the line's
    /// `ground` point or `to`.
    pub fn new(body: impl Into<String>, axis: [f64; 2]) -> Self {
        Self {
            body: body.into(),
            node: None,
            s: None,
            point: None,
            ground: None,
            to: None,
            axis,
            lock_rotation: true,
        }
    }
}

/// A slider with no body yet (set `body`, the line's `ground` or `to`)
/// along x, its rotation locked. Used with `..PrismaticJoint::default()`;
/// an empty `body` is an unknown body when the scene is built.
impl Default for PrismaticJoint {
    fn default() -> Self {
        Self::new("", [1.0, 0.0])
    }
}

/// The coordinate a driver prescribes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Coordinate {
    /// x of a rigid body's centre of mass or of a beam node (m).
    X,
    /// y of a rigid body's centre of mass or of a beam node (m).
    Y,
    /// A rigid body's angle (rad).
    Angle,
}

/// A driver: `coordinate` of `body` (a rigid body, a point mass, or a beam
/// `node` for x and y), minus the same coordinate of `relative_to` when
/// given, follows its initial value plus `speed` t (m/s or rad/s), the
/// `polynomial` `c0 + c1 t + c2 t^2 + ...` (t in s), or the time
/// `function` (a table through a C2 cubic spline). Give exactly one of the
/// three. Its reaction is the driving force (N) or torque (N m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriverDef {
    /// Body name.
    pub body: String,
    /// Node index (beams, x and y only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<i64>,
    /// The driven coordinate.
    pub coordinate: Coordinate,
    /// A second rigid body: drive the difference of coordinates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_to: Option<String>,
    /// Constant rate from the initial value (m/s or rad/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f64>,
    /// Polynomial coefficients `c0, c1, ...` of the prescribed value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polynomial: Option<Vec<f64>>,
    /// The prescribed value as a time function.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub function: Option<FunctionDef>,
}

impl DriverDef {
    /// A driver of `body`'s `coordinate`; set exactly one of `speed`,
    /// `polynomial` and `function`.
    pub fn new(body: impl Into<String>, coordinate: Coordinate) -> Self {
        Self {
            body: body.into(),
            node: None,
            coordinate,
            relative_to: None,
            speed: None,
            polynomial: None,
            function: None,
        }
    }
}

/// A driver of an angle with no body and no motion yet: set `body` and
/// one of `speed`, `polynomial` and `function` (`..DriverDef::default()`);
/// an empty `body` is an unknown body when the scene is built.
impl Default for DriverDef {
    fn default() -> Self {
        Self::new("", Coordinate::Angle)
    }
}

/// A function of time, externally tagged:
///
/// * `{"polynomial": [c0, c1, ...]}`: `c0 + c1 t + c2 t^2 + ...`;
/// * `{"sine": {"frequency": f, "phase": p, "amplitude": a, "offset": b}}`:
///   `b + a sin(2 pi f t + p)` (Hz, rad; phase and offset default 0,
///   amplitude 1);
/// * `{"smooth_step": {"t0": a, "t1": b, "from": y0, "to": y1}}`: a quintic
///   rest-to-rest move from `y0` at `a` to `y1` at `b`, with zero velocity
///   and acceleration at both ends, held outside `[a, b]`;
/// * `{"custom": name}`: a time law written in Rust (value and two
///   derivatives), given to the simulation under that name;
/// * `{"table": [[t0, y0], [t1, y1], ...]}` (times increasing): linear
///   between the points as a load's factor, a C2 cubic spline with zero end
///   slopes as a driver's motion; held at the end values outside (where the
///   spline's acceleration jumps to zero).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum FunctionDef {
    /// Coefficients `c0, c1, ...` (units of the value per s^k).
    Polynomial(Vec<f64>),
    /// `sin(2 pi f t + p)`.
    Sine(SineDef),
    /// A quintic rest-to-rest move.
    SmoothStep(SmoothStepDef),
    /// Points `[t, y]` (s, value), at least two, times increasing.
    Table(Vec<[f64; 2]>),
    /// A time law written in Rust, by the name it was given to the
    /// simulation with (see `simulation::Extensions`).
    Custom(String),
}

/// `offset + amplitude sin(2 pi frequency t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineDef {
    /// Frequency `f` (Hz).
    pub frequency: f64,
    /// Phase `p` (rad), default 0.
    #[serde(default)]
    pub phase: f64,
    /// Amplitude (units of the value), default 1.
    #[serde(default = "one")]
    pub amplitude: f64,
    /// Offset (units of the value), default 0.
    #[serde(default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

impl SineDef {
    /// `sin(2 pi frequency t)`, `frequency` in Hz: phase 0, amplitude 1,
    /// offset 0.
    pub fn new(frequency: f64) -> Self {
        Self {
            frequency,
            phase: 0.0,
            amplitude: 1.0,
            offset: 0.0,
        }
    }
}

/// `sin(2 pi t)`: 1 Hz, phase 0, amplitude 1, offset 0.
impl Default for SineDef {
    fn default() -> Self {
        Self::new(1.0)
    }
}

/// A quintic move `y0 + (y1 - y0) (10 s^3 - 15 s^4 + 6 s^5)`,
/// `s = (t - t0) / (t1 - t0)`, held outside `[t0, t1]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SmoothStepDef {
    /// Start time (s).
    pub t0: f64,
    /// End time (s), > `t0`.
    pub t1: f64,
    /// Value before `t0`.
    pub from: f64,
    /// Value after `t1`.
    pub to: f64,
}

impl SmoothStepDef {
    /// The move from `from` at `t0` (s) to `to` at `t1` (s).
    pub fn new(t0: f64, t1: f64, from: f64, to: f64) -> Self {
        Self { t0, t1, from, to }
    }
}

/// The unit move from 0 at t = 0 to 1 at t = 1 s.
impl Default for SmoothStepDef {
    fn default() -> Self {
        Self::new(0.0, 1.0, 0.0, 1.0)
    }
}

/// A load definition, tagged by `"type"`. Every load may carry `"time"`,
/// a function of time multiplying it (evaluated at t = 0 in statics);
/// without it the load is constant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LoadDef {
    /// A force (N), fixed in direction, at a beam `node` or point `s`, at a
    /// rigid body's local `point` (default its centre of mass; off the
    /// centre it also exerts a moment), or on a point mass.
    Point(PointLoadDef),
    /// A torque (N m) on a rigid body.
    Torque(TorqueDef),
    /// A force per unit length (N/m, global direction) along a whole beam,
    /// as consistent nodal forces.
    Distributed(DistributedLoadDef),
}

/// The fields of a point load.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLoadDef {
    /// Body name.
    pub body: String,
    /// Node index (beams).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<i64>,
    /// Arc length along the beam (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s: Option<f64>,
    /// Local point (rigid bodies, m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 2]>,
    /// Force (N).
    pub force: [f64; 2],
    /// Time factor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<FunctionDef>,
}

impl PointLoadDef {
    /// A constant `force` (N) at `body`'s centre of mass (rigid) or on a
    /// point mass; set `node`, `s` or `point` for another point.
    pub fn new(body: impl Into<String>, force: [f64; 2]) -> Self {
        Self {
            body: body.into(),
            force,
            ..Self::default()
        }
    }
}

/// The fields of a torque load.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorqueDef {
    /// Body name.
    pub body: String,
    /// Torque, counter-clockwise positive (N m).
    pub torque: f64,
    /// Time factor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<FunctionDef>,
}

impl TorqueDef {
    /// A constant `torque` (N m, counter-clockwise) on the rigid `body`.
    pub fn new(body: impl Into<String>, torque: f64) -> Self {
        Self {
            body: body.into(),
            torque,
            time: None,
        }
    }
}

/// The fields of a distributed load.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistributedLoadDef {
    /// The beam's name.
    pub body: String,
    /// Force per unit of reference length `[wx, wy]` (N/m).
    pub force_per_length: [f64; 2],
    /// Time factor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<FunctionDef>,
}

impl DistributedLoadDef {
    /// A constant `force_per_length` (N/m) along the beam `body`.
    pub fn new(body: impl Into<String>, force_per_length: [f64; 2]) -> Self {
        Self {
            body: body.into(),
            force_per_length,
            time: None,
        }
    }
}

/// A force element, tagged by `"type"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceDef {
    /// A spring and a damper in parallel between a point of `body` (`node`,
    /// `s` or `point`, as for joints) and a ground point or another body's
    /// point `to`, acting along the line between them with the tension
    /// `stiffness (d - rest_length) + damping d'` (N; d in m).
    SpringDamper(SpringDamperDef),
    /// A torsional spring and damper on a rigid body's angle relative to
    /// another rigid body's (or the ground's), with the torque
    /// `stiffness (phi - rest_angle) + damping phi'` (N m; phi in rad).
    RotationalSpringDamper(RotationalSpringDamperDef),
}

/// The fields of a spring-damper between two points; give exactly one of
/// `ground` and `to`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringDamperDef {
    /// Body name of the first point.
    pub body: String,
    /// Node index (beams).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<i64>,
    /// Arc length along the beam (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub s: Option<f64>,
    /// Local point (rigid bodies, m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 2]>,
    /// Ground point of the other end (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<[f64; 2]>,
    /// The other end on a body.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<NodeRef>,
    /// Stiffness `k` (N/m), >= 0; default 0.
    #[serde(default)]
    pub stiffness: f64,
    /// Damping `c` (N s/m), >= 0; default 0.
    #[serde(default)]
    pub damping: f64,
    /// Rest length `l0` (m), >= 0; default the initial distance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_length: Option<f64>,
}

impl SpringDamperDef {
    /// A spring-damper from `body`'s centre of mass (rigid) or point mass,
    /// of zero stiffness and damping; set the point, `ground` or `to`,
    /// `stiffness` and `damping`.
    pub fn new(body: impl Into<String>) -> Self {
        Self {
            body: body.into(),
            ..Self::default()
        }
    }
}

/// The fields of a rotational spring-damper.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationalSpringDamperDef {
    /// The rigid body whose angle it acts on.
    pub body: String,
    /// A second rigid body: the angle is relative to its; default the ground.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_to: Option<String>,
    /// Stiffness `k` (N m/rad), >= 0; default 0.
    #[serde(default)]
    pub stiffness: f64,
    /// Damping `c` (N m s/rad), >= 0; default 0.
    #[serde(default)]
    pub damping: f64,
    /// Rest angle (rad); default the initial relative angle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rest_angle: Option<f64>,
}

impl RotationalSpringDamperDef {
    /// A torsional spring-damper on the rigid `body`'s angle to the
    /// ground, of zero stiffness and damping.
    pub fn new(body: impl Into<String>) -> Self {
        Self {
            body: body.into(),
            ..Self::default()
        }
    }
}

/// What a sensor records: `{"body": name, "node": i}` (or `"s"`,
/// `"point"`: a point's position, m; with `"quantity"` another quantity of
/// it, see [`Quantity`]), `{"energy": kind}` (an energy of the whole
/// system, J), `{"reaction": j}` (the reactions of `joints[j]`: the forces,
/// N, and moments, N m, it exerts on its first body) or `{"force": i}`
/// (the tension, N, or torque, N m, of `forces[i]`).
#[derive(Debug, Clone, PartialEq)]
pub enum SensorDef {
    /// The position of a body point.
    Node(NodeRef),
    /// Another quantity of a body point or body.
    Quantity {
        /// The point (for a rigid body's angle: the body).
        at: NodeRef,
        /// What is recorded.
        quantity: Quantity,
    },
    /// An energy of the whole system.
    Energy(EnergyKind),
    /// The reactions of the joint with this index in `joints`.
    Reaction(usize),
    /// The tension or torque of the force element with this index in
    /// `forces`.
    Force(usize),
}

/// What a point sensor records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// The point's position (m): the default.
    #[default]
    Position,
    /// The point's velocity (m/s).
    Velocity,
    /// A rigid body's angle (rad), continuous (no wrap at pi).
    Angle,
    /// A rigid body's angular velocity (rad/s).
    AngularVelocity,
    /// A beam's axial strain at the point: the linear model's chord strain
    /// of the element, the cable's `|r'| - 1`.
    Strain,
    /// A beam's curvature `(r' x r'') / |r'|^2` at the point (1/m).
    Curvature,
    /// A beam's axial force at the point, tension positive (N): `EA` times
    /// the strain, plus `d_a` times its rate with material damping.
    AxialForce,
    /// A beam's bending moment at the point (N m): `EI` times the
    /// curvature, plus `d_b` times its rate with material damping.
    BendingMoment,
}

/// The energies a sensor can record (J). The linear stiffness model is not
/// derived from a potential, so `strain` (`1/2 e^T K_T e + 1/2 EA l eps^2`
/// per element, plus the springs' `1/2 k (d - l0)^2`) and hence `total` are
/// not exactly conserved even by an energy-conserving integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnergyKind {
    /// `1/2 q'^T M q'`.
    Kinetic,
    /// Potential of gravity and the loads, `-F^T (q - q0)` with each load
    /// at its current time factor (zero in the initial configuration).
    Potential,
    /// Elastic energy of the beams and springs.
    Strain,
    /// Kinetic + potential + strain.
    Total,
}

const SENSOR_FORMAT: &str = r#"expected {"body": name, "node": i | "s": arc length | "point": [x, y], "quantity": "position" | "velocity" | "angle" | "angular_velocity" | "strain" | "curvature" | "axial_force" | "bending_moment"}, {"energy": "kinetic" | "potential" | "strain" | "total"}, {"reaction": joint index} or {"force": force element index}"#;

impl<'de> Deserialize<'de> for SensorDef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error as _;
        let mut v = serde_json::Value::deserialize(d)?;
        let Some(map) = v.as_object_mut() else {
            return Err(D::Error::custom(SENSOR_FORMAT));
        };
        let context = |e: serde_json::Error| D::Error::custom(format!("{e}: {SENSOR_FORMAT}"));
        for key in ["energy", "reaction", "force"] {
            let Some(value) = map.get(key) else { continue };
            if map.len() > 1 {
                return Err(D::Error::custom(format!(
                    "a {key} sensor has the one key \"{key}\": {SENSOR_FORMAT}"
                )));
            }
            let value = value.clone();
            return match key {
                "energy" => serde_json::from_value(value).map(SensorDef::Energy),
                "reaction" => serde_json::from_value(value).map(SensorDef::Reaction),
                _ => serde_json::from_value(value).map(SensorDef::Force),
            }
            .map_err(context);
        }
        let quantity: Quantity = match map.remove("quantity") {
            Some(q) => serde_json::from_value(q).map_err(context)?,
            None => Quantity::Position,
        };
        let at = serde_json::from_value(v).map_err(context)?;
        Ok(match quantity {
            Quantity::Position => SensorDef::Node(at),
            quantity => SensorDef::Quantity { at, quantity },
        })
    }
}

impl Serialize for SensorDef {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            SensorDef::Node(r) => r.serialize(s),
            SensorDef::Quantity { at, quantity } => {
                let mut v = serde_json::to_value(at).map_err(serde::ser::Error::custom)?;
                v["quantity"] = serde_json::json!(quantity);
                v.serialize(s)
            }
            SensorDef::Energy(k) => serde_json::json!({ "energy": k }).serialize(s),
            SensorDef::Reaction(j) => serde_json::json!({ "reaction": j }).serialize(s),
            SensorDef::Force(i) => serde_json::json!({ "force": i }).serialize(s),
        }
    }
}

/// Which quantity the step is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepPolicy {
    /// `step` is the physical step `h` (s), whatever the scales.
    #[default]
    Physical,
    /// `step` is the non-dimensional step `h*`; the physical step is `T h*`
    /// (the paper's practice).
    Scaled,
}

/// The scales of the non-dimensional layer: `"none"` (dimensional),
/// `"paper"` (L = beam length, F = weight of one element) or
/// `{"length": L, "force": F}` (m, N).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ScalesDef {
    /// Dimensional: the solver sees SI values.
    #[default]
    None,
    /// The paper's scales, from the first beam (by name).
    Paper,
    /// Custom length (m) and force (N) scales, both > 0.
    Custom {
        /// Length scale (m).
        length: f64,
        /// Force scale (N).
        force: f64,
    },
}

const SCALES_FORMAT: &str = r#"expected "none", "paper" or {"length": L, "force": F}"#;

impl<'de> Deserialize<'de> for ScalesDef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use serde::de::Error as _;
        match serde_json::Value::deserialize(d)? {
            serde_json::Value::String(s) => match s.as_str() {
                "none" => Ok(ScalesDef::None),
                "paper" => Ok(ScalesDef::Paper),
                other => Err(D::Error::custom(format!(
                    "unknown scales \"{other}\": {SCALES_FORMAT}"
                ))),
            },
            serde_json::Value::Object(map) => {
                let get = |k: &str| {
                    map.get(k)
                        .and_then(serde_json::Value::as_f64)
                        .ok_or_else(|| {
                            D::Error::custom(format!(
                                "scales: missing number \"{k}\": {SCALES_FORMAT}"
                            ))
                        })
                };
                if let Some(k) = map.keys().find(|k| *k != "length" && *k != "force") {
                    return Err(D::Error::custom(format!(
                        "scales: unknown key \"{k}\": {SCALES_FORMAT}"
                    )));
                }
                Ok(ScalesDef::Custom {
                    length: get("length")?,
                    force: get("force")?,
                })
            }
            _ => Err(D::Error::custom(SCALES_FORMAT)),
        }
    }
}

impl Serialize for ScalesDef {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            ScalesDef::None => s.serialize_str("none"),
            ScalesDef::Paper => s.serialize_str("paper"),
            ScalesDef::Custom { length, force } => {
                serde_json::json!({"length": length, "force": force}).serialize(s)
            }
        }
    }
}

/// Newmark parameters; an omitted field takes its default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NewmarkDef {
    /// `beta` (default 0.3025).
    pub beta: f64,
    /// `gamma` (default 0.6).
    pub gamma: f64,
}

impl Default for NewmarkDef {
    /// `alpha = 0.1`: `gamma = 1/2 + alpha = 0.6`, `beta = (1 + alpha)^2 / 4 = 0.3025`,
    /// unconditionally stable with mild high-frequency damping.
    fn default() -> Self {
        Self {
            beta: 0.3025,
            gamma: 0.6,
        }
    }
}

impl NewmarkDef {
    /// Newmark's `beta` and `gamma`.
    pub fn new(beta: f64, gamma: f64) -> Self {
        Self { beta, gamma }
    }
}

/// HHT-alpha parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HhtDef {
    /// `alpha in [-1/3, 0]`; more negative damps more.
    pub alpha: f64,
}

impl HhtDef {
    /// HHT with `alpha` in `[-1/3, 0]`.
    pub fn new(alpha: f64) -> Self {
        Self { alpha }
    }
}

/// `alpha = -0.1`: mild high-frequency damping, spectral radius
/// `(1 + alpha) / (1 - alpha) = 0.82` at infinite `omega h`.
impl Default for HhtDef {
    fn default() -> Self {
        Self::new(-0.1)
    }
}

/// Generalized-alpha parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneralizedAlphaDef {
    /// Spectral radius at infinite `omega h`, in `[0, 1]`; smaller damps
    /// the high frequencies more (1: none).
    pub rho_inf: f64,
}

impl GeneralizedAlphaDef {
    /// Generalized-alpha with the spectral radius `rho_inf` in `[0, 1]`.
    pub fn new(rho_inf: f64) -> Self {
        Self { rho_inf }
    }
}

/// `rho_inf = 0.9`, the spectral radius of Exudyn's default.
impl Default for GeneralizedAlphaDef {
    fn default() -> Self {
        Self::new(0.9)
    }
}

/// Solver settings; every field has a documented default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverDef {
    /// End time (s), default 2.
    pub end_time: f64,
    /// Step: physical `h` (s) or `h*`, per `step_policy`; default 1e-3. The
    /// run takes whole steps, the last one reaching or passing `end_time`.
    pub step: f64,
    /// How `step` is read; default `physical`.
    pub step_policy: StepPolicy,
    /// Scales of the non-dimensional layer; default `none`.
    pub scales: ScalesDef,
    /// Newmark parameters; default beta = 0.3025, gamma = 0.6. Exclusive
    /// with `hht`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub newmark: Option<NewmarkDef>,
    /// HHT-alpha instead of Newmark: `{"alpha": a}`, `a in [-1/3, 0]`
    /// (second order; `alpha = 0` is the trapezoidal rule).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hht: Option<HhtDef>,
    /// Generalized-alpha instead of Newmark: `{"rho_inf": r}`, `r in [0, 1]`
    /// (second order, equations at `t_{n+1}`, least low-frequency damping).
    /// Exclusive with `newmark` and `hht`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub generalized_alpha: Option<GeneralizedAlphaDef>,
    /// Newton's matrix policy: `"reuse"` (modified Newton, default) or
    /// `"full"` (refresh at every iteration).
    pub jacobian: JacobianDef,
    /// The LU of Newton's matrix: `"auto"` (default: banded when the
    /// unknowns, reordered, leave a narrow band, as for beams and chains;
    /// sparse otherwise), `"band"` or `"sparse"`. Changes round-off only.
    pub linear_solver: LinearSolverDef,
    /// Newton convergence tolerance on the weighted increment, relative to
    /// the model's size ([`crate::Model::characteristic_length`]); default
    /// 1e-10, at least 1e-15 (double precision's reach).
    pub tolerance: f64,
    /// Newton iteration budget per step; default 25.
    pub max_iterations: usize,
    /// Bound on every element's |chord strain| beyond which the run stops
    /// as unphysical for the linear stiffness model; default 0.1. (Measured
    /// on the paper's pendulum: damped converged runs reach 2-3 %, lightly
    /// damped HHT runs 5-6 %; the diverging one-element model passes 0.1 at
    /// t = 0.755 s and 0.34 two steps later.)
    pub strain_limit: f64,
    /// Assemble the initial state from rough placements; default false.
    /// When set, initial positions that violate the joints (drivers at
    /// `t = 0` included) are moved onto them by the least rigid change:
    /// rigid bodies by their `x`, `y`, angle, point masses by translation,
    /// each beam as a rigid body (so it stays unstressed), with a warning
    /// per moved body (see [`crate::model::Moved`]). When not set, a
    /// violation beyond [`crate::model::PROJECTION_LIMIT`] of the largest
    /// body's size is rejected and smaller ones are projected away.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub assemble: bool,
}

/// Newton's matrix policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JacobianDef {
    /// Full Newton: a fresh matrix at every iteration.
    Full,
    /// Modified Newton: the matrix is kept while it serves (the default).
    #[default]
    Reuse,
}

/// The LU of Newton's matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinearSolverDef {
    /// Banded when the reordered unknowns leave a narrow band, sparse
    /// otherwise (the default).
    #[default]
    Auto,
    /// The banded LU.
    Band,
    /// faer's sparse LU.
    Sparse,
}

impl Default for SolverDef {
    fn default() -> Self {
        Self {
            end_time: 2.0,
            step: 1e-3,
            step_policy: StepPolicy::Physical,
            scales: ScalesDef::None,
            newmark: None,
            hht: None,
            generalized_alpha: None,
            jacobian: JacobianDef::Reuse,
            linear_solver: LinearSolverDef::Auto,
            tolerance: 1e-10,
            max_iterations: 25,
            strain_limit: 0.1,
            assemble: false,
        }
    }
}

/// The shape of a planar rigid body, in its local frame (m).
///
/// Externally tagged in scene files:
///
/// * `{"ball": r}`: a disc of radius `r` centred on the origin;
/// * `{"cuboid": [a, b]}`: a rectangle of half extents `a` along the local x
///   axis and `b` along the local y axis, centred on the origin;
/// * `{"capsule": {"half_height": h, "radius": r}}`: the segment from
///   `(0, -h)` to `(0, h)` (along the local y axis, as rapier's `capsule_y`)
///   swept by a disc of radius `r`: a `2r x 2h` rectangle with a half disc
///   on each end;
/// * `{"convex": [[x, y], ...]}`: a convex polygon given by its vertices in
///   order around the boundary (either direction).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeDef {
    /// A disc: its radius (m), > 0.
    Ball(f64),
    /// A rectangle: its half width and half height `[a, b]` (m), > 0.
    Cuboid([f64; 2]),
    /// A stadium along the local y axis.
    Capsule {
        /// Half length of the core segment (m), > 0.
        half_height: f64,
        /// Radius of the swept disc (m), > 0.
        radius: f64,
    },
    /// A convex polygon: at least 3 vertices `[x, y]` (m) in boundary order,
    /// counter-clockwise or clockwise; collinear vertices are allowed.
    Convex(Vec<[f64; 2]>),
}
