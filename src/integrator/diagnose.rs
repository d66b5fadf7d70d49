//! What a failed iteration matrix says about the model, in words: the
//! bodies and coordinates of its null space (a free motion, a repeated
//! condition) or its conditioning ([`crate::linalg::null_space`] finds
//! them). Run only after a failure.
//!
//! A null vector `[dq; d lambda]` whose coordinate part vanishes (at most
//! [`MOTION_SHARE`] of its largest equilibrated component) repeats a
//! condition: its multiplier rows name the joints. Otherwise `dq`, in
//! physical units, is a free motion: each body it moves (by at least
//! [`INVOLVED`] of the largest body's motion, in lengths: slopes and
//! angles times the length that makes them one) is fitted with an
//! infinitesimal rigid motion `d p = t + theta e_z x p` (a beam's nodes,
//! with its slopes turning by `theta`): a translation when
//! `|theta| L <= 1e-6 |t|` (`L` the model's size), a rotation about the
//! centre `c = p + e_z x t_p / theta` otherwise, and a deformation when the
//! fit leaves more than 1e-3 of the beam's motion.
//!
//! A beam's stiffness is positive, so a nearly free deformation is a fine
//! mesh's softest bending within round-off of zero: a null space of such
//! deformations alone is reported as ill-conditioning (with its smallest
//! relative singular value), and beside a free motion it is left out.

use nalgebra::{Matrix3, Vector3};

use super::Dae;
use crate::error::Cause;
use crate::linalg::null_space::{self, Analysis, NullVector};
use crate::model::Model;
use crate::scaling::Scaling;

/// Largest equilibrated coordinate component, relative to the null
/// vector's largest, of a repeated condition (exactly 0 up to round-off,
/// 1e-16; a free motion's is of order one).
pub const MOTION_SHARE: f64 = 1e-6;

/// Smallest share of the largest body's motion for a body to be named as
/// taking part in a free motion.
pub const INVOLVED: f64 = 1e-3;

/// Free motions and repeated conditions named in a message; more are
/// counted.
const MAX_NAMED: usize = 6;

/// How a DAE's unknowns map to the model's bodies and joints, for
/// messages ([`Dae::layout`]).
#[derive(Debug, Clone, Copy)]
pub struct Layout<'a> {
    /// The model: bodies, coordinates and constraint rows.
    pub model: &'a Model,
    /// The non-dimensional scaling between the DAE's unknowns and the
    /// model's (`None`: the DAE is physical).
    pub scaling: Option<&'a Scaling>,
}

