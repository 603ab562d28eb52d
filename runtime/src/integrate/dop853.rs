//! Dormand–Prince 8(5,3), "DOP853" (Hairer, Nørsett & Wanner, vol. I; Hairer's `dop853.f`),
//! as SciPy's `DOP853` steps it: 12 stages and an FSAL stage, the error estimate combining
//! the embedded 5th- and 3rd-order solutions, SciPy's step-size controller (safety 0.9,
//! factors in [0.2, 10], exponent −1/8, no growth after a rejection), and the order-7 dense
//! output from three extra stages, evaluated only on steps that carry a sample or an event.
//! At tight tolerances it takes far fewer steps than Dormand–Prince 5(4).

#![allow(clippy::needless_range_loop)] // stage and tableau indices read like the method

use super::dop853_coeffs::{A, B, C, D, E3, E5, N_STAGES, N_STAGES_EXTENDED};
use super::{call, finite, lincomb, Event, IntegrationError, Rhs, Solution, MAX_TERMS};

const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
const ERROR_EXPONENT: f64 = -1.0 / 8.0;

/// Settings of the eighth-order integrator (the same as [`super::Dopri5`]'s).
#[derive(Clone, Debug)]
pub struct Dop853 {
    pub rtol: f64,
    pub atol: f64,
    /// Initial step (0: chosen from the problem's scales).
    pub h0: f64,
    pub hmax: f64,
    /// Below this step (relative to |t|) the integration fails with `StepSizeUnderflow`.
    pub hmin_rel: f64,
    pub max_steps: usize,
}

impl Default for Dop853 {
    fn default() -> Self {
        Dop853 {
            rtol: 1e-9,
            atol: 1e-12,
            h0: 0.0,
            hmax: f64::INFINITY,
            hmin_rel: 1e-14,
            max_steps: 10_000_000,
        }
    }
}

/// The interpolant of one accepted step: y(t_old + x h) = y_old + x (F0 + (1 − x)(F1 + x (F2 +
/// (1 − x)(F3 + x (F4 + (1 − x)(F5 + x F6)))))).
struct Dense {
    t_old: f64,
    h: f64,
    y_old: Vec<f64>,
    f: [Vec<f64>; 7],
}

impl Dense {
    fn eval(&self, t: f64, out: &mut [f64]) {
        let x = (t - self.t_old) / self.h;
        for i in 0..out.len() {
            let mut y = 0.0;
            for (k, fk) in self.f.iter().rev().enumerate() {
                y += fk[i];
                y *= if k % 2 == 0 { x } else { 1.0 - x };
            }
            out[i] = y + self.y_old[i];
        }
    }
}

/// A row of the tableau without its zero weights, as [`lincomb`] terms: leaving them out is
/// exact, because a sum that starts at +0 is never −0 (a sum of two numbers is −0 only when
/// both are), so adding the ±0 of a zero weight would change nothing (the stages are finite).
#[derive(Clone, Copy)]
struct Weights {
    terms: [(usize, f64); MAX_TERMS],
    n: usize,
}

impl Weights {
    fn of(w: &[f64]) -> Weights {
        let mut terms = [(0, 0.0); MAX_TERMS];
        let mut n = 0;
        for (j, &wj) in w.iter().enumerate() {
            if wj != 0.0 {
                terms[n] = (j, wj);
                n += 1;
            }
        }
        Weights { terms, n }
    }
}

/// The tableau's rows as [`Weights`], built once.
struct Tableau {
    a: [Weights; N_STAGES_EXTENDED],
    b: Weights,
    e5: Weights,
    e3: Weights,
    d: [Weights; 4],
}

fn tableau() -> &'static Tableau {
    static T: std::sync::OnceLock<Tableau> = std::sync::OnceLock::new();
    T.get_or_init(|| Tableau {
        a: std::array::from_fn(|s| Weights::of(&A[s])),
        b: Weights::of(&B),
        e5: Weights::of(&E5),
        e3: Weights::of(&E3),
        d: std::array::from_fn(|r| Weights::of(&D[r])),
    })
}

/// `acc = Σ_j w_j k_j`, in stage order.
#[inline]
fn combine(acc: &mut [f64], k: &[Vec<f64>], w: &Weights) {
    lincomb(acc, None, k, &w.terms[..w.n]);
}

