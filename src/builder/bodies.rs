//! Bodies by their geometry: rigid bars, ANCF beams, point masses, and
//! the materials beams (and solid bars) are made of.

use super::handles::{BarHandle, BeamHandle, MassHandle};
use crate::error::{Error, Result, positive};
use crate::scene::{BeamDampingDef, BodyDef, FormulationDef, SectionDef};

/// An isotropic elastic material: density (kg/m^3) and Young's modulus
/// (Pa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Density (kg/m^3).
    pub density: f64,
    /// Young's modulus (Pa).
    pub youngs_modulus: f64,
}

impl Material {
    /// A material of `density` (kg/m^3) and `youngs_modulus` (Pa).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let titanium = Material::new(4430.0, 114e9);
    /// b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, titanium, SectionDef::circle(0.01)).name("rod"));
    /// let scene = b.build()?;
    /// assert!(matches!(scene.bodies["rod"], BodyDef::AncfBeam { density: 4430.0, youngs_modulus: 114e9, .. }));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub const fn new(density: f64, youngs_modulus: f64) -> Self {
        Self {
            density,
            youngs_modulus,
        }
    }
}

/// Structural steel: E = 210 GPa (EN 1993-1-1, 3.2.6), density 7850
/// kg/m^3 (EN 1991-1-1, Annex A: 78.5 kN/m^3).
pub const STEEL: Material = Material::new(7850.0, 210e9);

/// Aluminium alloys: E = 70 GPa, density 2700 kg/m^3 (EN 1999-1-1,
/// 3.2.5).
pub const ALUMINIUM: Material = Material::new(2700.0, 70e9);

/// A body the [`super::SceneBuilder`] can add: its scene definition and
/// the handle to it.
pub trait BodyBuilder {
    /// The handle [`super::SceneBuilder::add`] returns.
    type Handle;
    /// The stem of generated names (`bar` gives `bar1`, `bar2`, ...).
    const STEM: &'static str;
    /// The name given with `.name(...)`, if any.
    fn given_name(&self) -> Option<&str>;
    /// The handle to the body called `name`.
    fn handle(&self, name: &str) -> Self::Handle;
    /// The scene's definition of the body; `location` (`bodies.<name>`)
    /// names it in errors.
    fn def(self, location: &str) -> Result<BodyDef>;
}

/// How a bar's mass is given.
#[derive(Debug, Clone, PartialEq)]
enum BarMass {
    /// Mass (kg), uniform along the bar.
    Given(f64),
    /// A solid prism of `density` (kg/m^3) and `section`.
    Solid { density: f64, section: SectionDef },
}

/// A rigid bar between two points (m): a rigid body at their midpoint,
/// its local x axis from `start` to `end`. Its handle's points are
/// measured along it from `start` ([`BarHandle::at`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BarBuilder {
    start: [f64; 2],
    end: [f64; 2],
    mass: BarMass,
    inertia: Option<f64>,
    name: Option<String>,
    velocity: Option<[f64; 2]>,
    angular_velocity: Option<f64>,
}

impl BarBuilder {
    fn new(start: [f64; 2], end: [f64; 2], mass: BarMass) -> Self {
        Self {
            start,
            end,
            mass,
            inertia: None,
            name: None,
            velocity: None,
            angular_velocity: None,
        }
    }

    /// A bar of `mass` (kg) and, unless [`BarBuilder::inertia`] gives
    /// another, the inertia of a slender uniform bar, `m L^2 / 12`.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(BarBuilder::with_mass([0.0, 0.0], [0.0, 2.0], 3.0).name("bar"));
    /// let scene = b.build()?;
    /// let expected = BodyDef::rigid([0.0, 1.0], std::f64::consts::FRAC_PI_2, 3.0, 1.0);
    /// assert_eq!(scene.bodies["bar"], expected); // J = 3 kg (2 m)^2 / 12
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn with_mass(start: [f64; 2], end: [f64; 2], mass: f64) -> Self {
        Self::new(start, end, BarMass::Given(mass))
    }