impl Layout<'_> {
    /// The physical displacement (m, slope, rad) of coordinate `i` from
    /// the DAE's value `x`.
    fn displacement(&self, i: usize, x: f64) -> f64 {
        self.scaling.map_or(x, |s| s.coordinate(i, x))
    }

    /// The absolute physical coordinate `i` at the DAE's value `x`.
    fn absolute(&self, i: usize, x: f64) -> f64 {
        self.model.q0[i] + self.displacement(i, x)
    }

    /// The body owning coordinate `i`, with the coordinate's name.
    fn coordinate_name(&self, i: usize) -> String {
        match self.owner(i) {
            Some((body, first, names)) => {
                let k = i - first;
                if names.len() == 4 {
                    format!("body '{}' node {} {}", body.name(), k / 4, names[k % 4])
                } else {
                    format!("body '{}' {}", body.name(), names[k])
                }
            }
            None => format!("coordinate {i}"),
        }
    }

    /// The body owning coordinate `i`, its first coordinate, and its
    /// coordinate names (a beam's per node).
    fn owner(&self, i: usize) -> Option<(Body<'_>, usize, &'static [&'static str])> {
        self.bodies()
            .find(|(b, first)| (*first..first + b.ndof()).contains(&i))
            .map(|(b, first)| (b, first, b.names()))
    }

    /// Every body with its first coordinate.
    fn bodies(&self) -> impl Iterator<Item = (Body<'_>, usize)> + '_ {
        let m = self.model;
        let beams = m.beams.iter().map(|b| (Body::Beam(b), b.offset));
        let rigids = m.rigids.iter().map(|r| (Body::Rigid(&r.name), r.offset));
        let points = m
            .point_masses
            .iter()
            .map(|p| (Body::Point(&p.name), p.offset));
        beams.chain(rigids).chain(points)
    }
}

/// A body, for naming its coordinates and motions.
#[derive(Clone, Copy)]
enum Body<'a> {
    Beam(&'a crate::model::Beam),
    Rigid(&'a str),
    Point(&'a str),
}

impl Body<'_> {
    fn name(&self) -> &str {
        match self {
            Body::Beam(b) => &b.name,
            Body::Rigid(n) | Body::Point(n) => n,
        }
    }

    fn ndof(&self) -> usize {
        match self {
            Body::Beam(b) => b.ndof(),
            Body::Rigid(_) => 3,
            Body::Point(_) => 2,
        }
    }

    fn names(&self) -> &'static [&'static str] {
        match self {
            Body::Beam(_) => &["x", "y", "x'", "y'"],
            Body::Rigid(_) => &["x", "y", "angle"],
            Body::Point(_) => &["x", "y"],
        }
    }
}

/// A body's part in a free motion.
#[derive(Debug, Clone, PartialEq)]
enum Motion {
    /// Along the unit direction.
    Translation([f64; 2]),
    /// About a centre (m); `own` when it is the rigid body's centre of mass.
    Rotation { centre: [f64; 2], own: bool },
    /// A beam's deformation, largest at these nodes.
    Deformation { nodes: (usize, usize) },
}

/// The cause of the failure of the iteration matrix `vals` (on
/// [`Dae::pattern`], in the DAE's units) assembled at the coordinates `q`.
pub(crate) fn cause(dae: &impl Dae, vals: &[f64], q: &[f64]) -> Cause {
    let nq = dae.n_q();
    match null_space::analyse(dae.pattern(), vals) {
        Analysis::Regular { smallest } => Cause::Conditioning { smallest },
        Analysis::Undetermined => Cause::Unknown,
        Analysis::NonFinite { column } => Cause::NonFinite {
            unknown: match dae.layout() {
                Some(l) if column < nq => l.coordinate_name(column),
                Some(l) => row_name(l.model, column - nq),
                None => format!("unknown {column}"),
            },
        },
        Analysis::NullSpace(vectors) => {
            let mut findings: Vec<(Finding, f64)> = vectors
                .iter()
                .map(|v| match dae.layout() {
                    Some(l) => (describe(l, nq, q, v), v.residual),
                    None => (Finding::Other(anonymous(nq, v)), v.residual),
                })
                .collect();
            // A beam's stiffness is positive: a nearly free deformation is
            // a fine mesh's softest bending within round-off of zero,
            // ill-conditioning, beside any free motion it is mixed with.
            let soft = |f: &(Finding, f64)| {
                matches!(
                    f.0,
                    Finding::Free {
                        motion: Motion::Deformation { .. },
                        ..
                    }
                )
            };
            if findings.iter().all(soft) {
                let smallest = findings.iter().map(|f| f.1).fold(f64::INFINITY, f64::min);
                return Cause::Conditioning { smallest };
            }
            findings.retain(|f| !soft(f));
            let phrases = words(findings.into_iter().map(|f| f.0));
            let more = phrases.len().saturating_sub(MAX_NAMED);
            let mut named: Vec<String> = phrases.into_iter().take(MAX_NAMED).collect();
            if more > 0 {
                named.push(format!("and {more} more"));
            }
            Cause::NullSpace(named)
        }
    }
}

/// `joints[j]'s multiplier fy` (its reaction's name) of constraint row `r`.
fn row_name(model: &Model, r: usize) -> String {
    match model.row_labels().nth(r) {
        Some((joint, label)) => format!("joints[{joint}]'s multiplier {label}"),
        None => format!("constraint row {r}"),
    }
}

/// A null vector of a DAE without a model: its largest unknowns by index.
fn anonymous(nq: usize, v: &NullVector) -> String {
    let (q, rows) = (&v.y[..nq], &v.y[nq..]);
    if q.iter().all(|y| y.abs() <= MOTION_SHARE) {
        let r: Vec<String> = significant(rows).map(|r| r.to_string()).collect();
        format!("constraint rows {} are dependent", r.join(", "))
    } else {
        let c: Vec<String> = significant(q).map(|i| i.to_string()).collect();
        format!("coordinates {} can move freely", c.join(", "))
    }
}

/// Indices of the components of at least [`INVOLVED`] of the largest.
fn significant(y: &[f64]) -> impl Iterator<Item = usize> + '_ {
    let m = y.iter().fold(0.0_f64, |m, y| m.max(y.abs()));
    (0..y.len()).filter(move |&i| m > 0.0 && y[i].abs() >= INVOLVED * m)
}

