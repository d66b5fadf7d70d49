//! `Scene -> Model`: validation of every value, name and index resolution,
//! the coordinate map, constant loads and constraint rows.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use super::joint::{self, FORCE, SLOPE, fix_pair, tie_pair};
use super::{
    AncfElement, Beam, ConstraintRow, Equation, Model, Nonlinear, Point, Polynomial, RigidBody,
    RowKind, Sensor, SensorKind, beam, rank, shape,
};
use crate::error::{Error, Result};
use crate::scene::{
    BodyDef, Coordinate, DriverDef, JointDef, LoadDef, NodeRef, PointJoint, PrismaticJoint,
    ReferenceDef, ScalesDef, Scene, SectionDef, SensorDef, SolverDef,
};

/// A joint may be off at the initial state by at most this fraction of the
/// largest body's size: smaller violations are assembly tolerances, projected away
/// before a run (with a warning); larger ones are rejected as a misplaced
/// point.
pub const PROJECTION_LIMIT: f64 = 0.01;

/// Upper bound on the elements of one beam: 4e5 coordinates, about 0.5 GB
/// of matrix storage; far beyond what a planar beam needs to converge.
pub const MAX_ELEMENTS: usize = 100_000;

fn positive(location: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            location,
            format!("must be a finite number > 0, got {value}"),
        ))
    }
}

fn finite2(location: &str, v: [f64; 2]) -> Result<[f64; 2]> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(Error::invalid(
            location,
            format!("must be finite, got {v:?}"),
        ))
    }
}

