//! A beam's deformation, as the viewer magnifies it.
//!
//! The deformation of a beam is its displacement from a rigid motion of
//! its reference (straight) configuration, `X -> c + R(theta) (X - C)`
//! with `C` the reference centroid (mid-length). Which rigid motion
//! follows from where the beam is held, so that a magnified drawing keeps
//! the beam on its joints:
//!
//! 1. a point whose slope direction a joint holds (a clamp, a weld, a
//!    prismatic joint that locks rotation): the frame attached there, its
//!    current position and slope direction (the beam is a cantilever from
//!    it, and magnified its deflection grows as a cantilever's would);
//! 2. else two or more points held by joints: the least-squares fit to
//!    them (a pinned-pinned link: its chord);
//! 3. else one held point: the rotation about it that fits all nodes best
//!    (a pinned pendulum);
//! 4. else (a free beam): the fit to all nodes, its mean axis (the
//!    Buckens frame of floating-frame formulations).
//!
//! A fit of positions `x_k` to reference points `X_k` with weights `w_k`
//! about anchors `P` (reference) and `p` (current) is closed form:
//! `theta = atan2(sum w (X' x y' - X' y x'), sum w X' . x')` with `X' = X - P`,
//! `x' = x - p`, where the anchors are the held point (case 3) or the
//! weighted centroids (cases 2 and 4). Over all nodes the weights are the
//! trapezoid rule's (1/2 at the two ends, 1 inside: the integral along the
//! beam of its piecewise-linear interpolant). The node deformation is
//! `d_i = x_i - c - R (X_i - C)` (m) and the slope deformation
//! `d'_i = r_s,i - R u` (dimensionless, `u` the reference direction).
//!
//! Drawn magnified by `M`, a node is at `c + R (X_i - C) + M d_i` and its
//! slope `R u + M d'_i`. The held points stay on their joints in cases 1
//! and 3; in case 2 they move by `M` times their share of the axial
//! stretch along the chord, and in case 4 nothing is held.

use crate::model::Beam;
use crate::model::beam::{shape, shape_d1};
use crate::scene::{JointDef, Scene};

/// A beam's rigid motion: reference point `X` goes to
/// `centre + R(angle) (X - C)`, `C` the reference centroid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RigidFit {
    /// Where the reference centroid `C` goes, `c` (m).
    pub centre: [f64; 2],
    /// The rotation `theta` from the reference (rad), in `(-pi, pi]`.
    pub angle: f64,
}

/// Where a beam is held, by arc length from its first node (m).
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Held {
    /// Points a joint holds (any kind), without repeats.
    pub points: Vec<f64>,
    /// Points whose slope direction a joint holds as well.
    pub slopes: Vec<f64>,
}

impl Held {
    /// Where `scene`'s joints hold `beam`.
    pub fn of(scene: &Scene, beam: &Beam) -> Self {
        let mut held = Held::default();
        let arc = |node: Option<i64>, s: Option<f64>| match node {
            Some(-1) => Some(beam.length()),
            Some(i) => Some(i as f64 * beam.element.length),
            None => s,
        };
        for def in &scene.joints {
            let (ends, slope) = match def {
                JointDef::Clamp { body, node } => (vec![(body, Some(*node), None)], true),
                JointDef::Revolute(j) | JointDef::Weld(j) => {
                    let mut ends = vec![(&j.body, j.node, j.s)];
                    ends.extend(j.to.iter().map(|t| (&t.body, t.node, t.s)));
                    (ends, matches!(def, JointDef::Weld(_)))
                }
                JointDef::Prismatic(j) => {
                    let mut ends = vec![(&j.body, j.node, j.s)];
                    ends.extend(j.to.iter().map(|t| (&t.body, t.node, t.s)));
                    (ends, j.lock_rotation)
                }
                JointDef::Driver(d) => (vec![(&d.body, d.node, None)], false),
            };
            for (body, node, s) in ends {
                let Some(s) = arc(node, s).filter(|_| *body == beam.name) else {
                    continue;
                };
                for (list, yes) in [(&mut held.points, true), (&mut held.slopes, slope)] {
                    if yes && !list.contains(&s) {
                        list.push(s);
                    }
                }
            }
        }
        held
    }
}

/// The trapezoid weight of node `i` of `n + 1`.
fn weight(i: usize, elements: usize) -> f64 {
    if i == 0 || i == elements { 0.5 } else { 1.0 }
}