/// What one null vector is.
enum Finding {
    /// One body's free motion.
    Free { body: String, motion: Motion },
    /// A mechanism's: the bodies it moves (names quoted) and each one's
    /// part, in words.
    Mechanism { bodies: String, parts: String },
    /// Anything else, in words.
    Other(String),
}

/// One null vector in words.
fn describe(l: Layout, nq: usize, q: &[f64], v: &NullVector) -> Finding {
    if v.y[..nq].iter().all(|y| y.abs() <= MOTION_SHARE) {
        return Finding::Other(repeated(l.model, &v.y[nq..]));
    }
    let dq: Vec<f64> = (0..nq).map(|i| l.displacement(i, v.x[i])).collect();
    let size = l.model.characteristic_length();
    // Each body's largest motion, in lengths.
    let moved: Vec<(Body, usize, f64)> = l
        .bodies()
        .map(|(b, first)| {
            let m = (first..first + b.ndof())
                .map(|i| (dq[i] * l.model.length_factor[i]).abs())
                .fold(0.0, f64::max);
            (b, first, m)
        })
        .collect();
    let largest = moved.iter().map(|m| m.2).fold(0.0, f64::max);
    let parts: Vec<(Body, Motion)> = moved
        .into_iter()
        .filter(|m| m.2 >= INVOLVED * largest)
        .map(|(b, first, _)| {
            let p: Vec<f64> = (first..first + b.ndof())
                .map(|i| l.absolute(i, q[i]))
                .collect();
            (b, motion(b, &p, &dq[first..first + b.ndof()], size))
        })
        .collect();
    match parts.as_slice() {
        [(b, m)] => Finding::Free {
            body: b.name().to_string(),
            motion: m.clone(),
        },
        _ => {
            let names: Vec<String> = parts
                .iter()
                .map(|(b, _)| format!("'{}'", b.name()))
                .collect();
            let each: Vec<String> = parts
                .iter()
                .map(|(b, m)| format!("'{}' {}", b.name(), third_person(m)))
                .collect();
            Finding::Mechanism {
                bodies: names.join(", "),
                parts: each.join(", "),
            }
        }
    }
}

/// A repeated condition: the joints of the multiplier rows `y`.
fn repeated(model: &Model, y: &[f64]) -> String {
    let labels: Vec<(usize, &str)> = model.row_labels().collect();
    let mut joints: Vec<usize> = significant(y)
        .filter_map(|r| labels.get(r).map(|l| l.0))
        .collect();
    joints.sort_unstable();
    joints.dedup();
    match joints.as_slice() {
        [] => "the constraint rows are dependent".to_string(),
        [j] => format!("joints[{j}] constrains one condition twice"),
        [held @ .., last] => {
            let held: Vec<String> = held.iter().map(|j| format!("joints[{j}]")).collect();
            format!(
                "joints[{last}] repeats a condition already held by {}",
                held.join(", ")
            )
        }
    }
}

/// The rigid part of a body's displacement `d` at its absolute
/// coordinates `p` (`size`: the model's, m).
fn motion(body: Body, p: &[f64], d: &[f64], size: f64) -> Motion {
    match body {
        Body::Point(_) => Motion::Translation(unit([d[0], d[1]])),
        Body::Rigid(_) => rigid([p[0], p[1]], [d[0], d[1]], d[2], size, true),
        Body::Beam(b) => {
            // Least squares for (t_x, t_y, theta) about the origin: per
            // node, d x = t_x - theta y, d y = t_y + theta x, and the
            // slopes' l d x' = -theta l y', l d y' = theta l x'.
            let l = b.element.length;
            let mut normal = Matrix3::zeros();
            let mut rhs = Vector3::zeros();
            let mut rows = Vec::with_capacity(d.len());
            for (pn, dn) in p.chunks_exact(4).zip(d.chunks_exact(4)) {
                let eqs = [
                    (Vector3::new(1.0, 0.0, -pn[1]), dn[0]),
                    (Vector3::new(0.0, 1.0, pn[0]), dn[1]),
                    (Vector3::new(0.0, 0.0, -l * pn[3]), l * dn[2]),
                    (Vector3::new(0.0, 0.0, l * pn[2]), l * dn[3]),
                ];
                for (a, b) in eqs {
                    normal += a * a.transpose();
                    rhs += a * b;
                    rows.push((a, b));
                }
            }
            let fit = normal.lu().solve(&rhs).unwrap_or_else(Vector3::zeros);
            let residual: Vec<f64> = rows.iter().map(|(a, b)| (a.dot(&fit) - b).abs()).collect();
            let (worst, total) = (
                residual.iter().fold(0.0_f64, |m, r| m.max(*r)),
                rows.iter().fold(0.0_f64, |m, (_, b)| m.max(b.abs())),
            );
            if worst > 1e-3 * total {
                let nodes: Vec<usize> = significant(&residual).map(|k| k / 4).collect();
                let (first, last) = (nodes[0], nodes[nodes.len() - 1]);
                Motion::Deformation {
                    nodes: (first, last),
                }
            } else {
                rigid([0.0, 0.0], [fit[0], fit[1]], fit[2], size, false)
            }
        }
    }
}