/// `(A, I)` of a section (m^2, m^4).
fn section(location: &str, s: &SectionDef) -> Result<(f64, f64)> {
    match *s {
        SectionDef {
            circle: Some(d),
            area: None,
            second_moment: None,
        } => {
            let d = positive(&format!("{location}.circle"), d)?;
            Ok((PI * d * d / 4.0, PI * d.powi(4) / 64.0))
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

fn beam(name: &str, def: &BodyDef, offset: usize) -> Result<Beam> {
    let BodyDef::AncfBeam {
        start,
        end,
        elements,
        density,
        youngs_modulus,
        section: sec,
    } = def
    else {
        unreachable!("beam() is called for beams only");
    };
    let loc = format!("bodies.{name}");
    let start = finite2(&format!("{loc}.start"), *start)?;
    let end = finite2(&format!("{loc}.end"), *end)?;
    let length = (end[0] - start[0]).hypot(end[1] - start[1]);
    if length.is_nan() || length <= 0.0 {
        return Err(Error::invalid(
            format!("{loc}.end"),
            format!("beam length must be > 0, but start and end are both {start:?}"),
        ));
    }
    if *elements == 0 || *elements > MAX_ELEMENTS {
        return Err(Error::invalid(
            format!("{loc}.elements"),
            format!("must be in 1..={MAX_ELEMENTS}, got {elements}"),
        ));
    }
    let rho = positive(&format!("{loc}.density"), *density)?;
    let e = positive(&format!("{loc}.youngs_modulus"), *youngs_modulus)?;
    let (a, i) = section(&format!("{loc}.section"), sec)?;
    let l = length / *elements as f64;
    Ok(Beam {
        name: name.to_string(),
        offset,
        elements: *elements,
        element: AncfElement::new(l, rho * a, e * a, e * i),
        start,
        direction: [(end[0] - start[0]) / length, (end[1] - start[1]) / length],
    })
}

/// A body of the scene, by kind and index.
#[derive(Debug, Clone, Copy, PartialEq)]
enum BodyIndex {
    Beam(usize),
    Rigid(usize),
}

/// What a scene point resolves to.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Attachment {
    /// `(beam index, node index)`.
    Node(usize, usize),
    /// A point inside a beam: `(beam index, element, xi in [0, 1])`.
    BeamAt(usize, usize, f64),
    /// `(rigid body index, local point)`.
    Rigid(usize, [f64; 2]),
}

/// Resolves body names, node indices and body points.
struct Resolver<'a> {
    beams: &'a [Beam],
    rigids: &'a [RigidBody],
    index: BTreeMap<&'a str, BodyIndex>,
}

impl<'a> Resolver<'a> {
    fn new(beams: &'a [Beam], rigids: &'a [RigidBody]) -> Self {
        let index = beams
            .iter()
            .enumerate()
            .map(|(k, b)| (b.name.as_str(), BodyIndex::Beam(k)))
            .chain(
                rigids
                    .iter()
                    .enumerate()
                    .map(|(k, r)| (r.name.as_str(), BodyIndex::Rigid(k))),
            )
            .collect();
        Self {
            beams,
            rigids,
            index,
        }
    }

    fn body(&self, location: &str, name: &str) -> Result<BodyIndex> {
        self.index.get(name).copied().ok_or_else(|| {
            let known: Vec<&str> = self.index.keys().copied().collect();
            Error::invalid(
                format!("{location}.body"),
                format!("unknown body '{name}' (bodies: {})", known.join(", ")),
            )
        })
    }

    /// The rigid body `name`.
    fn rigid(&self, location: &str, name: &str, what: &str) -> Result<usize> {
        match self.body(location, name)? {
            BodyIndex::Rigid(k) => Ok(k),
            BodyIndex::Beam(_) => Err(Error::invalid(
                format!("{location}.body"),
                format!("'{name}' is a beam: {what}"),
            )),
        }
    }

    /// `(beam index, node index)` of a beam node.
    fn node(&self, location: &str, body: &str, node: i64) -> Result<(usize, usize)> {
        let BodyIndex::Beam(k) = self.body(location, body)? else {
            return Err(Error::invalid(
                format!("{location}.body"),
                format!("'{body}' is a rigid body: this applies to beam nodes only"),
            ));
        };
        let n = self.beams[k].elements as i64;
        let i = match node {
            -1 => n,
            0.. if node <= n => node,
            _ => {
                return Err(Error::invalid(
                    format!("{location}.node"),
                    format!(
                        "node {node} out of range for body '{body}': use 0..={n} or -1 for the last"
                    ),
                ));
            }
        };
        Ok((k, i as usize))
    }

    /// A beam node (`node`), a beam point at arc length `s`, or a
    /// rigid-body point (`point`, default the centre of mass).
    fn attachment(
        &self,
        location: &str,
        body: &str,
        node: Option<i64>,
        s: Option<f64>,
        point: Option<[f64; 2]>,
    ) -> Result<Attachment> {
        match (self.body(location, body)?, node, s, point) {
            (BodyIndex::Beam(_), Some(n), None, None) => {
                let (b, i) = self.node(location, body, n)?;
                Ok(Attachment::Node(b, i))
            }
            (BodyIndex::Beam(b), None, Some(s), None) => {
                let beam = &self.beams[b];
                let length = beam.length();
                if !(0.0..=length).contains(&s) {
                    return Err(Error::invalid(
                        format!("{location}.s"),
                        format!("arc length {s} m is off beam '{body}': use 0..={length} m"),
                    ));
                }
                let x = s / beam.element.length;
                let e = (x.floor() as usize).min(beam.elements - 1);
                Ok(Attachment::BeamAt(b, e, x - e as f64))
            }
            (BodyIndex::Beam(_), _, _, _) => Err(Error::invalid(
                format!("{location}.node"),
                format!(
                    "'{body}' is a beam: give one of its \"node\" and \"s\" (and no \"point\")"
                ),
            )),
            (BodyIndex::Rigid(k), None, None, p) => {
                let p = finite2(&format!("{location}.point"), p.unwrap_or([0.0, 0.0]))?;
                Ok(Attachment::Rigid(k, p))
            }
            (BodyIndex::Rigid(_), _, _, _) => Err(Error::invalid(
                format!("{location}.node"),
                format!(
                    "'{body}' is a rigid body: give a local \"point\", not a \"node\" or \"s\""
                ),
            )),
        }
    }

    fn attachment_ref(&self, location: &str, r: &NodeRef) -> Result<Attachment> {
        self.attachment(location, &r.body, r.node, r.s, r.point)
    }

    fn dof(&self, (b, node): (usize, usize)) -> usize {
        self.beams[b].node_dof(node)
    }

    /// The joint point of an attachment.
    fn point(&self, a: Attachment) -> Point {
        match a {
            Attachment::Node(b, i) => Point::Node(self.dof((b, i))),
            Attachment::BeamAt(b, e, xi) => {
                let l = self.beams[b].element.length;
                let s = beam::shape(xi);
                Point::Beam {
                    dof: self.dof((b, e)),
                    weights: [s[0], l * s[1], s[2], l * s[3]],
                }
            }
            Attachment::Rigid(k, local) => Point::Rigid {
                dof: self.rigids[k].offset,
                local,
            },
        }
    }

    /// Where a joint's point is, for messages.
    fn describe(&self, a: Attachment) -> String {
        match a {
            Attachment::Node(b, i) => format!("'{}' node {i}", self.beams[b].name),
            Attachment::BeamAt(b, e, xi) => {
                let beam = &self.beams[b];
                let s = (e as f64 + xi) * beam.element.length;
                format!("'{}' at s = {s} m", beam.name)
            }
            Attachment::Rigid(k, p) => format!("'{}' point {p:?}", self.rigids[k].name),
        }
    }
}

/// Union-find over node positions plus ground (index 0), used to reject a
/// joint that constrains what the joints before it already fix. (A clamp
/// grounds the position too, so a second clamp or a revolute on a clamped
/// node is caught by the position alone.) Redundancies it cannot see
/// (closed loops, sliders, drivers) are caught by the rank check of
/// `Phi_q` after all joints are built.
struct Connectivity {
    parent: Vec<usize>,
    key: BTreeMap<String, usize>,
}

impl Connectivity {
    fn new() -> Self {
        Self {
            parent: vec![0],
            key: BTreeMap::new(),
        }
    }

    fn id(&mut self, a: Attachment) -> usize {
        let bits = |x: f64| x.to_bits();
        let key = match a {
            Attachment::Node(b, i) => format!("beam {b} node {i}"),
            Attachment::BeamAt(b, e, xi) => format!("beam {b} element {e} at {:x}", bits(xi)),
            Attachment::Rigid(k, p) => {
                format!("rigid {k} point {:x} {:x}", bits(p[0]), bits(p[1]))
            }
        };
        let next = self.parent.len();
        let id = *self.key.entry(key).or_insert(next);
        if id == next {
            self.parent.push(id);
        }
        id
    }

    fn root(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }

    /// Joins `a` and `b`; false when they were already tied.
    fn join(&mut self, a: usize, b: usize) -> bool {
        let (ra, rb) = (self.root(a), self.root(b));
        self.parent[ra] = rb;
        ra != rb
    }
}

fn over(location: &str, message: String) -> Error {
    Error::OverConstrained {
        location: location.to_string(),
        message,
    }
}

/// The constraint equations under construction, with what the scene's
/// joints have tied so far.
struct Builder<'a> {
    res: &'a Resolver<'a>,
    q0: &'a [f64],
    /// The run's end time (s): drivers must stay finite up to it.
    end_time: f64,
    rows: Vec<ConstraintRow>,
    nonlinear: Vec<Nonlinear>,
    positions: Connectivity,
    /// Orientations tied to the ground (index 0) or to each other.
    orientations: Connectivity,
}

