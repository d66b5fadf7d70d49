//! The crate's one error type.
//!
//! Every variant says *what* went wrong, *where* (scene path, or simulation
//! time, step and body/element) and, through [`Error::hint`], what to try.

use std::fmt;

/// Where a failure happened: a step of a run, or statics.
#[derive(Debug, Clone, PartialEq)]
pub struct At {
    /// Physical time of the step being solved (s); 0 in statics.
    pub time: f64,
    /// Index of the step being solved (1 = first step; 0 = initial state).
    pub step: usize,
    /// In statics (and the modal analysis' equilibrium), which have no
    /// time or step.
    pub statics: bool,
}

impl At {
    /// Statics.
    pub const STATICS: At = At {
        time: 0.0,
        step: 0,
        statics: true,
    };

    /// Step `step` of a run, at physical time `time` (s).
    pub fn step(time: f64, step: usize) -> Self {
        Self {
            time,
            step,
            statics: false,
        }
    }
}

impl fmt::Display for At {
    /// `at t = ... s (step k)`, or `in statics`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.statics {
            write!(f, "in statics")
        } else {
            write!(f, "at t = {:.6e} s (step {})", self.time, self.step)
        }
    }
}

/// What the analysis of an iteration matrix found after a failure (see
/// [`crate::linalg::null_space`]): it words the message and chooses the
/// hint.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Cause {
    /// Not analysed: a DAE without a model's layout, or a matrix beyond
    /// [`crate::linalg::null_space::DENSE_LIMIT`] unknowns with no empty
    /// column.
    Unknown,
    /// The matrix has a null space: per free motion or repeated condition,
    /// what moves or repeats, in words (e.g. "body 'mass' can rotate
    /// freely: no joint or force holds its angle").
    NullSpace(Vec<String>),
    /// No null space: the smallest relative singular value `s_min / s_max`
    /// of the equilibrated matrix (dimensionless; the condition number is
    /// about its inverse). Below [`ILL_CONDITIONED`] the matrix is
    /// ill-conditioned.
    Conditioning {
        /// `s_min / s_max`.
        smallest: f64,
    },
    /// An entry of the matrix is not finite.
    NonFinite {
        /// The unknown of its column, e.g. `body 'beam' node 3 y`.
        unknown: String,
    },
}

/// The smallest relative singular value below which a matrix without a
/// null space is ill-conditioned: 1e-8, a condition number of 1e8 at
/// which a solve's relative error reaches `1e8 eps = 2e-8`, above
/// Newton's default tolerance (1e-10) of the increments.
pub const ILL_CONDITIONED: f64 = 1e-8;

impl Cause {
    /// True when the matrix is ill-conditioned without a null space.
    fn ill_conditioned(&self) -> bool {
        matches!(self, Cause::Conditioning { smallest } if *smallest < ILL_CONDITIONED)
    }
}

impl fmt::Display for Cause {
    /// The finding, after "singular iteration matrix in statics: ".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cause::Unknown => write!(f, "not analysed"),
            Cause::NullSpace(what) => write!(f, "{}", what.join("; ")),
            Cause::Conditioning { smallest } => {
                let kind = if self.ill_conditioned() {
                    "ill-conditioned"
                } else {
                    "well-conditioned"
                };
                write!(
                    f,
                    "no null space, {kind}: smallest relative singular value {smallest:.1e} \
                     (condition number ~{:.1e})",
                    1.0 / smallest
                )
            }
            Cause::NonFinite { unknown } => {
                write!(f, "a non-finite entry in the column of {unknown}")
            }
        }
    }
}

/// The hint of a matrix found ill-conditioned in a run.
const CONDITIONING_HINT: &str = "the matrix is ill-conditioned, not singular: use the \
     non-dimensional scaling (solver \"scales\": \"paper\"), a smaller step, a tighter \
     solver.tolerance, or a stiffer model";

/// The hint of a matrix found ill-conditioned in statics, which has no step.
const STATIC_CONDITIONING_HINT: &str = "the matrix is ill-conditioned, not singular: use the \
     non-dimensional scaling (solver \"scales\": \"paper\"), a tighter solver.tolerance, \
     fewer elements, or a stiffer model";