    /// A solid bar of `density` (kg/m^3) and cross-section `section`
    /// (e.g. [`STEEL`]`.density`): mass `m = rho A L` and inertia about
    /// its midpoint `rho L (A L^2 / 12 + I)`, with `I` the section's
    /// second moment about the axis normal to the plane (a slender bar's
    /// `m L^2 / 12` plus the section's own share).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let section = SectionDef::rectangle(0.01, 0.02); // 10 mm thick, 20 mm high
    /// b.add(BarBuilder::solid([0.0, 0.0], [0.5, 0.0], 2700.0, section).name("bar"));
    /// let scene = b.build()?;
    /// let BodyDef::Rigid { mass: Some(m), inertia: Some(j), .. } = scene.bodies["bar"] else {
    ///     unreachable!()
    /// };
    /// assert!((m - 2700.0 * 0.01 * 0.02 * 0.5).abs() < 1e-15);
    /// // A w x h x L block about its centre: m (L^2 + h^2) / 12.
    /// assert!((j - m * (0.25 + 0.0004) / 12.0).abs() < 1e-15);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn solid(start: [f64; 2], end: [f64; 2], density: f64, section: SectionDef) -> Self {
        Self::new(start, end, BarMass::Solid { density, section })
    }

    /// The bar's moment of inertia about its midpoint (kg m^2), instead
    /// of the one its mass or section gives.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 2.0).inertia(0.5).name("bar"));
    /// let scene = b.build()?;
    /// assert_eq!(scene.bodies["bar"], BodyDef::rigid([0.5, 0.0], 0.0, 2.0, 0.5));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn inertia(mut self, inertia: f64) -> Self {
        self.inertia = Some(inertia);
        self
    }

    /// The bar's name (default `bar1`, `bar2`, ... in the order added).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let crank = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).name("crank"));
    /// let other = b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0));
    /// assert_eq!((crank.name(), other.name()), ("crank", "bar1"));
    /// ```
    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }

    /// The initial velocity of the bar's midpoint (m/s); default 0.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).velocity([1.0, 0.0]).name("bar"));
    /// let scene = b.build()?;
    /// assert!(matches!(scene.bodies["bar"], BodyDef::Rigid { velocity: Some([1.0, 0.0]), .. }));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn velocity(mut self, velocity: [f64; 2]) -> Self {
        self.velocity = Some(velocity);
        self
    }

    /// The initial angular velocity (rad/s); default 0.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(BarBuilder::with_mass([0.0, 0.0], [1.0, 0.0], 1.0).angular_velocity(2.0).name("bar"));
    /// let scene = b.build()?;
    /// assert!(matches!(scene.bodies["bar"], BodyDef::Rigid { angular_velocity: Some(2.0), .. }));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn angular_velocity(mut self, angular_velocity: f64) -> Self {
        self.angular_velocity = Some(angular_velocity);
        self
    }

    fn length(&self) -> f64 {
        (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1])
    }
}

impl BodyBuilder for BarBuilder {
    type Handle = BarHandle;
    const STEM: &'static str = "bar";

    fn given_name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn handle(&self, name: &str) -> BarHandle {
        BarHandle {
            name: name.to_string(),
            length: self.length(),
        }
    }

    fn def(self, location: &str) -> Result<BodyDef> {
        let (a, b) = (self.start, self.end);
        let l = self.length();
        if !(l.is_finite() && l > 0.0) {
            return Err(Error::invalid(
                location,
                format!("a bar needs two distinct finite points, got start {a:?} and end {b:?}"),
            ));
        }
        let (mass, inertia) = match self.mass {
            BarMass::Given(mass) => (mass, mass * l * l / 12.0),
            BarMass::Solid { density, section } => {
                let rho = positive(&format!("{location}.density"), density)?;
                let (area, second_moment) = section.constants(&format!("{location}.section"))?;
                let mass = rho * area * l;
                (mass, mass * l * l / 12.0 + rho * l * second_moment)
            }
        };
        let mut def = BodyDef::rigid(
            [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])],
            (b[1] - a[1]).atan2(b[0] - a[0]),
            mass,
            self.inertia.unwrap_or(inertia),
        );
        if let BodyDef::Rigid {
            velocity,
            angular_velocity,
            ..
        } = &mut def
        {
            *velocity = self.velocity;
            *angular_velocity = self.angular_velocity;
        }
        Ok(def)
    }
}

