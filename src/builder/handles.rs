//! Handles to the bodies a [`super::SceneBuilder`] holds, and the points
//! they name. A handle carries its body's name and the geometry its points
//! need (a bar's length); a [`Point`] becomes a scene reference
//! ([`NodeRef`], or a ground point) when a joint, force, load or sensor
//! takes it.

use crate::error::{Error, Result, finite};
use crate::scene::NodeRef;

/// The ground: `Ground.at([x, y])` is a fixed point (m) for joints and
/// spring-dampers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ground;

impl Ground {
    /// The ground point `[x, y]` (m).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, -1.0], 1.0));
    /// b.spring_damper(ball.point(), Ground.at([0.0, 0.0]), 100.0, 0.0);
    /// let scene = b.build()?;
    /// let ForceDef::SpringDamper(s) = &scene.forces[0] else { unreachable!() };
    /// assert_eq!(s.ground, Some([0.0, 0.0]));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn at(self, point: [f64; 2]) -> Point {
        Point(Where::Ground(point))
    }
}

/// Where a point is, before the builder turns it into scene fields.
#[derive(Debug, Clone, PartialEq)]
enum Where {
    /// A ground point (m).
    Ground([f64; 2]),
    /// A point of the body of this name.
    Body(String, Place),
}

/// Where on its body a point is.
#[derive(Debug, Clone, PartialEq)]
enum Place {
    /// A rigid body's centre of mass, or a point mass.
    Centre,
    /// A rigid body's local point (m).
    Local([f64; 2]),
    /// Distance `d` (m) from a bar's start towards its end; the bar is
    /// `length` (m) long.
    Along {
        /// Distance from the start (m).
        d: f64,
        /// The bar's length (m).
        length: f64,
    },
    /// A beam node (`-1` the last).
    Node(i64),
    /// A beam point at arc length `s` (m).
    S(f64),
}

/// A point of the ground or of a body, for joints, spring-dampers, loads
/// and sensors. Made by [`Ground::at`] and the handles' methods.
#[derive(Debug, Clone, PartialEq)]
pub struct Point(Where);

/// What a [`Point`] is in scene terms: a ground point or a body point.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Target {
    /// A ground point (m).
    Ground([f64; 2]),
    /// A body point.
    Body(NodeRef),
}

impl Point {
    fn on(body: &str, place: Place) -> Self {
        Point(Where::Body(body.to_string(), place))
    }

    /// The scene reference of the point; `location` (e.g. `joints[2]`)
    /// names it in errors: a bar point off the bar, or a value that is
    /// not finite.
    pub(super) fn target(&self, location: &str) -> Result<Target> {
        let (body, place) = match &self.0 {
            Where::Ground(p) => {
                for (k, x) in p.iter().enumerate() {
                    finite(&format!("{location}.ground[{k}]"), *x)?;
                }
                return Ok(Target::Ground(*p));
            }
            Where::Body(body, place) => (body, place),
        };
        let mut r = NodeRef::new(body.clone());
        match *place {
            Place::Centre => {}
            Place::Local(p) => r.point = Some(p),
            Place::Along { d, length } => {
                if !(0.0..=length).contains(&d) {
                    return Err(Error::invalid(
                        location,
                        format!(
                            "bar '{body}': at({d}) is not on the bar, whose length is {length} m: give a distance in 0..={length} from its start, or local([x, y]) for a point off the bar"
                        ),
                    ));
                }
                r.point = Some([d - 0.5 * length, 0.0]);
            }
            Place::Node(i) => r.node = Some(i),
            Place::S(s) => r.s = Some(finite(&format!("{location}.s"), s)?),
        }
        Ok(Target::Body(r))
    }

    /// The scene reference of a body point; the ground is an error at
    /// `location`, where `what` says what needed a body.
    pub(super) fn body_ref(&self, location: &str, what: &str) -> Result<NodeRef> {
        match self.target(location)? {
            Target::Body(r) => Ok(r),
            Target::Ground(p) => Err(Error::invalid(
                location,
                format!("{what} needs a body's point, got the ground point {p:?}"),
            )),
        }
    }
}

/// A rigid bar's handle, from [`super::SceneBuilder::add`] with a
/// [`super::BarBuilder`]. Its points are on its axis, measured from its
/// start point: `at(d)` is the point `d` metres from the start towards
/// the end (`0 <= d <= length`).
#[derive(Debug, Clone, PartialEq)]
pub struct BarHandle {
    pub(super) name: String,
    pub(super) length: f64,
}

impl BarHandle {
    /// The bar's name in the scene.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0));
    /// assert!(b.build()?.bodies.contains_key(bar.name()));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The bar's length (m).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [3.0, 4.0], 1.0));
    /// assert_eq!(bar.length(), 5.0);
    /// ```
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The point on the bar's axis `d` (m) from its start point, in
    /// `0..=length` (outside it the builder's `build` fails: use
    /// [`BarHandle::local`] for points off the bar). In the scene it is
    /// the local point `[d - length / 2, 0]`.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [0.0, -2.0], 1.0).name("bar"));
    /// b.revolute(bar.at(0.5), Ground.at([0.0, -0.5]));
    /// let scene = b.build()?;
    /// let JointDef::Revolute(j) = &scene.joints[0] else { unreachable!() };
    /// assert_eq!(j.point, Some([-0.5, 0.0])); // 0.5 m from the start, in the bar's frame
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn at(&self, d: f64) -> Point {
        Point::on(
            &self.name,
            Place::Along {
                d,
                length: self.length,
            },
        )
    }

