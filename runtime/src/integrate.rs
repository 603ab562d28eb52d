//! ODE integrators for `ẋ = f(t, x)`: fixed-step classical Runge–Kutta (RK4) and the adaptive
//! Dormand–Prince 5(4) pair with error control, dense output and event location.
//!
//! Which to choose:
//! - **Dormand–Prince** (`Dopri5`) for everything that is not a timing study: it keeps the local
//!   error below `atol + rtol |x|` and takes the small steps the 16000 rpm flywheel's nutation
//!   needs (hundreds of rad/s) only where the motion needs them. Use `rtol = 1e-9` for
//!   reproductions and energy checks. Its dense output (order 4, Hairer's continuous extension)
//!   gives the samples at the requested times and locates events (the wheel falls over) to
//!   `1e-12` in time.
//! - **RK4** (`rk4`) when a fixed step is wanted (a controller running at a fixed rate, an
//!   order-of-convergence study). The step must resolve the fastest mode: h ω ≲ 0.5.
//!
//! A failure (step size underflow, a NaN, a singular mass matrix) is an [`IntegrationError`]
//! carrying the time and the state, never a NaN in the output.

#![allow(clippy::needless_range_loop)] // stage and tableau indices read like the method

use std::fmt;

mod dop853;
mod dop853_coeffs;

pub use dop853::Dop853;

/// Why an integration stopped early.
#[derive(Clone, Debug, PartialEq)]
pub enum IntegrationError {
    /// The right-hand side failed (singular M̄, a NaN in the inputs, …).
    Rhs { t: f64, x: Vec<f64>, message: String },
    /// The step size fell below the minimum: the solution is (nearly) singular here.
    StepSizeUnderflow { t: f64, h: f64, x: Vec<f64> },
    /// A NaN or infinity appeared in the state.
    NonFinite { t: f64, x: Vec<f64> },
    /// More steps than allowed.
    TooManySteps { t: f64, steps: usize, x: Vec<f64> },
}

impl fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let show = |x: &[f64]| {
            x.iter()
                .map(|v| format!("{v:.6e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        match self {
            IntegrationError::Rhs { t, x, message } => {
                write!(f, "at t = {t:.9} s: {message}; state [{}]", show(x))
            }
            IntegrationError::StepSizeUnderflow { t, h, x } => {
                write!(
                    f,
                    "at t = {t:.9} s the step size fell to {h:.3e} s; state [{}]",
                    show(x)
                )
            }
            IntegrationError::NonFinite { t, x } => {
                write!(f, "at t = {t:.9} s the state is not finite: [{}]", show(x))
            }
            IntegrationError::TooManySteps { t, steps, x } => {
                write!(
                    f,
                    "at t = {t:.9} s after {steps} steps the step limit was reached; state [{}]",
                    show(x)
                )
            }
        }
    }
}

impl std::error::Error for IntegrationError {}

/// A right-hand side: `dx = f(t, x)`, or an error message.
pub trait Rhs {
    fn eval(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), String>;
}

impl<F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), String>> Rhs for F {
    fn eval(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), String> {
        self(t, x, dx)
    }
}

/// The length of a vector of `d` entries padded with zeros to whole blocks of [`lincomb`].
pub(crate) fn padded(d: usize) -> usize {
    d.div_ceil(4) * 4
}

/// Up to this many stages enter one linear combination (DOP853's 16).
pub(crate) const MAX_TERMS: usize = 16;

/// `out[i] = init[i] + Σ c k_r[i]` over `terms = [(r, c)]`, summed in the order of `terms`
/// for every component (`init` absent: from +0). Each component sees exactly the operations
/// of the scalar loop `acc += c * k[r][i]`, one multiplication and one addition (no fused
/// multiply-add), so the result is that loop's to the bit; the components go four at a time
/// with the accumulators in registers.
#[inline]
pub(crate) fn lincomb(out: &mut [f64], init: Option<&[f64]>, k: &[Vec<f64>], terms: &[(usize, f64)]) {
    let d = out.len();
    let mut j = 0;
    while j + 4 <= d {
        let mut acc = match init {
            Some(x) => [x[j], x[j + 1], x[j + 2], x[j + 3]],
            None => [0.0; 4],
        };
        for &(r, c) in terms {
            let kr = &k[r][j..j + 4];
            for l in 0..4 {
                acc[l] += c * kr[l];
            }
        }
        out[j..j + 4].copy_from_slice(&acc);
        j += 4;
    }
    for i in j..d {
        let mut acc = init.map_or(0.0, |x| x[i]);
        for &(r, c) in terms {
            acc += c * k[r][i];
        }
        out[i] = acc;
    }
}

