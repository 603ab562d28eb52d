//! The resolved model: every name bound, every expression parsed into one [`Pool`].
//!
//! A `System` is what the spec *means*; it is built by `resolve.rs` and read by every stage of
//! the derivation. Frames store only their relation to their parent; everything else is derived
//! along the tree by `kinematics.rs`.

use crate::diag::{FileId, Sources};
use expr::{ExprId, Matrix, Pool, SymId};
use std::ops::Range;

/// Where an item was written: file and byte span.
pub type Loc = (FileId, Range<usize>);

macro_rules! typed_id {
    ($name:ident) => {
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(pub u32);
        impl $name {
            pub fn index(self) -> usize {
                self.0 as usize
            }
        }
    };
}
typed_id!(FrameId);
typed_id!(BodyId);
typed_id!(CoordId);

/// A parameter: a constant symbol with its default value.
#[derive(Clone, Debug)]
pub struct Param {
    pub name: String,
    pub sym: SymId,
    pub value: f64,
    pub unit: String,
    pub description: String,
    pub latex: Option<String>,
    /// Where it was declared (for unit errors).
    pub at: Option<Loc>,
}

/// What a coordinate becomes after elimination.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Role {
    /// In q₂: its acceleration is a state of the reduced equations.
    Independent,
    /// Its velocity is solved from the constraints.
    Dependent,
    /// Its rate is the given constant expression (the flywheel spin γ̇_a); its equation is
    /// dropped (a motor holds the rate).
    Prescribed(ExprId),
    /// Its rate is an input symbol (the decoupled tilt β̇_a = u_βa); its equation is dropped.
    KinematicInput(ExprId),
}

#[derive(Clone, Debug)]
pub struct Coord {
    pub name: String,
    pub q: ExprId,
    pub qd: ExprId,
    pub qdd: ExprId,
    pub role: Role,
    pub at: Loc,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    X,
    Y,
    Z,
}

#[derive(Clone, Debug)]
pub struct Frame {
    pub name: String,
    /// `None` only for the inertial frame `O`.
    pub parent: Option<FrameId>,
    /// Elementary rotations, applied left to right: R = R₁(a₁) R₂(a₂) …
    pub rotation: Vec<(Axis, ExprId)>,
    /// Origin in parent coordinates.
    pub origin: [ExprId; 3],
    pub at: Option<Loc>,
}

#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    pub frame: FrameId,
    pub mass: ExprId,
    /// Inertia about the mass centre, in body-frame coordinates.
    pub inertia: Matrix,
    /// Mass centre in body-frame coordinates.
    pub center: [ExprId; 3],
    pub at: Loc,
}

#[derive(Clone, Debug)]
pub enum Constraint {
    RollingDisk {
        body: BodyId,
        radius: ExprId,
        axle: FrameId,
        at: Loc,
    },
    RollingSphere {
        body: BodyId,
        radius: ExprId,
        at: Loc,
    },
    Velocity {
        equations: Vec<ExprId>,
        at: Loc,
    },
    Holonomic {
        equations: Vec<ExprId>,
        at: Loc,
    },
}

