//! The model spec file format, as read from TOML (see `model-specs/README.md`).
//!
//! These types mirror the file one to one and keep byte spans, so the resolver
//! (`resolve.rs`) can report every error at its file, line and column. Nothing here interprets
//! the physics.

use indexmap::IndexMap;
use serde::Deserialize;
use toml::Spanned;

/// A whole spec file.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct SpecFile {
    pub model: ModelSection,
    #[serde(default)]
    pub parameters: IndexMap<String, Spanned<ParamSpec>>,
    #[serde(default)]
    pub coordinates: Option<CoordSection>,
    #[serde(default)]
    pub frames: IndexMap<String, Spanned<FrameSpec>>,
    #[serde(default)]
    pub bodies: IndexMap<String, Spanned<BodySpec>>,
    #[serde(default)]
    pub constraints: Vec<Spanned<ConstraintSpec>>,
    #[serde(default)]
    pub gravity: Option<GravitySpec>,
    #[serde(default)]
    pub inputs: IndexMap<String, Spanned<InputSpec>>,
    #[serde(default)]
    pub friction: Vec<Spanned<FrictionSpec>>,
    /// Variant edits applied on top of an extended spec.
    #[serde(default)]
    pub variant: Option<VariantSection>,
    /// The steady motion the linear models are taken about.
    #[serde(default)]
    pub operating_point: Option<Spanned<OperatingPointSpec>>,
    /// Linear models about the operating point, by name (`[linear.roll]`).
    #[serde(default)]
    pub linear: IndexMap<String, Spanned<LinearSpec>>,
    /// Steady-motion relations solved from one reduced equation (`[steady.turning_rate]`).
    #[serde(default)]
    pub steady: IndexMap<String, Spanned<SteadySpec>>,
    /// Closed-form relations solved from the equations of motion and the constraint forces
    /// (`[relation.slipping_torque]`).
    #[serde(default)]
    pub relation: IndexMap<String, Spanned<RelationSpec>>,
}

/// `[relation.NAME]`: an expression in the coordinates, rates, accelerations, inputs,
/// parameters and named constraint forces, set to zero and solved for `solve_for` (an input,
/// a parameter or an expression such as `sin(phi)`), with the accelerations taken from the
/// equations of motion.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct RelationSpec {
    #[serde(default)]
    pub source: String,
    #[serde(default)]
    pub description: String,
    pub expression: Expr,
    pub solve_for: Expr,
    #[serde(default)]
    pub zero: Vec<Spanned<String>>,
    #[serde(default = "first_order")]
    pub order: Spanned<u32>,
}

/// `[operating_point]`: coordinate values, steady rates and steady inputs. Anything not
/// listed is zero. Rates may name parameters (`gamma = "Omega0"`), which then stay symbolic in
/// the linear model.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct OperatingPointSpec {
    #[serde(default)]
    pub description: String,
    /// Coordinate values: `{ beta = "pi/2" }`.
    #[serde(default)]
    pub at: IndexMap<String, Expr>,
    /// Steady rates of independent coordinates: `{ gamma = "Omega0" }`.
    #[serde(default)]
    pub rates: IndexMap<String, Expr>,
    /// Steady inputs (trim): `{ u1 = "mu_g*Omega0" }`.
    #[serde(default)]
    pub inputs: IndexMap<String, Expr>,
    /// Equations (by coordinate) allowed to be out of balance at the point: a stated
    /// approximation, reported with its residual, never silent.
    #[serde(default)]
    pub unbalanced: Vec<Spanned<String>>,
    /// `"steady"`: the point is a steady motion solved when the spec is read (`rollgen
    /// steady`'s solver); `at`, `rates` and `inputs` hold the values fixed, `guess` starts the
    /// others.
    #[serde(default)]
    pub kind: Option<Spanned<String>>,
    /// With `kind = "steady"`: start values of the unknowns (coordinates, rates `NAMEd`,
    /// inputs, or parameters, which are then solved for).
    #[serde(default)]
    pub guess: IndexMap<String, Expr>,
}