fn finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

fn call(f: &mut dyn Rhs, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), IntegrationError> {
    f.eval(t, x, dx).map_err(|message| IntegrationError::Rhs {
        t,
        x: x.to_vec(),
        message,
    })?;
    if !finite(dx) {
        return Err(IntegrationError::Rhs {
            t,
            x: x.to_vec(),
            message: "the right-hand side is not finite".into(),
        });
    }
    Ok(())
}

/// Fixed-step RK4 from `t0` over `n` steps of `h`; `observe(t, x)` sees every step, the
/// initial state included. Returns the final state.
pub fn rk4(
    f: &mut dyn Rhs,
    t0: f64,
    x0: &[f64],
    h: f64,
    n: usize,
    observe: &mut dyn FnMut(f64, &[f64]),
) -> Result<Vec<f64>, IntegrationError> {
    let d = x0.len();
    let mut x = x0.to_vec();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; d],
        vec![0.0; d],
        vec![0.0; d],
        vec![0.0; d],
        vec![0.0; d],
    );
    observe(t0, &x);
    for i in 0..n {
        let t = t0 + i as f64 * h;
        call(f, t, &x, &mut k1)?;
        for j in 0..d {
            tmp[j] = x[j] + 0.5 * h * k1[j];
        }
        call(f, t + 0.5 * h, &tmp, &mut k2)?;
        for j in 0..d {
            tmp[j] = x[j] + 0.5 * h * k2[j];
        }
        call(f, t + 0.5 * h, &tmp, &mut k3)?;
        for j in 0..d {
            tmp[j] = x[j] + h * k3[j];
        }
        call(f, t + h, &tmp, &mut k4)?;
        for j in 0..d {
            x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        if !finite(&x) {
            return Err(IntegrationError::NonFinite { t: t + h, x });
        }
        observe(t0 + (i + 1) as f64 * h, &x);
    }
    Ok(x)
}

// Dormand–Prince 5(4) coefficients (Dormand & Prince 1980; Hairer, Nørsett, Wanner, vol. I).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// 5th-order weights minus the embedded 4th-order ones.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// The error combination as terms of [`lincomb`].
const E_TERMS: [(usize, f64); 7] = [
    (0, E[0]),
    (1, E[1]),
    (2, E[2]),
    (3, E[3]),
    (4, E[4]),
    (5, E[5]),
    (6, E[6]),
];
/// Dense output: y(t + θh) = y + h Σᵢ kᵢ Σⱼ P[i][j] θ^(j+1) (Hairer's order-4 extension, as
/// in Shampine's and SciPy's RK45).
const P: [[f64; 4]; 7] = [
    [
        1.0,
        -8048581381.0 / 2820520608.0,
        8663915743.0 / 2820520608.0,
        -12715105075.0 / 11282082432.0,
    ],
    [0.0, 0.0, 0.0, 0.0],
    [
        0.0,
        131558114200.0 / 32700410799.0,
        -68118460800.0 / 10900136933.0,
        87487479700.0 / 32700410799.0,
    ],
    [
        0.0,
        -1754552775.0 / 470086768.0,
        14199869525.0 / 1410260304.0,
        -10690763975.0 / 1880347072.0,
    ],
    [
        0.0,
        127303824393.0 / 49829197408.0,
        -318862633887.0 / 49829197408.0,
        701980252875.0 / 199316789632.0,
    ],
    [
        0.0,
        -282668133.0 / 205662961.0,
        2019193451.0 / 616988883.0,
        -1453857185.0 / 822651844.0,
    ],
    [
        0.0,
        40617522.0 / 29380423.0,
        -110615467.0 / 29380423.0,
        69997945.0 / 29380423.0,
    ],
];

/// Settings of the adaptive integrator.
#[derive(Clone, Debug)]
pub struct Dopri5 {
    pub rtol: f64,
    pub atol: f64,
    /// Initial step (0: chosen from the problem's scales).
    pub h0: f64,
    pub hmax: f64,
    /// Below this step (relative to |t|) the integration fails with `StepSizeUnderflow`.
    pub hmin_rel: f64,
    pub max_steps: usize,
}

