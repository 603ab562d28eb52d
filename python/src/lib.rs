//! `rollgen._rollgen`: the Rust side of the Python package (see `rollgen/__init__.py`).
//!
//! A [`Model`] holds the derived spec and its compiled model: the module compiled into
//! rollgen when its fingerprint matches the spec, else the runtime-compiled one (Cranelift),
//! as `rollgen simulate` chooses. Right-hand sides, mass matrices and forcings are computed
//! here, with no Python loop; a batch of states is one call.

use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rollgen_derive::equations::Equations;
use rollgen_derive::system::System;
use rollgen_derive::LinearAnalysis;
use runtime::DynModel;
use std::cell::RefCell;
use std::path::PathBuf;
use std::sync::Arc;

pyo3::create_exception!(_rollgen, SpecError, PyValueError, "A spec, scenario or study that rollgen refuses; the message is the located diagnostic the command line prints.");

/// The derivation a model came from (for its linear models and equations).
struct Derived {
    sys: System,
    eqs: Equations,
    la: LinearAnalysis,
}

/// A derived spec and its compiled model. The derivation's expression pool is not shared
/// between threads (`unsendable`): load a model in the thread that uses it.
#[pyclass(frozen, unsendable, module = "rollgen._rollgen")]
struct Model {
    path: PathBuf,
    model: Arc<dyn DynModel>,
    backend: String,
    defaults: Vec<f64>,
    param_names: Vec<String>,
    states: Vec<String>,
    inputs: Vec<String>,
    derived: RefCell<Derived>,
}

/// Derive the spec at `path` and compile its model.
#[pyfunction]
fn load(path: PathBuf) -> PyResult<Model> {
    let (mut sys, eqs) = rollgen_derive::derive_file(&path).map_err(|d| SpecError::new_err(d.render()))?;
    let la = rollgen_derive::analyze(&mut sys, &eqs).map_err(|d| SpecError::new_err(d.render()))?;
    let (model, how) = rollgen::simulate::plant::nonlinear(&mut sys, &eqs, &la)
        .map_err(|e| SpecError::new_err(format!("{}: {e}", path.display())))?;
    let backend = match how {
        rollgen::simulate::plant::ModelPath::Compiled => "compiled".to_string(),
        rollgen::simulate::plant::ModelPath::Runtime { backend, .. } => backend.to_string(),
    };
    let param_names: Vec<String> = model.param_names().iter().map(|s| s.to_string()).collect();
    let mut defaults = vec![0.0; param_names.len()];
    model.default_params(&mut defaults).map_err(err)?;
    Ok(Model {
        path,
        backend,
        defaults,
        param_names,
        states: model.state_names().iter().map(|s| s.to_string()).collect(),
        inputs: model.input_names().iter().map(|s| s.to_string()).collect(),
        model,
        derived: RefCell::new(Derived { sys, eqs, la }),
    })
}

fn err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A float vector from a 1-D array or anything `numpy.asarray` takes.
fn floats<'py>(py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = x.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    let np = py.import("numpy")?;
    let a = np.call_method1("ascontiguousarray", (x, "float64"))?;
    Ok(a.cast_into::<PyArrayDyn<f64>>()?)
}

impl Model {
    /// The parameter vector: the defaults with `params` (name → value) over them.
    fn values(&self, params: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<f64>> {
        let mut p = self.defaults.clone();
        if let Some(d) = params {
            for (k, v) in d.iter() {
                let k: String = k.extract()?;
                let v: f64 = v.extract()?;
                let i = self.param_names.iter().position(|n| *n == k).ok_or_else(|| {
                    PyKeyError::new_err(format!(
                        "`{k}` is not a parameter of `{}`; the parameters are {}",
                        self.model.name(),
                        self.param_names.join(", ")
                    ))
                })?;
                p[i] = v;
            }
        }
        Ok(p)
    }

    /// `x` (and `u`) as rows of states: (rows, n, data), 1-D being one row.
    fn rows<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        n: usize,
        what: &str,
    ) -> PyResult<(Option<usize>, Vec<f64>)> {
        let a = floats(py, x)?;
        let ro: PyReadonlyArrayDyn<f64> = a.readonly();
        let shape = ro.shape().to_vec();
        let data: Vec<f64> = match ro.as_slice() {
            Ok(s) => s.to_vec(),
            Err(_) => ro.as_array().iter().copied().collect(),
        };
        match shape.as_slice() {
            [k] if *k == n => Ok((None, data)),
            [r, k] if *k == n => Ok((Some(*r), data)),
            _ => Err(PyValueError::new_err(format!(
                "{what} has shape {shape:?}; `{}` needs ({n},) or (rows, {n}) (in the order {:?})",
                self.model.name(),
                if what == "x" { &self.states } else { &self.inputs }
            ))),
        }
    }

