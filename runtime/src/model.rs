//! The trait every generated model implements.
//!
//! The state of a model is `x = [q, ν]`: every coordinate of the spec (the path X, Y and
//! prescribed angles included), then the rates ν = q̇₂ of the independent coordinates. Inputs
//! `u` are the generalized inputs followed by the kinematic inputs, and `u̇` their rates (only
//! kinematic inputs have an effect through u̇). The first-order system is
//!
//! ```text
//!   q̇ = C(q) ν + d(q, u),      M̄(q) ν̇ = B̄(q, ν) u + R(q, ν, u, u̇) − N̄(q, ν)
//! ```
//!
//! Slices are checked against the model's sizes: a wrong length is an error, never a panic.

use crate::linalg::SolveError;

/// Why an evaluation failed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModelError {
    /// A slice had the wrong length.
    Length {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// M̄ is singular (or not positive definite) at this state.
    Singular { pivot: usize, value: f64 },
    /// A NaN or infinity appeared.
    NonFinite,
}

impl From<SolveError> for ModelError {
    fn from(e: SolveError) -> Self {
        match e {
            SolveError::Singular { pivot, value } => ModelError::Singular { pivot, value },
            SolveError::NonFinite => ModelError::NonFinite,
        }
    }
}

impl core::fmt::Display for ModelError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ModelError::Length { what, expected, got } => {
                write!(f, "{what} has length {got}, the model needs {expected}")
            }
            ModelError::Singular { pivot, value } => {
                write!(
                    f,
                    "the mass matrix is singular at this state (pivot {pivot}: {value:e})"
                )
            }
            ModelError::NonFinite => write!(f, "a NaN or infinity in the state, inputs or parameters"),
        }
    }
}

/// Check a slice length.
pub fn check_len(what: &'static str, s: &[f64], expected: usize) -> Result<(), ModelError> {
    if s.len() == expected {
        Ok(())
    } else {
        Err(ModelError::Length {
            what,
            expected,
            got: s.len(),
        })
    }
}

/// A slice as a fixed-size array (a length error otherwise).
pub fn to_array<const K: usize>(what: &'static str, s: &[f64]) -> Result<[f64; K], ModelError> {
    check_len(what, s, K)?;
    let mut a = [0.0; K];
    a.copy_from_slice(s);
    Ok(a)
}

/// A slice as a reference to a fixed-size array, without copying (a length error otherwise).
pub fn as_array<'a, const K: usize>(what: &'static str, s: &'a [f64]) -> Result<&'a [f64; K], ModelError> {
    s.try_into().map_err(|_| ModelError::Length {
        what,
        expected: K,
        got: s.len(),
    })
}

/// A mutable slice as a reference to a fixed-size array (a length error otherwise).
pub fn as_array_mut<'a, const K: usize>(
    what: &'static str,
    s: &'a mut [f64],
) -> Result<&'a mut [f64; K], ModelError> {
    let got = s.len();
    s.try_into().map_err(|_| ModelError::Length {
        what,
        expected: K,
        got,
    })
}

/// A matrix into a row-major slice of the right length (checked by the caller).
pub fn flatten<const R: usize, const C: usize>(m: &[[f64; C]; R], out: &mut [f64]) {
    for (row, chunk) in m.iter().zip(out.chunks_exact_mut(C.max(1))) {
        chunk[..C].copy_from_slice(row);
    }
}