/// A unit vector along `v`, or an error when it has no direction.
fn unit(location: &str, v: [f64; 2]) -> Result<[f64; 2]> {
    let v = finite2(location, v)?;
    let n = v[0].hypot(v[1]);
    if n > 0.0 && n.is_finite() {
        Ok([v[0] / n, v[1] / n])
    } else {
        Err(Error::invalid(
            location,
            format!("needs a non-zero direction, got {v:?}"),
        ))
    }
}

/// `R(-theta) v`: a global vector in a body frame at angle `theta`.
fn to_local(theta: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
}

impl Builder<'_> {
    /// A dimensionless row locking `sum c_k q_k` at its initial value.
    fn lock(&mut self, terms: Vec<(usize, f64)>, joint: usize, label: &'static str) {
        let target = terms.iter().map(|&(d, c)| c * self.q0[d]).sum();
        self.rows.push(ConstraintRow::fixed(
            terms,
            target,
            RowKind::Dimensionless,
            joint,
            label,
        ));
    }

    /// The direction `r_s / |r_s|` of a beam node's initial slope.
    fn slope_direction(&self, n: (usize, usize)) -> [f64; 2] {
        let d = self.res.dof(n) + 2;
        let (x, y) = (self.q0[d], self.q0[d + 1]);
        let l = x.hypot(y);
        [x / l, y / l]
    }

    /// Ties the orientations of `a` and `b` (ground when `None`); an
    /// error when earlier joints already did.
    fn tie_orientation(&mut self, loc: &str, a: Attachment, b: Option<Attachment>) -> Result<()> {
        // Orientation keys: a rigid body as a whole, or a beam node.
        let key = |x: Attachment| match x {
            Attachment::Rigid(k, _) => Attachment::Rigid(k, [0.0, 0.0]),
            node => node,
        };
        let ia = self.orientations.id(key(a));
        let ib = b.map_or(0, |b| self.orientations.id(key(b)));
        if self.orientations.join(ia, ib) {
            Ok(())
        } else {
            Err(over(
                loc,
                "this orientation is already locked there by earlier joints".into(),
            ))
        }
    }

    /// The equations keeping the orientation of `a` at its initial value
    /// relative to `b` (the ground when `None`): a rigid body's angle, a
    /// beam node's slope, or a beam slope's direction along a rigid axis.
    fn orientation(
        &mut self,
        loc: &str,
        a: Attachment,
        b: Option<Attachment>,
        joint: usize,
    ) -> Result<()> {
        self.tie_orientation(loc, a, b)?;
        let angle = |k: usize| self.res.rigids[k].offset + 2;
        let slope = |n: (usize, usize)| self.res.dof(n) + 2;
        match (a, b) {
            (Attachment::Rigid(k, _), None) => self.lock(vec![(angle(k), 1.0)], joint, "m"),
            (Attachment::Rigid(k, _), Some(Attachment::Rigid(m, _))) => {
                self.lock(vec![(angle(k), 1.0), (angle(m), -1.0)], joint, "m");
            }
            (Attachment::Node(bi, i), None) => {
                let s = slope((bi, i));
                let value = [self.q0[s], self.q0[s + 1]];
                let rows = fix_pair(s, value, RowKind::Dimensionless, joint, SLOPE);
                self.rows.extend(rows);
            }
            (Attachment::Node(bi, i), Some(Attachment::Node(bj, k))) => {
                let (s, t) = (slope((bi, i)), slope((bj, k)));
                let target = [self.q0[s] - self.q0[t], self.q0[s + 1] - self.q0[t + 1]];
                let rows = tie_pair(s, t, target, RowKind::Dimensionless, joint, SLOPE);
                self.rows.extend(rows);
            }
            (Attachment::Node(bi, i), Some(Attachment::Rigid(k, _)))
            | (Attachment::Rigid(k, _), Some(Attachment::Node(bi, i))) => {
                // R(theta) e x r_s = 0 with e the slope's initial direction
                // in the body frame: the slope stays along that body axis.
                // The joint's own body is the cross product's `a`, so the
                // reaction is the moment on it.
                let theta = self.q0[angle(k)];
                let slope = Point::Node(slope((bi, i)));
                let axis = Point::Axis {
                    angle: angle(k),
                    local: to_local(theta, self.slope_direction((bi, i))),
                };
                let (a, d) = match a {
                    Attachment::Node(..) => (slope, axis),
                    _ => (axis, slope),
                };
                self.nonlinear.push(Nonlinear {
                    equation: Equation::Cross {
                        a,
                        b: Point::Ground([0.0, 0.0]),
                        d,
                        kind: RowKind::Dimensionless,
                    },
                    joint,
                });
            }
            _ => {
                return Err(Error::invalid(
                    loc,
                    "a weld locks the orientation of a beam node or a rigid body: give the beam's \"node\", not \"s\"",
                ));
            }
        }
        Ok(())
    }

    fn clamp(&mut self, loc: &str, body: &str, node: i64, j: usize) -> Result<()> {
        let n = self.res.node(loc, body, node)?;
        let id = self.positions.id(Attachment::Node(n.0, n.1));
        if !self.positions.join(id, 0) {
            return Err(over(
                loc,
                format!("the position of '{body}' node {} is already fixed", n.1),
            ));
        }
        let d = self.res.dof(n);
        let rows = fix_pair(d, [self.q0[d], self.q0[d + 1]], RowKind::Length, j, FORCE);
        self.rows.extend(rows);
        // A clamp locks the slope too: later welds see it.
        self.orientation(loc, Attachment::Node(n.0, n.1), None, j)
    }

    /// A revolute joint (`weld` false) or a weld.
    fn point_joint(&mut self, loc: &str, def: &PointJoint, weld: bool, j: usize) -> Result<()> {
        let PointJoint {
            body,
            node,
            s,
            point,
            ground,
            to,
        } = def;
        let res = self.res;
        let a = res.attachment(loc, body, *node, *s, *point)?;
        let ia = self.positions.id(a);
        let (partner, other, b) = match (ground, to) {
            (Some(p), None) => {
                let p = finite2(&format!("{loc}.ground"), *p)?;
                (0, None, Point::Ground(p))
            }
            (None, Some(to)) => {
                let b = res.attachment_ref(&format!("{loc}.to"), to)?;
                if b == a {
                    return Err(Error::invalid(
                        format!("{loc}.to"),
                        "a joint needs two different nodes or points",
                    ));
                }
                (self.positions.id(b), Some(b), res.point(b))
            }
            _ => {
                return Err(Error::invalid(
                    loc,
                    r#"a revolute joint or weld needs exactly one of "ground": [x, y] and "to": {"body", "node", "s" or "point"}"#,
                ));
            }
        };
        if !self.positions.join(ia, partner) {
            return Err(over(
                loc,
                format!(
                    "{} is already tied there by earlier joints",
                    res.describe(a)
                ),
            ));
        }
        match (res.point(a), b) {
            (Point::Node(da), Point::Ground(p)) => {
                self.rows.extend(fix_pair(da, p, RowKind::Length, j, FORCE));
            }
            (Point::Node(da), Point::Node(db)) => {
                let rows = tie_pair(da, db, [0.0, 0.0], RowKind::Length, j, FORCE);
                self.rows.extend(rows);
            }
            (pa, pb) => self.nonlinear.push(Nonlinear {
                equation: Equation::Coincide { a: pa, b: pb },
                joint: j,
            }),
        }
        if weld {
            self.orientation(loc, a, other, j)?;
        }
        Ok(())
    }

    fn prismatic(&mut self, loc: &str, def: &PrismaticJoint, j: usize) -> Result<()> {
        let res = self.res;
        let a = res.attachment(loc, &def.body, def.node, def.s, def.point)?;
        let axis = unit(&format!("{loc}.axis"), def.axis)?;
        let (origin, direction, line) = match (&def.ground, &def.to) {
            (Some(p), None) => {
                let p = finite2(&format!("{loc}.ground"), *p)?;
                (Point::Ground(p), Point::Ground(axis), None)
            }
            (None, Some(to)) => {
                let tloc = format!("{loc}.to");
                let b = res.attachment_ref(&tloc, to)?;
                let Attachment::Rigid(k, _) = b else {
                    return Err(Error::invalid(
                        format!("{tloc}.body"),
                        "a prismatic joint's line is fixed in the ground or in a rigid body",
                    ));
                };
                if matches!(a, Attachment::Rigid(m, _) if m == k) {
                    return Err(Error::invalid(
                        format!("{tloc}.body"),
                        "the slider and its line must be on different bodies",
                    ));
                }
                let angle = res.rigids[k].offset + 2;
                (res.point(b), Point::Axis { angle, local: axis }, Some(b))
            }
            _ => {
                return Err(Error::invalid(
                    loc,
                    r#"a prismatic joint needs exactly one of "ground": [x, y] and "to": {"body", "point"} for its line"#,
                ));
            }
        };
        self.nonlinear.push(Nonlinear {
            equation: Equation::Cross {
                a: res.point(a),
                b: origin,
                d: direction,
                kind: RowKind::Length,
            },
            joint: j,
        });
        if !def.lock_rotation {
            return Ok(());
        }
        match a {
            Attachment::Rigid(..) => self.orientation(loc, a, line, j),
            Attachment::Node(bi, i) => {
                // The node's slope keeps its initial direction relative to
                // the line's body (a sleeve).
                self.tie_orientation(loc, a, line)?;
                let slope = self.slope_direction((bi, i));
                let d = match line {
                    Some(Attachment::Rigid(k, _)) => {
                        let angle = res.rigids[k].offset + 2;
                        let local = to_local(self.q0[angle], slope);
                        Point::Axis { angle, local }
                    }
                    _ => Point::Ground(slope),
                };
                self.nonlinear.push(Nonlinear {
                    equation: Equation::Cross {
                        a: Point::Node(res.dof((bi, i)) + 2),
                        b: Point::Ground([0.0, 0.0]),
                        d,
                        kind: RowKind::Dimensionless,
                    },
                    joint: j,
                });
                Ok(())
            }
            Attachment::BeamAt(..) => Err(Error::invalid(
                format!("{loc}.lock_rotation"),
                "a beam point at \"s\" has no orientation to lock: set \"lock_rotation\": false or use a \"node\"",
            )),
        }
    }

    fn driver(&mut self, loc: &str, def: &DriverDef, j: usize) -> Result<()> {
        let res = self.res;
        let offset = match def.coordinate {
            Coordinate::X => 0,
            Coordinate::Y => 1,
            Coordinate::Angle => 2,
        };
        let dof = match (res.body(loc, &def.body)?, def.node, def.coordinate) {
            (BodyIndex::Rigid(k), None, _) => res.rigids[k].offset + offset,
            (BodyIndex::Beam(_), Some(n), Coordinate::X | Coordinate::Y) => {
                res.dof(res.node(loc, &def.body, n)?) + offset
            }
            (BodyIndex::Beam(_), _, _) => {
                return Err(Error::invalid(
                    format!("{loc}.coordinate"),
                    format!(
                        "'{}' is a beam: drive the \"x\" or \"y\" of one of its \"node\"s (to drive a beam's angle, weld it to a driven rigid hub)",
                        def.body
                    ),
                ));
            }
            (BodyIndex::Rigid(_), Some(_), _) => {
                return Err(Error::invalid(
                    format!("{loc}.node"),
                    format!("'{}' is a rigid body: it has no nodes", def.body),
                ));
            }
        };
        let mut terms = vec![(dof, 1.0)];
        if let Some(other) = &def.relative_to {
            let k = res.rigid(
                &format!("{loc}.relative_to"),
                other,
                "a driver is relative to a rigid body",
            )?;
            let d = res.rigids[k].offset + offset;
            if d == dof {
                return Err(Error::invalid(
                    format!("{loc}.relative_to"),
                    "a body cannot be driven relative to itself",
                ));
            }
            terms.push((d, -1.0));
        }
        let initial: f64 = terms.iter().map(|&(d, c)| c * self.q0[d]).sum();
        let (target, coefficients) = match (def.speed, &def.polynomial) {
            (Some(w), None) if w.is_finite() => (initial, vec![0.0, w]),
            (None, Some(c)) if !c.is_empty() && c.iter().all(|x| x.is_finite()) => (0.0, c.clone()),
            _ => {
                return Err(Error::invalid(
                    loc,
                    r#"a driver needs exactly one of "speed": rate and "polynomial": [c0, c1, ...], all finite"#,
                ));
            }
        };
        // |f^(m)(t)| <= sum_k k^m |c_k| T^k on [0, T]: all finite, or the
        // motion overflows before the run ends.
        let bound: f64 = coefficients
            .iter()
            .enumerate()
            .map(|(k, c)| {
                (k * k).max(1) as f64 * c.abs() * self.end_time.abs().max(1.0).powi(k as i32)
            })
            .sum();
        if !bound.is_finite() {
            return Err(Error::invalid(
                format!("{loc}.polynomial"),
                format!(
                    "the motion overflows within end_time = {} s: give coefficients whose polynomial stays finite",
                    self.end_time
                ),
            ));
        }
        let (kind, label) = match def.coordinate {
            Coordinate::X => (RowKind::Length, "fx"),
            Coordinate::Y => (RowKind::Length, "fy"),
            Coordinate::Angle => (RowKind::Dimensionless, "m"),
        };
        self.rows.push(ConstraintRow {
            terms,
            target,
            motion: Some(Polynomial { coefficients }),
            kind,
            joint: j,
            label,
        });
        Ok(())
    }
}