/// All failures of flexmb: invalid input and failed or unphysical solutions.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Error {
    /// The scene text is not valid JSON or does not match the scene format.
    SceneParse {
        /// serde_json's message, with line and column.
        message: String,
    },
    /// The scene parsed but a value is invalid.
    InvalidScene {
        /// Path of the offending field, e.g. `bodies.beam.elements`.
        location: String,
        /// What is wrong with it.
        message: String,
    },
    /// A joint constrains what another joint already fixes.
    OverConstrained {
        /// Path of the redundant joint, e.g. `joints[1]`.
        location: String,
        /// What is constrained twice.
        message: String,
    },
    /// Newton's iteration did not converge within its iteration budget
    /// (full Newton's run: modified Newton falls back to it, and only its
    /// own iterations are counted here).
    NewtonFailed {
        /// Where.
        at: At,
        /// Iterations done.
        iterations: usize,
        /// First weighted increment norm of that run (dimensionless,
        /// relative to the model's size): with `increment` it tells a
        /// diverging iteration from a stalling one.
        first_increment: f64,
        /// Last weighted increment norm (dimensionless, relative to the model's size).
        increment: f64,
        /// The tolerance it was to fall below.
        tolerance: f64,
    },
    /// The iteration matrix could not be factorised.
    Singular {
        /// Where.
        at: At,
        /// What that usually means for this kind of run, the message when
        /// `cause` is [`Cause::Unknown`]; otherwise empty, or a remark
        /// appended to the cause's words (starting with its separator).
        reason: String,
        /// What the matrix's analysis found.
        cause: Cause,
    },
    /// The initial state could not be projected onto the constraints.
    Inconsistent {
        /// Largest constraint residual left (in the solver's units).
        violation: f64,
        /// Projection iterations done.
        iterations: usize,
    },
    /// Statics found no equilibrium, even with load stepping.
    NoEquilibrium {
        /// Largest load factor (0..1) at which equilibrium was found.
        load_factor: f64,
        /// The failure at the next load level.
        reason: String,
        /// What the analysis of the tangent at the last equilibrium found
        /// ([`Cause::Unknown`] when not analysed).
        cause: Cause,
    },
    /// A coordinate or multiplier became NaN or infinite.
    NonFinite {
        /// Where.
        at: At,
        /// Which quantity.
        what: String,
    },
    /// An element's strain went beyond `solver.strain_limit` (the linear
    /// stiffness model's validity range).
    StrainLimit {
        /// Where.
        at: At,
        /// Body name.
        body: String,
        /// Element index within the body (0-based).
        element: usize,
        /// The element's strain (chord strain, or the cable's largest |eps|).
        strain: f64,
        /// The admissible bound on |strain|.
        limit: f64,
    },
    /// An element reached a state where it is undefined (a spring-damper
    /// at zero length).
    Unphysical {
        /// Where.
        at: At,
        /// The element, as the scene names it (e.g. `forces[0] (spring_damper)`).
        element: String,
        /// What happened to it.
        reason: String,
    },
    /// A part of flexmb this build was compiled without.
    Unavailable {
        /// What was asked for.
        what: String,
        /// The cargo feature that provides it.
        feature: &'static str,
    },
    /// Reading or writing a file failed.
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidScene`].
    pub(crate) fn invalid(location: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidScene {
            location: location.into(),
            message: message.into(),
        }
    }

    /// A suggestion of what to try, for the user.
    pub fn hint(&self) -> &'static str {
        match self {
            Error::SceneParse { .. } => {
                "check the scene against the format in docs/scene.md (every key, unit and default)"
            }
            Error::InvalidScene { .. } => "fix the value named above",
            Error::OverConstrained { .. } => "remove the redundant joint",
            Error::NewtonFailed { .. } => {
                "reduce the step or add numerical damping (gamma > 1/2); if the increments fell \
                 steadily but slowly on a finely meshed beam, the linear solves' round-off sets \
                 the pace (relative error per iteration ~ elements^4 step^2 EI / (rho A L^4): \
                 2e-3 for the paper's steel cantilever at 10 000 elements and 1e-3 s, 0.25 at \
                 30 000, failing near 100 000), so also take fewer elements or a looser \
                 solver.tolerance"
            }
            Error::Singular {
                at,
                cause: Cause::NullSpace(_),
                ..
            } if at.statics => {
                "hold each free motion named above by a joint, a spring or a stiffness, or \
                 remove the repeated joint; a mechanism whose loads have no restoring moment where \
                 it starts (a pendulum held horizontal) has no equilibrium nearby for statics to \
                 find: start it near one (a pendulum hanging), or run it dynamically with damping"
            }
            Error::Singular {
                cause: Cause::NullSpace(_),
                ..
            } => "give each coordinate named above mass, or remove the repeated joint",
            Error::Singular { at, cause, .. } if cause.ill_conditioned() => {
                if at.statics {
                    STATIC_CONDITIONING_HINT
                } else {
                    CONDITIONING_HINT
                }
            }
            Error::Singular {
                cause: Cause::NonFinite { .. },
                ..
            } => "check the parameters for extreme values and any force law written in Rust",
            Error::Singular { .. } => {
                "check that no joint repeats another and that every coordinate has mass or \
                 stiffness; if so, the matrix is ill-conditioned: try the non-dimensional \
                 scaling (solver \"scales\": \"paper\")"
            }
            Error::Inconsistent { .. } => {
                "check the joints' points and the drivers' initial values: the scene's initial \
                 state is too far from any state its joints allow"
            }
            Error::NoEquilibrium {
                cause: Cause::NullSpace(_),
                ..
            } => {
                "check that every body is held by a joint: a mechanism started far from its \
                 equilibrium (a pendulum held horizontal) gives statics a tangent without \
                 restoring stiffness; start it near the equilibrium (a pendulum hanging), or run \
                 it dynamically with damping"
            }
            Error::NoEquilibrium { cause, .. } if cause.ill_conditioned() => {
                STATIC_CONDITIONING_HINT
            }
            Error::NoEquilibrium { .. } => {
                "the structure may not carry the full load (buckling, a snap-through) or its \
                 equilibrium lies far from the initial state: check the loads and the stiffness, \
                 or run it dynamically with damping to see where it settles"
            }
            Error::NonFinite { .. } => {
                "reduce the step, check the parameters for extreme values, and check any \
                 force or time law written in Rust for a NaN or an infinity"
            }
            Error::StrainLimit { .. } => {
                "refine the mesh (more elements), reduce the step, or stiffen the beam: \
                 the linear stiffness model is valid for small strain only (the nonlinear \
                 cable for any, but a beam stretched by more than solver.strain_limit is \
                 rarely what was meant)"
            }
            Error::Unphysical { .. } => {
                "check the element's attachment points and initial state; if its length passes \
                 through zero, give it a rest length or points that stay apart, or reduce the step"
            }
            Error::Unavailable { .. } => "rebuild with the cargo feature named above",
            Error::Io { .. } => "check the path and its permissions",
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::SceneParse { message } => write!(f, "invalid scene file: {message}"),
            Error::InvalidScene { location, message } => write!(f, "{location}: {message}"),
            Error::OverConstrained { location, message } => {
                write!(f, "{location}: over-constrained: {message}")
            }
            Error::NewtonFailed {
                at,
                iterations,
                first_increment,
                increment,
                tolerance,
            } => write!(
                f,
                "Newton did not converge {at}: in {iterations} iterations full Newton's \
                 relative increment went from {first_increment:.3e} to {increment:.3e}, still \
                 above the tolerance {tolerance:.1e}"
            ),
            Error::Singular { at, reason, cause } => match cause {
                Cause::Unknown => write!(f, "singular iteration matrix {at}: {reason}"),
                cause => write!(f, "singular iteration matrix {at}: {cause}{reason}"),
            },
            Error::Inconsistent {
                violation,
                iterations,
            } => write!(
                f,
                "the initial state could not be projected onto the constraints: residual {violation:.3e} left after {iterations} iterations"
            ),
            Error::NoEquilibrium {
                load_factor,
                reason,
                cause,
            } => {
                write!(
                    f,
                    "no static equilibrium found beyond load factor {load_factor} of 1: {reason}"
                )?;
                match cause {
                    Cause::Unknown => Ok(()),
                    Cause::NullSpace(_) => write!(
                        f,
                        "; the tangent at load factor {load_factor} is singular: {cause}"
                    ),
                    cause => write!(f, "; the tangent at load factor {load_factor}: {cause}"),
                }
            }
            Error::NonFinite { at, what } => write!(f, "non-finite {what} {at}"),
            Error::StrainLimit {
                at,
                body,
                element,
                strain,
                limit,
            } => write!(
                f,
                "unphysical solution {at}: body '{body}' element {element} has \
                 strain {strain:.4} (the linear model's chord strain, the cable's largest \
                 |eps|) beyond the bound |strain| <= {limit} (solver.strain_limit)"
            ),
            Error::Unphysical {
                at,
                element,
                reason,
            } => write!(f, "unphysical solution {at}: {element}: {reason}"),
            Error::Unavailable { what, feature } => {
                write!(
                    f,
                    "{what} needs the cargo feature \"{feature}\", which this build lacks"
                )
            }
            Error::Io { path, message } => write!(f, "{path}: {message}"),
        }
    }
}

impl std::error::Error for Error {}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

/// `value` when it is finite, else the input error at `location` (a
/// scene field's path).
pub(crate) fn finite(location: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::invalid(
            location,
            format!("must be finite, got {value}"),
        ))
    }
}

/// `value` when it is a finite number > 0, else the input error at
/// `location` (a scene field's path).
pub(crate) fn positive(location: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(
            location,
            format!("must be a finite number > 0, got {value}"),
        ))
    }
}

/// A state that is not physical, found by a system; the integrator adds
/// where (time, step) and turns it into an [`Error`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Violation {
    /// An element's chord strain beyond the model's bound.
    Strain {
        /// Body name.
        body: String,
        /// Element index within the body.
        element: usize,
        /// The strain.
        strain: f64,
        /// The bound.
        limit: f64,
    },
    /// A non-finite value.
    NonFinite {
        /// Which quantity.
        what: String,
    },
    /// An element in a state where it is undefined.
    Unphysical {
        /// The element, as the scene names it.
        element: String,
        /// What happened to it.
        reason: String,
    },
}

impl Violation {
    /// The error this violation is at `at`.
    pub fn at(self, at: At) -> Error {
        match self {
            Violation::Strain {
                body,
                element,
                strain,
                limit,
            } => Error::StrainLimit {
                at,
                body,
                element,
                strain,
                limit,
            },
            Violation::NonFinite { what } => Error::NonFinite { at, what },
            Violation::Unphysical { element, reason } => Error::Unphysical {
                at,
                element,
                reason,
            },
        }
    }
}