#[derive(Clone, Debug)]
pub struct Input {
    pub name: String,
    pub sym: SymId,
    /// Generalized force per unit input on each coordinate.
    pub generalized: Vec<(CoordId, ExprId)>,
    pub unit: String,
    pub description: String,
    /// Where it was declared (for unit errors).
    pub at: Option<Loc>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrictionLaw {
    Viscous,
    Coulomb,
}

#[derive(Clone, Debug)]
pub struct Friction {
    pub coord: CoordId,
    pub law: FrictionLaw,
    pub coefficient: ExprId,
}

/// The steady motion linear models are taken about (`[operating_point]`); every coordinate,
/// independent rate and input not listed is zero there.
#[derive(Clone, Debug)]
pub struct OperatingPoint {
    pub description: String,
    pub values: Vec<(CoordId, ExprId)>,
    pub rates: Vec<(CoordId, ExprId)>,
    /// (input symbol, steady value).
    pub inputs: Vec<(ExprId, ExprId)>,
    /// Equations whose residual at the point is accepted (a stated approximation).
    pub unbalanced: Vec<CoordId>,
    pub at: Loc,
    /// `kind = "steady"`: the values held and the guesses, by name; the point's values are
    /// replaced by the solved steady motion when the spec is analysed.
    pub steady: Option<SteadyPoint>,
    /// The values are numbers from a solve: an equation balances to rounding (1e-9), not
    /// exactly.
    pub solved: bool,
}

/// The held values and guesses of a steady operating point.
#[derive(Clone, Debug)]
pub struct SteadyPoint {
    pub fixed: Vec<(String, ExprId)>,
    pub guess: Vec<(String, ExprId)>,
}

/// A component of a linear model's state: the deviation of a coordinate or of a rate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateVar {
    Position(CoordId),
    Rate(CoordId),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputRate {
    /// E u̇ kept: the state-space realisation uses x − E u as its state.
    Keep,
    /// E u̇ dropped (as the thesis does), stated in the spec.
    Neglect,
}

/// A `[linear.NAME]` request, resolved.
#[derive(Clone, Debug)]
pub struct LinearRequest {
    pub name: String,
    pub title: String,
    pub source: String,
    pub state: Vec<(StateVar, Loc)>,
    /// (name, input symbol).
    pub inputs: Vec<(String, ExprId)>,
    /// (source text, expression).
    pub outputs: Vec<(String, ExprId, Loc)>,
    pub input_rate: InputRate,
    pub at: Loc,
}

/// A `[steady.NAME]` request, resolved.
#[derive(Clone, Debug)]
pub struct SteadyRequest {
    pub name: String,
    pub source: String,
    pub equation: CoordId,
    pub unknown: ExprId,
    pub zero: Vec<ExprId>,
    pub order: u32,
    pub at: Loc,
}

/// A named constraint force: the multiplier of one constraint row (`forces = [..]`).
#[derive(Clone, Debug)]
pub struct ForceName {
    pub name: String,
    /// The symbol relations use for it.
    pub sym: ExprId,
    /// Index into `System::constraints`, and the equation (or contact component) within it.
    pub constraint: usize,
    pub component: usize,
    pub at: Loc,
}

/// `[relation.NAME]`, resolved.
#[derive(Clone, Debug)]
pub struct RelationRequest {
    pub name: String,
    pub source: String,
    pub description: String,
    pub expression: ExprId,
    pub unknown: ExprId,
    pub zero: Vec<ExprId>,
    pub order: u32,
    pub at: Loc,
}

/// A resolved model.
#[derive(Clone, Debug)]
pub struct System {
    pub name: String,
    pub title: String,
    pub source: String,
    pub sources: Sources,
    pub pool: Pool,
    pub params: Vec<Param>,
    pub coords: Vec<Coord>,
    pub frames: Vec<Frame>,
    pub bodies: Vec<Body>,
    pub constraints: Vec<Constraint>,
    /// Gravitational acceleration in `O`.
    pub gravity: [ExprId; 3],
    /// Where the gravity vector was written.
    pub gravity_at: Option<Loc>,
    pub inputs: Vec<Input>,
    pub friction: Vec<Friction>,
    /// Expressions known to be positive (for square roots).
    pub assume_positive: Vec<ExprId>,
    /// Where `coordinates.independent` was written (for elimination errors).
    pub independent_at: Option<Loc>,
    pub operating_point: Option<OperatingPoint>,
    pub linear: Vec<LinearRequest>,
    pub steady: Vec<SteadyRequest>,
    pub forces: Vec<ForceName>,
    pub relations: Vec<RelationRequest>,
    /// Every expression as written in the spec, with where it was written and the size of its
    /// expanded form: what a budget error blames (see [`System::largest_written`]).
    pub written: Vec<Written>,
    /// The form the derivation keeps its expressions in ([`crate::form`]).
    pub form: crate::form::Form,
    /// The identity test's probe points (DAG form).
    pub probes: crate::form::Probes,
}

/// An expression as written in a spec.
#[derive(Clone, Debug)]
pub struct Written {
    pub at: Loc,
    pub expr: ExprId,
    pub src: String,
    /// Used as a rotation angle (its sine and cosine are expanded too).
    pub angle: bool,
    /// Terms of its trig normal form (of its sine and cosine, for an angle).
    pub size: usize,
}

impl System {
    pub fn coord(&self, c: CoordId) -> &Coord {
        &self.coords[c.index()]
    }
    pub fn coord_ids(&self) -> impl Iterator<Item = CoordId> + '_ {
        (0..self.coords.len() as u32).map(CoordId)
    }
    pub fn with_role(&self, pred: impl Fn(&Role) -> bool) -> Vec<CoordId> {
        self.coord_ids().filter(|c| pred(&self.coord(*c).role)).collect()
    }
    pub fn independent(&self) -> Vec<CoordId> {
        self.with_role(|r| *r == Role::Independent)
    }
    pub fn dependent(&self) -> Vec<CoordId> {
        self.with_role(|r| *r == Role::Dependent)
    }
    /// The written expression with the largest expanded form, if it is large enough to be
    /// a suspect when a derivation exceeds its budget.
    pub fn largest_written(&self) -> Option<&Written> {
        self.written
            .iter()
            .filter(|w| w.size >= 20)
            .max_by_key(|w| (w.size, std::cmp::Reverse(w.at.1.start)))
    }
    pub fn param(&self, name: &str) -> Option<&Param> {
        self.params.iter().find(|p| p.name == name)
    }
    pub fn frame_by_name(&self, name: &str) -> Option<FrameId> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .map(|i| FrameId(i as u32))
    }
    pub fn sym_of(&self, e: ExprId) -> SymId {
        self.pool.as_sym(e).expect("coordinate expressions are symbols")
    }
}
