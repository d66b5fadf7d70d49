//! `Scene -> Model`: validation of every value, name and index resolution,
//! the coordinate map, constant loads and constraint rows.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use super::joint::{fix_pair, tie_pair};
use super::{
    AncfElement, Beam, ConstraintRow, Model, Pin, Point, RigidBody, RowKind, Sensor, SensorKind,
};
use crate::error::{Error, Result};
use crate::scene::{
    BodyDef, HhtDef, JointDef, LoadDef, NewmarkDef, NodeRef, PointJoint, ReferenceDef, ScalesDef,
    Scene, SectionDef, SensorDef, SolverDef,
};

/// A constrained node position may be off its joint by at most this fraction
/// of the model length before the scene is rejected.
const INITIAL_VIOLATION_TOL: f64 = 1e-9;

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

    /// A beam node (`node` given) or a rigid-body point (`point`, default
    /// the centre of mass).
    fn attachment(
        &self,
        location: &str,
        body: &str,
        node: Option<i64>,
        point: Option<[f64; 2]>,
    ) -> Result<Attachment> {
        match (self.body(location, body)?, node, point) {
            (BodyIndex::Beam(_), Some(n), None) => {
                let (b, i) = self.node(location, body, n)?;
                Ok(Attachment::Node(b, i))
            }
            (BodyIndex::Beam(_), _, _) => Err(Error::invalid(
                format!("{location}.node"),
                format!("'{body}' is a beam: give its \"node\" (and no \"point\")"),
            )),
            (BodyIndex::Rigid(k), None, p) => {
                let p = finite2(&format!("{location}.point"), p.unwrap_or([0.0, 0.0]))?;
                Ok(Attachment::Rigid(k, p))
            }
            (BodyIndex::Rigid(_), Some(_), _) => Err(Error::invalid(
                format!("{location}.node"),
                format!("'{body}' is a rigid body: give a local \"point\", not a \"node\""),
            )),
        }
    }

    fn attachment_ref(&self, location: &str, r: &NodeRef) -> Result<Attachment> {
        self.attachment(location, &r.body, r.node, r.point)
    }

    fn dof(&self, (b, node): (usize, usize)) -> usize {
        self.beams[b].node_dof(node)
    }

    /// The joint point of an attachment.
    fn point(&self, a: Attachment) -> Point {
        match a {
            Attachment::Node(b, i) => Point::Node(self.dof((b, i))),
            Attachment::Rigid(k, local) => Point::Rigid {
                dof: self.rigids[k].offset,
                local,
            },
        }
    }
}