impl Default for Dopri5 {
    fn default() -> Self {
        Dopri5 {
            rtol: 1e-9,
            atol: 1e-12,
            h0: 0.0,
            hmax: f64::INFINITY,
            hmin_rel: 1e-14,
            max_steps: 10_000_000,
        }
    }
}

/// The event function g(t, x).
pub type EventFn<'a> = Box<dyn FnMut(f64, &[f64]) -> f64 + 'a>;

/// An event: `g(t, x)` crossing zero. `terminal` events stop the integration there.
pub struct Event<'a> {
    pub name: String,
    pub g: EventFn<'a>,
    pub terminal: bool,
}

/// Locate a sign change of `ev.g` between `t` (where it is `g0`) and `t_new` by bisection on
/// the dense output `dense`, to 1e-13 relative; returns the time and leaves the state there
/// in `buf`. Shared by every integrator with dense output.
pub(crate) fn locate_event(
    ev: &mut Event<'_>,
    t: f64,
    t_new: f64,
    g0: f64,
    buf: &mut [f64],
    dense: &mut dyn FnMut(f64, &mut [f64]),
) -> f64 {
    let (mut a, mut b) = (t, t_new);
    let mut ga = g0;
    for _ in 0..100 {
        if b - a <= 1e-13 * b.abs().max(1.0) {
            break;
        }
        let m = 0.5 * (a + b);
        dense(m, buf);
        let gm = (ev.g)(m, buf);
        if (gm < 0.0) == (ga < 0.0) && gm != 0.0 {
            a = m;
            ga = gm;
        } else {
            b = m;
        }
    }
    dense(b, buf);
    b
}

/// What an integration produced.
#[derive(Clone, Debug, Default)]
pub struct Solution {
    /// Samples at the requested times (up to a terminal event).
    pub t: Vec<f64>,
    pub x: Vec<Vec<f64>>,
    /// Events that occurred: (name, time, state).
    pub events: Vec<(String, f64, Vec<f64>)>,
    pub steps: usize,
    pub rejected: usize,
    pub evaluations: usize,
    /// Final time reached (the end, or a terminal event).
    pub t_end: f64,
    pub x_end: Vec<f64>,
}

/// One accepted step's dense output, borrowing the step's state and stages (nothing is
/// copied or allocated per step).
struct Step<'a> {
    t: f64,
    h: f64,
    x: &'a [f64],
    k: &'a [Vec<f64>; 7],
}

impl Step<'_> {
    fn dense(&self, t: f64, out: &mut [f64]) {
        let th = (t - self.t) / self.h;
        let pw = [th, th * th, th * th * th, th * th * th * th];
        let mut terms = [(0, 0.0); 7];
        for (i, t) in terms.iter_mut().enumerate() {
            *t = (
                i,
                P[i][0] * pw[0] + P[i][1] * pw[1] + P[i][2] * pw[2] + P[i][3] * pw[3],
            );
        }
        lincomb(out, None, self.k, &terms);
        for (o, xj) in out.iter_mut().zip(self.x) {
            *o = xj + self.h * *o;
        }
    }
}

impl Dopri5 {
    /// Integrate from `t0` to `t_end`, sampling at `times` (increasing, within the interval),
    /// and stopping at the first terminal event. `progress(t)` is called after each step.
    #[allow(clippy::too_many_arguments)]
    /// Integrate `f` from `(t0, x0)` to `t_end` with no sample times, events or progress: the
    /// short form of [`Dopri5::solve`]. With `Dopri5::default()` the tolerances are
    /// `rollgen simulate`'s defaults (rtol 1e-9, atol 1e-12), so a crate and a scenario with no
    /// `[integrator]` section give the same trajectory.
    pub fn run(
        &self,
        f: &mut dyn Rhs,
        t0: f64,
        x0: &[f64],
        t_end: f64,
    ) -> Result<Solution, IntegrationError> {
        self.solve(f, t0, x0, t_end, &[], &mut [], &mut |_| {})
    }

