//! `Scene -> Model`, by stage: value checks and body constants
//! ([`validate`]), point resolution ([`resolve`]), joint lowering
//! ([`joints`]), assembly from rough placements when the scene asks for it
//! ([`assemble`]), the joints' checks at the initial state ([`checks`]),
//! loads ([`loads`]), force elements ([`forces`]) and sensors
//! ([`sensors`]).

pub(super) mod assemble;
mod checks;
mod forces;
mod joints;
mod loads;
mod resolve;
mod sensors;
mod validate;

use checks::{check_assembly, check_rank};
use resolve::Resolver;
use validate::{finite, finite2, positive};

use super::function::TimeLaws;
use super::{Model, Point, PointMass, RigidBody};
use crate::error::{Error, Result};
use crate::scene::{BodyDef, NodeRef, Scene};

/// A joint may be off at the initial state by at most this fraction of the
/// largest body's size: smaller violations are assembly tolerances, projected away
/// before a run (with a warning); larger ones are rejected as a misplaced
/// point.
pub const PROJECTION_LIMIT: f64 = 0.01;

/// Upper bound on the elements of one beam: 4e5 coordinates, about 0.5 GB
/// of matrix storage; far beyond what a planar beam needs to converge.
pub const MAX_ELEMENTS: usize = 100_000;

/// A body's initial state: its coordinates and velocities (a beam's
/// coordinates are its reference mesh, filled in from the beam).
type Start = (Vec<f64>, Vec<f64>);

/// Writes `beam`'s straight reference configuration into its coordinates
/// of `q`: node `i` at `start + s_i u` with the unit slope `u`.
fn reference_mesh(beam: &super::Beam, q: &mut [f64]) {
    let (l, u) = (beam.element.length, beam.direction);
    for node in 0..=beam.elements {
        let d = beam.node_dof(node);
        let s = node as f64 * l;
        q[d..d + 4].copy_from_slice(&[
            beam.start[0] + s * u[0],
            beam.start[1] + s * u[1],
            u[0],
            u[1],
        ]);
    }
}

/// The nodal velocities of `beam` in the rigid motion at velocity `v`
/// (m/s) of its first node and angular velocity `w` (rad/s): a node at
/// `r` moves at `v + w k x (r - start)`, its unit slope `u` at `w k x u`.
fn beam_rigid_motion(beam: &super::Beam, v: [f64; 2], w: f64) -> Vec<f64> {
    let (l, u) = (beam.element.length, beam.direction);
    (0..=beam.elements)
        .flat_map(|node| {
            let s = node as f64 * l;
            [
                v[0] - w * s * u[1],
                v[1] + w * s * u[0],
                -w * u[1],
                w * u[0],
            ]
        })
        .collect()
}

impl Model {
    /// Validates `scene` (all but its `solver` section, which
    /// [`crate::simulation::Settings`] validates; its `strain_limit` and
    /// `end_time` bound the model's states and time functions, and its
    /// `assemble` moves rough placements onto the joints, see
    /// [`Model::moved`]) and builds the model.
    pub fn from_scene(scene: &Scene) -> Result<Self> {
        Self::from_scene_with(scene, &TimeLaws::new())
    }

