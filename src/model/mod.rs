//! The validated model: bodies with their coordinates, constraint rows,
//! loads and sensors, all resolved to global coordinate indices and in SI
//! units. Built once from a [`crate::Scene`]; immutable afterwards. It
//! holds no solver settings (see [`crate::simulation::Settings`]).

pub mod beam;
mod build;
pub mod cable;
pub mod function;
pub mod joint;
pub(crate) mod lanes;
mod rank;
pub mod shape;

pub use beam::AncfElement;
pub use build::PROJECTION_LIMIT;
pub use build::assemble::{ASSEMBLY_TOLERANCE, Moved};
pub use function::TimeFunction;
pub use joint::{ConstraintRow, Equation, Nonlinear, Point, RowKind};

use crate::element::{Load, PointLoad, RotationalSpringDamper, SpringDamper};
use crate::scene::EnergyKind;

/// A planar ANCF beam meshed into equal elements.
///
/// Node `i` owns the four global coordinates `offset + 4 i .. offset + 4 i + 4`
/// = `[x, y, dx/ds, dy/ds]`; element `k` spans nodes `k` and `k + 1`, i.e. the
/// eight consecutive coordinates starting at `offset + 4 k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Beam {
    /// Body name from the scene.
    pub name: String,
    /// First global coordinate.
    pub offset: usize,
    /// Number of elements `n`.
    pub elements: usize,
    /// The (common) element of this uniform mesh.
    pub element: AncfElement,
    /// First node's reference position (m).
    pub start: [f64; 2],
    /// Unit direction from the first to the last node.
    pub direction: [f64; 2],
    /// Bound on every element's |chord strain| beyond which a state is
    /// unphysical for the linear stiffness model.
    pub strain_limit: f64,
    /// Material damping, if any.
    pub damping: Option<BeamDamping>,
    /// The model of its elastic forces.
    pub formulation: Formulation,
}

/// A beam's elastic model: the paper's linear stiffness model, with the
/// forces of [`AncfElement`], or the fully nonlinear cable of
/// [`cable::CableElement`] (the mass is the same for both).
#[derive(Debug, Clone, Copy, PartialEq)]
#[expect(
    clippy::large_enum_variant,
    reason = "one per beam, copied once into the beam at build time"
)]
pub enum Formulation {
    /// Berzeri & Shabana's linear stiffness model (the paper's).
    LinearStiffness,
    /// The nonlinear cable, with its quadrature.
    Nonlinear(cable::CableElement),
}

/// A beam's material damping: the axial force gains `axial` times the
/// chord strain rate (N s), the bending moment `bending` times the rate of
/// the curvature `kappa` of [`cable::Section`] (N m^2 s). Both rates vanish
/// under rigid motions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamDamping {
    /// `d_a` (N s).
    pub axial: f64,
    /// `d_b` (N m^2 s).
    pub bending: f64,
}

impl Beam {
    /// Global index of node `node`'s x coordinate.
    pub fn node_dof(&self, node: usize) -> usize {
        self.offset + 4 * node
    }

    /// Total length (m).
    pub fn length(&self) -> f64 {
        self.element.length * self.elements as f64
    }

    /// Number of coordinates, `4 (n + 1)`.
    pub fn ndof(&self) -> usize {
        4 * (self.elements + 1)
    }
}

/// A planar rigid body: coordinates `(x, y, theta)` of its centre of mass
/// and orientation, at `offset .. offset + 3`; constant mass matrix
/// `diag(m, m, J)`.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    /// Body name from the scene.
    pub name: String,
    /// First global coordinate.
    pub offset: usize,
    /// Mass (kg).
    pub mass: f64,
    /// Moment of inertia about the centre of mass (kg m^2).
    pub inertia: f64,
}

impl RigidBody {
    /// Radius of gyration `sqrt(J / m)` (m): the length that turns an angle
    /// into a displacement for Newton's convergence test.
    pub fn radius(&self) -> f64 {
        (self.inertia / self.mass).sqrt()
    }
}

/// A point mass: coordinates `(x, y)` at `offset .. offset + 2`, mass
/// matrix `diag(m, m)`.
#[derive(Debug, Clone, PartialEq)]
pub struct PointMass {
    /// Body name from the scene.
    pub name: String,
    /// First global coordinate.
    pub offset: usize,
    /// Mass (kg).
    pub mass: f64,
}

