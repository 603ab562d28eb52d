//! The closed loop: the plant, first-order actuators for its kinematic inputs, the control
//! laws with their integrators, measurement noise and complementary filters, composed into
//! one vector field for `runtime::integrate`, and the run it produces.
//!
//! The integrated vector is `[plant state | actuators | controller integrators | filters]`.
//! Measurement noise is a pure function of (seed, state index, time / hold), so a run does
//! not depend on the integrator's step sequence.

#![allow(clippy::needless_range_loop)] // parallel per-input arrays indexed together

use super::design::Law;
use super::plant::Plant;
use runtime::integrate::{Dopri5, Event, IntegrationError};
use std::sync::Arc;

/// Zero-mean unit Gaussian from a counter: (seed, stream, index) → N(0, 1), by SplitMix64
/// and Box–Muller.
pub fn gaussian(seed: u64, stream: u64, k: i64) -> f64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    let h = mix(seed ^ mix(stream ^ mix(k as u64)));
    let u1 = ((h >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    let u2 = ((mix(h) >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A terminal event on one state: (state index, below, above, reason, state name).
pub type Stop = (usize, Option<f64>, Option<f64>, String, String);

/// The integration method of a scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    Dopri5,
    Dop853,
}

/// A model's configuration constraints f(q) = 0, evaluated along a run to report their drift
/// (the integration keeps them only at velocity level).
pub(crate) struct Configuration {
    pub pool: expr::Pool,
    pub fs: Vec<(expr::ExprId, String)>,
    pub bind: expr::Bindings,
    /// (state index, coordinate symbol).
    pub slots: Vec<(usize, expr::SymId)>,
}

impl Configuration {
    /// The largest |f| over the samples, and which constraint.
    fn drift(&self, rows: &[Vec<f64>]) -> Option<(f64, String)> {
        let es: Vec<expr::ExprId> = self.fs.iter().map(|(f, _)| *f).collect();
        let mut worst: Option<(f64, String)> = None;
        let mut b = self.bind.clone();
        for r in rows {
            for (i, s) in &self.slots {
                b.set(*s, r[*i]);
            }
            let vs = self.pool.eval_many(&es, &b).ok()?;
            for (v, (_, what)) in vs.iter().zip(&self.fs) {
                if worst.as_ref().is_none_or(|(w, _)| v.abs() > *w) {
                    worst = Some((v.abs(), what.clone()));
                }
            }
        }
        worst
    }
}

/// The result of a run.
pub struct Run {
    /// The nonlinear model run, `None` for a linear plant.
    pub model: Option<Arc<dyn runtime::DynModel>>,
    /// What ran, for the summary: the model's name, or `NAME [linear.L]`.
    pub plant: String,
    /// The spec's model name.
    pub model_name: String,
    /// Why the model does not run on compiled code, when it does not.
    pub note: Option<String>,
    pub names: Vec<String>,
    /// The unit of each column (`""` where none is known).
    pub units: Vec<String>,
    pub t: Vec<f64>,
    /// Per sample: plant state, then inputs applied, then controller and filter states.
    pub rows: Vec<Vec<f64>>,
    pub events: Vec<(String, f64)>,
    pub gains: Vec<String>,
    pub steps: usize,
    pub evaluations: usize,
    pub t_end: f64,
    /// The largest violation of a configuration constraint over the samples, and which.
    pub drift: Option<(f64, String)>,
}

impl Run {
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

/// A scenario ready to integrate: the plant, the compiled control laws, the sensors.
pub struct Prepared {
    /// Eigenvalues of every linear model's A at these parameters.
    pub linear_eigenvalues: Vec<(String, Vec<nalgebra::Complex<f64>>)>,
    /// Every `[relation.NAME]` of the spec, its roots evaluated at these parameters with each
    /// input at the scenario's steady command (its `offset`/reference; 0 when uncontrolled).
    pub relations: Vec<(String, Result<Vec<f64>, String>)>,
    pub(crate) label: String,
    pub(crate) plant_label: String,
    pub(crate) model_name: String,
    pub(crate) note: Option<String>,
    pub(crate) plant: Plant,
    /// Per plant state: the standard deviation of its measurement noise.
    pub(crate) noise_std: Vec<f64>,
    pub(crate) noise_seed: u64,
    pub(crate) noise_hold: f64,
    /// (angle, rate, τ, filter state) of each complementary filter.
    pub(crate) filters: Vec<(usize, usize, f64, usize)>,
    /// Where the controller states start in the integrated vector, and how many controller
    /// and filter states follow.
    pub(crate) ctrl_off: usize,
    pub(crate) n_extra: usize,
    pub(crate) x0: Vec<f64>,
    pub(crate) laws: Vec<Law>,
    pub(crate) kin_slot: Vec<Option<usize>>,
    pub(crate) tau: f64,
    pub(crate) nx: usize,
    pub(crate) nu: usize,
    pub(crate) names: Vec<String>,
    /// The unit of each column (`""` where none is known: a controller state).
    pub(crate) units: Vec<String>,
    pub(crate) gains: Vec<String>,
    pub(crate) stops: Vec<Stop>,
    pub solver: Dopri5,
    /// The method the tolerances of `solver` are used with.
    pub method: Method,
    pub(crate) configuration: Option<Configuration>,
    pub samples: usize,
    pub duration: f64,
    /// Added to every input's command (after the control laws, before their limits): the
    /// inputs an FMU's importer drives. Zero in a scenario run.
    pub external: Vec<f64>,
}

impl Prepared {
    /// Where the controllers' measurement of each plant state comes from: a filter's
    /// estimate where a filter replaces the state, else the state, plus its noise where it
    /// has some. Looked up once per run instead of once per term and evaluation.
    pub(crate) fn sources(&self) -> Vec<Source> {
        (0..self.nx)
            .map(|i| match self.filters.iter().find(|f| f.0 == i) {
                Some(f) => Source::Filter(f.3),
                None if self.noise_std[i] == 0.0 => Source::State,
                None => Source::Noisy(self.noise_std[i]),
            })
            .collect()
    }

    /// The measurement of plant state `i` the controllers see.
    #[inline]
    fn measure(&self, src: &[Source], t: f64, x: &[f64], i: usize) -> f64 {
        match src[i] {
            Source::State => x[i],
            Source::Filter(slot) => x[slot],
            Source::Noisy(sd) => self.noisy(sd, t, x, i),
        }
    }

    /// State `i` as its sensor reads it (the filters' inputs).
    fn sensor(&self, t: f64, x: &[f64], i: usize) -> f64 {
        let sd = self.noise_std[i];
        if sd == 0.0 {
            return x[i];
        }
        self.noisy(sd, t, x, i)
    }

    fn noisy(&self, sd: f64, t: f64, x: &[f64], i: usize) -> f64 {
        let k = (t / self.noise_hold).floor() as i64;
        x[i] + sd * gaussian(self.noise_seed, i as u64, k)
    }

    /// The commanded inputs at time t for the whole integrated vector `x` (plant, actuators,
    /// controller and filter states).
    pub(crate) fn command(&self, src: &[Source], t: f64, x: &[f64], u: &mut [f64]) {
        for v in u.iter_mut() {
            *v = 0.0;
        }
        for law in &self.laws {
            u[law.input] = law.u_ref;
        }
        for law in &self.laws {
            let mut v = 0.0;
            for (i, k, r) in &law.terms {
                v -= k * (self.measure(src, t, x, *i) - r);
            }
            for (_, k, _, z) in &law.integral {
                v -= k * x[self.ctrl_off + z];
            }
            if let Some(sw) = &law.switching {
                let sigma: f64 = sw
                    .terms
                    .iter()
                    .map(|(i, c, r)| c * (self.measure(src, t, x, *i) - r))
                    .sum::<f64>()
                    + sw.int_terms
                        .iter()
                        .map(|(z, c)| c * x[self.ctrl_off + z])
                        .sum::<f64>();
                let s = if sw.boundary > 0.0 {
                    (sigma / sw.boundary).clamp(-1.0, 1.0)
                } else {
                    runtime::math::sign(sigma)
                };
                v -= sw.gain * s;
            }
            for w in &law.schedule {
                if t >= w[0] && t < w[1] {
                    v += w[2];
                }
            }
            u[law.input] += v;
        }
        for (u, e) in u.iter_mut().zip(&self.external) {
            *u += e;
        }
        for law in &self.laws {
            if let Some([lo, hi]) = law.limit {
                // `limit` is checked when the scenario is read: finite, lo ≤ hi.
                u[law.input] = u[law.input].clamp(lo, hi);
            }
        }
    }

    /// The vector field of the closed loop at (t, x).
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64], scratch: &mut Scratch<'_>) -> Result<(), String> {
        let nu = self.nu;
        let Scratch {
            ucmd,
            u,
            ud,
            src,
            plant,
        } = scratch;
        self.command(src, t, x, ucmd);
        for law in &self.laws {
            for (i, _, r, z) in &law.integral {
                dx[self.ctrl_off + z] = self.measure(src, t, x, *i) - r;
            }
        }
        for (angle, rate, tau, slot) in &self.filters {
            dx[*slot] = self.sensor(t, x, *rate) + (self.sensor(t, x, *angle) - x[*slot]) / tau;
        }
        for j in 0..nu {
            match self.kin_slot[j] {
                Some(s) => {
                    u[j] = x[s];
                    ud[j] = (ucmd[j] - x[s]) / self.tau;
                    dx[s] = ud[j];
                }
                None => {
                    u[j] = ucmd[j];
                    ud[j] = 0.0;
                }
            }
        }
        let nx = self.nx;
        plant.rhs(&x[..nx], u, ud, &mut dx[..nx])
    }

    /// The evaluation buffers of a run, with the plant's parameters bound.
    fn scratch(&self) -> Result<Scratch<'_>, String> {
        let nu = self.nu;
        Ok(Scratch {
            ucmd: vec![0.0; nu],
            u: vec![0.0; nu],
            ud: vec![0.0; nu],
            src: self.sources(),
            plant: self
                .plant
                .bind()
                .map_err(|e| format!("{}: the model's parameters are not usable: {e}", self.label))?,
        })
    }

    /// The `[[stop]]` conditions as terminal events.
    fn stop_events(&self) -> Vec<Event<'static>> {
        let mut events: Vec<Event> = Vec::new();
        for (i, below, above, reason, state) in &self.stops {
            let i = *i;
            let name = |cond: String| if reason.is_empty() { cond } else { reason.clone() };
            if let Some(lo) = *below {
                events.push(Event {
                    name: name(format!("{state} < {lo}")),
                    g: Box::new(move |_, x: &[f64]| x[i] - lo),
                    terminal: true,
                });
            }
            if let Some(hi) = *above {
                events.push(Event {
                    name: name(format!("{state} > {hi}")),
                    g: Box::new(move |_, x: &[f64]| hi - x[i]),
                    terminal: true,
                });
            }
        }
        events
    }

    /// Integrate over `[0, duration]`.
    pub fn integrate(&self, progress: &mut dyn FnMut(f64)) -> Result<Run, String> {
        let (nx, nu) = (self.nx, self.nu);
        let mut scratch = self.scratch()?;
        let duration = self.duration;
        let deadline = crate::cost::Deadline::start(format!("{}: error: this run", self.label));
        let mut calls = 0u32;
        let mut rhs = |t: f64, x: &[f64], dx: &mut [f64]| -> Result<(), String> {
            calls = calls.wrapping_add(1);
            if calls % 4096 == 0 {
                deadline.check(t / duration)?;
            }
            self.rhs(t, x, dx, &mut scratch)
        };
        let ns = self.samples;
        let times: Vec<f64> = (0..ns).map(|i| duration * i as f64 / (ns - 1) as f64).collect();
        let mut events = self.stop_events();
        let mut report = |t: f64| progress(t / duration);
        let sol = self.solve(&mut rhs, 0.0, &self.x0, duration, &times, &mut events, &mut report)
        .map_err(|e: IntegrationError| {
            format!(
                "{}: error: the integration failed {e}\n  the state's names: [{}]\n  help: a tighter [integrator] rtol and atol, a shorter duration, or a [[stop]] before the model leaves its valid range",
                self.label,
                self.names[..nx].join(", ")
            )
        })?;
        let src = &scratch.src;
        let mut rows = Vec::with_capacity(sol.t.len());
        let mut uc = vec![0.0; nu];
        for (t, x) in sol.t.iter().zip(&sol.x) {
            let mut row = Vec::with_capacity(nx + nu + self.n_extra);
            row.extend_from_slice(&x[..nx]);
            self.command(src, *t, x, &mut uc);
            for j in 0..nu {
                row.push(match self.kin_slot[j] {
                    Some(s) => x[s],
                    None => uc[j],
                });
            }
            row.extend_from_slice(&x[self.ctrl_off..self.ctrl_off + self.n_extra]);
            if let Some(k) = row.iter().position(|v| !v.is_finite()) {
                return Err(format!(
                    "{}: at t = {t:.9} s the output `{}` is {}",
                    self.label, self.names[k], row[k]
                ));
            }
            rows.push(row);
        }
        let drift = self.configuration.as_ref().and_then(|c| c.drift(&rows));
        Ok(Run {
            model: self.plant.model().cloned(),
            plant: self.plant_label.clone(),
            model_name: self.model_name.clone(),
            note: self.note.clone(),
            names: self.names.clone(),
            units: self.units.clone(),
            t: sol.t,
            rows,
            events: sol.events.iter().map(|(n, t, _)| (n.clone(), *t)).collect(),
            gains: self.gains.clone(),
            steps: sol.steps,
            evaluations: sol.evaluations,
            t_end: sol.t_end,
            drift,
        })
    }
}

