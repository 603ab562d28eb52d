//! Figures of the linear models (`[linear.NAME]`) at the parameter values: the Bode plot and
//! the step response of every input–output pair, the pole–zero map of every model and, given
//! a sweep (`rollgen analyze --sweep`), the root locus over the swept parameter.
//!
//! In: a derived [`System`] and its [`LinearAnalysis`]. The numbers come from the realisation
//! the analyses use (`Analysis::a … d`: with `input_rate = "keep"` the state `x − E u`, with
//! `"neglect"` the `E u̇` term dropped, as `numeric_analysis` does), evaluated by the `expr`
//! evaluator; the zeros are the roots of the exact transfer functions' numerators (a DAG-form
//! model has no exact transfer functions: its zeros are taken numerically, by the determinant
//! lemma on A, B, C, D). Out: `PREFIX{spec}_{linear}_bode_{input}_{output}`, `_step_…`,
//! `_pzmap` and `_locus`, each as SVG and PNG through [`OutDir`], each with its caption.

mod bode;
mod draw;
mod locus;
mod pzmap;
mod step;
#[cfg(test)]
mod tests;

pub use bode::{freq_response, omega_grid, unwrap_degrees};
pub use step::{dc_gain, step_response, Step};

use crate::output::OutDir;
use expr::Bindings;
use nalgebra::{Complex, DMatrix};
use rollgen_derive::analysis::Analysis;
use rollgen_derive::control::{self, Sweep};
use rollgen_derive::{LinearAnalysis, System};
use std::path::PathBuf;

/// A linear model's realisation at the parameter values, with its poles and zeros.
#[derive(Clone, Debug)]
pub struct Model {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    /// Eigenvalues of A.
    pub poles: Vec<Complex<f64>>,
    /// The zeros of the transfer function from input `i` to output `o`: `zeros[o][i]`.
    pub zeros: Vec<Vec<Vec<Complex<f64>>>>,
}

impl Model {
    /// The model from numeric matrices, its zeros by the determinant lemma
    /// `c adj(sI − A) b + d det(sI − A) = det(sI − A + b c) − (1 − d) det(sI − A)`.
    pub fn new(mats: [DMatrix<f64>; 4], inputs: Vec<String>, outputs: Vec<String>) -> Result<Model, String> {
        let [a, b, c, d] = mats;
        let n = a.nrows();
        let shapes_ok = a.ncols() == n
            && b.nrows() == n
            && c.ncols() == n
            && d.shape() == (c.nrows(), b.ncols())
            && inputs.len() == b.ncols()
            && outputs.len() == c.nrows();
        if !shapes_ok {
            return Err("the matrices A, B, C, D and the names do not fit together".into());
        }
        if [&a, &b, &c, &d].iter().any(|m| m.iter().any(|x| !x.is_finite())) {
            return Err("an entry of A, B, C or D is not finite".into());
        }
        let poles = control::eigenvalues(&a);
        let zeros = (0..c.nrows())
            .map(|o| {
                (0..b.ncols())
                    .map(|i| numeric_zeros(&a, &b, &c, &d, o, i))
                    .collect()
            })
            .collect();
        Ok(Model {
            a,
            b,
            c,
            d,
            inputs,
            outputs,
            poles,
            zeros,
        })
    }

    /// The analysed realisation at `b`; the zeros from the exact transfer functions when the
    /// analysis has them (the numbers `rollgen analyze` prints), else numerically.
    pub fn of(sys: &System, an: &Analysis, bind: &Bindings, names: [&[String]; 2]) -> Result<Model, String> {
        let num = |m: &expr::Matrix| control::numeric(&sys.pool, m, bind);
        let mats = [num(&an.a)?, num(&an.b)?, num(&an.c)?, num(&an.d)?];
        let mut m = Model::new(mats, names[0].to_vec(), names[1].to_vec())?;
        if an.transfer.is_empty() {
            return Ok(m);
        }
        let na = rollgen_derive::linear_report::numeric_analysis(sys, an, bind)?;
        for (out, inp, z, _) in na.zeros {
            let o = m.outputs.iter().position(|x| *x == out);
            let i = m.inputs.iter().position(|x| *x == inp);
            if let (Some(o), Some(i)) = (o, i) {
                m.zeros[o][i] = z;
            }
        }
        Ok(m)
    }

    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// The inputs' and outputs' names.
    pub fn names(&self) -> Vec<String> {
        self.inputs.iter().chain(&self.outputs).cloned().collect()
    }
}

