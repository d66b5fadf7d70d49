//! What connects the builder's bodies: joints and drivers, force
//! elements, loads, and the sensors that record them. Each method turns
//! its [`Point`]s into the scene's fields; the raw forms
//! ([`SceneBuilder::joint`], [`SceneBuilder::force`],
//! [`SceneBuilder::load`]) take any scene definition, with the bodies
//! named by their handles' `name()`.

use super::SceneBuilder;
use super::handles::{BarHandle, BeamHandle, ForceHandle, JointHandle, Point, Target};
use crate::error::{Error, Result};
use crate::scene::{
    Coordinate, DistributedLoadDef, DriverDef, EnergyKind, ForceDef, FunctionDef, JointDef,
    LoadDef, NodeRef, PointJoint, PointLoadDef, PrismaticJoint, Quantity,
    RotationalSpringDamperDef, SensorDef, SpringDamperDef, TorqueDef,
};

/// How a driver moves its coordinate (m or rad).
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// From its initial value at a constant rate (m/s or rad/s).
    Speed(f64),
    /// The polynomial `c0 + c1 t + ...` (t in s).
    Polynomial(Vec<f64>),
    /// A function of time.
    Function(FunctionDef),
}

/// The two ends of a joint or spring: the first a body's point, the
/// second the ground's (`ground`) or a body's (`to`).
struct Ends {
    first: NodeRef,
    ground: Option<[f64; 2]>,
    to: Option<NodeRef>,
}

fn ends(location: &str, what: &str, a: &Point, b: &Point) -> Result<Ends> {
    let first = a.body_ref(location, &format!("{what}'s first point"))?;
    let (ground, to) = match b.target(location)? {
        Target::Ground(p) => (Some(p), None),
        Target::Body(r) => (None, Some(r)),
    };
    Ok(Ends { first, ground, to })
}

impl SceneBuilder {
    /// Adds `def` to the scene, or keeps the error.
    fn push<T>(&mut self, def: Result<T>, list: impl FnOnce(&mut Self, T)) {
        match def {
            Ok(def) => list(self, def),
            Err(e) => self.fail(e),
        }
    }

    fn next_joint(&self) -> (JointHandle, String) {
        let k = self.scene.joints.len();
        (JointHandle(k), format!("joints[{k}]"))
    }

    /// Any joint, as the scene defines it.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0));
    /// let pin = b.revolute(bar.start(), Ground.at([0.0, 0.0]));
    /// let drive = DriverDef { speed: Some(1.0), ..DriverDef::new(bar.name(), Coordinate::Angle) };
    /// let driver = b.joint(JointDef::Driver(drive));
    /// assert_eq!((pin, driver), (JointHandle(0), JointHandle(1)));
    /// assert!(b.build().is_ok());
    /// ```
    pub fn joint(&mut self, def: JointDef) -> JointHandle {
        let (handle, _) = self.next_joint();
        self.scene.joints.push(def);
        handle
    }

    fn point_joint(
        &mut self,
        a: Point,
        b: Point,
        what: &str,
        kind: fn(PointJoint) -> JointDef,
    ) -> JointHandle {
        let (handle, loc) = self.next_joint();
        let def = ends(&loc, what, &a, &b).map(|e| {
            kind(PointJoint {
                body: e.first.body,
                node: e.first.node,
                s: e.first.s,
                point: e.first.point,
                ground: e.ground,
                to: e.to,
            })
        });
        self.push(def, |s, d| s.scene.joints.push(d));
        handle
    }