    fn inputs_for<'py>(
        &self,
        py: Python<'py>,
        u: Option<&Bound<'py, PyAny>>,
        rows: Option<usize>,
    ) -> PyResult<(bool, Vec<f64>)> {
        let nu = self.inputs.len();
        match u {
            None => Ok((false, vec![0.0; nu])),
            Some(u) => {
                let (r, data) = self.rows(py, u, nu, "u")?;
                match (r, rows) {
                    (None, _) => Ok((false, data)),
                    (Some(r), Some(k)) if r == k => Ok((true, data)),
                    (Some(r), _) => Err(PyValueError::new_err(format!(
                        "u has {r} rows but x has {}",
                        rows.map(|k| k.to_string()).unwrap_or_else(|| "one".into())
                    ))),
                }
            }
        }
    }
}

#[pymethods]
impl Model {
    /// The model's name (the spec's `[model] name`).
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_string()
    }
    /// The spec file it was derived from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }
    /// How the right-hand side runs: "compiled" (the module compiled into rollgen, its
    /// fingerprint equal to this spec's), "jit" (compiled at load time by Cranelift) or "tape"
    /// (the interpreter, where no JIT is built in).
    #[getter]
    fn backend(&self) -> String {
        self.backend.clone()
    }
    /// The parameters and their spec values, in the model's order.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.param_names.iter().zip(&self.defaults) {
            d.set_item(k, v)?;
        }
        Ok(d)
    }
    /// The state names, in the order of x.
    #[getter]
    fn states(&self) -> Vec<String> {
        self.states.clone()
    }
    /// The input names, in the order of u.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }
    /// The names of the spec's linear models (`[linear.NAME]`).
    #[getter]
    fn linear_models(&self) -> Vec<String> {
        let d = self.derived.borrow();
        d.la.linearization.models.iter().map(|m| m.name.clone()).collect()
    }

    /// ẋ = f(x, u) at one state (1-D x) or at every row of a 2-D x; u is zero when omitted,
    /// one input vector for every row, or one row per state.
    #[pyo3(signature = (t, x, u=None, params=None))]
    fn rhs<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        x: &Bound<'py, PyAny>,
        u: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let _ = t;
        let n = self.states.len();
        let p = self.values(params)?;
        let (rows, xs) = self.rows(py, x, n, "x")?;
        let (per_row, us) = self.inputs_for(py, u, rows)?;
        let nu = self.inputs.len();
        let ud = vec![0.0; nu];
        let mut out = vec![0.0; xs.len()];
        let bound = self.model.bind_rhs(&p).map_err(err)?;
        for (k, (xr, dr)) in xs.chunks(n.max(1)).zip(out.chunks_mut(n.max(1))).enumerate() {
            let ur = if per_row {
                &us[k * nu..(k + 1) * nu]
            } else {
                &us[..]
            };
            bound(xr, ur, &ud, dr).map_err(|e| match rows {
                Some(_) => err(format!("row {k}: {e}")),
                None => err(e),
            })?;
        }
        let a = PyArray1::from_vec(py, out);
        Ok(match rows {
            None => a.into_any(),
            Some(r) => a.reshape([r, n])?.into_any(),
        })
    }

    /// A callable `f(t, x)` for `scipy.integrate.solve_ivp`, with the parameters and a
    /// constant input fixed.
    #[pyo3(signature = (params=None, u=None))]
    fn ode<'py>(
        &self,
        py: Python<'py>,
        params: Option<&Bound<'py, PyDict>>,
        u: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Ode> {
        let p = self.values(params)?;
        let (_, us) = self.inputs_for(py, u, None)?;
        Ok(Ode {
            model: self.model.clone(),
            params: p,
            u: us,
            n: self.states.len(),
        })
    }

    /// M̄(q) at the state x (q₂ × q₂).
    #[pyo3(signature = (x, params=None))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let p = self.values(params)?;
        let (_, xs) = self.one(py, x)?;
        let n2 = self.model.n_independent();
        let mut out = vec![0.0; n2 * n2];
        self.model.mass_matrix(&p, &xs, &mut out).map_err(err)?;
        Ok(PyArray1::from_vec(py, out).reshape([n2, n2])?)
    }

    /// The right side B̄ u + R − N̄ of M̄ q̈₂ = B̄ u + R − N̄ at the state x (q₂ entries).
    #[pyo3(signature = (x, u=None, params=None))]
    fn forcing<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = self.values(params)?;
        let (_, xs) = self.one(py, x)?;
        let (_, us) = self.inputs_for(py, u, None)?;
        let ud = vec![0.0; us.len()];
        let mut out = vec![0.0; self.model.n_independent()];
        self.model.forcing(&p, &xs, &us, &ud, &mut out).map_err(err)?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// The total energy T + V at the state x.
    #[pyo3(signature = (x, u=None, params=None))]
    fn energy<'py>(
        &self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        u: Option<&Bound<'py, PyAny>>,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<f64> {
        let p = self.values(params)?;
        let (_, xs) = self.one(py, x)?;
        let (_, us) = self.inputs_for(py, u, None)?;
        self.model.energy(&p, &xs, &us).map_err(err)
    }

    /// The linear model `name` (the first when omitted) at the parameter values: a dict of
    /// numpy A, B, C, D (a proper realization: with the spec's input-rate term E folded in)
    /// and E, and the state, input and output names.
    #[pyo3(signature = (name=None, params=None))]
    fn _linearize<'py>(
        &self,
        py: Python<'py>,
        name: Option<String>,
        params: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut overrides = Vec::new();
        if let Some(d) = params {
            for (k, v) in d.iter() {
                overrides.push((k.extract::<String>()?, v.extract::<f64>()?));
            }
        }
        let mut g = self.derived.borrow_mut();
        let Derived { sys, la, .. } = &mut *g;
        let models = &la.linearization.models;
        if models.is_empty() {
            return Err(PyValueError::new_err(format!(
                "`{}` has no [linear.NAME] sections",
                sys.name
            )));
        }
        let k = match &name {
            None => 0,
            Some(n) => models.iter().position(|m| m.name == *n).ok_or_else(|| {
                let names: Vec<&str> = models.iter().map(|m| m.name.as_str()).collect();
                PyKeyError::new_err(format!(
                    "`{n}` is not a linear model of `{}`; they are {}",
                    sys.name,
                    names.join(", ")
                ))
            })?,
        };
        let b = rollgen_derive::control::bindings(sys, &overrides).map_err(|e| PyKeyError::new_err(e))?;
        let m = models[k].clone();
        let (ra, rb, rc, rd) = m.realization(&mut sys.pool);
        let d = PyDict::new(py);
        let num = |mat: &expr::Matrix| -> PyResult<Vec<Vec<f64>>> {
            let v = rollgen_derive::control::numeric(&sys.pool, mat, &b).map_err(err)?;
            Ok((0..v.nrows())
                .map(|i| (0..v.ncols()).map(|j| v[(i, j)]).collect())
                .collect())
        };
        let (nx, nu, ny) = (m.state.len(), m.inputs.len(), m.outputs.len());
        for (key, mat, shape) in [
            ("A", &ra, [nx, nx]),
            ("B", &rb, [nx, nu]),
            ("C", &rc, [ny, nx]),
            ("D", &rd, [ny, nu]),
            ("E", &m.e, [nx, nu]),
        ] {
            // An empty matrix keeps its shape by the names (no inputs: B is nx × 0).
            let data = num(mat)?.concat();
            let data = if data.is_empty() {
                vec![0.0; shape[0] * shape[1]]
            } else {
                data
            };
            if data.len() != shape[0] * shape[1] {
                return Err(err(format!(
                    "linear model `{}`: {key} has {} entries, not {} × {}",
                    m.name,
                    data.len(),
                    shape[0],
                    shape[1]
                )));
            }
            d.set_item(key, PyArray1::from_vec(py, data).reshape(shape)?)?;
        }
        d.set_item("name", &m.name)?;
        d.set_item("title", &m.title)?;
        d.set_item("states", &m.state)?;
        d.set_item("inputs", &m.inputs)?;
        d.set_item("outputs", &m.outputs)?;
        Ok(d)
    }

    /// For `bench.py`: the seconds the batch `x` (rows of states, zero input) takes in a Rust
    /// loop over the same bound right-hand side as `rhs`, without Python in between.
    fn _bench_rust_batch<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<f64> {
        let n = self.states.len();
        let (_, xs) = self.rows(py, x, n, "x")?;
        let u = vec![0.0; self.inputs.len()];
        let mut out = vec![0.0; xs.len()];
        let bound = self.model.bind_rhs(&self.defaults).map_err(err)?;
        let t0 = std::time::Instant::now();
        for (xr, dr) in xs.chunks(n.max(1)).zip(out.chunks_mut(n.max(1))) {
            bound(xr, &u, &u, dr).map_err(err)?;
        }
        let dt = t0.elapsed().as_secs_f64();
        std::hint::black_box(&out);
        Ok(dt)
    }

    /// The Python source of the SymPy module (`rollgen derive --format sympy`).
    fn _sympy_source(&self) -> String {
        let g = self.derived.borrow();
        rollgen_derive::script::sympy(&g.sys, &g.eqs)
    }

    fn __repr__(&self) -> String {
        format!(
            "<rollgen.Model {} ({} states, {} inputs, {}) from {}>",
            self.model.name(),
            self.states.len(),
            self.inputs.len(),
            self.backend,
            self.path.display()
        )
    }
}

