//! Value checks and the bodies' constants: every number a scene gives is
//! checked here (finite, positive, in range) with the field it came from.

use super::MAX_ELEMENTS;
use crate::error::{Error, Result};
pub(super) use crate::error::{finite, positive};
use crate::model::cable::CableElement;
use crate::model::shape;
use crate::model::{AncfElement, Beam, BeamDamping, Formulation};
use crate::scene::{BeamDampingDef, BodyDef, FormulationDef};

/// A finite value >= 0 (a stiffness or damping that may be absent).
pub(super) fn non_negative(location: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            location,
            format!("must be a finite number >= 0, got {value}"),
        ))
    }
}

pub(super) fn finite2(location: &str, v: [f64; 2]) -> Result<[f64; 2]> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(Error::invalid(
            location,
            format!("must be finite, got {v:?}"),
        ))
    }
}

pub(super) fn beam(name: &str, def: &BodyDef, offset: usize, strain_limit: f64) -> Result<Beam> {
    let BodyDef::AncfBeam {
        start,
        end,
        elements,
        density,
        youngs_modulus,
        section: sec,
        damping,
        formulation,
        reduced_integration,
        ..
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
    let (a, i) = sec.constants(&format!("{loc}.section"))?;
    let damping = match damping {
        Some(BeamDampingDef { axial, bending }) => Some(BeamDamping {
            axial: non_negative(&format!("{loc}.damping.axial"), *axial)?,
            bending: non_negative(&format!("{loc}.damping.bending"), *bending)?,
        }),
        None => None,
    }
    // No damping is no damper: no velocity pass, no damping matrix.
    .filter(|d| d.axial != 0.0 || d.bending != 0.0);
    let l = length / *elements as f64;
    let formulation = match (formulation, reduced_integration) {
        (FormulationDef::LinearStiffness, false) => Formulation::LinearStiffness,
        (FormulationDef::LinearStiffness, true) => {
            return Err(Error::invalid(
                format!("{loc}.reduced_integration"),
                "reduced integration is the nonlinear cable's: give \"formulation\": \"nonlinear\" with it",
            ));
        }
        (FormulationDef::Nonlinear, reduced) => {
            Formulation::Nonlinear(CableElement::new(l, e * a, e * i, *reduced))
        }
    };
    Ok(Beam {
        name: name.to_string(),
        offset,
        elements: *elements,
        element: AncfElement::new(l, rho * a, e * a, e * i),
        start,
        direction: [(end[0] - start[0]) / length, (end[1] - start[1]) / length],
        strain_limit,
        damping,
        formulation,
    })
}

/// A unit vector along `v`, or an error when it has no direction.
pub(super) fn unit(location: &str, v: [f64; 2]) -> Result<[f64; 2]> {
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

/// Mass (kg) and inertia (kg m^2) of a rigid body: given, or from its
/// shape and density.
pub(super) fn rigid_mass(loc: &str, def: &BodyDef) -> Result<(f64, f64)> {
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