/// A stage's state `ys = x + (Σ_j a_j k_j) h`.
#[inline]
fn stage_state(ys: &mut [f64], acc: &mut [f64], x: &[f64], k: &[Vec<f64>], a: &Weights, h: f64) {
    combine(acc, k, a);
    for ((y, xi), ai) in ys.iter_mut().zip(x).zip(acc.iter()) {
        *y = xi + ai * h;
    }
}

/// The root-mean-square norm.
fn rms(v: impl Iterator<Item = f64>, n: usize) -> f64 {
    (v.map(|x| x * x).sum::<f64>() / n as f64).sqrt()
}

impl Dop853 {
    /// SciPy's `select_initial_step` for an error estimator of order 7.
    fn initial_step(
        &self,
        f: &mut dyn Rhs,
        t0: f64,
        x0: &[f64],
        f0: &[f64],
        t_end: f64,
        evaluations: &mut usize,
    ) -> Result<f64, IntegrationError> {
        let d = x0.len();
        let span = t_end - t0;
        let scale: Vec<f64> = x0.iter().map(|x| self.atol + x.abs() * self.rtol).collect();
        let d0 = rms((0..d).map(|i| x0[i] / scale[i]), d);
        let d1 = rms((0..d).map(|i| f0[i] / scale[i]), d);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(span);
        let x1: Vec<f64> = (0..d).map(|i| x0[i] + h0 * f0[i]).collect();
        let mut f1 = vec![0.0; d];
        call(f, t0 + h0, &x1, &mut f1)?;
        *evaluations += 1;
        let d2 = rms((0..d).map(|i| (f1[i] - f0[i]) / scale[i]), d) / h0;
        let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / 8.0)
        };
        Ok((100.0 * h0).min(h1).min(span).min(self.hmax))
    }

    /// Integrate from `t0` to `t_end`, sampling at `times` (increasing, within the interval),
    /// and stopping at the first terminal event; as [`super::Dopri5::solve`].
    #[allow(clippy::too_many_arguments)]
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
        let mut run = Run::start(self, f, t0, x0, t_end, times, events)?;
        while run.t < t_end {
            // Attempt steps until one is accepted.
            let (t_new, hs) = run.attempt(t_end)?;
            run.sol.steps += 1;
            let d = run.d;
            if !finite(&run.x_new[..d]) {
                return Err(IntegrationError::NonFinite {
                    t: t_new,
                    x: run.x_new[..d].to_vec(),
                });
            }
            // Events, then samples: both need the dense output, built (into the buffers kept
            // between steps) only when asked.
            run.built = false;
            let stop = run.step_events(events, t_new, hs)?;
            let t_stop = stop.map_or(t_new, |(ts, _)| ts);
            run.step_samples(times, t_new, hs, t_stop)?;
            if let Some((ts, _)) = stop {
                return Ok(run.stop_at(ts));
            }
            run.advance(t_new);
            progress(run.t);
        }
        Ok(run.finish())
    }
}

/// The state of one [`Dop853::solve`], shared by its phases: the current point, the step,
/// the stages and the buffers kept between steps, and the solution so far.
struct Run<'a> {
    opts: &'a Dop853,
    f: &'a mut dyn Rhs,
    tab: &'static Tableau,
    d: usize,
    t: f64,
    h: f64,
    x: Vec<f64>,
    k: Vec<Vec<f64>>,
    sol: Solution,
    next_sample: usize,
    g_prev: Vec<f64>,
    ys: Vec<f64>,
    x_new: Vec<f64>,
    acc: Vec<f64>,
    acc3: Vec<f64>,
    buf: Vec<f64>,
    dense: Dense,
    /// Whether `dense` holds the current step's interpolant.
    built: bool,
}

