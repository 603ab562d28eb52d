//! State feedback on a linear model of the spec: `u = u* − K (x − x*)` on the deviations of
//! `[linear.NAME]`, K from the design the `[[control]]` names, one law per input of the model.

use super::{backstepping, gains, integral, lqr, poles, sliding_mode, Context, Designed, Law, Switch};
use crate::simulate::format::{ControlSpec, Name};
use nalgebra::DMatrix;
use rollgen_derive::control;
use rollgen_derive::diag::Diagnostic;
use toml::Spanned;

/// The numeric A and B of a linear model at the run's parameters.
pub fn matrices(ctx: &Context, k: usize, at: &Name) -> Result<(DMatrix<f64>, DMatrix<f64>), Diagnostic> {
    let an = &ctx.la.analyses[k];
    let a = control::numeric(&ctx.sys.pool, &an.a, ctx.bind);
    let b = control::numeric(&ctx.sys.pool, &an.b, ctx.bind);
    match (a, b) {
        (Ok(a), Ok(b)) => Ok((a, b)),
        (Err(e), _) | (_, Err(e)) => Err(ctx
            .at(
                at.span(),
                format!("[linear.{}] at the run's parameters: {e}", an.model),
            )
            .label("this linear model")),
    }
}

/// The index of `[linear.NAME]`, or an error naming the models there are.
pub fn linear_index(ctx: &Context, lname: &Name) -> Result<usize, Diagnostic> {
    ctx.la
        .analyses
        .iter()
        .position(|a| &a.model == lname.get_ref())
        .ok_or_else(|| {
            let have: Vec<&str> = ctx.la.analyses.iter().map(|a| a.model.as_str()).collect();
            ctx.at(
                lname.span(),
                format!("the spec has no [linear.{}]", lname.get_ref()),
            )
            .label("unknown linear model")
            .help(if have.is_empty() {
                "the spec has no linear models".to_string()
            } else {
                format!("its linear models are {}", have.join(", "))
            })
        })
}

/// A `[[control]]` on `[linear.NAME]`: the model's states and matrices, augmented with the
/// integrals the control asks for.
struct Model<'x> {
    c: &'x Spanned<ControlSpec>,
    lname: &'x Name,
    state: Vec<String>,
    a0: DMatrix<f64>,
    b0: DMatrix<f64>,
    aug: integral::Augmented,
    /// The linear model's states, and those with the integrals.
    nl: usize,
    n: usize,
}

pub fn design(ctx: &mut Context, c: &Spanned<ControlSpec>, lname: &Name) -> Result<Designed, Diagnostic> {
    let cs = c.get_ref();
    let k = linear_index(ctx, lname)?;
    let (a0, b0) = matrices(ctx, k, lname)?;
    let lm = &ctx.la.linearization.models[k];
    let state = lm.state.clone();
    let lm_inputs = lm.inputs.clone();
    let nl = a0.nrows();
    let aug = integral::augment(ctx, cs, &state, &a0, &b0)?;
    let ni = aug.states.len();
    let n = nl + ni;
    let m = Model {
        c,
        lname,
        state,
        a0,
        b0,
        aug,
        nl,
        n,
    };
    let (kmat, mut switch) = gain_matrix(ctx, &m)?;
    let mut out = Designed {
        laws: Vec::new(),
        text: Vec::new(),
    };
    for (row, uname) in lm_inputs.iter().enumerate() {
        let (law, text) = row_law(ctx, &m, &kmat, row, uname, &mut switch)?;
        out.text.push(text);
        out.laws.push(law);
    }
    Ok(out)
}

/// The gain matrix K from the design the control names (and a sliding mode's switch).
fn gain_matrix(ctx: &mut Context, m: &Model) -> Result<(DMatrix<f64>, Option<Switch>), Diagnostic> {
    let (c, cs, lname) = (m.c, m.c.get_ref(), m.lname);
    let (state, a0, b0) = (&m.state, &m.a0, &m.b0);
    let ni = m.aug.states.len();
    let n = m.n;
    let (a, b) = (&m.aug.a, &m.aug.b);
    let design = cs.design.as_ref().map_or("lqr", |d| d.get_ref().as_str());
    let design_at = cs.design.as_ref().map_or(c.span(), |d| d.span());
    let mut switch: Option<Switch> = None;
    let kmat: DMatrix<f64> = match design {
        "sliding_mode" => {
            if ni > 0 {
                return Err(ctx.at(design_at, "sliding_mode does not combine with `integrate`"));
            }
            let (kmat, sw) = sliding_mode::design(ctx, cs, c.span(), state, a0, b0)?;
            switch = Some(sw);
            kmat
        }
        "lqr" => lqr::design(ctx, cs, c.span(), a, b)?,
        "poles" => poles::design(ctx, cs, c.span(), a, b)?,
        "backstepping" => {
            if ni > 0 {
                return Err(ctx.at(design_at, "`integrate` does not combine with backstepping"));
            }
            backstepping::design(ctx, cs, c.span(), state, a, b, lname.get_ref())?
        }
        "gains" => gains::design(ctx, cs, c.span(), n, b.ncols())?,
        other => {
            return Err(ctx
                .at(design_at, format!("unknown design `{other}`"))
                .help("use lqr, poles, gains, backstepping or sliding_mode"))
        }
    };
    Ok((kmat, switch))
}