/// Union-find over node positions plus ground (index 0), used to reject a
/// joint that constrains what the joints before it already fix. (A clamp
/// grounds the position too, so a second clamp or a revolute on a clamped
/// node is caught by the position alone.)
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
        let key = match a {
            Attachment::Node(b, i) => format!("beam {b} node {i}"),
            Attachment::Rigid(k, p) => {
                format!("rigid {k} point {:x} {:x}", p[0].to_bits(), p[1].to_bits())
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

/// The orientation-locking rows of a weld between `a` and `b` (the ground
/// when `None`): a rigid body's angle, or a beam node's slope, kept at its
/// initial value relative to the other side.
fn orientation_rows(
    loc: &str,
    res: &Resolver,
    orientations: &mut Connectivity,
    a: Attachment,
    b: Option<Attachment>,
    q0: &[f64],
    joint: usize,
) -> Result<Vec<ConstraintRow>> {
    // Orientation keys: a rigid body as a whole, or a beam node.
    let key = |x: Attachment| match x {
        Attachment::Rigid(k, _) => Attachment::Rigid(k, [0.0, 0.0]),
        node => node,
    };
    let ia = orientations.id(key(a));
    let ib = b.map_or(0, |b| orientations.id(key(b)));
    if !orientations.join(ia, ib) {
        return Err(over(
            loc,
            "this orientation is already locked there by earlier welds".into(),
        ));
    }
    let row = |terms: Vec<(usize, f64)>| ConstraintRow {
        target: terms.iter().map(|&(d, c)| c * q0[d]).sum(),
        terms,
        kind: RowKind::Dimensionless,
        joint,
    };
    let angle = |k: usize| res.rigids[k].offset + 2;
    let slope = |n: (usize, usize)| res.dof(n) + 2;
    Ok(match (a, b) {
        (Attachment::Rigid(k, _), None) => vec![row(vec![(angle(k), 1.0)])],
        (Attachment::Rigid(k, _), Some(Attachment::Rigid(m, _))) => {
            vec![row(vec![(angle(k), 1.0), (angle(m), -1.0)])]
        }
        (Attachment::Node(bi, i), None) => {
            let s = slope((bi, i));
            vec![row(vec![(s, 1.0)]), row(vec![(s + 1, 1.0)])]
        }
        (Attachment::Node(bi, i), Some(Attachment::Node(bj, k))) => {
            let (s, t) = (slope((bi, i)), slope((bj, k)));
            vec![
                row(vec![(s, 1.0), (t, -1.0)]),
                row(vec![(s + 1, 1.0), (t + 1, -1.0)]),
            ]
        }
        _ => {
            return Err(Error::invalid(
                loc,
                "a weld between a beam node and a rigid body is not supported yet: use a revolute joint, or weld rigid bodies and beam nodes among themselves",
            ));
        }
    })
}

/// The constraint equations of the scene's joints: linear rows for beam
/// nodes and ground points, pins for joints involving a rigid-body point.
fn joints(
    scene: &Scene,
    res: &Resolver,
    q0: &[f64],
    scale: f64,
) -> Result<(Vec<ConstraintRow>, Vec<Pin>)> {
    let (mut rows, mut pins) = (Vec::new(), Vec::new());
    let mut conn = Connectivity::new();
    // Orientations tied to the ground (index 0) or to each other by welds.
    let mut orientations = Connectivity::new();
    for (j, def) in scene.joints.iter().enumerate() {
        let loc = format!("joints[{j}]");
        let (new_rows, pin): (Vec<ConstraintRow>, Option<Pin>) = match def {
            JointDef::Clamp { body, node } => {
                let n = res.node(&loc, body, *node)?;
                let id = conn.id(Attachment::Node(n.0, n.1));
                // A clamp locks the slope too: later welds see it.
                let slope = orientations.id(Attachment::Node(n.0, n.1));
                orientations.join(slope, 0);
                if !conn.join(id, 0) {
                    return Err(over(
                        &loc,
                        format!("the position of '{body}' node {} is already fixed", n.1),
                    ));
                }
                let d = res.dof(n);
                let mut r = fix_pair(d, [q0[d], q0[d + 1]], RowKind::Length, j).to_vec();
                r.extend(fix_pair(
                    d + 2,
                    [q0[d + 2], q0[d + 3]],
                    RowKind::Dimensionless,
                    j,
                ));
                (r, None)
            }
            JointDef::Revolute(PointJoint {
                body,
                node,
                point,
                ground,
                to,
            })
            | JointDef::Weld(PointJoint {
                body,
                node,
                point,
                ground,
                to,
            }) => {
                let a = res.attachment(&loc, body, *node, *point)?;
                let ia = conn.id(a);
                let (partner, b) = match (ground, to) {
                    (Some(p), None) => (0, Point::Ground(finite2(&format!("{loc}.ground"), *p)?)),
                    (None, Some(other)) => {
                        let b = res.attachment_ref(&format!("{loc}.to"), other)?;
                        if b == a {
                            return Err(Error::invalid(
                                format!("{loc}.to"),
                                "a revolute joint needs two different nodes or points",
                            ));
                        }
                        (conn.id(b), res.point(b))
                    }
                    _ => {
                        return Err(Error::invalid(
                            &loc,
                            r#"a revolute joint needs exactly one of "ground": [x, y] and "to": {"body", "node" or "point"}"#,
                        ));
                    }
                };
                if !conn.join(ia, partner) {
                    let what = match a {
                        Attachment::Node(_, i) => format!("node {i}"),
                        Attachment::Rigid(_, p) => format!("point {p:?}"),
                    };
                    return Err(over(
                        &loc,
                        format!("'{body}' {what} is already tied there by earlier joints"),
                    ));
                }
                let (mut rows, pin) = match (res.point(a), b) {
                    (Point::Node(da), Point::Ground(p)) => {
                        (fix_pair(da, p, RowKind::Length, j).to_vec(), None)
                    }
                    (Point::Node(da), Point::Node(db)) => (tie_pair(da, db, j).to_vec(), None),
                    (pa, pb) => (
                        Vec::new(),
                        Some(Pin {
                            a: pa,
                            b: pb,
                            joint: j,
                        }),
                    ),
                };
                if matches!(def, JointDef::Weld(_)) {
                    let other = to
                        .as_ref()
                        .map(|t| res.attachment_ref(&format!("{loc}.to"), t))
                        .transpose()?;
                    rows.extend(orientation_rows(
                        &loc,
                        res,
                        &mut orientations,
                        a,
                        other,
                        q0,
                        j,
                    )?);
                }
                (rows, pin)
            }
        };
        let violation = new_rows
            .iter()
            .filter(|r| r.kind == RowKind::Length)
            .map(|r| r.residual(q0).abs())
            .chain(pin.iter().flat_map(|p| p.residual(|i| q0[i]).map(f64::abs)))
            .fold(0.0, f64::max);
        if violation > INITIAL_VIOLATION_TOL * scale {
            let (field, fix) = match def {
                JointDef::Revolute(PointJoint { to: Some(_), .. })
                | JointDef::Weld(PointJoint { to: Some(_), .. }) => {
                    ("to", "the two points must coincide at rest")
                }
                _ => ("ground", "place the ground point at the body's point"),
            };
            return Err(Error::invalid(
                format!("{loc}.{field}"),
                format!("the joint is violated by {violation:.3e} m at the initial state: {fix}"),
            ));
        }
        rows.extend(new_rows);
        pins.extend(pin);
    }
    Ok((rows, pins))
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
                let d = match res.attachment(&loc, body, *node, None)? {
                    Attachment::Node(b, i) => res.dof((b, i)),
                    Attachment::Rigid(r, _) => res.rigids[r].offset,
                };
                f[d] += force[0];
                f[d + 1] += force[1];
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
    positive("solver.tolerance", s.tolerance)?;
    positive("solver.strain_limit", s.strain_limit)?;
    match (s.newmark, s.hht) {
        (Some(_), Some(_)) => {
            return Err(Error::invalid(
                "solver",
                r#"give either "newmark" or "hht", not both"#,
            ));
        }
        (_, Some(HhtDef { alpha })) => {
            if !(-1.0 / 3.0..=0.0).contains(&alpha) {
                return Err(Error::invalid(
                    "solver.hht.alpha",
                    format!("must lie in [-1/3, 0], got {alpha}"),
                ));
            }
        }
        (newmark, None) => {
            let NewmarkDef { beta, gamma } = newmark.unwrap_or_default();
            positive("solver.newmark.beta", beta)?;
            if !(gamma >= 0.5 && 2.0 * beta >= gamma) {
                return Err(Error::invalid(
                    "solver.newmark",
                    format!(
                        "beta = {beta}, gamma = {gamma} is not unconditionally stable: \
                         need gamma >= 1/2 and beta >= gamma / 2 (e.g. beta = 0.3025, gamma = 0.6)"
                    ),
                ));
            }
        }
    }
    if s.max_iterations == 0 {
        return Err(Error::invalid("solver.max_iterations", "must be >= 1"));
    }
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
                    mass,
                    inertia,
                } => {
                    let loc = format!("bodies.{name}");
                    let p = finite2(&format!("{loc}.position"), *position)?;
                    if !angle.is_finite() {
                        return Err(Error::invalid(
                            format!("{loc}.angle"),
                            format!("must be finite, got {angle}"),
                        ));
                    }
                    rigids.push(RigidBody {
                        name: name.clone(),
                        offset,
                        mass: positive(&format!("{loc}.mass"), *mass)?,
                        inertia: positive(&format!("{loc}.inertia"), *inertia)?,
                    });
                    start.push([p[0], p[1], *angle]);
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
        for (r, x) in rigids.iter().zip(&start) {
            q0[r.offset..r.offset + 3].copy_from_slice(x);
            length_factor[r.offset + 2] = r.radius();
        }
        let angles = rigids.iter().map(|r| r.offset + 2).collect();
        let res = Resolver::new(&beams, &rigids);
        let scale =
            super::longest(&beams).max(rigids.iter().map(RigidBody::radius).fold(0.0, f64::max));
        let (rows, pins) = joints(scene, &res, &q0, scale)?;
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
                let kind = match def {
                    SensorDef::Node(r) => {
                        SensorKind::Position(res.point(res.attachment_ref(&format!("sensors.{name}"), r)?))
                    }
                    SensorDef::Energy(k) => SensorKind::Energy(*k),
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
            length_factor,
            rows,
            pins,
            external_force,
            gravity,
            sensors,
            solver,
        })
    }
}
