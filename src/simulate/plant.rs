//! The plant a scenario runs: the spec's nonlinear equations as a [`runtime::DynModel`]
//! (the compiled module when its fingerprint matches the spec's), or a linear model
//! `ẋ = A (x − x*) + B (u − u*)` of the spec, which needs no generated code at all.

use nalgebra::DMatrix;
use rollgen_derive::system::System;
use rollgen_derive::{Equations, LinearAnalysis};
use std::sync::Arc;

/// What the integrator advances.
pub enum Plant {
    Nonlinear {
        model: Arc<dyn runtime::DynModel>,
        /// The run's parameter values, in the model's order.
        params: Vec<f64>,
        /// How the model was built, for the run's summary.
        path: ModelPath,
    },
    Linear {
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        xs: Vec<f64>,
        us: Vec<f64>,
    },
}

/// A plant's vector field with its parameters bound ([`Plant::bind`]).
pub enum Bound<'a> {
    Model(runtime::model::BoundRhs<'a>),
    Linear(&'a Plant),
}

impl Bound<'_> {
    /// `dx = f(x, u, u̇)`, as [`Plant::rhs`].
    #[inline]
    pub fn rhs(&self, x: &[f64], u: &[f64], ud: &[f64], dx: &mut [f64]) -> Result<(), String> {
        match self {
            Bound::Model(f) => f(x, u, ud, dx).map_err(|e| e.to_string()),
            Bound::Linear(p) => p.rhs(x, u, ud, dx),
        }
    }
}

/// Where a nonlinear model's code came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ModelPath {
    /// The module compiled into this binary (`generated`), its fingerprint equal to the spec's.
    Compiled,
    /// Built from the spec at run time (the tape interpreter or native code), with the reason
    /// the compiled path was not taken.
    Runtime { backend: &'static str, why: String },
}

impl ModelPath {
    /// The line the command line prints when a spec does not run on compiled code.
    pub fn note(&self, name: &str) -> Option<String> {
        match self {
            ModelPath::Compiled => None,
            ModelPath::Runtime { backend, why } => Some(format!(
                "{name}: {why}; using the runtime-compiled model ({backend})"
            )),
        }
    }
}

impl Plant {
    /// `dx = f(x, u, u̇)` of the plant's own state (`nx` entries).
    pub fn rhs(&self, x: &[f64], u: &[f64], ud: &[f64], dx: &mut [f64]) -> Result<(), String> {
        match self {
            Plant::Nonlinear { model, params, .. } => {
                model.rhs(params, x, u, ud, dx).map_err(|e| e.to_string())
            }
            Plant::Linear { a, b, xs, us } => {
                let (nx, nu) = (xs.len(), us.len());
                for i in 0..nx {
                    let mut v = 0.0;
                    for j in 0..nx {
                        v += a[(i, j)] * (x[j] - xs[j]);
                    }
                    for j in 0..nu {
                        v += b[(i, j)] * (u[j] - us[j]);
                    }
                    dx[i] = v;
                }
                if dx[..nx].iter().all(|v| v.is_finite()) {
                    Ok(())
                } else {
                    Err("the linear model's rate is not finite".into())
                }
            }
        }
    }

    /// The vector field with the parameters bound, for a run's many evaluations (a compiled
    /// model computes its parameter-only terms once: [`runtime::DynModel::bind_rhs`]); the
    /// same numbers as [`Plant::rhs`].
    pub fn bind(&self) -> Result<Bound<'_>, String> {
        match self {
            Plant::Nonlinear { model, params, .. } => {
                Ok(Bound::Model(model.bind_rhs(params).map_err(|e| e.to_string())?))
            }
            Plant::Linear { .. } => Ok(Bound::Linear(self)),
        }
    }

    /// The nonlinear model, if the plant is one.
    pub fn model(&self) -> Option<&Arc<dyn runtime::DynModel>> {
        match self {
            Plant::Nonlinear { model, .. } => Some(model),
            Plant::Linear { .. } => None,
        }
    }
}