    pub fn solve(
        &self,
        f: &mut dyn Rhs,
        t0: f64,
        x0: &[f64],
        t_end: f64,
        times: &[f64],
        events: &mut [Event<'_>],
        progress: &mut dyn FnMut(f64),
    ) -> Result<Solution, IntegrationError> {
        if !finite(x0) {
            return Err(IntegrationError::NonFinite {
                t: t0,
                x: x0.to_vec(),
            });
        }
        let mut run = Dopri5Run::start(self, f, t0, x0, t_end, times, events)?;
        while run.t < t_end {
            run.check_step(t_end)?;
            run.stages()?;
            let err = run.error();
            if !err.is_finite() {
                // A NaN in a stage: shrink hard and retry.
                run.sol.rejected += 1;
                run.h *= 0.1;
                run.err_fail = true;
                continue;
            }
            if err > 1.0 {
                run.sol.rejected += 1;
                run.h *= (0.9 * err.powf(-0.2)).max(0.2);
                run.err_fail = true;
                continue;
            }
            // Accepted.
            run.sol.steps += 1;
            let t_new = run.t + run.h;
            let stop = run.step_events(events, t_new);
            let t_stop = stop.map_or(t_new, |(ts, _)| ts);
            run.step_samples(times, t_stop);
            if let Some((ts, _)) = stop {
                return Ok(run.stop_at(ts));
            }
            let d = run.d;
            if !finite(&run.x_new[..d]) {
                return Err(IntegrationError::NonFinite {
                    t: t_new,
                    x: run.x_new[..d].to_vec(),
                });
            }
            run.advance(t_new);
            progress(run.t);
            run.next_h(err);
        }
        Ok(run.finish())
    }

    /// The initial step (Hairer's heuristic, simplified) from the state `x` and its rate `k0`.
    fn initial_step(&self, t0: f64, t_end: f64, x: &[f64], k0: &[f64]) -> f64 {
        let d = k0.len();
        let scale = |x: &[f64], i: usize| self.atol + self.rtol * x[i].abs();
        let d0 = (0..d).map(|i| (x[i] / scale(x, i)).powi(2)).sum::<f64>().sqrt() / (d as f64).sqrt();
        let d1 = (0..d).map(|i| (k0[i] / scale(x, i)).powi(2)).sum::<f64>().sqrt() / (d as f64).sqrt();
        let h = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h.min(t_end - t0).min(self.hmax)
    }
}

/// The state of one [`Dopri5::solve`], shared by its phases: the current point, the step,
/// the stages and buffers, and the solution so far.
struct Dopri5Run<'a> {
    opts: &'a Dopri5,
    f: &'a mut dyn Rhs,
    d: usize,
    t: f64,
    h: f64,
    x: Vec<f64>,
    k: [Vec<f64>; 7],
    sol: Solution,
    next_sample: usize,
    g_prev: Vec<f64>,
    xs: Vec<f64>,
    x_new: Vec<f64>,
    es: Vec<f64>,
    /// Whether the last attempt was rejected (no increase of the step right after).
    err_fail: bool,
}

impl<'a> Dopri5Run<'a> {
    /// The first stage, the initial step, the events' initial values and the samples at `t0`.
    fn start(
        opts: &'a Dopri5,
        f: &'a mut dyn Rhs,
        t0: f64,
        x0: &[f64],
        t_end: f64,
        times: &[f64],
        events: &mut [Event<'_>],
    ) -> Result<Dopri5Run<'a>, IntegrationError> {
        let d = x0.len();
        let mut sol = Solution::default();
        // The stages and states are kept padded with zeros to whole blocks of `lincomb`; the
        // right-hand side, the error norm, events and samples see the first `d` entries.
        let dp = padded(d);
        let mut x = x0.to_vec();
        x.resize(dp, 0.0);
        let t = t0;
        let mut k: [Vec<f64>; 7] = std::array::from_fn(|_| vec![0.0; dp]);
        call(f, t, &x[..d], &mut k[0][..d])?;
        sol.evaluations += 1;
        let h = if opts.h0 > 0.0 {
            opts.h0
        } else {
            opts.initial_step(t0, t_end, &x[..d], &k[0][..d])
        };
        let mut next_sample = 0usize;
        let g_prev: Vec<f64> = events.iter_mut().map(|e| (e.g)(t, &x[..d])).collect();
        while next_sample < times.len() && times[next_sample] <= t0 {
            sol.t.push(times[next_sample]);
            sol.x.push(x[..d].to_vec());
            next_sample += 1;
        }
        Ok(Dopri5Run {
            opts,
            f,
            d,
            t,
            h,
            x,
            k,
            sol,
            next_sample,
            g_prev,
            xs: vec![0.0; dp],
            x_new: vec![0.0; dp],
            es: vec![0.0; dp],
            err_fail: false,
        })
    }