impl<'a> Run<'a> {
    /// The first stage, the initial step, the events' initial values and the samples at `t0`.
    fn start(
        opts: &'a Dop853,
        f: &'a mut dyn Rhs,
        t0: f64,
        x0: &[f64],
        t_end: f64,
        times: &[f64],
        events: &mut [Event<'_>],
    ) -> Result<Run<'a>, IntegrationError> {
        let d = x0.len();
        let mut sol = Solution::default();
        // Stages and states padded with zeros to whole blocks of `lincomb` (as in Dopri5).
        let dp = super::padded(d);
        let tab = tableau();
        let mut x = x0.to_vec();
        x.resize(dp, 0.0);
        let t = t0;
        let mut k: Vec<Vec<f64>> = vec![vec![0.0; dp]; N_STAGES_EXTENDED];
        call(f, t, &x[..d], &mut k[0][..d])?;
        sol.evaluations += 1;
        let h = if opts.h0 > 0.0 {
            opts.h0.min(t_end - t0)
        } else {
            opts.initial_step(f, t0, &x[..d], &k[0][..d], t_end, &mut sol.evaluations)?
        };
        let mut next_sample = 0usize;
        let g_prev: Vec<f64> = events.iter_mut().map(|e| (e.g)(t, &x[..d])).collect();
        while next_sample < times.len() && times[next_sample] <= t0 {
            sol.t.push(times[next_sample]);
            sol.x.push(x[..d].to_vec());
            next_sample += 1;
        }
        let ys = vec![0.0; dp];
        let x_new = vec![0.0; dp];
        let (acc, acc3, buf) = (vec![0.0; dp], vec![0.0; dp], vec![0.0; d]);
        let dense = Dense {
            t_old: t,
            h: 0.0,
            y_old: vec![0.0; dp],
            f: std::array::from_fn(|_| vec![0.0; dp]),
        };
        Ok(Run {
            opts,
            f,
            tab,
            d,
            t,
            h,
            x,
            k,
            sol,
            next_sample,
            g_prev,
            ys,
            x_new,
            acc,
            acc3,
            buf,
            dense,
            built: false,
        })
    }

    /// Attempt steps from `t` until one is accepted; returns its end and its size, with `h`
    /// set for the next step.
    fn attempt(&mut self, t_end: f64) -> Result<(f64, f64), IntegrationError> {
        let mut rejected = false;
        loop {
            self.check_step()?;
            let mut t_new = self.t + self.h;
            if t_new > t_end {
                t_new = t_end;
            }
            let hs = t_new - self.t;
            self.stages(hs)?;
            let err = self.error(hs);
            if !err.is_finite() {
                // A NaN in a stage: shrink hard and retry.
                self.sol.rejected += 1;
                self.h = hs * 0.1;
                rejected = true;
                continue;
            }
            if err < 1.0 {
                let mut factor = if err == 0.0 {
                    MAX_FACTOR
                } else {
                    MAX_FACTOR.min(SAFETY * err.powf(ERROR_EXPONENT))
                };
                if rejected {
                    factor = factor.min(1.0);
                }
                self.h = hs * factor;
                break Ok((t_new, hs));
            }
            self.sol.rejected += 1;
            self.h = hs * MIN_FACTOR.max(SAFETY * err.powf(ERROR_EXPONENT));
            rejected = true;
        }
    }