/// A model generated from a spec.
pub trait Model {
    /// The parameters, with the spec's values as `Default`.
    type Params: Default + Clone + core::fmt::Debug;
    /// The spec's model name.
    const NAME: &'static str;
    /// The fingerprint of the equations the code was generated from: compiled code is used
    /// for a spec only when the spec's fingerprint is this one.
    const FINGERPRINT: &'static str;
    /// State names: coordinates, then independent rates (`betad`).
    const STATE_NAMES: &'static [&'static str];
    /// Input names: generalized, then kinematic inputs.
    const INPUT_NAMES: &'static [&'static str];
    /// Parameter names, in spec order.
    const PARAM_NAMES: &'static [&'static str];
    /// Which inputs are kinematic (a coordinate's rate, β̇_a = u_βa) rather than forces.
    const KINEMATIC_INPUTS: &'static [bool];
    /// Number of coordinates (the first part of the state).
    const N_COORDS: usize;
    /// Number of independent coordinates (the rates part of the state).
    const N_INDEPENDENT: usize;

    /// The linear models: (name, states, inputs, outputs).
    const LINEAR: &'static [(&'static str, usize, usize, usize)];

    /// Parameters from a slice in `PARAM_NAMES` order.
    fn params_from_slice(s: &[f64]) -> Result<Self::Params, ModelError>;
    /// Parameters into a slice in `PARAM_NAMES` order.
    fn params_to_slice(p: &Self::Params, out: &mut [f64]) -> Result<(), ModelError>;
    /// Set a parameter by name; `false` if there is none of that name.
    fn set_param(p: &mut Self::Params, name: &str, value: f64) -> bool;
    /// A parameter by name.
    fn param(p: &Self::Params, name: &str) -> Option<f64>;
    /// M̄(q), row-major, `N_INDEPENDENT²` entries.
    fn mass_matrix(p: &Self::Params, x: &[f64], out: &mut [f64]) -> Result<(), ModelError>;
    /// The forcing `B̄ u + R − N̄`, `N_INDEPENDENT` entries.
    fn forcing(p: &Self::Params, x: &[f64], u: &[f64], ud: &[f64], out: &mut [f64])
        -> Result<(), ModelError>;
    /// `ẋ`: the coordinate rates from the velocity map and ν̇ from `M̄ ν̇ = forcing`.
    fn rhs(p: &Self::Params, x: &[f64], u: &[f64], ud: &[f64], dx: &mut [f64]) -> Result<(), ModelError>;
    /// The parameters with what the right-hand side computes from them alone.
    type Prepared: Clone + core::fmt::Debug + 'static;
    /// [`Model::Prepared`] of these parameters.
    fn prepare(p: &Self::Params) -> Self::Prepared;
    /// [`Model::rhs`] on prepared parameters: the same operations, so the same bits, without
    /// recomputing the parameter-only terms or copying the slices (`dx` may be partly written
    /// when it fails).
    fn rhs_prepared(
        pp: &Self::Prepared,
        x: &[f64],
        u: &[f64],
        ud: &[f64],
        dx: &mut [f64],
    ) -> Result<(), ModelError>;
    /// The total energy T + V.
    fn energy(p: &Self::Params, x: &[f64], u: &[f64]) -> Result<f64, ModelError>;
    /// q̇ of every coordinate (`N_COORDS` entries) from the velocity map.
    fn velocities(p: &Self::Params, x: &[f64], u: &[f64], out: &mut [f64]) -> Result<(), ModelError>;
    /// The matrices of linear model `name` (row-major); `Ok(false)` if there is none.
    fn linear(
        p: &Self::Params,
        name: &str,
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
        d: &mut [f64],
    ) -> Result<bool, ModelError>;

    fn n_state() -> usize {
        Self::STATE_NAMES.len()
    }
    fn n_inputs() -> usize {
        Self::INPUT_NAMES.len()
    }
}

/// A list of names: a compiled module's static ones, or a runtime-built model's own.
#[derive(Clone, Copy, Debug)]
pub enum Names<'a> {
    Static(&'a [&'a str]),
    #[cfg(feature = "alloc")]
    Owned(&'a [alloc::string::String]),
}

impl<'a> Names<'a> {
    pub fn len(&self) -> usize {
        match self {
            Names::Static(s) => s.len(),
            #[cfg(feature = "alloc")]
            Names::Owned(s) => s.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn get(&self, i: usize) -> Option<&'a str> {
        match *self {
            Names::Static(s) => s.get(i).copied(),
            #[cfg(feature = "alloc")]
            Names::Owned(s) => s.get(i).map(|x| x.as_str()),
        }
    }
    pub fn iter(&self) -> impl Iterator<Item = &'a str> + 'a {
        let me = *self;
        (0..me.len()).map(move |i| me.get(i).expect("in range"))
    }
    /// The index of `name`.
    pub fn position(&self, name: &str) -> Option<usize> {
        self.iter().position(|n| n == name)
    }
    /// The names as owned strings.
    #[cfg(feature = "alloc")]
    pub fn to_vec(&self) -> alloc::vec::Vec<alloc::string::String> {
        self.iter().map(alloc::string::String::from).collect()
    }
}

impl PartialEq<[&str]> for Names<'_> {
    fn eq(&self, other: &[&str]) -> bool {
        self.len() == other.len() && self.iter().zip(other).all(|(a, b)| a == *b)
    }
}