/// The constraint equations of the scene's joints: linear rows where the
/// equation is linear in the coordinates, nonlinear joints where it
/// involves a rigid body's angle or a point inside a beam element.
fn joints(
    scene: &Scene,
    res: &Resolver,
    q0: &[f64],
) -> Result<(Vec<ConstraintRow>, Vec<Nonlinear>)> {
    let mut b = Builder {
        res,
        q0,
        end_time: scene.solver.end_time,
        rows: Vec::new(),
        nonlinear: Vec::new(),
        positions: Connectivity::new(),
        orientations: Connectivity::new(),
    };
    for (j, def) in scene.joints.iter().enumerate() {
        let loc = format!("joints[{j}]");
        match def {
            JointDef::Clamp { body, node } => b.clamp(&loc, body, *node, j)?,
            JointDef::Revolute(p) => b.point_joint(&loc, p, false, j)?,
            JointDef::Weld(p) => b.point_joint(&loc, p, true, j)?,
            JointDef::Prismatic(p) => b.prismatic(&loc, p, j)?,
            JointDef::Driver(d) => b.driver(&loc, d, j)?,
        }
    }
    Ok((b.rows, b.nonlinear))
}

/// Rejects joints whose points are far apart at the initial state (a typo,
/// not an assembly tolerance): violations up to [`PROJECTION_LIMIT`] of the
/// largest body's size (its longest beam or rigid radius of gyration) are
/// projected away before a run, with a warning.
fn check_assembly(
    scene: &Scene,
    rows: &[ConstraintRow],
    nonlinear: &[Nonlinear],
    q0: &[f64],
    scale: f64,
) -> Result<()> {
    let q = |i: usize| q0[i];
    for (j, def) in scene.joints.iter().enumerate() {
        let linear: Vec<ConstraintRow> = rows.iter().filter(|r| r.joint == j).cloned().collect();
        let other: Vec<Nonlinear> = nonlinear.iter().filter(|n| n.joint == j).cloned().collect();
        for (kind, limit, unit) in [
            (RowKind::Length, PROJECTION_LIMIT * scale, " m"),
            (RowKind::Dimensionless, PROJECTION_LIMIT, " (rad or slope)"),
        ] {
            let violation = joint::violation(&linear, &other, q, 0.0, kind);
            if violation <= limit {
                continue;
            }
            let (field, fix) = match def {
                JointDef::Revolute(PointJoint { to: Some(_), .. })
                | JointDef::Weld(PointJoint { to: Some(_), .. }) => {
                    ("to", "the two points must coincide at the initial state")
                }
                JointDef::Prismatic(p) if p.ground.is_some() => {
                    ("ground", "the point must start on the line")
                }
                JointDef::Prismatic(_) => ("to", "the point must start on the line"),
                JointDef::Driver(_) => (
                    "polynomial",
                    "start the motion at the coordinate's initial value",
                ),
                _ => ("ground", "place the ground point at the body's point"),
            };
            return Err(Error::invalid(
                format!("joints[{j}].{field}"),
                format!(
                    "the joint is violated by {violation:.3e}{unit} at the initial state (limit {limit:.3e}{unit}, {PROJECTION_LIMIT} of the largest body's size {scale} m for positions): {fix}"
                ),
            ));
        }
    }
    Ok(())
}