/// The rigid motion `(t, theta)` at the point `p`: a translation or a
/// rotation about its centre (`rigid`: `p` is a centre of mass).
fn rigid(p: [f64; 2], t: [f64; 2], theta: f64, size: f64, rigid: bool) -> Motion {
    let norm = t[0].hypot(t[1]);
    if theta.abs() * size <= 1e-6 * norm {
        return Motion::Translation(unit(t));
    }
    let centre = [p[0] - t[1] / theta, p[1] + t[0] / theta];
    let own = rigid && norm <= 1e-6 * theta.abs() * size;
    Motion::Rotation { centre, own }
}

fn unit(t: [f64; 2]) -> [f64; 2] {
    let n = t[0].hypot(t[1]);
    // Sign: the larger component positive.
    let s = if t[0].abs() >= t[1].abs() { t[0] } else { t[1] };
    let n = if s < 0.0 { -n } else { n };
    [t[0] / n, t[1] / n]
}

/// A direction in words: `x`, `y` or `(0.6, 0.8)`.
fn direction(u: [f64; 2]) -> String {
    if u[1].abs() <= 1e-6 {
        "x".to_string()
    } else if u[0].abs() <= 1e-6 {
        "y".to_string()
    } else {
        format!("({}, {})", number(u[0]), number(u[1]))
    }
}