/// Coefficients (low order first) of `det(sI − M)` from its eigenvalues.
fn charpoly(m: &DMatrix<f64>) -> Vec<f64> {
    let eig = control::eigenvalues(m);
    control::poly_from_roots(&eig).unwrap_or_else(|_| vec![f64::NAN; m.nrows() + 1])
}

/// The zeros of the transfer function `o ← i`, numerically (trailing coefficients below
/// 1e-9 of the largest dropped).
fn numeric_zeros(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    o: usize,
    i: usize,
) -> Vec<Complex<f64>> {
    let bc = b.column(i) * c.row(o);
    let p0 = charpoly(a);
    let p1 = charpoly(&(a - bc));
    let dk = d[(o, i)];
    let mut num: Vec<f64> = p1.iter().zip(&p0).map(|(x, y)| x - y + dk * y).collect();
    let scale = num.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if !(scale.is_finite() && scale > 0.0) {
        return vec![];
    }
    while num.len() > 1 && num.last().unwrap().abs() <= 1e-9 * scale {
        num.pop();
    }
    control::poly_roots(&num)
}

/// What every caption of one model says about its source.
pub(crate) struct Ctx {
    /// `gyrover_system1_drive`: the start of every file name.
    pub stem: String,
    /// "gyrover_system1's linear model `drive` (…) about …".
    pub what: String,
    /// "at the spec's parameter values" or "at m=2 (others the spec's)".
    pub at: String,
}

impl Ctx {
    fn new(sys: &System, la: &LinearAnalysis, k: usize, params: &[(String, f64)]) -> Ctx {
        let m = &la.linearization.models[k];
        let an = &la.analyses[k];
        let mut about = vec![];
        for s in [&m.title, &m.source] {
            if !s.is_empty() {
                about.push(s.clone());
            }
        }
        let mut what = format!("{}'s linear model `{}`", sys.name, m.name);
        if !about.is_empty() {
            what += &format!(" ({})", about.join("; "));
        }
        if !la.linearization.description.is_empty() {
            what += &format!(" about {}", la.linearization.description);
        }
        if m.has_input_rate(&sys.pool) {
            what += match m.input_rate {
                rollgen_derive::system::InputRate::Keep => ", realised with the state x − E u",
                _ => ", its E u̇ term neglected as the spec states",
            };
        }
        if an.at_values.is_some() {
            what += ", zeros taken numerically (DAG form)";
        }
        let at = if params.is_empty() {
            "at the spec's parameter values".to_string()
        } else {
            let g: Vec<String> = params.iter().map(|(k, v)| format!("{k} = {v}")).collect();
            format!("at {} (the other parameters the spec's)", g.join(", "))
        };
        Ctx {
            stem: format!("{}_{}", sys.name, m.name),
            what,
            at,
        }
    }
}

/// A name as a file-name part: letters, digits, `_` and `-` kept, anything else `_`.
pub(crate) fn part(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Write every figure of every linear model of `la` (see the module docs) at the spec's
/// parameter values with `params` applied; `sweeps[k]`, when there, is the sweep of model `k`
/// (its root locus). Returns the files written; nothing, with a warning, without a font.
pub fn write(
    sys: &System,
    la: &LinearAnalysis,
    out: &mut OutDir,
    prefix: &str,
    params: &[(String, f64)],
    sweeps: &[Option<&Sweep>],
) -> Result<Vec<PathBuf>, String> {
    if !crate::simulate::outputs::font() {
        eprintln!("warning: no DejaVu Sans font found: the linear models' figures skipped");
        return Ok(vec![]);
    }
    let bind = control::bindings(sys, params)?;
    let mut files = Vec::new();
    for (k, (lm, an)) in la.linearization.models.iter().zip(&la.analyses).enumerate() {
        let model = Model::of(sys, an, &bind, [&lm.inputs, &lm.outputs])
            .map_err(|e| format!("{}: {}: {e}", sys.name, lm.name))?;
        let ctx = Ctx::new(sys, la, k, params);
        let pre = format!("{prefix}{}", ctx.stem);
        files.extend(bode::write(&model, &ctx, out, &pre)?);
        files.extend(step::write(&model, &ctx, out, &pre)?);
        files.extend(pzmap::write(&model, &ctx, out, &pre)?);
        if let Some(Some(sw)) = sweeps.get(k) {
            files.extend(locus::write(sw, &ctx, out, &pre)?);
        }
    }
    Ok(files)
}