    /// As [`Model::from_scene`], with the Rust time laws the scene's
    /// `{"custom": name}` functions name.
    pub fn from_scene_with(scene: &Scene, laws: &TimeLaws) -> Result<Self> {
        if scene.bodies.is_empty() {
            return Err(Error::invalid("bodies", "the scene has no bodies"));
        }
        let strain_limit = positive("solver.strain_limit", scene.solver.strain_limit)?;
        let (mut beams, mut rigids, mut masses) = (Vec::new(), Vec::new(), Vec::new());
        let mut offset = 0;
        let mut start: Vec<(usize, Start)> = vec![];
        // Each beam's initial rigid motion: its first node's velocity and
        // its angular velocity, applied once assembly has placed it.
        let mut beam_motions = Vec::new();
        for (name, def) in &scene.bodies {
            let loc = format!("bodies.{name}");
            match def {
                BodyDef::AncfBeam {
                    velocity,
                    angular_velocity,
                    ..
                } => {
                    let b = validate::beam(name, def, offset, strain_limit)?;
                    let v = finite2(&format!("{loc}.velocity"), velocity.unwrap_or([0.0; 2]))?;
                    let w = finite(
                        &format!("{loc}.angular_velocity"),
                        angular_velocity.unwrap_or(0.0),
                    )?;
                    beam_motions.push((v, w));
                    offset += b.ndof();
                    beams.push(b);
                }
                BodyDef::Rigid {
                    position,
                    angle,
                    velocity,
                    angular_velocity,
                    ..
                } => {
                    let p = finite2(&format!("{loc}.position"), *position)?;
                    let v = finite2(&format!("{loc}.velocity"), velocity.unwrap_or([0.0; 2]))?;
                    let angle = finite(&format!("{loc}.angle"), *angle)?;
                    let w = finite(
                        &format!("{loc}.angular_velocity"),
                        angular_velocity.unwrap_or(0.0),
                    )?;
                    let (mass, inertia) = validate::rigid_mass(&loc, def)?;
                    rigids.push(RigidBody {
                        name: name.clone(),
                        offset,
                        mass,
                        inertia,
                    });
                    start.push((offset, (vec![p[0], p[1], angle], vec![v[0], v[1], w])));
                    offset += 3;
                }
                BodyDef::PointMass {
                    position,
                    mass,
                    velocity,
                } => {
                    let p = finite2(&format!("{loc}.position"), *position)?;
                    let v = finite2(&format!("{loc}.velocity"), velocity.unwrap_or([0.0; 2]))?;
                    masses.push(PointMass {
                        name: name.clone(),
                        offset,
                        mass: positive(&format!("{loc}.mass"), *mass)?,
                    });
                    start.push((offset, (p.to_vec(), v.to_vec())));
                    offset += 2;
                }
            }
        }
        let mut q0 = vec![0.0; offset];
        let mut v0 = vec![0.0; offset];
        for (o, (x, v)) in &start {
            q0[*o..*o + x.len()].copy_from_slice(x);
            v0[*o..*o + v.len()].copy_from_slice(v);
        }
        for b in &beams {
            reference_mesh(b, &mut q0);
        }
        // A joint's points are checked against the largest body, not the
        // whole scene: a pin misplaced by a link of a long chain is a typo.
        let scale = super::largest_body(&beams, &rigids);
        let (rows, nonlinear) =
            joints::joints(scene, &Resolver::new(&beams, &rigids, &masses), &q0, laws)?;
        let moved = if scene.solver.assemble {
            let size = super::characteristic_length(&beams, &rigids, &masses, &q0);
            let placement = assemble::Placement {
                beams: &mut beams,
                rigids: &rigids,
                masses: &masses,
                rows: &rows,
                nonlinear: &nonlinear,
                joints: &scene.joints,
                size,
            };
            assemble::assemble(placement, &mut q0)?
        } else {
            Vec::new()
        };
        let mut length_factor = vec![1.0; offset];
        for (b, &(v, w)) in beams.iter().zip(&beam_motions) {
            v0[b.offset..b.offset + b.ndof()].copy_from_slice(&beam_rigid_motion(b, v, w));
            for node in 0..=b.elements {
                let d = b.node_dof(node);
                length_factor[d + 2] = b.element.length;
                length_factor[d + 3] = b.element.length;
            }
        }
        for r in &rigids {
            length_factor[r.offset + 2] = r.radius();
        }
        let angles: Vec<usize> = rigids.iter().map(|r| r.offset + 2).collect();
        check_assembly(scene, &rows, &nonlinear, &q0, scale)?;
        check_rank(&rows, &nonlinear, &q0, &angles, scale)?;
        let res = Resolver::new(&beams, &rigids, &masses);
        // Zero gravity is no gravity: no force vector, no gravity pass.
        let gravity = scene
            .gravity
            .map(|g| finite2("gravity", g))
            .transpose()?
            .filter(|g| g[0] != 0.0 || g[1] != 0.0);
        let (loads, point_loads) = loads::loads(scene, &res, laws)?;
        let forces = forces::forces(&scene.forces, &res, &q0)?;
        let sensors = sensors::sensors(scene, &res, &rows, &nonlinear)?;
        if let Some(r) = &scene.reference {
            sensors::reference(r, &sensors)?;
        }
        Ok(Model {
            beams,
            rigids,
            point_masses: masses,
            angles,
            q0,
            v0,
            length_factor,
            rows,
            nonlinear,
            loads,
            point_loads,
            forces,
            gravity,
            sensors,
            moved,
        })
    }

    /// The point a scene reference names on this model's bodies (a beam
    /// node or point, a rigid-body point, a point mass), for attaching a
    /// user's force law ([`crate::element::user`]); `location` names it in
    /// errors.
    pub fn point(&self, location: &str, at: &NodeRef) -> Result<Point> {
        let res = Resolver::new(&self.beams, &self.rigids, &self.point_masses);
        Ok(res.point(res.attachment_ref(location, at)?))
    }

    /// The first coordinate of the rigid body `name`, for attaching a
    /// user's force law to the body as a whole.
    pub fn rigid_body(&self, location: &str, name: &str) -> Result<&RigidBody> {
        let res = Resolver::new(&self.beams, &self.rigids, &self.point_masses);
        Ok(&self.rigids[res.rigid(location, name, "the force law acts on a rigid body")?])
    }
}