    /// The step limit, then `h` capped at `hmax` and checked against the minimum step.
    fn check_step(&mut self) -> Result<(), IntegrationError> {
        let (t, d) = (self.t, self.d);
        if self.sol.steps + self.sol.rejected >= self.opts.max_steps {
            return Err(IntegrationError::TooManySteps {
                t,
                steps: self.sol.steps,
                x: self.x[..d].to_vec(),
            });
        }
        self.h = self.h.min(self.opts.hmax);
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

    /// The stages of a step of size `hs`, the 8th-order solution `x_new` and the FSAL stage.
    fn stages(&mut self, hs: f64) -> Result<(), IntegrationError> {
        let (t, d, tab) = (self.t, self.d, self.tab);
        let k = &mut self.k;
        for s in 1..N_STAGES {
            stage_state(&mut self.ys, &mut self.acc, &self.x, &k[..s], &tab.a[s], hs);
            let (_, rest) = k.split_at_mut(s);
            call(self.f, t + C[s] * hs, &self.ys[..d], &mut rest[0][..d])?;
            self.sol.evaluations += 1;
        }
        combine(&mut self.acc, &k[..N_STAGES], &tab.b);
        for i in 0..d {
            self.x_new[i] = self.x[i] + hs * self.acc[i];
        }
        // The FSAL stage, f(t + h, y_new).
        {
            let (_, rest) = k.split_at_mut(N_STAGES);
            call(self.f, t + hs, &self.x_new[..d], &mut rest[0][..d])?;
            self.sol.evaluations += 1;
        }
        Ok(())
    }

    /// The error: the 5th-order estimate, tempered by the 3rd-order one.
    fn error(&mut self, hs: f64) -> f64 {
        let (d, tab, k) = (self.d, self.tab, &self.k);
        let (acc, acc3) = (&mut self.acc, &mut self.acc3);
        let (x, x_new) = (&self.x, &self.x_new);
        combine(acc, &k[..=N_STAGES], &tab.e5);
        combine(acc3, &k[..=N_STAGES], &tab.e3);
        let (mut e5, mut e3) = (0.0, 0.0);
        for i in 0..d {
            let sc = self.opts.atol + x[i].abs().max(x_new[i].abs()) * self.opts.rtol;
            let (a5, a3) = (acc[i], acc3[i]);
            e5 += (a5 / sc) * (a5 / sc);
            e3 += (a3 / sc) * (a3 / sc);
        }
        if e5 == 0.0 && e3 == 0.0 {
            0.0
        } else {
            hs.abs() * e5 / ((e5 + 0.01 * e3) * d as f64).sqrt()
        }
    }

    /// The dense output of the accepted step of size `hs` (its three extra stages and the
    /// interpolant's coefficients), built once per step.
    fn ensure_dense(&mut self, hs: f64) -> Result<(), IntegrationError> {
        if self.built {
            return Ok(());
        }
        let (t, d, tab) = (self.t, self.d, self.tab);
        let (k, x, x_new) = (&mut self.k, &self.x, &self.x_new);
        for s in N_STAGES + 1..N_STAGES_EXTENDED {
            stage_state(&mut self.ys, &mut self.acc, x, &k[..s], &tab.a[s], hs);
            let (_, rest) = k.split_at_mut(s);
            call(self.f, t + C[s] * hs, &self.ys[..d], &mut rest[0][..d])?;
            self.sol.evaluations += 1;
        }
        let fv = &mut self.dense.f;
        for i in 0..d {
            let dy = x_new[i] - x[i];
            fv[0][i] = dy;
            fv[1][i] = hs * k[0][i] - dy;
            fv[2][i] = 2.0 * dy - hs * (k[N_STAGES][i] + k[0][i]);
        }
        for r in 0..4 {
            combine(&mut fv[3 + r], k, &tab.d[r]);
            for v in fv[3 + r].iter_mut() {
                *v *= hs;
            }
        }
        self.dense.t_old = t;
        self.dense.h = hs;
        self.dense.y_old.copy_from_slice(x);
        self.built = true;
        Ok(())
    }

    /// Locate the events of the accepted step ending at `t_new`; returns the earliest
    /// terminal one (time, index).
    fn step_events(
        &mut self,
        events: &mut [Event<'_>],
        t_new: f64,
        hs: f64,
    ) -> Result<Option<(f64, usize)>, IntegrationError> {
        let d = self.d;
        let mut stop: Option<(f64, usize)> = None;
        for (ie, ev) in events.iter_mut().enumerate() {
            let g1 = (ev.g)(t_new, &self.x_new[..d]);
            let g0 = self.g_prev[ie];
            if (g0 < 0.0 && g1 >= 0.0) || (g0 > 0.0 && g1 <= 0.0) {
                self.ensure_dense(hs)?;
                let dn = &self.dense;
                let b = super::locate_event(ev, self.t, t_new, g0, &mut self.buf, &mut |m, y| dn.eval(m, y));
                self.sol.events.push((ev.name.clone(), b, self.buf.clone()));
                if ev.terminal && stop.is_none_or(|(ts, _)| b < ts) {
                    stop = Some((b, ie));
                }
            }
            self.g_prev[ie] = g1;
        }
        Ok(stop)
    }

    /// The samples of the accepted step ending at `t_new`, up to `t_stop`.
    fn step_samples(
        &mut self,
        times: &[f64],
        t_new: f64,
        hs: f64,
        t_stop: f64,
    ) -> Result<(), IntegrationError> {
        let d = self.d;
        while self.next_sample < times.len() && times[self.next_sample] <= t_stop {
            let ts = times[self.next_sample];
            if ts == t_new {
                self.buf.copy_from_slice(&self.x_new[..d]);
            } else {
                self.ensure_dense(hs)?;
                self.dense.eval(ts, &mut self.buf);
            }
            self.sol.t.push(ts);
            self.sol.x.push(self.buf.clone());
            self.next_sample += 1;
        }
        Ok(())
    }

    /// The solution ending at the terminal event at `ts`.
    fn stop_at(mut self, ts: f64) -> Solution {
        debug_assert!(self.built, "an event built it");
        self.dense.eval(ts, &mut self.buf);
        self.sol.t_end = ts;
        self.sol.x_end = self.buf;
        self.sol
    }

    /// Move to the accepted step's end `t_new`.
    fn advance(&mut self, t_new: f64) {
        self.t = t_new;
        self.x.copy_from_slice(&self.x_new);
        // First same as last: the last stage is the next step's first (a swap, no copy; the
        // slot swapped out is recomputed before it is read).
        self.k.swap(0, N_STAGES);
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
    fn the_tableau_satisfies_its_order_conditions() {
        // Σ b = 1, Σ_j a_sj = c_s, and the quadrature conditions Σ b c^(q−1) = 1/q up to 8.
        assert!((B.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        for s in 0..N_STAGES_EXTENDED {
            assert!((A[s].iter().sum::<f64>() - C[s]).abs() < 1e-14, "row {s}");
        }
        for q in 1..=8 {
            let v: f64 = (0..N_STAGES).map(|j| B[j] * C[j].powi(q - 1)).sum();
            assert!((v - 1.0 / q as f64).abs() < 1e-14, "order condition {q}");
        }
        // The error estimators vanish on constants.
        assert!(E5.iter().sum::<f64>().abs() < 1e-15 && E3.iter().sum::<f64>().abs() < 1e-15);
    }

    #[test]
    fn it_meets_its_tolerance_in_few_steps_and_samples_to_order_seven() {
        for rtol in [1e-6, 1e-9, 1e-12] {
            let s = Dop853 {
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
            assert!(worst < 50.0 * rtol, "rtol {rtol}: worst error {worst}");
            let dp5 = super::super::Dopri5 {
                rtol,
                atol: rtol * 1e-3,
                ..Default::default()
            }
            .solve(&mut oscillator, 0.0, &[1.0, 0.0], 10.0, &[], &mut [], &mut |_| {})
            .unwrap();
            if rtol <= 1e-9 {
                assert!(
                    sol.steps * 3 < dp5.steps,
                    "rtol {rtol}: {} steps vs {}",
                    sol.steps,
                    dp5.steps
                );
            }
        }
    }

    #[test]
    fn fixed_steps_converge_with_order_eight() {
        // y' = y on [0, 4] with the step forced (h0 = h, rtol huge so that every step is
        // accepted and not grown beyond hmax); h = 1, 1/2, 1/4 (smaller steps reach rounding).
        let mut errs = Vec::new();
        for n in [4usize, 8, 16] {
            let h = 4.0 / n as f64;
            let s = Dop853 {
                rtol: 1e3,
                atol: 1e3,
                h0: h,
                hmax: h,
                ..Default::default()
            };
            let mut exp = |_t: f64, x: &[f64], dx: &mut [f64]| -> Result<(), String> {
                dx[0] = x[0];
                Ok(())
            };
            let sol = s
                .solve(&mut exp, 0.0, &[1.0], 4.0, &[], &mut [], &mut |_| {})
                .unwrap();
            assert_eq!(sol.steps, n);
            errs.push((sol.x_end[0] - 4.0f64.exp()).abs());
        }
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!((7.5..8.5).contains(&order), "observed order {order}");
        }
    }

    #[test]
    fn events_are_located_on_the_dense_output() {
        let mut ev = [Event {
            name: "x = 0".into(),
            g: Box::new(|_, x: &[f64]| x[0]),
            terminal: true,
        }];
        let sol = Dop853::default()
            .solve(&mut oscillator, 0.0, &[1.0, 0.0], 10.0, &[], &mut ev, &mut |_| {})
            .unwrap();
        assert_eq!(sol.events.len(), 1);
        assert!(
            (sol.t_end - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
            "{}",
            sol.t_end
        );
    }
}