impl Model {
    fn one<'py>(&self, py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<(Option<usize>, Vec<f64>)> {
        let r = self.rows(py, x, self.states.len(), "x")?;
        if r.0.is_some() {
            return Err(PyValueError::new_err("x must be one state (1-D) here"));
        }
        Ok(r)
    }
}

/// `f(t, x)` of a model with its parameters and input fixed ([`Model::ode`]).
#[pyclass(frozen, module = "rollgen._rollgen")]
struct Ode {
    model: Arc<dyn DynModel>,
    params: Vec<f64>,
    u: Vec<f64>,
    n: usize,
}

#[pymethods]
impl Ode {
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        x: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let _ = t;
        let a = floats(py, x)?;
        let ro = a.readonly();
        let xs = ro.as_slice().map_err(err)?;
        if xs.len() != self.n {
            return Err(PyValueError::new_err(format!(
                "x has {} entries; `{}` has {} states",
                xs.len(),
                self.model.name(),
                self.n
            )));
        }
        let ud = vec![0.0; self.u.len()];
        let mut out = vec![0.0; self.n];
        self.model
            .rhs(&self.params, xs, &self.u, &ud, &mut out)
            .map_err(err)?;
        Ok(PyArray1::from_vec(py, out))
    }
}

/// Run a scenario file: a dict with `t` and every column of the run (states, inputs,
/// outputs) as numpy arrays, and `events` (name, time).
#[pyfunction]
#[pyo3(signature = (scenario_path, params=None))]
fn simulate<'py>(
    py: Python<'py>,
    scenario_path: PathBuf,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut extra = std::collections::BTreeMap::new();
    if let Some(d) = params {
        for (k, v) in d.iter() {
            extra.insert(k.extract::<String>()?, v.extract::<f64>()?);
        }
    }
    let (sc, prep) = rollgen::simulate::prepare_with(&scenario_path, &extra).map_err(SpecError::new_err)?;
    rollgen::simulate::check_output_size(&sc, &prep).map_err(SpecError::new_err)?;
    let run = prep.integrate(&mut |_| {}).map_err(SpecError::new_err)?;
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, run.t.clone()))?;
    for (i, n) in run.names.iter().enumerate() {
        let col: Vec<f64> = run.rows.iter().map(|r| r[i]).collect();
        d.set_item(n, PyArray1::from_vec(py, col))?;
    }
    d.set_item("events", run.events.clone())?;
    Ok(d)
}