/// The spec's nonlinear model: the compiled module of that name when it was generated from
/// the same equations (equal fingerprints); otherwise the same code built at run time from the
/// spec (`runtime_model`), saying why.
pub fn nonlinear(
    sys: &mut System,
    eqs: &Equations,
    la: &LinearAnalysis,
) -> Result<(Arc<dyn runtime::DynModel>, ModelPath), String> {
    let fp = rollgen_derive::codegen::fingerprint(sys, eqs, &la.linearization, &la.analyses);
    let why = match generated::model(&sys.name) {
        Some(m) if m.fingerprint() == fp => return Ok((Arc::new(m), ModelPath::Compiled)),
        Some(m) => format!(
            "the compiled `{}` was generated from other equations ({})",
            sys.name,
            difference(sys, eqs, m)
        ),
        None => "not compiled into this binary".to_string(),
    };
    let (model, backend) = runtime_model(sys, eqs, la)?;
    Ok((model, ModelPath::Runtime { backend, why }))
}

/// How a runtime-built model evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    /// Native code where the JIT is available, else the tape interpreter.
    Best,
    /// The tape interpreter.
    Tape,
}

/// The spec's generated code built at run time: native code where the JIT is available, the
/// tape interpreter otherwise.
pub fn runtime_model(
    sys: &mut System,
    eqs: &Equations,
    la: &LinearAnalysis,
) -> Result<(Arc<dyn runtime::DynModel>, &'static str), String> {
    runtime_model_with(sys, eqs, la, Backend::Best)
}

/// As [`runtime_model`], with the back end chosen.
pub fn runtime_model_with(
    sys: &mut System,
    eqs: &Equations,
    la: &LinearAnalysis,
    backend: Backend,
) -> Result<(Arc<dyn runtime::DynModel>, &'static str), String> {
    let (layout, programs) =
        rollgen_derive::codegen::tape::programs(sys, eqs, &la.linearization, &la.analyses)?;
    let (kernels, backend) = kernels(&programs, backend);
    Ok((
        Arc::new(runtime::dynamic::RuntimeModel {
            layout,
            kernels,
            backend,
        }),
        backend,
    ))
}

/// The kernels of the programs: compiled by the JIT when the `jit` feature is on and it
/// succeeds, else interpreted.
fn kernels(p: &runtime::dynamic::Programs, backend: Backend) -> (runtime::dynamic::Kernels, &'static str) {
    #[cfg(feature = "jit")]
    if backend == Backend::Best {
        if let Ok(k) = rollgen_jit::compile(p) {
            return (k, "jit");
        }
    }
    let _ = backend;
    (runtime::dynamic::Kernels::interpreted(p), "tape")
}

/// What differs between a spec and a compiled model of the same name, for people.
fn difference(sys: &System, eqs: &Equations, m: &dyn runtime::DynModel) -> String {
    let params: Vec<&str> = sys.params.iter().map(|p| p.name.as_str()).collect();
    if m.param_names() != params[..] {
        return format!(
            "the parameters differ: the spec has {}, the compiled model {}",
            params.join(", "),
            m.param_names().iter().collect::<Vec<_>>().join(", ")
        );
    }
    let coords: Vec<&str> = sys.coords.iter().map(|c| c.name.as_str()).collect();
    if !coords
        .iter()
        .enumerate()
        .all(|(i, c)| m.state_names().get(i) == Some(*c))
    {
        return format!("the coordinates differ: the spec has {}", coords.join(", "));
    }
    if eqs
        .input_names
        .iter()
        .map(|s| s.as_str())
        .ne(m.input_names().iter())
    {
        return format!("the inputs differ: the spec has {}", eqs.input_names.join(", "));
    }
    "the names agree, the equations or parameter values differ".into()
}