/// An object-safe view of a model, compiled ([`Erased`] of a [`Model`]) or built at run time
/// (`dynamic::RuntimeModel`), with parameters as a slice in `param_names` order: what the
/// integrator and the simulation see.
pub trait DynModel: Send + Sync {
    fn name(&self) -> &str;
    /// The fingerprint of the equations the code was generated from.
    fn fingerprint(&self) -> &str;
    fn state_names(&self) -> Names<'_>;
    fn input_names(&self) -> Names<'_>;
    fn param_names(&self) -> Names<'_>;
    fn kinematic_inputs(&self) -> &[bool];
    fn n_coords(&self) -> usize;
    fn n_independent(&self) -> usize;
    /// Linear model `k`: (name, states, inputs, outputs).
    fn linear_model(&self, k: usize) -> Option<(&str, usize, usize, usize)>;
    /// The spec's parameter values.
    fn default_params(&self, out: &mut [f64]) -> Result<(), ModelError>;
    fn mass_matrix(&self, params: &[f64], x: &[f64], out: &mut [f64]) -> Result<(), ModelError>;
    fn forcing(
        &self,
        params: &[f64],
        x: &[f64],
        u: &[f64],
        ud: &[f64],
        out: &mut [f64],
    ) -> Result<(), ModelError>;
    fn rhs(&self, params: &[f64], x: &[f64], u: &[f64], ud: &[f64], dx: &mut [f64])
        -> Result<(), ModelError>;
    /// [`DynModel::rhs`] with the parameters fixed, for an integrator's many evaluations: a
    /// compiled model reads the parameter slice and computes its parameter-only terms once
    /// ([`Model::rhs_prepared`]); the results are the same bits as `rhs`'s.
    #[cfg(feature = "alloc")]
    fn bind_rhs<'a>(&'a self, params: &[f64]) -> Result<BoundRhs<'a>, ModelError> {
        let p = params.to_vec();
        Ok(alloc::boxed::Box::new(move |x, u, ud, dx| {
            self.rhs(&p, x, u, ud, dx)
        }))
    }
    fn energy(&self, params: &[f64], x: &[f64], u: &[f64]) -> Result<f64, ModelError>;
    fn velocities(&self, params: &[f64], x: &[f64], u: &[f64], out: &mut [f64]) -> Result<(), ModelError>;
    fn linear(
        &self,
        params: &[f64],
        name: &str,
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
        d: &mut [f64],
    ) -> Result<bool, ModelError>;
}

/// A right-hand side `(x, u, u̇, ẋ)` with its parameters bound ([`DynModel::bind_rhs`]).
#[cfg(feature = "alloc")]
pub type BoundRhs<'a> =
    alloc::boxed::Box<dyn Fn(&[f64], &[f64], &[f64], &mut [f64]) -> Result<(), ModelError> + 'a>;

/// The [`DynModel`] of a [`Model`] type.
pub struct Erased<M: Model>(pub core::marker::PhantomData<M>);