    /// The step limit, then `h` cut to the end and to `hmax` and checked against the
    /// minimum step.
    fn check_step(&mut self, t_end: f64) -> Result<(), IntegrationError> {
        let (t, d) = (self.t, self.d);
        if self.sol.steps + self.sol.rejected >= self.opts.max_steps {
            return Err(IntegrationError::TooManySteps {
                t,
                steps: self.sol.steps,
                x: self.x[..d].to_vec(),
            });
        }
        self.h = self.h.min(t_end - t).min(self.opts.hmax);
        let hmin = self.opts.hmin_rel * t.abs().max(1.0);
        if self.h < hmin {
            return Err(IntegrationError::StepSizeUnderflow {
                t,
                h: self.h,
                x: self.x[..d].to_vec(),
            });
        }
        Ok(())
    }

    /// The six stages after the first, the last at the 5th-order solution.
    fn stages(&mut self) -> Result<(), IntegrationError> {
        let (t, h, d) = (self.t, self.h, self.d);
        // Each stage state x + Σ (h a_sr) k_r: `lincomb` does per component exactly the
        // scalar loop's operations, in its order.
        for s in 1..7 {
            let mut terms = [(0, 0.0); 6];
            for (r, a) in A[s].iter().take(s).enumerate() {
                terms[r] = (r, h * a);
            }
            lincomb(&mut self.xs, Some(&self.x), &self.k, &terms[..s]);
            call(self.f, t + C[s] * h, &self.xs[..d], &mut self.k[s][..d])?;
            self.sol.evaluations += 1;
        }
        Ok(())
    }

    /// The new state and the RMS norm of the error estimate.
    fn error(&mut self) -> f64 {
        let (h, d) = (self.h, self.d);
        // The 7th stage is evaluated at the 5th-order solution (FSAL).
        self.x_new.copy_from_slice(&self.xs);
        lincomb(&mut self.es, None, &self.k, &E_TERMS);
        let (x, x_new, es) = (&self.x, &self.x_new, &self.es);
        let mut err = 0.0;
        for j in 0..d {
            let sc = self.opts.atol + self.opts.rtol * x[j].abs().max(x_new[j].abs());
            err += (h * es[j] / sc).powi(2);
        }
        (err / d as f64).sqrt()
    }