/// A planar ANCF beam between two points (m), meshed into equal
/// elements, of the paper's linear stiffness model unless
/// [`BeamBuilder::formulation`] says otherwise; at rest and undamped by
/// default.
#[derive(Debug, Clone, PartialEq)]
pub struct BeamBuilder {
    start: [f64; 2],
    end: [f64; 2],
    elements: usize,
    material: Material,
    section: SectionDef,
    damping: Option<BeamDampingDef>,
    formulation: FormulationDef,
    reduced_integration: bool,
    velocity: Option<[f64; 2]>,
    angular_velocity: Option<f64>,
    name: Option<String>,
}

impl BeamBuilder {
    /// A beam from `start` to `end` (m) of `elements` elements, made of
    /// `material` with the cross-section `section`.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let section = SectionDef::circle(0.02);
    /// b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 8, ALUMINIUM, section.clone()).name("arm"));
    /// let scene = b.build()?;
    /// let expected = BodyDef::ancf_beam([0.0, 0.0], [1.0, 0.0], 8, 2700.0, 70e9, section);
    /// assert_eq!(scene.bodies["arm"], expected);
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn new(
        start: [f64; 2],
        end: [f64; 2],
        elements: usize,
        material: Material,
        section: SectionDef,
    ) -> Self {
        Self {
            start,
            end,
            elements,
            material,
            section,
            damping: None,
            formulation: FormulationDef::LinearStiffness,
            reduced_integration: false,
            velocity: None,
            angular_velocity: None,
            name: None,
        }
    }

    /// The beam's name (default `beam1`, `beam2`, ... in the order added).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(0.01)).name("rod"));
    /// assert_eq!(beam.name(), "rod");
    /// ```
    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }

    /// Material damping: `axial` (N s) times the strain rate and
    /// `bending` (N m^2 s) times the curvature rate.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(0.01)).damping(0.0, 0.1).name("rod"));
    /// let scene = b.build()?;
    /// let BodyDef::AncfBeam { damping, .. } = &scene.bodies["rod"] else { unreachable!() };
    /// assert_eq!(*damping, Some(BeamDampingDef::new(0.0, 0.1)));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn damping(mut self, axial: f64, bending: f64) -> Self {
        self.damping = Some(BeamDampingDef::new(axial, bending));
        self
    }

    /// The beam model (default the linear stiffness model).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(0.01));
    /// b.add(beam.formulation(FormulationDef::Nonlinear).name("rod"));
    /// let scene = b.build()?;
    /// assert!(matches!(scene.bodies["rod"], BodyDef::AncfBeam { formulation: FormulationDef::Nonlinear, .. }));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn formulation(mut self, formulation: FormulationDef) -> Self {
        self.formulation = formulation;
        self
    }

    /// The nonlinear cable with 4 axial and 2 bending Gauss points
    /// instead of 5 and 3 (with [`FormulationDef::Nonlinear`] only).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(0.01));
    /// b.add(beam.reduced_integration()); // without the nonlinear formulation
    /// assert!(b.build().is_err());
    /// ```
    pub fn reduced_integration(mut self) -> Self {
        self.reduced_integration = true;
        self
    }

    /// The initial velocity (m/s) of the first node; with
    /// [`BeamBuilder::angular_velocity`] the beam starts in a rigid
    /// motion.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(0.01));
    /// b.add(beam.velocity([0.0, 1.0]).name("rod"));
    /// let scene = b.build()?;
    /// assert!(matches!(scene.bodies["rod"], BodyDef::AncfBeam { velocity: Some([0.0, 1.0]), .. }));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn velocity(mut self, velocity: [f64; 2]) -> Self {
        self.velocity = Some(velocity);
        self
    }

    /// The initial angular velocity (rad/s) of the rigid motion about the
    /// first node.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let beam = BeamBuilder::new([0.0, 0.0], [1.0, 0.0], 2, STEEL, SectionDef::circle(0.01));
    /// b.add(beam.angular_velocity(3.0).name("rod"));
    /// let scene = b.build()?;
    /// assert!(matches!(scene.bodies["rod"], BodyDef::AncfBeam { angular_velocity: Some(3.0), .. }));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn angular_velocity(mut self, angular_velocity: f64) -> Self {
        self.angular_velocity = Some(angular_velocity);
        self
    }
}