impl<M: Model + Send + Sync> DynModel for Erased<M> {
    fn name(&self) -> &str {
        M::NAME
    }
    fn fingerprint(&self) -> &str {
        M::FINGERPRINT
    }
    fn state_names(&self) -> Names<'_> {
        Names::Static(M::STATE_NAMES)
    }
    fn input_names(&self) -> Names<'_> {
        Names::Static(M::INPUT_NAMES)
    }
    fn param_names(&self) -> Names<'_> {
        Names::Static(M::PARAM_NAMES)
    }
    fn kinematic_inputs(&self) -> &[bool] {
        M::KINEMATIC_INPUTS
    }
    fn n_coords(&self) -> usize {
        M::N_COORDS
    }
    fn n_independent(&self) -> usize {
        M::N_INDEPENDENT
    }
    fn linear_model(&self, k: usize) -> Option<(&str, usize, usize, usize)> {
        M::LINEAR.get(k).copied()
    }
    fn default_params(&self, out: &mut [f64]) -> Result<(), ModelError> {
        M::params_to_slice(&M::Params::default(), out)
    }
    fn mass_matrix(&self, params: &[f64], x: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        M::mass_matrix(&M::params_from_slice(params)?, x, out)
    }
    fn forcing(
        &self,
        params: &[f64],
        x: &[f64],
        u: &[f64],
        ud: &[f64],
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        M::forcing(&M::params_from_slice(params)?, x, u, ud, out)
    }
    fn rhs(
        &self,
        params: &[f64],
        x: &[f64],
        u: &[f64],
        ud: &[f64],
        dx: &mut [f64],
    ) -> Result<(), ModelError> {
        M::rhs(&M::params_from_slice(params)?, x, u, ud, dx)
    }
    #[cfg(feature = "alloc")]
    fn bind_rhs<'a>(&'a self, params: &[f64]) -> Result<BoundRhs<'a>, ModelError> {
        let pp = M::prepare(&M::params_from_slice(params)?);
        Ok(alloc::boxed::Box::new(move |x, u, ud, dx| {
            M::rhs_prepared(&pp, x, u, ud, dx)
        }))
    }
    fn energy(&self, params: &[f64], x: &[f64], u: &[f64]) -> Result<f64, ModelError> {
        M::energy(&M::params_from_slice(params)?, x, u)
    }
    fn velocities(&self, params: &[f64], x: &[f64], u: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        M::velocities(&M::params_from_slice(params)?, x, u, out)
    }
    fn linear(
        &self,
        params: &[f64],
        name: &str,
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
        d: &mut [f64],
    ) -> Result<bool, ModelError> {
        M::linear(&M::params_from_slice(params)?, name, a, b, c, d)
    }
}

/// A reference to a model is a model (a compiled module's `&'static dyn DynModel` held where
/// an owned one is expected).
impl<M: DynModel + ?Sized> DynModel for &M {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn fingerprint(&self) -> &str {
        (**self).fingerprint()
    }
    fn state_names(&self) -> Names<'_> {
        (**self).state_names()
    }
    fn input_names(&self) -> Names<'_> {
        (**self).input_names()
    }
    fn param_names(&self) -> Names<'_> {
        (**self).param_names()
    }
    fn kinematic_inputs(&self) -> &[bool] {
        (**self).kinematic_inputs()
    }
    fn n_coords(&self) -> usize {
        (**self).n_coords()
    }
    fn n_independent(&self) -> usize {
        (**self).n_independent()
    }
    fn linear_model(&self, k: usize) -> Option<(&str, usize, usize, usize)> {
        (**self).linear_model(k)
    }
    fn default_params(&self, out: &mut [f64]) -> Result<(), ModelError> {
        (**self).default_params(out)
    }
    fn mass_matrix(&self, params: &[f64], x: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        (**self).mass_matrix(params, x, out)
    }
    fn forcing(
        &self,
        params: &[f64],
        x: &[f64],
        u: &[f64],
        ud: &[f64],
        out: &mut [f64],
    ) -> Result<(), ModelError> {
        (**self).forcing(params, x, u, ud, out)
    }
    fn rhs(
        &self,
        params: &[f64],
        x: &[f64],
        u: &[f64],
        ud: &[f64],
        dx: &mut [f64],
    ) -> Result<(), ModelError> {
        (**self).rhs(params, x, u, ud, dx)
    }
    #[cfg(feature = "alloc")]
    fn bind_rhs<'a>(&'a self, params: &[f64]) -> Result<BoundRhs<'a>, ModelError> {
        (**self).bind_rhs(params)
    }
    fn energy(&self, params: &[f64], x: &[f64], u: &[f64]) -> Result<f64, ModelError> {
        (**self).energy(params, x, u)
    }
    fn velocities(&self, params: &[f64], x: &[f64], u: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
        (**self).velocities(params, x, u, out)
    }
    fn linear(
        &self,
        params: &[f64],
        name: &str,
        a: &mut [f64],
        b: &mut [f64],
        c: &mut [f64],
        d: &mut [f64],
    ) -> Result<bool, ModelError> {
        (**self).linear(params, name, a, b, c, d)
    }
}