/// The reference position of arc length `s` relative to the reference
/// centroid `C`, at mid-length of the straight beam (m).
fn reference_at(beam: &Beam, s: f64) -> [f64; 2] {
    let s = s - 0.5 * beam.length();
    [s * beam.direction[0], s * beam.direction[1]]
}

/// Node `i`'s reference position relative to the reference centroid (m).
pub(super) fn reference_offset(beam: &Beam, i: usize) -> [f64; 2] {
    reference_at(beam, i as f64 * beam.element.length)
}

/// The current position (m) and slope `r_s` of arc length `s` at `q`,
/// through the element's cubic Hermite shape functions.
fn current_at(beam: &Beam, q: &[f64], s: f64) -> ([f64; 2], [f64; 2]) {
    let l = beam.element.length;
    let e = ((s / l).floor() as usize).min(beam.elements - 1);
    let xi = s / l - e as f64;
    let (n, dn) = (shape(xi), shape_d1(xi));
    let d = beam.node_dof(e);
    let hat = [1.0, l, 1.0, l];
    let (mut r, mut t) = ([0.0; 2], [0.0; 2]);
    for k in 0..4 {
        for c in 0..2 {
            let x = hat[k] * q[d + 2 * k + c];
            r[c] += n[k] * x;
            t[c] += dn[k] * x / l;
        }
    }
    (r, t)
}

/// The rotation that best fits the pairs `(w, X', x')` of reference and
/// current offsets from their anchors.
fn rotation(pairs: impl Iterator<Item = (f64, [f64; 2], [f64; 2])>) -> f64 {
    let (mut cross, mut dot) = (0.0, 0.0);
    for (w, r, x) in pairs {
        cross += w * (r[0] * x[1] - r[1] * x[0]);
        dot += w * (r[0] * x[0] + r[1] * x[1]);
    }
    cross.atan2(dot)
}

/// The weighted centroid of `(w, p)`.
fn centroid(points: &[(f64, [f64; 2])]) -> [f64; 2] {
    let total: f64 = points.iter().map(|p| p.0).sum();
    let sum = points
        .iter()
        .fold([0.0; 2], |a, (w, p)| [a[0] + w * p[0], a[1] + w * p[1]]);
    [sum[0] / total, sum[1] / total]
}

/// The rigid motion of `beam` at the absolute coordinates `q`, held as
/// `held` says (see the module documentation).
pub(super) fn best_fit(beam: &Beam, q: &[f64], held: &Held) -> RigidFit {
    // Reference and current positions of the fitted points, weighted.
    let nodes = || {
        (0..=beam.elements).map(|i| {
            let d = beam.node_dof(i);
            (
                weight(i, beam.elements),
                reference_offset(beam, i),
                [q[d], q[d + 1]],
            )
        })
    };
    let points: Vec<(f64, [f64; 2], [f64; 2])> = if held.points.len() >= 2 {
        let at = |&s: &f64| (1.0, reference_at(beam, s), current_at(beam, q, s).0);
        held.points.iter().map(at).collect()
    } else {
        nodes().collect()
    };
    // The anchors (reference, current) and the rotation.
    let (anchor, angle) = if let Some(&s) = held.slopes.first() {
        let (p, t) = current_at(beam, q, s);
        let u = beam.direction;
        let angle = (u[0] * t[1] - u[1] * t[0]).atan2(u[0] * t[0] + u[1] * t[1]);
        ((reference_at(beam, s), p), angle)
    } else {
        let anchor = match held.points.as_slice() {
            [s] => (reference_at(beam, *s), current_at(beam, q, *s).0),
            _ => {
                let reference: Vec<_> = points.iter().map(|p| (p.0, p.1)).collect();
                let current: Vec<_> = points.iter().map(|p| (p.0, p.2)).collect();
                (centroid(&reference), centroid(&current))
            }
        };
        let (r0, x0) = anchor;
        let offsets = points.iter().map(|&(w, r, x)| {
            (
                w,
                [r[0] - r0[0], r[1] - r0[1]],
                [x[0] - x0[0], x[1] - x0[1]],
            )
        });
        (anchor, rotation(offsets))
    };
    // X -> p + R (X - P) = (p - R (P - C)) + R (X - C), P - C = anchor.0.
    let (r0, x0) = anchor;
    let shift = rotate(angle, r0);
    RigidFit {
        centre: [x0[0] - shift[0], x0[1] - shift[1]],
        angle,
    }
}