/// Rejects redundant or conflicting joints: `Phi_q(q0)` must have full row
/// rank. Angle columns are scaled by the largest body's size so that every entry
/// is a length ratio.
fn check_rank(
    rows: &[ConstraintRow],
    nonlinear: &[Nonlinear],
    q0: &[f64],
    angles: &[usize],
    scale: f64,
) -> Result<()> {
    let column = |d: usize| {
        if angles.contains(&d) {
            1.0 / scale
        } else {
            1.0
        }
    };
    let mut entries: Vec<(Vec<(usize, f64)>, usize)> = rows
        .iter()
        .map(|r| {
            (
                r.terms.iter().map(|&(d, c)| (d, c * column(d))).collect(),
                r.joint,
            )
        })
        .collect();
    let mut eval = joint::Evaluation::new();
    for n in nonlinear {
        n.evaluate(|i| q0[i], None, &mut eval);
        for k in 0..n.rows() {
            let row = eval
                .jacobian
                .iter()
                .filter(|e| e.0 == k)
                .map(|&(_, d, v)| (d, v * column(d)))
                .collect();
            entries.push((row, n.joint));
        }
    }
    if let Some((_, joint)) = entries
        .iter()
        .find(|(e, _)| e.iter().any(|(_, v)| !v.is_finite()))
    {
        return Err(Error::invalid(
            format!("joints[{joint}]"),
            "the joint's Jacobian is not finite at the initial state: are the bodies' positions within range?",
        ));
    }
    // In joint order, so that the first dependent row found belongs to the
    // later of the joints involved (the stable sort keeps each joint's
    // rows in order).
    entries.sort_by_key(|(_, joint)| *joint);
    let jacobian: Vec<rank::JacobianRow> = entries
        .iter()
        .map(|(e, joint)| rank::JacobianRow {
            entries: e,
            joint: *joint,
        })
        .collect();
    let Some(dep) = rank::first_dependent(&jacobian, rank::RANK_TOLERANCE) else {
        return Ok(());
    };
    let (joint, with) = rank::describe(&dep, &jacobian);
    let others: Vec<String> = with
        .iter()
        .filter(|&&k| k != joint)
        .map(|k| format!("joints[{k}]"))
        .collect();
    let message = if others.is_empty() {
        "its equations are redundant among themselves (Phi_q loses rank)".to_string()
    } else {
        format!(
            "redundant with {} (Phi_q loses rank at the initial state): remove one of them, or free a coordinate (e.g. a revolute instead of a weld)",
            others.join(", ")
        )
    };
    Err(over(&format!("joints[{joint}]"), message))
}