/// `[linear.NAME]`: which deviations form the state, which inputs are kept, the outputs.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct LinearSpec {
    #[serde(default)]
    pub title: String,
    #[serde(default)]
    pub source: String,
    /// State deviations in order: coordinate names (positions) and rate names (`betad`).
    pub state: Spanned<Vec<Spanned<String>>>,
    /// Inputs kept (the others are held at their steady values).
    pub inputs: Spanned<Vec<Spanned<String>>>,
    /// Outputs: expressions in the coordinates and rates (`"alphad"`), linearised.
    #[serde(default)]
    pub outputs: Vec<Expr>,
    /// `"keep"` (default) or `"neglect"` the input-rate term E u̇ of kinematic inputs.
    #[serde(default)]
    pub input_rate: Option<Spanned<String>>,
}

/// `[steady.NAME]`: solve reduced equation `equation` for the rate `solve_for`, with every
/// acceleration zero, the names in `zero` zero, and terms above degree `order` in the unknown
/// dropped (the thesis's "low yaw rate", eq. 2.10).
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct SteadySpec {
    #[serde(default)]
    pub source: String,
    pub equation: Spanned<String>,
    pub solve_for: Spanned<String>,
    #[serde(default)]
    pub zero: Vec<Spanned<String>>,
    #[serde(default = "first_order")]
    pub order: Spanned<u32>,
}