/// `R(angle) v`.
fn rotate(angle: f64, v: [f64; 2]) -> [f64; 2] {
    let (s, c) = angle.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// Node `i`'s deformation from `fit` at `q`: `[d_x, d_y, d'_x, d'_y]`
/// (m, m, -, -).
pub(super) fn node_deformation(beam: &Beam, q: &[f64], fit: &RigidFit, i: usize) -> [f64; 4] {
    let d = beam.node_dof(i);
    let x = rotate(fit.angle, reference_offset(beam, i));
    let u = rotate(fit.angle, beam.direction);
    [
        q[d] - fit.centre[0] - x[0],
        q[d + 1] - fit.centre[1] - x[1],
        q[d + 2] - u[0],
        q[d + 3] - u[1],
    ]
}

/// Deformations below this share of the view are round-off: a rigidly
/// moving beam's nodes differ from their fitted rigid motion by about
/// 1e-16 of their coordinates, which the default would magnify by 1e14.
const ROUND_OFF: f64 = 1e-10;

/// The default magnification: the largest node deformation `d_max` (m)
/// drawn as [`super::DEFORMATION_SHARE`] of the view's size `view` (m),
/// rounded down to 1, 2 or 5 times a power of ten, and never below 1 (a
/// deformation that is visible as it is stays as it is; no beam or no
/// deformation: 1). A deformation below [`ROUND_OFF`] of the view is the
/// coordinates' round-off (a beam in rigid motion), not a shape: 1.
pub(super) fn default_magnification(d_max: f64, view: f64) -> f64 {
    let m = super::DEFORMATION_SHARE * view / d_max;
    if !(m.is_finite() && m > 1.0) || d_max < ROUND_OFF * view {
        return 1.0;
    }
    let decade = 10f64.powf(m.log10().floor());
    let step = [5.0, 2.0, 1.0]
        .into_iter()
        .find(|&k| k * decade <= m * (1.0 + 1e-12))
        .unwrap_or(1.0);
    (step * decade).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_off_is_not_magnified() {
        // A free beam in rigid translation: 2.2e-16 m of noise in a 1 m view.
        assert_eq!(default_magnification(2.2e-16, 1.0), 1.0);
        assert_eq!(default_magnification(0.0, 1.0), 1.0);
        // A real deformation just above the floor is drawn at 5 % of the view.
        assert_eq!(default_magnification(2e-10, 1.0), 2e8);
        assert_eq!(default_magnification(1e-3, 1.0), 50.0);
    }
    use crate::Model;

    /// The beam of the 4-element pendulum, and its reference coordinates.
    fn beam() -> (Beam, Vec<f64>) {
        let model = Model::from_scene(&crate::samples::pendulum(4)).unwrap();
        (model.beams[0].clone(), model.q0.clone())
    }

    /// The four ways a beam can be held: free, pinned at its first node,
    /// pinned at both ends, clamped at its first node (arc lengths, m).
    fn holds(b: &Beam) -> [Held; 4] {
        let l = b.length();
        let held = |points: &[f64], slopes: &[f64]| Held {
            points: points.to_vec(),
            slopes: slopes.to_vec(),
        };
        [
            held(&[], &[]),
            held(&[0.0], &[]),
            held(&[0.0, l], &[]),
            held(&[0.0], &[0.0]),
        ]
    }

    /// A deformed state of the beam: a bend, a stretch and a drift.
    fn deformed(b: &Beam, q0: &[f64]) -> Vec<f64> {
        let mut q = q0.to_vec();
        for i in 0..=b.elements {
            let d = b.node_dof(i);
            let t = i as f64;
            q[d] += 0.1 * (1.3 * t).sin() + 0.02 * t;
            q[d + 1] += 0.05 * t * t - 0.3 * t;
            q[d + 3] += 0.1 * t - 0.2;
        }
        q
    }

    #[test]
    fn a_rigid_motion_is_fitted_exactly_and_leaves_no_deformation() {
        let (b, q0) = beam();
        let (angle, shift) = (2.5, [0.3, -1.2]);
        let mut q = q0.clone();
        for i in 0..=b.elements {
            let d = b.node_dof(i);
            let p = rotate(angle, [q0[d], q0[d + 1]]);
            let u = rotate(angle, [q0[d + 2], q0[d + 3]]);
            q[d..d + 4].copy_from_slice(&[p[0] + shift[0], p[1] + shift[1], u[0], u[1]]);
        }
        for held in holds(&b) {
            let fit = best_fit(&b, &q, &held);
            assert!((fit.angle - angle).abs() < 1e-14, "{held:?}: {}", fit.angle);
            for i in 0..=b.elements {
                let d = node_deformation(&b, &q, &fit, i);
                assert!(
                    d.iter().all(|x| x.abs() < 1e-14),
                    "{held:?}, node {i}: {d:?}"
                );
            }
        }
    }

    #[test]
    fn each_fit_satisfies_its_conditions() {
        // The residuals of a least-squares fit have zero weighted sum
        // (d/dc = 0) and zero weighted moment about the anchor
        // (d/dtheta = 0); a held anchor has no deformation; a clamp's
        // slope none either.
        let (b, q0) = beam();
        let q = deformed(&b, &q0);
        let n = b.elements;
        let [free, pinned, pin_pin, clamped] = holds(&b);
        let moment = |fit: &RigidFit, about: usize, nodes: &[usize], w: &dyn Fn(usize) -> f64| {
            let a = rotate(fit.angle, reference_offset(&b, about));
            nodes.iter().fold(0.0, |m, &i| {
                let d = node_deformation(&b, &q, fit, i);
                let r = rotate(fit.angle, reference_offset(&b, i));
                let r = [r[0] - a[0], r[1] - a[1]];
                m + w(i) * (r[0] * d[1] - r[1] * d[0])
            })
        };
        let all: Vec<usize> = (0..=n).collect();
        let trapezoid = |i| weight(i, n);
        let fit = best_fit(&b, &q, &free);
        let sum = all.iter().fold([0.0; 2], |s, &i| {
            let d = node_deformation(&b, &q, &fit, i);
            [s[0] + weight(i, n) * d[0], s[1] + weight(i, n) * d[1]]
        });
        assert!(sum[0].abs() < 1e-14 && sum[1].abs() < 1e-14, "{sum:?}");
        assert!(moment(&fit, 0, &all, &trapezoid).abs() < 1e-14);

        let fit = best_fit(&b, &q, &pinned);
        let pin = node_deformation(&b, &q, &fit, 0);
        assert!(pin[0].abs() < 1e-15 && pin[1].abs() < 1e-15, "{pin:?}");
        assert!(moment(&fit, 0, &all, &trapezoid).abs() < 1e-14);

        let fit = best_fit(&b, &q, &pin_pin);
        let (d0, dn) = (
            node_deformation(&b, &q, &fit, 0),
            node_deformation(&b, &q, &fit, n),
        );
        assert!((d0[0] + dn[0]).abs() < 1e-15 && (d0[1] + dn[1]).abs() < 1e-15);
        assert!(moment(&fit, 0, &[0, n], &|_| 1.0).abs() < 1e-14);
        // The two pins move only along the chord (its stretch), not across.
        let chord = rotate(fit.angle, b.direction);
        assert!((d0[0] * chord[1] - d0[1] * chord[0]).abs() < 1e-15);

        // The clamp's node stays and its slope keeps its direction (only
        // its length, the stretch, differs from the frame's unit slope).
        let fit = best_fit(&b, &q, &clamped);
        let c = node_deformation(&b, &q, &fit, 0);
        let t = [q[b.node_dof(0) + 2], q[b.node_dof(0) + 3]];
        assert!(c[0].abs() < 1e-15 && c[1].abs() < 1e-15, "{c:?}");
        assert!((c[2] * t[1] - c[3] * t[0]).abs() < 1e-15, "{c:?}");
    }

    #[test]
    fn default_magnification_rounds_down_to_a_round_number() {
        // 5 % of a 1 m view over 2 mm: 25, drawn as 20.
        assert_eq!(default_magnification(2e-3, 1.0), 20.0);
        assert_eq!(default_magnification(1e-6, 0.65), 20000.0);
        assert_eq!(default_magnification(5e-4, 1.0), 100.0);
        // Visible as it is, or nothing to magnify: 1.
        assert_eq!(default_magnification(0.2, 1.0), 1.0);
        assert_eq!(default_magnification(0.0, 1.0), 1.0);
    }
}