    /// The bar's start point: `at(0.0)`.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0));
    /// assert_eq!(bar.start(), bar.at(0.0));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn start(&self) -> Point {
        self.at(0.0)
    }

    /// The bar's end point: `at(length)`.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [3.0, 4.0], 1.0));
    /// assert_eq!(bar.end(), bar.at(5.0));
    /// ```
    pub fn end(&self) -> Point {
        self.at(self.length)
    }

    /// The bar's centre of mass (its midpoint).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).name("bar"));
    /// b.point_load(bar.centre(), [0.0, -1.0]);
    /// let scene = b.build()?;
    /// let LoadDef::Point(p) = &scene.loads[0] else { unreachable!() };
    /// assert_eq!(p.point, None); // the scene's default point: the centre of mass
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn centre(&self) -> Point {
        Point::on(&self.name, Place::Centre)
    }

    /// The point `[x, y]` (m) in the bar's frame: origin at its midpoint,
    /// x axis from its start to its end.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let bar = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0));
    /// b.sensor("corner", bar.local([0.5, 0.1]));
    /// let scene = b.build()?;
    /// let SensorDef::Node(r) = &scene.sensors["corner"] else { unreachable!() };
    /// assert_eq!(r.point, Some([0.5, 0.1]));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn local(&self, point: [f64; 2]) -> Point {
        Point::on(&self.name, Place::Local(point))
    }
}

/// An ANCF beam's handle, from [`super::SceneBuilder::add`] with a
/// [`super::BeamBuilder`]: its nodes and its points by arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamHandle {
    pub(super) name: String,
    pub(super) length: f64,
}

impl BeamHandle {
    /// The beam's name in the scene.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(0.01)));
    /// assert!(b.build()?.bodies.contains_key(beam.name()));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The beam's length (m).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [0.0, 2.0], 2, STEEL, SectionDef::circle(0.01)));
    /// assert_eq!(beam.length(), 2.0);
    /// ```
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The first node.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 4, STEEL, SectionDef::circle(0.01)));
    /// b.clamp(beam.start());
    /// let scene = b.build()?;
    /// assert!(matches!(scene.joints[0], JointDef::Clamp { node: 0, .. }));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn start(&self) -> Point {
        self.node(0)
    }

    /// The last node.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 4, STEEL, SectionDef::circle(0.01)));
    /// b.sensor("tip", beam.end());
    /// let scene = b.build()?;
    /// let SensorDef::Node(r) = &scene.sensors["tip"] else { unreachable!() };
    /// assert_eq!(r.node, Some(-1));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn end(&self) -> Point {
        self.node(-1)
    }

    /// Node `index` (`0..=elements`; `-1` is the last node, as in scene
    /// files).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 4, STEEL, SectionDef::circle(0.01)));
    /// b.clamp(beam.start());
    /// b.sensor("middle", beam.node(2));
    /// let eq = simulation::solve_static(&b.build()?)?;
    /// assert_eq!(eq.sensor("middle"), Some([0.5, 0.0])); // no load: the beam stays straight
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn node(&self, index: i64) -> Point {
        Point::on(&self.name, Place::Node(index))
    }

    /// The point at arc length `s` (m) from the start, in `0..=length`,
    /// through the element's shape functions.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 4, STEEL, SectionDef::circle(0.01)));
    /// b.clamp(beam.start());
    /// b.sensor("p", beam.at_s(0.3));
    /// let eq = simulation::solve_static(&b.build()?)?;
    /// let p = eq.sensor("p").unwrap();
    /// assert!((p[0] - 0.3).abs() < 1e-12 && p[1].abs() < 1e-12);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn at_s(&self, s: f64) -> Point {
        Point::on(&self.name, Place::S(s))
    }
}

/// A point mass's handle, from [`super::SceneBuilder::add`] with a
/// [`super::PointMassBuilder`].
#[derive(Debug, Clone, PartialEq)]
pub struct MassHandle {
    pub(super) name: String,
}

impl MassHandle {
    /// The point mass's name in the scene.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// assert!(b.build()?.bodies.contains_key(ball.name()));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The point mass itself, as a point.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, 0.0], 1.0).name("ball"));
    /// b.sensor("ball", ball.point());
    /// let scene = b.build()?;
    /// assert_eq!(scene.sensors["ball"], SensorDef::Node(NodeRef::new("ball")));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn point(&self) -> Point {
        Point::on(&self.name, Place::Centre)
    }
}

/// A joint's handle: its index in the scene's `joints`, for a reaction
/// sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointHandle(pub usize);

/// A force element's handle: its index in the scene's `forces`, for a
/// force sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ForceHandle(pub usize);