impl Prepared {
    /// Integrate with the scenario's method and tolerances.
    #[allow(clippy::too_many_arguments)]
    fn solve(
        &self,
        rhs: &mut dyn runtime::integrate::Rhs,
        t0: f64,
        x0: &[f64],
        t1: f64,
        times: &[f64],
        events: &mut [Event<'_>],
        report: &mut dyn FnMut(f64),
    ) -> Result<runtime::integrate::Solution, IntegrationError> {
        solve_with(&self.solver, self.method, rhs, t0, x0, t1, times, events, report)
    }

    // The closed loop as an outside integrator or an FMU drives it: the integrated vector
    // `[plant | actuators | controller integrators | filters]`, its vector field, and steps.

    /// The integrated vector's initial value.
    pub fn initial(&self) -> &[f64] {
        &self.x0
    }

    /// How many entries of the integrated vector are the plant's own state.
    pub fn n_plant(&self) -> usize {
        self.nx
    }

    /// The names of the integrated vector's entries: the plant's states, `INPUT_actuator`
    /// for each kinematic input's actuator, then the controller and filter states.
    pub fn state_names(&self) -> Vec<String> {
        let (nx, nu) = (self.nx, self.nu);
        let mut v: Vec<String> = self.names[..nx].to_vec();
        for j in 0..nu {
            if self.kin_slot[j].is_some() {
                v.push(format!("{}_actuator", self.names[nx + j]));
            }
        }
        v.extend(self.names[nx + nu..].iter().cloned());
        v
    }

    /// The units of [`Prepared::state_names`] (`""` where none is known).
    pub fn state_units(&self) -> Vec<String> {
        let (nx, nu) = (self.nx, self.nu);
        let mut v: Vec<String> = self.units[..nx].to_vec();
        for j in 0..nu {
            if self.kin_slot[j].is_some() {
                v.push(self.units[nx + j].clone());
            }
        }
        v.extend(self.units[nx + nu..].iter().cloned());
        v
    }

    /// The model's inputs, in order, with their units.
    pub fn inputs(&self) -> Vec<(String, String)> {
        let r = self.nx..self.nx + self.nu;
        self.names[r.clone()]
            .iter()
            .cloned()
            .zip(self.units[r].iter().cloned())
            .collect()
    }

    /// The nonlinear plant's parameter names and the run's values, in the model's order.
    pub fn plant_params(&self) -> Option<(Vec<String>, Vec<f64>)> {
        match &self.plant {
            Plant::Nonlinear { model, params, .. } => Some((
                model.param_names().iter().map(|s| s.to_string()).collect(),
                params.clone(),
            )),
            Plant::Linear { .. } => None,
        }
    }

    /// The vector field of the closed loop at (t, x).
    pub fn field(&self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), String> {
        let mut scratch = self.scratch()?;
        self.rhs(t, x, dx, &mut scratch)
    }

    /// The inputs applied to the plant at (t, x): an actuator's state, else the command.
    pub fn applied(&self, t: f64, x: &[f64], u: &mut [f64]) {
        self.command(&self.sources(), t, x, u);
        for (j, u) in u.iter_mut().enumerate() {
            if let Some(s) = self.kin_slot[j] {
                *u = x[s];
            }
        }
    }

    /// Advance `x` from `t0` to `t1` with the scenario's method and tolerances (`tol`
    /// replaces its rtol when given), stopping early at a `[[stop]]`: returns the time
    /// reached and the stop's reason when one fired.
    pub fn advance(
        &self,
        t0: f64,
        x: &mut [f64],
        t1: f64,
        tol: Option<f64>,
    ) -> Result<(f64, Option<String>), String> {
        let mut scratch = self.scratch()?;
        let mut rhs = |t: f64, x: &[f64], dx: &mut [f64]| self.rhs(t, x, dx, &mut scratch);
        let mut events = self.stop_events();
        let mut solver = self.solver.clone();
        if let Some(r) = tol {
            solver.rtol = r;
        }
        let sol = solve_with(
            &solver,
            self.method,
            &mut rhs,
            t0,
            x,
            t1,
            &[],
            &mut events,
            &mut |_| {},
        )
        .map_err(|e| format!("the integration failed {e}"))?;
        x.copy_from_slice(&sol.x_end);
        Ok((sol.t_end, sol.events.first().map(|(n, _, _)| n.clone())))
    }
}

/// Integrate with a method and its tolerances.
#[allow(clippy::too_many_arguments)]
fn solve_with(
    solver: &Dopri5,
    method: Method,
    rhs: &mut dyn runtime::integrate::Rhs,
    t0: f64,
    x0: &[f64],
    t1: f64,
    times: &[f64],
    events: &mut [Event<'_>],
    report: &mut dyn FnMut(f64),
) -> Result<runtime::integrate::Solution, IntegrationError> {
    match method {
        Method::Dopri5 => solver.solve(rhs, t0, x0, t1, times, events, report),
        Method::Dop853 => runtime::integrate::Dop853 {
            rtol: solver.rtol,
            atol: solver.atol,
            max_steps: solver.max_steps,
            ..Default::default()
        }
        .solve(rhs, t0, x0, t1, times, events, report),
    }
}

/// The inputs of one evaluation, kept between calls so the vector field allocates nothing,
/// the measurement sources of the run and its bound plant.
struct Scratch<'a> {
    ucmd: Vec<f64>,
    u: Vec<f64>,
    ud: Vec<f64>,
    src: Vec<Source>,
    /// The plant with its parameters bound for the run.
    plant: super::plant::Bound<'a>,
}

/// Where a controller's measurement of a plant state comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Source {
    /// The state itself.
    State,
    /// The state plus its measurement noise of this standard deviation.
    Noisy(f64),
    /// The estimate of a complementary filter, at this slot of the integrated vector.
    Filter(usize),
}