fn external_force(
    scene: &Scene,
    gravity: Option<[f64; 2]>,
    res: &Resolver,
    n_q: usize,
) -> Result<Option<Vec<f64>>> {
    if gravity.is_none() && scene.loads.is_empty() {
        return Ok(None);
    }
    let mut f = vec![0.0; n_q];
    if let Some(g) = gravity {
        for r in res.rigids {
            f[r.offset] += r.mass * g[0];
            f[r.offset + 1] += r.mass * g[1];
        }
        for b in res.beams {
            let fe = b.element.gravity(g);
            for k in 0..b.elements {
                let d = b.node_dof(k);
                for i in 0..8 {
                    f[d + i] += fe[i];
                }
            }
        }
    }
    for (k, load) in scene.loads.iter().enumerate() {
        let loc = format!("loads[{k}]");
        match load {
            LoadDef::Point { body, node, force } => {
                let force = finite2(&format!("{loc}.force"), *force)?;
                // Point::jacobian: d r / d q, so the generalised force of
                // F at the point is (d r / d q)^T F (a node, a beam point
                // through its shape functions, or a rigid body's centre).
                let point = res.point(res.attachment(&loc, body, *node, None, None)?);
                let mut jac = Vec::new();
                point.jacobian(|_| 0.0, &mut jac);
                for (d, dr) in jac {
                    f[d] += dr[0] * force[0] + dr[1] * force[1];
                }
            }
            LoadDef::Torque { body, torque } => {
                let BodyIndex::Rigid(r) = res.body(&loc, body)? else {
                    return Err(Error::invalid(
                        format!("{loc}.body"),
                        format!("'{body}' is a beam: torques apply to rigid bodies"),
                    ));
                };
                if !torque.is_finite() {
                    return Err(Error::invalid(
                        format!("{loc}.torque"),
                        format!("must be finite, got {torque}"),
                    ));
                }
                f[res.rigids[r].offset + 2] += torque;
            }
        }
    }
    Ok(Some(f))
}

