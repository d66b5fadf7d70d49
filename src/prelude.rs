//! What a mechanism needs, in one `use flexmb::prelude::*;`: the scene
//! builder with its bodies, handles and materials, the scene's
//! definition types (sections, joints, functions, sensors, solver
//! settings), the simulation's one-call forms and the error type.

pub use crate::builder::{
    ALUMINIUM, BarBuilder, BarHandle, BeamBuilder, BeamHandle, BodyBuilder, ForceHandle, Ground,
    JointHandle, MassHandle, Material, Motion, Point, PointMassBuilder, STEEL, SceneBuilder,
};
pub use crate::error::{Error, Result};
pub use crate::scene::{
    BeamDampingDef, BodyDef, Coordinate, DistributedLoadDef, DriverDef, EnergyKind, ForceDef,
    FormulationDef, FunctionDef, GeneralizedAlphaDef, HhtDef, JointDef, LoadDef, NewmarkDef,
    NodeRef, PointJoint, PointLoadDef, PrismaticJoint, Quantity, RotationalSpringDamperDef,
    ScalesDef, Scene, SectionDef, SensorDef, ShapeDef, SineDef, SmoothStepDef, SolverDef,
    SpringDamperDef, StepPolicy, TorqueDef,
};
pub use crate::simulation::{self, Equilibrium, Extensions, Run, Simulation};