impl BodyBuilder for BeamBuilder {
    type Handle = BeamHandle;
    const STEM: &'static str = "beam";

    fn given_name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn handle(&self, name: &str) -> BeamHandle {
        let (a, b) = (self.start, self.end);
        BeamHandle {
            name: name.to_string(),
            length: (b[0] - a[0]).hypot(b[1] - a[1]),
        }
    }

    /// The beam's values are checked by the model (`Model::from_scene`).
    fn def(self, _location: &str) -> Result<BodyDef> {
        Ok(BodyDef::AncfBeam {
            start: self.start,
            end: self.end,
            elements: self.elements,
            density: self.material.density,
            youngs_modulus: self.material.youngs_modulus,
            section: self.section,
            damping: self.damping,
            formulation: self.formulation,
            reduced_integration: self.reduced_integration,
            velocity: self.velocity,
            angular_velocity: self.angular_velocity,
        })
    }
}

/// A point mass (kg) at a position (m), at rest by default.
#[derive(Debug, Clone, PartialEq)]
pub struct PointMassBuilder {
    position: [f64; 2],
    mass: f64,
    velocity: Option<[f64; 2]>,
    name: Option<String>,
}

impl PointMassBuilder {
    /// A point mass of `mass` (kg) at `position` (m).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([1.0, 2.0], 0.5).name("ball"));
    /// let scene = b.build()?;
    /// assert_eq!(scene.bodies["ball"], BodyDef::point_mass([1.0, 2.0], 0.5));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn new(position: [f64; 2], mass: f64) -> Self {
        Self {
            position,
            mass,
            velocity: None,
            name: None,
        }
    }

    /// The point mass's name (default `mass1`, `mass2`, ... in the order
    /// added).
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// let ball = b.add(PointMassBuilder::new([0.0, 0.0], 1.0));
    /// assert_eq!(ball.name(), "mass1");
    /// ```
    pub fn name(mut self, name: impl Into<String>) -> Self {
        self.name = Some(name.into());
        self
    }

    /// The initial velocity (m/s); default 0.
    ///
    /// ```
    /// use flexmb::prelude::*;
    ///
    /// let mut b = SceneBuilder::new();
    /// b.add(PointMassBuilder::new([0.0, 0.0], 1.0).velocity([2.0, 0.0]).name("ball"));
    /// let scene = b.build()?;
    /// assert!(matches!(scene.bodies["ball"], BodyDef::PointMass { velocity: Some([2.0, 0.0]), .. }));
    /// # Ok::<(), flexmb::Error>(())
    /// ```
    pub fn velocity(mut self, velocity: [f64; 2]) -> Self {
        self.velocity = Some(velocity);
        self
    }
}

impl BodyBuilder for PointMassBuilder {
    type Handle = MassHandle;
    const STEM: &'static str = "mass";

    fn given_name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    fn handle(&self, name: &str) -> MassHandle {
        MassHandle {
            name: name.to_string(),
        }
    }

    /// The mass and position are checked by the model.
    fn def(self, _location: &str) -> Result<BodyDef> {
        Ok(BodyDef::PointMass {
            position: self.position,
            mass: self.mass,
            velocity: self.velocity,
        })
    }
}