/// The case names of a study file, in its order.
#[pyfunction]
fn _study_cases(path: PathBuf) -> PyResult<Vec<String>> {
    let l = rollgen::study::load_checked(&path).map_err(|d| SpecError::new_err(d.render()))?;
    Ok(l.file
        .cases
        .iter()
        .map(|c| c.get_ref().name.get_ref().clone())
        .collect())
}

/// Run a study's cases at `indices` (all when `None`): a dict with `columns`, `cases` (names)
/// and `rows` (one list of floats per case, NaN where the case gives no value).
#[pyfunction]
#[pyo3(signature = (path, indices=None))]
fn _study_run<'py>(
    py: Python<'py>,
    path: PathBuf,
    indices: Option<Vec<usize>>,
) -> PyResult<Bound<'py, PyDict>> {
    let r = py
        .detach(|| rollgen::study::run_selected(&path, indices.as_deref(), &|_, _| {}))
        .map_err(|d| SpecError::new_err(d.render()))?;
    let d = PyDict::new(py);
    let rows: Vec<Vec<f64>> = r
        .cases
        .iter()
        .map(|c| {
            r.columns
                .iter()
                .map(|k| c.values.get(k).copied().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    d.set_item("columns", &r.columns)?;
    d.set_item(
        "cases",
        r.cases.iter().map(|c| c.case.name.clone()).collect::<Vec<_>>(),
    )?;
    d.set_item("rows", rows)?;
    Ok(d)
}

#[pymodule]
fn _rollgen(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(_study_cases, m)?)?;
    m.add_function(wrap_pyfunction!(_study_run, m)?)?;
    m.add_class::<Model>()?;
    m.add_class::<Ode>()?;
    m.add("SpecError", m.py().get_type::<SpecError>())?;
    Ok(())
}