fn first_order() -> Spanned<u32> {
    Spanned::new(0..0, 1)
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct ModelSection {
    pub name: Spanned<String>,
    #[serde(default)]
    pub title: String,
    #[serde(default)]
    pub source: String,
    /// Path (relative to this file) of a spec this one extends.
    #[serde(default)]
    pub extends: Option<Spanned<String>>,
    /// `"canonical"` or `"dag"` (default: canonical while it stays small, see `form`).
    #[serde(default)]
    pub form: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct ParamSpec {
    pub value: f64,
    #[serde(default)]
    pub unit: String,
    #[serde(default)]
    pub description: String,
    /// LaTeX for the symbol when its name does not say it (`gamma_ad` → `\dot{\gamma}_a`).
    #[serde(default)]
    pub latex: Option<String>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct CoordSection {
    /// Every generalized coordinate, in order.
    pub all: Spanned<Vec<Spanned<String>>>,
    /// The independent coordinates q₂ after elimination of the constrained velocities.
    pub independent: Spanned<Vec<Spanned<String>>>,
    /// Coordinates spinning at a constant prescribed rate (the flywheel, `gamma_a`): the
    /// velocity symbol (`gamma_ad`) stays in the equations as a parameter with this default
    /// value, the acceleration is zero, and the coordinate's own equation is dropped.
    #[serde(default)]
    pub prescribed: IndexMap<String, Spanned<ParamSpec>>,
    /// Coordinates whose rate is an input (kinematic inputs): `beta_a = "u_beta_a"`.
    #[serde(default)]
    pub kinematic_inputs: IndexMap<String, Spanned<String>>,
    /// Expressions assumed positive, used to take square roots (`sin(beta)`).
    #[serde(default)]
    pub assume_positive: Vec<Spanned<String>>,
}

/// An expression written in the spec: a string, or a plain number.
#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum Scalar {
    Text(String),
    Int(i64),
    Float(f64),
}

impl Scalar {
    /// The expression source, and whether it came from a TOML string (whose span starts at
    /// the opening quote).
    pub fn source(&self) -> (String, bool) {
        match self {
            Scalar::Text(s) => (s.clone(), true),
            Scalar::Int(i) => (i.to_string(), false),
            Scalar::Float(f) => (format!("{f:?}"), false),
        }
    }
}

pub type Expr = Spanned<Scalar>;

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    /// The parent frame; `O` is the inertial frame.
    pub parent: Spanned<String>,
    /// Elementary rotations applied in order: `[{ z = "alpha" }, { y = "beta" }]` is
    /// R = R_Z(α) R_Y(β), the child's axes expressed in the parent.
    #[serde(default)]
    pub rotation: Vec<Spanned<IndexMap<String, Expr>>>,
    /// Position of the child's origin in parent coordinates.
    #[serde(default)]
    pub origin: Option<Spanned<Vec<Expr>>>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    pub frame: Spanned<String>,
    pub mass: Expr,
    /// Principal moments `[Ixx, Iyy, Izz]` or a full 3×3 tensor, in the body frame about the
    /// mass centre.
    #[serde(default)]
    pub inertia: Option<Spanned<InertiaSpec>>,
    /// Mass-centre position in the body frame (default: the frame origin).
    #[serde(default)]
    pub center: Option<Spanned<Vec<Expr>>>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(untagged)]
pub enum InertiaSpec {
    // Untagged enums cannot carry spans inside: an error in an entry is reported at the
    // whole tensor.
    Full(Vec<Vec<Scalar>>),
    Diagonal(Vec<Scalar>),
}

/// A constraint. (A flat struct rather than an enum tagged by `kind`: serde's tagged enums
/// buffer their content and would lose the spans.)
///
/// - `kind = "rolling_disk"`: a thin disk or wheel of `body` rolls without slipping on the
///   plane z = 0 of `O`; `axle_frame`'s z axis is the axle, the contact point is the lowest
///   point of the rim, `radius` the rim radius.
/// - `kind = "rolling_sphere"`: a sphere of `body`, centred at its frame origin, of `radius`.
/// - `kind = "velocity"`: `equations`, each `expr = 0` and linear in the velocities.
/// - `kind = "holonomic"`: `equations` `f(q) = 0`; their time derivatives are used.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    pub kind: Spanned<String>,
    #[serde(default)]
    pub body: Option<Spanned<String>>,
    #[serde(default)]
    pub radius: Option<Expr>,
    #[serde(default)]
    pub axle_frame: Option<Spanned<String>>,
    #[serde(default)]
    pub equations: Vec<Expr>,
    /// Names for the constraint forces (Lagrange multipliers), one per equation, or per
    /// contact velocity component x, y, z of a rolling contact.
    #[serde(default)]
    pub forces: Vec<Spanned<String>>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct GravitySpec {
    /// Gravitational acceleration as a vector in `O` (`["0", "-g*sin(phi)", "-g*cos(phi)"]`
    /// on an incline whose plane is z = 0).
    pub vector: Spanned<Vec<Expr>>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    /// Generalized force per coordinate per unit input: `{ gamma = "1", theta = "-1" }`.
    pub generalized: IndexMap<String, Expr>,
    #[serde(default)]
    pub unit: String,
    #[serde(default)]
    pub description: String,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    pub coordinate: Spanned<String>,
    /// Viscous: force −c q̇. Coulomb: force −c sign(q̇).
    #[serde(default = "viscous")]
    pub law: Spanned<String>,
    pub coefficient: Expr,
}

fn viscous() -> Spanned<String> {
    Spanned::new(0..0, "viscous".to_string())
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct VariantSection {
    /// Coordinates frozen at a value (`theta = "0"`): removed with their rates.
    #[serde(default)]
    pub fix: IndexMap<String, Expr>,
    /// Parameters replaced by an expression or number (`l1 = 0`).
    #[serde(default)]
    pub set: IndexMap<String, Expr>,
    /// Bodies removed from the parent spec.
    #[serde(default)]
    pub remove_bodies: Vec<Spanned<String>>,
    /// Inputs removed from the parent spec.
    #[serde(default)]
    pub remove_inputs: Vec<Spanned<String>>,
    /// Linear models of the parent spec that do not apply here (`[linear.NAME]` names).
    #[serde(default)]
    pub remove_linear: Vec<Spanned<String>>,
}