/// Mass (kg) and inertia (kg m^2) of a rigid body: given, or from its
/// shape and density.
fn rigid_mass(loc: &str, def: &BodyDef) -> Result<(f64, f64)> {
    let BodyDef::Rigid {
        mass,
        inertia,
        shape,
        density,
        ..
    } = def
    else {
        unreachable!("rigid_mass() is called for rigid bodies only");
    };
    match (mass, inertia, shape, density) {
        (Some(m), Some(j), None, None) => Ok((
            positive(&format!("{loc}.mass"), *m)?,
            positive(&format!("{loc}.inertia"), *j)?,
        )),
        (None, None, Some(shape), Some(rho)) => {
            let rho = positive(&format!("{loc}.density"), *rho)?;
            let p = shape::mass_properties(shape, rho)
                .map_err(|m| Error::invalid(format!("{loc}.shape"), m))?;
            let offset = p.center[0].hypot(p.center[1]);
            let size = (p.inertia / p.mass).sqrt();
            if offset > 1e-9 * size {
                return Err(Error::invalid(
                    format!("{loc}.shape"),
                    format!(
                        "the shape's centre of mass is at {:?}, not at the body origin: give its vertices relative to the centre of mass",
                        p.center
                    ),
                ));
            }
            Ok((p.mass, p.inertia))
        }
        _ => Err(Error::invalid(
            loc,
            r#"give either "mass" and "inertia", or "shape" and "density""#,
        )),
    }
}