    /// The accepted step's dense output.
    fn step(&self) -> Step<'_> {
        Step {
            t: self.t,
            h: self.h,
            x: &self.x[..self.d],
            k: &self.k,
        }
    }

    /// Events on the dense output of the accepted step ending at `t_new`; returns the earliest
    /// terminal one (time, index).
    fn step_events(&mut self, events: &mut [Event<'_>], t_new: f64) -> Option<(f64, usize)> {
        let d = self.d;
        let mut stop: Option<(f64, usize)> = None;
        for (ie, ev) in events.iter_mut().enumerate() {
            let g1 = (ev.g)(t_new, &self.x_new[..d]);
            let g0 = self.g_prev[ie];
            if (g0 < 0.0 && g1 >= 0.0) || (g0 > 0.0 && g1 <= 0.0) {
                let mut buf = vec![0.0; d];
                let step = self.step();
                let b = locate_event(ev, self.t, t_new, g0, &mut buf, &mut |m, y| step.dense(m, y));
                self.sol.events.push((ev.name.clone(), b, buf.clone()));
                if ev.terminal && stop.is_none_or(|(ts, _)| b < ts) {
                    stop = Some((b, ie));
                }
            }
            self.g_prev[ie] = g1;
        }
        stop
    }

    /// The samples of the accepted step up to `t_stop`.
    fn step_samples(&mut self, times: &[f64], t_stop: f64) {
        while self.next_sample < times.len() && times[self.next_sample] <= t_stop {
            let mut row = vec![0.0; self.d];
            self.step().dense(times[self.next_sample], &mut row);
            self.sol.t.push(times[self.next_sample]);
            self.sol.x.push(row);
            self.next_sample += 1;
        }
    }

    /// The solution ending at the terminal event at `ts`.
    fn stop_at(mut self, ts: f64) -> Solution {
        let mut end = vec![0.0; self.d];
        self.step().dense(ts, &mut end);
        self.sol.t_end = ts;
        self.sol.x_end = end;
        self.sol
    }

    /// Move to the accepted step's end `t_new`.
    fn advance(&mut self, t_new: f64) {
        self.t = t_new;
        self.x.copy_from_slice(&self.x_new);
        // First same as last: the last stage is the next step's first.
        self.k.swap(0, 6);
    }

    /// Step size for the next step (no increase right after a rejection).
    fn next_h(&mut self, err: f64) {
        let fac = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        self.h *= if self.err_fail { fac.min(1.0) } else { fac };
        self.err_fail = false;
    }

    /// The solution ending at `t_end`, reached.
    fn finish(mut self) -> Solution {
        self.sol.t_end = self.t;
        self.x.truncate(self.d);
        self.sol.x_end = self.x;
        self.sol
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn oscillator(_t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), String> {
        dx[0] = x[1];
        dx[1] = -x[0];
        Ok(())
    }

    #[test]
    fn rk4_converges_with_order_four() {
        let mut errs = Vec::new();
        for n in [50usize, 100, 200] {
            let h = 2.0 / n as f64;
            let x = rk4(&mut oscillator, 0.0, &[1.0, 0.0], h, n, &mut |_, _| {}).unwrap();
            errs.push((x[0] - 2.0f64.cos()).abs());
        }
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!((order - 4.0).abs() < 0.1, "observed order {order}");
        }
    }

    #[test]
    fn dopri5_meets_its_tolerance_and_dense_output_is_accurate() {
        for rtol in [1e-6, 1e-9, 1e-12] {
            let s = Dopri5 {
                rtol,
                atol: rtol * 1e-3,
                ..Default::default()
            };
            let times: Vec<f64> = (0..=100).map(|i| i as f64 * 0.1).collect();
            let sol = s
                .solve(
                    &mut oscillator,
                    0.0,
                    &[1.0, 0.0],
                    10.0,
                    &times,
                    &mut [],
                    &mut |_| {},
                )
                .unwrap();
            let worst = sol
                .t
                .iter()
                .zip(&sol.x)
                .map(|(t, x)| (x[0] - t.cos()).abs().max((x[1] + t.sin()).abs()))
                .fold(0.0, f64::max);
            // Global error over 1.6 periods stays within a small multiple of the tolerance.
            assert!(worst < 50.0 * rtol, "rtol {rtol}: worst error {worst}");
        }
    }

    #[test]
    fn events_are_located_on_the_dense_output() {
        let s = Dopri5::default();
        let mut ev = [Event {
            name: "x = 0".into(),
            g: Box::new(|_, x: &[f64]| x[0]),
            terminal: true,
        }];
        let sol = s
            .solve(&mut oscillator, 0.0, &[1.0, 0.0], 10.0, &[], &mut ev, &mut |_| {})
            .unwrap();
        assert_eq!(sol.events.len(), 1);
        assert!(
            (sol.t_end - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
            "{}",
            sol.t_end
        );
    }

    #[test]
    fn failures_carry_time_and_state() {
        let mut blow_up = |t: f64, x: &[f64], dx: &mut [f64]| -> Result<(), String> {
            if t > 0.5 {
                return Err("mass matrix singular".into());
            }
            dx[0] = x[0];
            Ok(())
        };
        let e = Dopri5::default()
            .solve(&mut blow_up, 0.0, &[1.0], 1.0, &[], &mut [], &mut |_| {})
            .unwrap_err();
        match e {
            IntegrationError::Rhs { t, message, .. } => {
                assert!(t > 0.5 && message.contains("singular"));
            }
            other => panic!("{other}"),
        }
        // ẋ = x² from 1 blows up at t = 1: the step size underflows before.
        let mut sq = |_t: f64, x: &[f64], dx: &mut [f64]| -> Result<(), String> {
            dx[0] = x[0] * x[0];
            Ok(())
        };
        let e = Dopri5::default()
            .solve(&mut sq, 0.0, &[1.0], 2.0, &[], &mut [], &mut |_| {})
            .unwrap_err();
        assert!(
            matches!(e, IntegrationError::StepSizeUnderflow { t, .. } | IntegrationError::NonFinite { t, .. } | IntegrationError::Rhs { t, .. } if t <= 1.0 + 1e-6),
            "{e}"
        );
    }
}