    /// A revolute joint (pin): the body point `a` stays on `b`, a ground
    /// point or another body's point. Its reactions act on `a`'s body.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).name("bar"));
    /// b.revolute(bar.start(), Ground.at([0.0, 0.0]));
    /// let expected = PointJoint {
    ///     point: Some([-0.5, 0.0]),
    ///     ground: Some([0.0, 0.0]),
    ///     ..PointJoint::new("bar")
    /// };
    /// assert_eq!(b.build()?.joints, [JointDef::Revolute(expected)]);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn revolute(&mut self, a: Point, b: Point) -> JointHandle {
        self.point_joint(a, b, "a revolute joint", JointDef::Revolute)
    }

    /// A weld: a revolute joint that also locks the relative orientation
    /// at its initial value.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let hub = b.add(BarBuilder::with_mass([-0.1, 0.0], [0.0, 0.0], 1.0));
    /// let arm = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 4, ALUMINIUM, SectionDef::circle(0.02)));
    /// b.revolute(hub.centre(), Ground.at([-0.05, 0.0]));
    /// b.weld(arm.start(), hub.end());
    /// assert!(matches!(b.build()?.joints[1], JointDef::Weld(_)));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn weld(&mut self, a: Point, b: Point) -> JointHandle {
        self.point_joint(a, b, "a weld", JointDef::Weld)
    }

    /// A clamp: a beam node's position and slope fixed at their initial
    /// values.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 4, STEEL, SectionDef::circle(0.01)).name("beam"));
    /// b.clamp(beam.start());
    /// assert_eq!(b.build()?.joints, [JointDef::Clamp { body: "beam".into(), node: 0 }]);
    /// b.clamp(beam.at_s(0.5)); // not a node
    /// assert!(b.build().unwrap_err().to_string().contains("joints[1]"));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn clamp(&mut self, node: Point) -> JointHandle {
        let (handle, loc) = self.next_joint();
        let def = node.body_ref(&loc, "a clamp").and_then(|r| match r {
            NodeRef {
                body,
                node: Some(node),
                s: None,
                point: None,
            } => Ok(JointDef::Clamp { body, node }),
            r => Err(Error::invalid(
                &loc,
                format!(
                    "a clamp holds a beam node, got a point of '{}': give beam.start(), beam.end() or beam.node(i)",
                    r.body
                ),
            )),
        });
        self.push(def, |s, d| s.scene.joints.push(d));
        handle
    }

    /// A prismatic joint (slider): the body point `a` stays on the line
    /// through `line` (a ground point, or a rigid body's point) along
    /// `axis` (global for the ground, in the line's body's frame
    /// otherwise; any non-zero length), its rotation locked to the
    /// line's. (For a free rotation, give [`SceneBuilder::joint`] a
    /// [`PrismaticJoint`] with `lock_rotation: false`.)
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let slider = b.add(BarBuilder::with_mass([0.0, 0.0], [0.1, 0.0], 1.0).name("slider"));
    /// b.prismatic(slider.centre(), Ground.at([0.0, 0.0]), [1.0, 0.0]);
    /// let JointDef::Prismatic(p) = &b.build()?.joints[0] else { unreachable!() };
    /// assert_eq!((p.ground, p.axis, p.lock_rotation), (Some([0.0, 0.0]), [1.0, 0.0], true));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn prismatic(&mut self, a: Point, line: Point, axis: [f64; 2]) -> JointHandle {
        let (handle, loc) = self.next_joint();
        let def = ends(&loc, "a prismatic joint", &a, &line).map(|e| {
            JointDef::Prismatic(PrismaticJoint {
                node: e.first.node,
                s: e.first.s,
                point: e.first.point,
                ground: e.ground,
                to: e.to,
                ..PrismaticJoint::new(e.first.body, axis)
            })
        });
        self.push(def, |s, d| s.scene.joints.push(d));
        handle
    }

    /// A driver of `coordinate` of `at`: a rigid body's centre of mass
    /// (x, y or its angle), a point mass, or a beam node (x, y), moving
    /// as `motion`. Its reaction is the driving force (N) or torque (N m).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 4, STEEL, SectionDef::circle(0.01)));
    /// b.clamp(beam.start());
    /// b.drive(beam.end(), Coordinate::Y, Motion::Polynomial(vec![0.0, 0.01]));
    /// b.sensor("tip", beam.end());
    /// b.end_time(0.1);
    /// let tip = simulation::run(&b.build()?)?.trajectory.sensor("tip").unwrap().last().unwrap()[1];
    /// assert!((tip - 0.001).abs() < 1e-12); // 0.01 m/s for 0.1 s
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn drive(&mut self, at: Point, coordinate: Coordinate, motion: Motion) -> JointHandle {
        let (handle, loc) = self.next_joint();
        let def = at.body_ref(&loc, "a driver").and_then(|r| match r {
            NodeRef {
                body,
                node,
                s: None,
                point: None,
            } => {
                let mut d = DriverDef {
                    node,
                    ..DriverDef::new(body, coordinate)
                };
                match motion {
                    Motion::Speed(v) => d.speed = Some(v),
                    Motion::Polynomial(c) => d.polynomial = Some(c),
                    Motion::Function(f) => d.function = Some(f),
                }
                Ok(JointDef::Driver(d))
            }
            r => Err(Error::invalid(
                &loc,
                format!(
                    "a driver moves a rigid body's centre, a point mass or a beam node, got another point of '{}': give bar.centre(), mass.point() or beam.node(i)",
                    r.body
                ),
            )),
        });
        self.push(def, |s, d| s.scene.joints.push(d));
        handle
    }

    /// A driver of the rigid bar's angle (rad): `drive(bar.centre(),
    /// Coordinate::Angle, motion)`.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let crank = b.add(BarBuilder::with_mass([0.0, 0.0], [0.2, 0.0], 1.0));
    /// b.revolute(crank.start(), Ground.at([0.0, 0.0]));
    /// b.drive_angle(&crank, Motion::Speed(std::f64::consts::PI));
    /// b.sensor("pin", crank.end());
    /// b.end_time(0.5);
    /// let pin = *simulation::run(&b.build()?)?.trajectory.sensor("pin").unwrap().last().unwrap();
    /// assert!(pin[0].abs() < 1e-9 && (pin[1] - 0.2).abs() < 1e-9); // a quarter turn
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn drive_angle(&mut self, bar: &BarHandle, motion: Motion) -> JointHandle {
        self.drive(bar.centre(), Coordinate::Angle, motion)
    }

    /// Any force element, as the scene defines it.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, -1.0], 1.0));
    /// let def = SpringDamperDef {
    ///     ground: Some([0.0, 0.0]),
    ///     stiffness: 10.0,
    ///     rest_length: Some(0.5),
    ///     ..SpringDamperDef::new(ball.name())
    /// };
    /// assert_eq!(b.force(ForceDef::SpringDamper(def)), ForceHandle(0));
    /// assert!(b.build().is_ok());
    /// ```
    pub fn force(&mut self, def: ForceDef) -> ForceHandle {
        self.scene.forces.push(def);
        ForceHandle(self.scene.forces.len() - 1)
    }

    /// A spring of `stiffness` (N/m) and a damper of `damping` (N s/m)
    /// in parallel between the body point `a` and `b` (a ground point or
    /// another body's point), at rest at their initial distance. (For
    /// another rest length, give [`SceneBuilder::force`] a
    /// [`SpringDamperDef`].)
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// // A mass on a spring: period 2 pi sqrt(m / k) = 2 pi / 10 s.
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, -1.0], 1.0).velocity([0.0, 1.0]));
    /// let spring = b.spring_damper(ball.point(), Ground.at([0.0, 0.0]), 100.0, 0.0);
    /// b.force_sensor("tension", spring);
    /// b.sensor("ball", ball.point());
    /// b.end_time(std::f64::consts::PI / 10.0).step(1e-4);
    /// let run = simulation::run(&b.build()?)?;
    /// let y = run.trajectory.sensor("ball").unwrap().last().unwrap()[1];
    /// assert!((y + 1.0).abs() < 1e-4); // back after half a period
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn spring_damper(
        &mut self,
        a: Point,
        b: Point,
        stiffness: f64,
        damping: f64,
    ) -> ForceHandle {
        let handle = ForceHandle(self.scene.forces.len());
        let loc = format!("forces[{}]", handle.0);
        let def = ends(&loc, "a spring-damper", &a, &b).map(|e| {
            ForceDef::SpringDamper(SpringDamperDef {
                body: e.first.body,
                node: e.first.node,
                s: e.first.s,
                point: e.first.point,
                ground: e.ground,
                to: e.to,
                stiffness,
                damping,
                rest_length: None,
            })
        });
        self.push(def, |s, d| s.scene.forces.push(d));
        handle
    }

    /// A torsional spring of `stiffness` (N m/rad) and damper of
    /// `damping` (N m s/rad) on `bar`'s angle relative to `relative_to`'s
    /// (the ground's when `None`), at rest at the initial angle.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).name("bar"));
    /// b.revolute(bar.centre(), Ground.at([0.5, 0.0]));
    /// b.rotational_spring_damper(&bar, None, 2.0, 0.1);
    /// let ForceDef::RotationalSpringDamper(r) = &b.build()?.forces[0] else { unreachable!() };
    /// assert_eq!((r.body.as_str(), r.stiffness, r.damping), ("bar", 2.0, 0.1));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn rotational_spring_damper(
        &mut self,
        bar: &BarHandle,
        relative_to: Option<&BarHandle>,
        stiffness: f64,
        damping: f64,
    ) -> ForceHandle {
        self.force(ForceDef::RotationalSpringDamper(
            RotationalSpringDamperDef {
                relative_to: relative_to.map(|r| r.name.clone()),
                stiffness,
                damping,
                ..RotationalSpringDamperDef::new(bar.name())
            },
        ))
    }

    /// Any load, as the scene defines it (e.g. with a time factor).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// let time = Some(FunctionDef::Sine(SineDef::new(2.0)));
    /// b.load(LoadDef::Point(PointLoadDef { time, ..PointLoadDef::new(ball.name(), [1.0, 0.0]) }));
    /// assert_eq!(b.build()?.loads.len(), 1);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn load(&mut self, def: LoadDef) -> &mut Self {
        self.scene.loads.push(def);
        self
    }

    /// A constant force (N), fixed in direction, at a body point.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// // A cantilever's tip load: deflection P L^3 / (3 E I).
    /// let mut b = SceneBuilder::new();
    /// let section = SectionDef::given(1e-4, 1e-8);
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 8, STEEL, section));
    /// b.clamp(beam.start());
    /// b.point_load(beam.end(), [0.0, -1.0]);
    /// b.sensor("tip", beam.end());
    /// let tip = simulation::solve_static(&b.build()?)?.sensor("tip").unwrap()[1];
    /// let exact = -1.0 / (3.0 * 210e9 * 1e-8);
    /// assert!((tip / exact - 1.0).abs() < 1e-6);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn point_load(&mut self, at: Point, force: [f64; 2]) -> &mut Self {
        let loc = format!("loads[{}]", self.scene.loads.len());
        let def = at.body_ref(&loc, "a point load").map(|r| {
            LoadDef::Point(PointLoadDef {
                node: r.node,
                s: r.s,
                point: r.point,
                ..PointLoadDef::new(r.body, force)
            })
        });
        self.push(def, |s, d| s.scene.loads.push(d));
        self
    }

    /// A constant torque (N m, counter-clockwise) on a rigid bar.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).name("bar"));
    /// b.torque(&bar, 0.5);
    /// assert_eq!(b.build()?.loads, [LoadDef::Torque(TorqueDef::new("bar", 0.5))]);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn torque(&mut self, bar: &BarHandle, torque: f64) -> &mut Self {
        self.load(LoadDef::Torque(TorqueDef::new(bar.name(), torque)))
    }

    /// A constant force per unit length (N/m, global direction) along a
    /// whole beam.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 4, STEEL, SectionDef::circle(0.01)).name("beam"));
    /// b.clamp(beam.start());
    /// b.distributed_load(&beam, [0.0, -10.0]);
    /// let expected = LoadDef::Distributed(DistributedLoadDef::new("beam", [0.0, -10.0]));
    /// assert_eq!(b.build()?.loads, [expected]);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn distributed_load(&mut self, beam: &BeamHandle, force_per_length: [f64; 2]) -> &mut Self {
        self.load(LoadDef::Distributed(DistributedLoadDef::new(
            beam.name(),
            force_per_length,
        )))
    }

    /// Adds the sensor `name`, or keeps the error of a name given twice.
    fn add_sensor(&mut self, name: &str, def: Result<SensorDef>) -> &mut Self {
        let def = def.and_then(|d| {
            if self.scene.sensors.contains_key(name) {
                Err(Error::invalid(
                    format!("sensors.{name}"),
                    "this name is taken by another sensor: give each sensor its own name",
                ))
            } else {
                Ok(d)
            }
        });
        self.push(def, |s, d| {
            s.scene.sensors.insert(name.to_string(), d);
        });
        self
    }

    /// A sensor `name` of a body point's position (m).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// b.sensor("ball", ball.point()).sensor("ball", ball.point());
    /// assert!(b.build().unwrap_err().to_string().contains("sensors.ball"));
    /// ```
    pub fn sensor(&mut self, name: &str, at: Point) -> &mut Self {
        self.sensor_of(name, at, Quantity::Position)
    }

    /// A sensor `name` of `quantity` at a body point (for a bar's angle
    /// or angular velocity: `bar.centre()`).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).angular_velocity(1.0));
    /// b.revolute(bar.centre(), Ground.at([0.5, 0.0]));
    /// b.sensor_of("angle", bar.centre(), Quantity::Angle).end_time(0.5);
    /// let angle = *simulation::run(&b.build()?)?.trajectory.channel("angle").unwrap().last().unwrap();
    /// assert!((angle - 0.5).abs() < 1e-9); // 1 rad/s for 0.5 s
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn sensor_of(&mut self, name: &str, at: Point, quantity: Quantity) -> &mut Self {
        let def = at
            .body_ref(&format!("sensors.{name}"), "a point sensor")
            .map(|at| match quantity {
                Quantity::Position => SensorDef::Node(at),
                quantity => SensorDef::Quantity { at, quantity },
            });
        self.add_sensor(name, def)
    }

    /// A sensor `name` of an energy of the whole system (J).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([0.0, 0.0], 2.0).velocity([3.0, 0.0]));
    /// b.energy_sensor("kinetic", EnergyKind::Kinetic).end_time(0.01);
    /// let ke = simulation::run(&b.build()?)?.trajectory.channel("kinetic").unwrap()[0];
    /// assert!((ke - 9.0).abs() < 1e-12); // m v^2 / 2
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn energy_sensor(&mut self, name: &str, kind: EnergyKind) -> &mut Self {
        self.add_sensor(name, Ok(SensorDef::Energy(kind)))
    }

    /// A sensor `name` of a joint's reactions on its first body (N, N m).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, 0.0], 2.0));
    /// let pin = b.revolute(ball.point(), Ground.at([0.0, 0.0]));
    /// b.reaction_sensor("pin", pin).gravity([0.0, -10.0]);
    /// let eq = simulation::solve_static(&b.build()?)?;
    /// let fy = eq.values.iter().find(|(n, _)| n == "pin.fy").unwrap().1;
    /// assert!((fy - 20.0).abs() < 1e-9); // the pin holds the weight
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn reaction_sensor(&mut self, name: &str, joint: JointHandle) -> &mut Self {
        self.add_sensor(name, Ok(SensorDef::Reaction(joint.0)))
    }

    /// A sensor `name` of a force element's tension (N) or torque (N m).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// // Thrown up at 1 m/s from rest length: tension -10 sin(10 t) N.
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, -1.0], 1.0).velocity([0.0, 1.0]));
    /// let spring = b.spring_damper(ball.point(), Ground.at([0.0, 0.0]), 100.0, 0.0);
    /// b.force_sensor("tension", spring).end_time(std::f64::consts::PI / 20.0).step(1e-4);
    /// let run = simulation::run(&b.build()?)?;
    /// let t = *run.trajectory.channel("tension").unwrap().last().unwrap();
    /// assert!((t + 10.0).abs() < 1e-3); // a quarter period: the largest compression
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn force_sensor(&mut self, name: &str, force: ForceHandle) -> &mut Self {
        self.add_sensor(name, Ok(SensorDef::Force(force.0)))
    }
}
