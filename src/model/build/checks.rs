//! Checks of the lowered joints at the initial state: their points close
//! enough to be projected (an assembly tolerance, not a typo), and
//! `Phi_q` of full row rank (no redundant joint).

use super::PROJECTION_LIMIT;
use super::joints::over;
use crate::error::{Error, Result};
use crate::model::{ConstraintRow, Nonlinear, RowKind, joint, rank};
use crate::scene::{JointDef, PointJoint, Scene};

/// Rejects joints whose points are far apart at the initial state (a typo,
/// not an assembly tolerance): violations up to [`PROJECTION_LIMIT`] of the
/// largest body's size (its longest beam or rigid radius of gyration) are
/// projected away before a run, with a warning. The message suggests
/// `"solver": {"assemble": true}`, which moves rough placements onto the
/// joints before this check (see [`super::assemble`]).
pub(super) fn check_assembly(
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
                    "the joint is violated by {violation:.3e}{unit} at the initial state (limit {limit:.3e}{unit}, {PROJECTION_LIMIT} of the largest body's size {scale} m for positions): {fix}, or set \"solver\": {{\"assemble\": true}} to move the bodies onto the joints"
                ),
            ));
        }
    }
    Ok(())
}

/// Rejects redundant or conflicting joints: `Phi_q(q0)` must have full row
/// rank. Angle columns are scaled by the largest body's size so that every entry
/// is a length ratio.
pub(super) fn check_rank(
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