/// A beam's section quantity (see [`crate::scene::Quantity`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SectionQuantity {
    /// Axial strain.
    Strain,
    /// Curvature (1/m).
    Curvature,
    /// Axial force (N).
    AxialForce,
    /// Bending moment (N m).
    BendingMoment,
}

/// A force element of the scene, in its `forces` order.
#[derive(Debug, Clone, PartialEq)]
pub enum Force {
    /// A spring-damper between two points.
    SpringDamper(SpringDamper),
    /// A rotational spring-damper between two angles.
    RotationalSpringDamper(RotationalSpringDamper),
}

/// What a sensor records.
#[derive(Debug, Clone, PartialEq)]
pub enum SensorKind {
    /// The position of a point: a beam node or point, a rigid-body point or
    /// a point mass.
    Position(Point),
    /// The velocity of such a point (m/s).
    Velocity(Point),
    /// A rigid body's angle (rad), by its coordinate.
    Angle(usize),
    /// A rigid body's angular velocity (rad/s), by its angle coordinate.
    AngularVelocity(usize),
    /// The tension (N) or torque (N m) of `forces[i]`.
    Force(usize),
    /// A section quantity of a beam at `xi` in one of its elements.
    Section {
        /// The beam's index in [`Model::beams`].
        beam: usize,
        /// The element.
        element: usize,
        /// The point in it, `xi = x / l` in `[0, 1]`.
        xi: f64,
        /// What is recorded.
        quantity: SectionQuantity,
    },
    /// An energy of the whole system.
    Energy(EnergyKind),
    /// The reactions of one joint: `-lambda_r` of its constraint rows `r`
    /// (global constraint indices), each with its component name.
    Reaction(Vec<(usize, &'static str)>),
}

/// The longest beam or the largest rigid radius of gyration (m): the size
/// of the model's largest body.
pub(crate) fn largest_body(beams: &[Beam], rigids: &[RigidBody]) -> f64 {
    let radius = rigids.iter().map(RigidBody::radius).fold(0.0, f64::max);
    beams
        .iter()
        .map(Beam::length)
        .fold(0.0, f64::max)
        .max(radius)
}

/// The model's size (m), see [`Model::characteristic_length`]; `q0` holds
/// the rigid bodies' initial centres and the point masses' positions.
pub(crate) fn characteristic_length(
    beams: &[Beam],
    rigids: &[RigidBody],
    point_masses: &[PointMass],
    q0: &[f64],
) -> f64 {
    let ends = beams.iter().flat_map(|b| {
        let (l, [x, y], [dx, dy]) = (b.length(), b.start, b.direction);
        [[x, y], [x + l * dx, y + l * dy]]
    });
    let offsets = rigids.iter().map(|r| r.offset);
    let centres = offsets
        .chain(point_masses.iter().map(|p| p.offset))
        .map(|o| [q0[o], q0[o + 1]]);
    let points: Vec<[f64; 2]> = ends.chain(centres).collect();
    // The largest distance between two points: unlike a bounding box's
    // diagonal, it does not change when the scene is rotated.
    let span = points
        .iter()
        .enumerate()
        .flat_map(|(k, p)| {
            points[k + 1..]
                .iter()
                .map(move |q| (p[0] - q[0]).hypot(p[1] - q[1]))
        })
        .fold(0.0, f64::max);
    let size = span.max(largest_body(beams, rigids));
    // A lone point mass has no extent of its own: measure it in metres.
    if size > 0.0 { size } else { 1.0 }
}

/// A recorded quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    /// Sensor name from the scene.
    pub name: String,
    /// What it records.
    pub kind: SensorKind,
}

/// The whole validated model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Beams, in the scene's (alphabetical) body order.
    pub beams: Vec<Beam>,
    /// Initial coordinates (the straight reference configuration).
    pub q0: Vec<f64>,
    /// Per coordinate, the factor turning it into a length: 1 for positions,
    /// the beam's element length for slopes (the paper's hat coordinates;
    /// meshes are uniform).
    pub length_factor: Vec<f64>,
    /// Rigid bodies, in the scene's body order.
    pub rigids: Vec<RigidBody>,
    /// Point masses, in the scene's body order.
    pub point_masses: Vec<PointMass>,
    /// Coordinates that are angles (rigid bodies): not scaled by lengths.
    pub angles: Vec<usize>,
    /// Initial velocities (m/s, rad/s; zero for beams); made consistent
    /// with the constraints before a run.
    pub v0: Vec<f64>,
    /// Linear constraint equations, in joint order.
    pub rows: Vec<ConstraintRow>,
    /// Nonlinear constraint equations, numbered after `rows`.
    pub nonlinear: Vec<Nonlinear>,
    /// The torques and distributed loads, as generalised forces.
    pub loads: Vec<Load>,
    /// The point loads.
    pub point_loads: Vec<PointLoad>,
    /// The force elements, in the scene's order.
    pub forces: Vec<Force>,
    /// Gravity vector (m/s^2), if any (never zero).
    pub gravity: Option<[f64; 2]>,
    /// Sensors.
    pub sensors: Vec<Sensor>,
    /// The bodies that assembly from rough placements moved onto the
    /// joints (`"solver": {"assemble": true}`), with how far; empty when
    /// nothing moved (or the scene did not ask). [`Model::q0`] and the
    /// beams' reference configurations are the assembled ones.
    pub moved: Vec<Moved>,
}