/// A number to four decimals, without trailing zeros (`0`, `-0.5`).
fn number(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// One body's free motion, after "body 'name' can ".
fn verb(m: &Motion) -> String {
    match m {
        Motion::Rotation { own: true, .. } => "rotate freely".to_string(),
        Motion::Rotation { centre, .. } => format!(
            "rotate freely about ({}, {})",
            number(centre[0]),
            number(centre[1])
        ),
        Motion::Translation(u) => format!("translate freely along {}", direction(*u)),
        Motion::Deformation { nodes } => format!("deform freely ({})", node_range(*nodes)),
    }
}

/// One body's part in a mechanism's motion, after its name.
fn third_person(m: &Motion) -> String {
    match m {
        Motion::Rotation { own: true, .. } => "rotates about its centre of mass".to_string(),
        Motion::Rotation { centre, .. } => {
            format!(
                "rotates about ({}, {})",
                number(centre[0]),
                number(centre[1])
            )
        }
        Motion::Translation(u) => format!("translates along {}", direction(*u)),
        Motion::Deformation { nodes } => format!("deforms ({})", node_range(*nodes)),
    }
}

fn node_range((first, last): (usize, usize)) -> String {
    if first == last {
        format!("node {first}")
    } else {
        format!("nodes {first} to {last}")
    }
}

/// The findings as phrases, one per body for the free motions of one
/// body ("body 'b' can translate freely along x and rotate freely: no
/// joint or force holds it"), one per set of bodies for a mechanism's
/// (whose basis is arbitrary: the first is given as an example), repeated
/// ones once.
fn words(findings: impl Iterator<Item = Finding>) -> Vec<String> {
    let mut bodies: Vec<(String, Vec<Motion>)> = Vec::new();
    let mut mechanisms: Vec<(String, String, usize)> = Vec::new();
    let mut other: Vec<String> = Vec::new();
    for f in findings {
        match f {
            Finding::Mechanism { bodies, parts } => {
                match mechanisms.iter_mut().find(|m| m.0 == bodies) {
                    Some(m) => m.2 += 1,
                    None => mechanisms.push((bodies, parts, 1)),
                }
            }
            Finding::Free { body, motion } => match bodies.iter_mut().find(|b| b.0 == body) {
                Some((_, motions)) if motions.contains(&motion) => {}
                Some((_, motions)) => motions.push(motion),
                None => bodies.push((body, vec![motion])),
            },
            Finding::Other(p) if other.contains(&p) => {}
            Finding::Other(p) => other.push(p),
        }
    }
    let free = bodies.into_iter().map(|(body, motions)| {
        let verbs: Vec<String> = motions.iter().map(verb).collect();
        let verbs = match verbs.as_slice() {
            [init @ .., last] if !init.is_empty() => format!("{} and {last}", init.join(", ")),
            _ => verbs.concat(),
        };
        let why = match motions.as_slice() {
            [Motion::Rotation { own: true, .. }] => "no joint or force holds its angle",
            m if m.iter().all(|m| matches!(m, Motion::Deformation { .. })) => {
                "no stiffness holds it"
            }
            _ => "no joint or force holds it",
        };
        format!("body '{body}' can {verbs}: {why}")
    });
    let mechanisms = mechanisms.into_iter().map(|(bodies, parts, count)| {
        if count == 1 {
            format!(
                "bodies {bodies} can move freely together (a mechanism: {parts}): no joint or \
                 force holds that motion"
            )
        } else {
            format!(
                "bodies {bodies} can move freely together in {count} independent ways (a \
                 mechanism; one: {parts}): no joint or force holds them"
            )
        }
    });
    free.chain(mechanisms).chain(other).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scene;

    /// A bar `bar` (centre (0.5, 0), mass 1, inertia 0.1) pinned to the
    /// ground at its end (0, 0) by joints[0], and joints[1], a second
    /// revolute at the same place (rows 2 and 3): its model.
    fn pinned_bar() -> Model {
        let scene = Scene::from_json(
            r#"{"bodies": {"bar": {"type": "rigid", "position": [0.5, 0.0], "mass": 1.0,
                                   "inertia": 0.1}},
                "joints": [{"type": "revolute", "body": "bar", "point": [-0.5, 0.0],
                            "ground": [0.0, 0.0]}],
                "solver": {"end_time": 0.1, "step": 1e-3}}"#,
        )
        .unwrap();
        Model::from_scene(&scene).unwrap()
    }

    fn physical(model: &Model) -> Layout<'_> {
        Layout {
            model,
            scaling: None,
        }
    }

    fn vector(y: Vec<f64>) -> NullVector {
        NullVector {
            x: y.clone(),
            y,
            residual: 0.0,
        }
    }

    #[test]
    fn a_free_motion_is_named_by_its_body_and_centre() {
        let model = pinned_bar();
        let l = physical(&model);
        let name = |y: Vec<f64>| words(std::iter::once(describe(l, 3, &[0.0; 3], &vector(y))));
        // Rotation about the pin: d(x, y) = theta e_z x (c - pin).
        assert_eq!(
            name(vec![0.0, 0.5, 1.0, 0.0, 0.0]),
            ["body 'bar' can rotate freely about (0, 0): no joint or force holds it"]
        );
        assert_eq!(
            name(vec![0.0, 0.0, 1.0, 0.0, 0.0]),
            ["body 'bar' can rotate freely: no joint or force holds its angle"]
        );
        assert_eq!(
            name(vec![0.6, -0.8, 0.0, 0.0, 0.0]),
            // The direction's larger component positive.
            ["body 'bar' can translate freely along (-0.6, 0.8): no joint or force holds it"]
        );
        assert_eq!(l.coordinate_name(2), "body 'bar' angle");
        assert_eq!(row_name(&model, 1), "joints[0]'s multiplier fy");
    }

    #[test]
    fn a_repeated_condition_names_its_joints() {
        // Multiplier rows only: the coordinates' part is zero.
        let model = pinned_bar();
        assert_eq!(
            repeated(&model, &[1.0, 0.0]),
            "joints[0] constrains one condition twice"
        );
        // The pin again as joints[1] (its rows after joints[0]'s).
        let mut twice = model.clone();
        let (mut rows, mut nonlinear) = (twice.rows.clone(), twice.nonlinear.clone());
        rows.iter_mut().for_each(|r| r.joint = 1);
        nonlinear.iter_mut().for_each(|r| r.joint = 1);
        twice.rows.extend(rows);
        twice.nonlinear.extend(nonlinear);
        assert_eq!(twice.n_constraints(), 4);
        let l = physical(&twice);
        let v = vector(vec![0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0]);
        assert_eq!(
            words(std::iter::once(describe(l, 3, &[0.0; 3], &v))),
            ["joints[1] repeats a condition already held by joints[0]"]
        );
    }
}