/// The reaction sensor of `joints[j]`: its rows and their names.
fn reaction(
    loc: &str,
    j: usize,
    scene: &Scene,
    rows: &[ConstraintRow],
    nonlinear: &[Nonlinear],
) -> Result<SensorKind> {
    if j >= scene.joints.len() {
        return Err(Error::invalid(
            format!("{loc}.reaction"),
            format!(
                "joint {j} does not exist: the scene has {} joints",
                scene.joints.len()
            ),
        ));
    }
    let mine: Vec<(usize, &'static str)> = joint::row_labels(rows, nonlinear)
        .enumerate()
        .filter(|(_, (joint, _))| *joint == j)
        .map(|(r, (_, label))| (r, label))
        .collect();
    Ok(SensorKind::Reaction(mine))
}

fn reference(r: &ReferenceDef, sensors: &[Sensor]) -> Result<()> {
    let exact = r.mean.is_some() || r.final_.is_some();
    if !exact && r.trajectory.is_none() {
        return Err(Error::invalid(
            "reference",
            r#"give "sensor" with "mean" and/or "final", or "trajectory""#,
        ));
    }
    for (k, v) in [("mean", r.mean), ("final", r.final_)] {
        if let Some(v) = v {
            finite2(&format!("reference.{k}"), v)?;
        }
    }
    match (&r.sensor, exact) {
        (Some(name), true) => {
            if !sensors
                .iter()
                .any(|s| &s.name == name && matches!(s.kind, SensorKind::Position(_)))
            {
                return Err(Error::invalid(
                    "reference.sensor",
                    format!("'{name}' is not a position sensor of the scene"),
                ));
            }
            Ok(())
        }
        (None, true) => Err(Error::invalid(
            "reference.sensor",
            r#""mean" and "final" need the "sensor" they refer to"#,
        )),
        (Some(_), false) => Err(Error::invalid(
            "reference.sensor",
            r#"a "sensor" needs "mean" and/or "final""#,
        )),
        (None, false) => Ok(()),
    }
}

fn solver(s: &SolverDef) -> Result<SolverDef> {
    positive("solver.end_time", s.end_time)?;
    positive("solver.step", s.step)?;
    positive("solver.strain_limit", s.strain_limit)?;
    let given = [
        s.newmark.is_some(),
        s.hht.is_some(),
        s.generalized_alpha.is_some(),
    ];
    if given.iter().filter(|&&g| g).count() > 1 {
        return Err(Error::invalid(
            "solver",
            r#"give one of "newmark", "hht" and "generalized_alpha", not several"#,
        ));
    }
    s.method()
        .check()
        .map_err(|(field, message)| Error::invalid(format!("solver.{field}"), message))?;
    s.newton_options().check()?;
    if let ScalesDef::Custom { length, force } = s.scales {
        positive("solver.scales.length", length)?;
        positive("solver.scales.force", force)?;
    }
    Ok(s.clone())
}

impl Model {
    /// Validates `scene` and builds the model.
    pub fn from_scene(scene: &Scene) -> Result<Self> {
        if scene.bodies.is_empty() {
            return Err(Error::invalid("bodies", "the scene has no bodies"));
        }
        let (mut beams, mut rigids) = (Vec::new(), Vec::new());
        let mut offset = 0;
        let mut start = vec![];
        for (name, def) in &scene.bodies {
            match def {
                BodyDef::AncfBeam { .. } => {
                    let b = beam(name, def, offset)?;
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
                    let loc = format!("bodies.{name}");
                    let p = finite2(&format!("{loc}.position"), *position)?;
                    let v = finite2(&format!("{loc}.velocity"), velocity.unwrap_or([0.0; 2]))?;
                    let w = angular_velocity.unwrap_or(0.0);
                    for (what, x) in [("angle", *angle), ("angular_velocity", w)] {
                        if !x.is_finite() {
                            return Err(Error::invalid(
                                format!("{loc}.{what}"),
                                format!("must be finite, got {x}"),
                            ));
                        }
                    }
                    let (mass, inertia) = rigid_mass(&loc, def)?;
                    rigids.push(RigidBody {
                        name: name.clone(),
                        offset,
                        mass,
                        inertia,
                    });
                    start.push(([p[0], p[1], *angle], [v[0], v[1], w]));
                    offset += 3;
                }
            }
        }
        let mut q0 = vec![0.0; offset];
        let mut length_factor = vec![1.0; offset];
        for b in &beams {
            let (l, u) = (b.element.length, b.direction);
            for node in 0..=b.elements {
                let d = b.node_dof(node);
                let s = node as f64 * l;
                q0[d..d + 4].copy_from_slice(&[
                    b.start[0] + s * u[0],
                    b.start[1] + s * u[1],
                    u[0],
                    u[1],
                ]);
                length_factor[d + 2] = l;
                length_factor[d + 3] = l;
            }
        }
        let mut v0 = vec![0.0; offset];
        for (r, (x, v)) in rigids.iter().zip(&start) {
            q0[r.offset..r.offset + 3].copy_from_slice(x);
            v0[r.offset..r.offset + 3].copy_from_slice(v);
            length_factor[r.offset + 2] = r.radius();
        }
        let angles: Vec<usize> = rigids.iter().map(|r| r.offset + 2).collect();
        let res = Resolver::new(&beams, &rigids);
        // A joint's points are checked against the largest body, not the
        // whole scene: a pin misplaced by a link of a long chain is a typo.
        let scale = super::largest_body(&beams, &rigids);
        let (rows, nonlinear) = joints(scene, &res, &q0)?;
        check_assembly(scene, &rows, &nonlinear, &q0, scale)?;
        check_rank(&rows, &nonlinear, &q0, &angles, scale)?;
        // Zero gravity is no gravity: no force vector, no gravity pass.
        let gravity = scene
            .gravity
            .map(|g| finite2("gravity", g))
            .transpose()?
            .filter(|g| g[0] != 0.0 || g[1] != 0.0);
        let external_force = external_force(scene, gravity, &res, offset)?;
        let sensors = scene
            .sensors
            .iter()
            .map(|(name, def)| {
                if name.is_empty() || name.contains([',', '"', '\n', '\r']) {
                    return Err(Error::invalid(
                        format!("sensors.{name:?}"),
                        "a sensor name must be non-empty, without commas, quotes or line breaks (it names CSV columns)",
                    ));
                }
                let loc = format!("sensors.{name}");
                let kind = match def {
                    SensorDef::Node(r) => SensorKind::Position(res.point(res.attachment_ref(&loc, r)?)),
                    SensorDef::Energy(k) => SensorKind::Energy(*k),
                    SensorDef::Reaction(j) => reaction(&loc, *j, scene, &rows, &nonlinear)?,
                };
                Ok(Sensor {
                    name: name.clone(),
                    kind,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        if let Some(r) = &scene.reference {
            reference(r, &sensors)?;
        }
        let solver = solver(&scene.solver)?;
        Ok(Model {
            beams,
            rigids,
            angles,
            q0,
            v0,
            length_factor,
            rows,
            nonlinear,
            external_force,
            gravity,
            sensors,
            solver,
        })
    }
}