impl Model {
    /// Number of coordinates.
    pub fn n_q(&self) -> usize {
        self.q0.len()
    }

    /// The model's size (m): the largest distance between two of its beams'
    /// ends, rigid bodies' centres of mass and point masses at the initial
    /// state, and at
    /// least its largest body (the longest beam, or a lone body's radius of
    /// gyration). Newton's convergence test is relative to it, so it
    /// behaves alike at every scale, and for a mechanism it measures the
    /// whole mechanism (a chain of 50 links of 0.1 m: 4.9 m, not a link's
    /// 0.029 m radius of gyration, which made the test 170 times stricter).
    /// Far-apart independent parts share one size, and so one tolerance. A
    /// model without extent (a lone point mass) has the size 1 m.
    pub fn characteristic_length(&self) -> f64 {
        characteristic_length(&self.beams, &self.rigids, &self.point_masses, &self.q0)
    }

    /// Every position coordinate (a beam node's, a rigid body's or a
    /// point mass's x and y), in coordinate order per body.
    pub fn position_coordinates(&self) -> impl Iterator<Item = usize> + '_ {
        let beam_nodes = self
            .beams
            .iter()
            .flat_map(|b| (0..=b.elements).map(|k| b.node_dof(k)));
        beam_nodes
            .chain(self.rigids.iter().map(|r| r.offset))
            .chain(self.point_masses.iter().map(|p| p.offset))
            .flat_map(|first| [first, first + 1])
    }

    /// Number of constraint equations: linear rows, then the nonlinear ones.
    pub fn n_constraints(&self) -> usize {
        self.rows.len() + self.nonlinear.iter().map(Nonlinear::rows).sum::<usize>()
    }

    /// Every constraint equation's dimension, in the global row order.
    pub fn row_kinds(&self) -> impl Iterator<Item = RowKind> + '_ {
        let nonlinear = self
            .nonlinear
            .iter()
            .flat_map(|j| std::iter::repeat_n(j.kind(), j.rows()));
        self.rows.iter().map(|r| r.kind).chain(nonlinear)
    }

    /// Every constraint equation's joint and reaction name, in the global
    /// row order.
    pub fn row_labels(&self) -> impl Iterator<Item = (usize, &'static str)> + '_ {
        let nonlinear = self
            .nonlinear
            .iter()
            .flat_map(|j| j.labels().iter().map(|&l| (j.joint, l)));
        self.rows
            .iter()
            .map(|r| (r.joint, r.label))
            .chain(nonlinear)
    }

    /// The warning listing [`Model::moved`], or `None` when nothing moved.
    pub fn assembly_warning(&self) -> Option<String> {
        build::assemble::warning(&self.moved)
    }

    /// The first beam (by name): the reference body of the paper's scales;
    /// `None` only for a hand-built model without beams.
    pub fn first_beam(&self) -> Option<&Beam> {
        self.beams.first()
    }
}