/// The law on the model's input `uname` (row `row` of K) and its text; the first row takes
/// the switch.
fn row_law(
    ctx: &mut Context,
    m: &Model,
    kmat: &DMatrix<f64>,
    row: usize,
    uname: &str,
    switch: &mut Option<Switch>,
) -> Result<(Law, String), Diagnostic> {
    let (cs, lname) = (m.c.get_ref(), m.lname);
    let input = ctx.inputs.iter().position(|x| x == uname).ok_or_else(|| {
        ctx.at(
            lname.span(),
            format!(
                "`{uname}` of [linear.{}] is not an input of the plant",
                lname.get_ref()
            ),
        )
    })?;
    let (terms, integral_terms) = row_terms(ctx, m, kmat, row)?;
    let text = row_text(ctx, m, kmat, row, uname, switch.as_ref());
    let law = Law {
        input,
        terms,
        integral: integral_terms,
        switching: switch.take(),
        u_ref: cs
            .offset
            .as_ref()
            .map(|o| *o.get_ref())
            .or(ctx.point.get(uname).copied())
            .unwrap_or(0.0),
        schedule: vec![],
        limit: cs.limit.as_ref().map(|l| *l.get_ref()),
    };
    Ok((law, text))
}

/// Row `row` of K as the law's terms on the plant's states and its integral terms (each
/// integral a new controller state).
fn row_terms(
    ctx: &mut Context,
    m: &Model,
    kmat: &DMatrix<f64>,
    row: usize,
) -> Result<(Vec<(usize, f64, f64)>, Vec<(usize, f64, f64, usize)>), Diagnostic> {
    let (cs, lname, state, nl) = (m.c.get_ref(), m.lname, &m.state, m.nl);
    let mut terms = Vec::new();
    let mut integral_terms = Vec::new();
    for (kk, j) in m.aug.states.iter().enumerate() {
        let sname = &state[*j];
        let idx = ctx
            .index(sname)
            .ok_or_else(|| ctx.at(lname.span(), format!("state `{sname}` not in the plant")))?;
        let r = ctx.reference(cs, sname);
        let z = ctx.new_state(format!("int_{sname}"));
        integral_terms.push((idx, kmat[(row, nl + kk)], r, z));
    }
    for (j, sname) in state.iter().enumerate() {
        let idx = ctx.index(sname).ok_or_else(|| {
            ctx.at(
                lname.span(),
                format!("state `{sname}` not in the generated model"),
            )
        })?;
        let r = ctx.reference(cs, sname);
        terms.push((idx, kmat[(row, j)], r));
    }
    Ok((terms, integral_terms))
}

/// The text of the law on `uname`: its gains on the deviations, and its switch if any.
fn row_text(
    ctx: &Context,
    m: &Model,
    kmat: &DMatrix<f64>,
    row: usize,
    uname: &str,
    switch: Option<&Switch>,
) -> String {
    let (state, n) = (&m.state, m.n);
    let mut labels = state.clone();
    labels.extend(m.aug.states.iter().map(|j| format!("∫{}", state[*j])));
    format!(
        "{uname} = {:.6} − [{}]·δ[{}]{}",
        ctx.point.get(uname).copied().unwrap_or(0.0),
        (0..n)
            .map(|j| format!("{:.6}", kmat[(row, j)]))
            .collect::<Vec<_>>()
            .join(", "),
        labels.join(", "),
        switch.map_or(String::new(), |sw| format!(
            " − {:.6}·sat(σ/{}), σ = [{}]·δ[{}]",
            sw.gain,
            sw.boundary,
            sw.terms
                .iter()
                .map(|t| format!("{:.6}", t.1))
                .collect::<Vec<_>>()
                .join(", "),
            state.join(", ")
        ))
    )
}
