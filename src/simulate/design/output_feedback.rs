//! Output feedback on one input:
//! `u = u* − Σ k (y − y*) − Σ kᵢ ∫(y − y*) − gain · sat(σ/boundary) + schedule(t)`, with gains
//! that are numbers or expressions in the spec's parameters.

use super::{show_gains, show_number, Context, Designed, Law, Switch};
use crate::simulate::format::{ControlSpec, Gain, Name};
use rollgen_derive::diag::Diagnostic;
use std::collections::BTreeMap;
use toml::Spanned;

/// The value of a gain at the run's parameters; an expression may name parameters only.
pub fn gain_value(ctx: &mut Context, g: &Spanned<Gain>, what: &str) -> Result<f64, Diagnostic> {
    let src = match g.get_ref() {
        Gain::Number(v) => return Ok(*v),
        Gain::Expr(src) => src.clone(),
    };
    let sys = &mut *ctx.sys;
    let syms: Vec<(String, expr::SymId)> = sys.params.iter().map(|p| (p.name.clone(), p.sym)).collect();
    let params: Vec<(String, expr::ExprId)> =
        syms.into_iter().map(|(n, s)| (n, sys.pool.sym_expr(s))).collect();
    let mut unknown = None;
    let e = expr::parse(&mut sys.pool, &src, &mut |n: &str| {
        let id = params.iter().find(|(k, _)| k == n).map(|(_, e)| *e);
        if id.is_none() && unknown.is_none() {
            unknown = Some(n.to_string());
        }
        id
    });
    let model = sys.name.clone();
    // An error inside the string is shown at its own characters.
    let text = &ctx.l.sources.get(ctx.l.file).text;
    let inside = |r: std::ops::Range<usize>| {
        rollgen_derive::span_map::StringMap::new(text, g.span().start, &src).map_or(g.span(), |m| m.range(r))
    };
    let e = match (e, unknown) {
        (Err(err), Some(n)) => {
            let names: Vec<&str> = params.iter().map(|(k, _)| k.as_str()).collect();
            return Err(ctx
                .at(
                    inside(err.span.clone()),
                    format!("{what}: `{n}` is not a parameter of `{model}`"),
                )
                .label("not a parameter")
                .help(format!(
                    "a gain may name the spec's parameters: {}",
                    names.join(", ")
                )));
        }
        (Err(err), None) => return Err(ctx.at(inside(err.span.clone()), format!("{what}: {}", err.message))),
        (Ok(e), _) => e,
    };
    let v = ctx
        .sys
        .pool
        .eval(e, ctx.bind)
        .map_err(|err| ctx.at(g.span(), format!("{what}: {err}")))?;
    if !v.is_finite() {
        return Err(ctx.at(
            g.span(),
            format!("{what}: the gain \"{src}\" is {v} at the run's parameters"),
        ));
    }
    Ok(v)
}

fn values(
    ctx: &mut Context,
    m: &BTreeMap<Name, Spanned<Gain>>,
    uname: &str,
    what: &str,
) -> Result<BTreeMap<String, f64>, Diagnostic> {
    let mut out = BTreeMap::new();
    for (n, g) in m {
        let v = gain_value(ctx, g, &format!("[[control]] {uname}: {what}.{}", n.get_ref()))?;
        out.insert(n.get_ref().clone(), v);
    }
    Ok(out)
}

/// A law's gains at the run's parameters, by state name.
struct Gains {
    feedback: BTreeMap<String, f64>,
    integral: BTreeMap<String, f64>,
    surface: BTreeMap<String, f64>,
    switch_gain: f64,
}

pub fn design(ctx: &mut Context, c: &Spanned<ControlSpec>, uname: &Name) -> Result<Designed, Diagnostic> {
    let cs = c.get_ref();
    let u = uname.get_ref();
    let input = ctx.inputs.iter().position(|x| x == u).ok_or_else(|| {
        ctx.at(uname.span(), format!("`{u}` is not an input of the plant"))
            .label("unknown input")
            .help(format!("the inputs are {}", ctx.inputs.join(", ")))
    })?;
    let gains = law_gains(ctx, cs, u)?;
    let terms = feedback_terms(ctx, cs, &gains.feedback)?;
    check_references(ctx, cs)?;
    let u_ref = cs
        .offset
        .as_ref()
        .map(|o| *o.get_ref())
        .or(ctx.point.get(u).copied())
        .unwrap_or(0.0);
    let integral = integral_terms(ctx, cs, &gains.integral)?;
    let switching = switching(ctx, cs, &gains, &integral)?;
    let schedule: Vec<[f64; 3]> = cs.schedule.iter().map(|w| *w.get_ref()).collect();
    let text = describe(cs, u, u_ref, &gains, &schedule);
    Ok(Designed {
        laws: vec![Law {
            input,
            terms,
            integral,
            switching,
            u_ref,
            schedule,
            limit: cs.limit.as_ref().map(|l| *l.get_ref()),
        }],
        text: vec![text],
    })
}

/// The feedback, integral and switching gains of the law on input `u`.
fn law_gains(ctx: &mut Context, cs: &ControlSpec, u: &str) -> Result<Gains, Diagnostic> {
    let feedback = values(ctx, &cs.feedback, u, "feedback")?;
    let integral_gains = values(ctx, &cs.integral, u, "integral")?;
    let (surface, switch_gain) = match &cs.switching {
        Some(sw) => (
            values(ctx, &sw.get_ref().surface, u, "switching.surface")?,
            gain_value(
                ctx,
                &sw.get_ref().gain,
                &format!("[[control]] {u}: switching.gain"),
            )?,
        ),
        None => (BTreeMap::new(), 0.0),
    };
    Ok(Gains {
        feedback,
        integral: integral_gains,
        surface,
        switch_gain,
    })
}

/// The error for a `what` term on a name that is not a state of the plant.
fn state_error(ctx: &Context, n: &Name, what: &str) -> Diagnostic {
    ctx.at(n.span(), format!("{what} on unknown state `{}`", n.get_ref()))
        .label("not a state of the plant")
        .help(format!("the states are {}", ctx.names.join(", ")))
}

/// The (state, gain, reference) feedback terms.
fn feedback_terms(
    ctx: &Context,
    cs: &ControlSpec,
    feedback: &BTreeMap<String, f64>,
) -> Result<Vec<(usize, f64, f64)>, Diagnostic> {
    let mut terms = Vec::new();
    for n in cs.feedback.keys() {
        let idx = ctx
            .index(n.get_ref())
            .ok_or_else(|| state_error(ctx, n, "feedback"))?;
        let r = ctx.reference(cs, n.get_ref());
        terms.push((idx, feedback[n.get_ref()], r));
    }
    Ok(terms)
}

/// Every reference must be of a state with a feedback, integral or surface gain.
fn check_references(ctx: &Context, cs: &ControlSpec) -> Result<(), Diagnostic> {
    for r in cs.reference.keys() {
        let in_surface = cs
            .switching
            .as_ref()
            .is_some_and(|sw| sw.get_ref().surface.contains_key(r));
        if !cs.feedback.contains_key(r) && !cs.integral.contains_key(r) && !in_surface {
            return Err(ctx.at(
                r.span(),
                format!("a reference for `{}`, which has no feedback gain", r.get_ref()),
            ));
        }
    }
    Ok(())
}

/// The (state, gain, reference, controller state) integral terms, one new state `int_X` each.
fn integral_terms(
    ctx: &mut Context,
    cs: &ControlSpec,
    integral_gains: &BTreeMap<String, f64>,
) -> Result<Vec<(usize, f64, f64, usize)>, Diagnostic> {
    let mut integral = Vec::new();
    for n in cs.integral.keys() {
        let idx = ctx
            .index(n.get_ref())
            .ok_or_else(|| state_error(ctx, n, "integral"))?;
        let r = ctx.reference(cs, n.get_ref());
        let z = ctx.new_state(format!("int_{}", n.get_ref()));
        integral.push((idx, integral_gains[n.get_ref()], r, z));
    }
    Ok(integral)
}

/// The switching term, its surface on plant states and on this law's integrals.
fn switching(
    ctx: &Context,
    cs: &ControlSpec,
    gains: &Gains,
    integral: &[(usize, f64, f64, usize)],
) -> Result<Option<Switch>, Diagnostic> {
    let surface = &gains.surface;
    let switching = match &cs.switching {
        None => None,
        Some(sw) => {
            let mut terms = Vec::new();
            let mut int_terms = Vec::new();
            for n in sw.get_ref().surface.keys() {
                let cf = surface[n.get_ref()];
                if let Some(of) = n.get_ref().strip_prefix("int_") {
                    if let Some((_, _, _, z)) = integral.iter().find(|(i, ..)| ctx.index(of) == Some(*i)) {
                        int_terms.push((*z, cf));
                        continue;
                    }
                }
                let idx = ctx.index(n.get_ref()).ok_or_else(|| {
                    ctx.at(
                        n.span(),
                        format!("switching surface on unknown state `{}`", n.get_ref()),
                    )
                    .help("a state of the plant, or `int_X` for X in this law's `integral`")
                })?;
                let r = ctx.reference(cs, n.get_ref());
                terms.push((idx, cf, r));
            }
            Some(Switch {
                terms,
                int_terms,
                gain: gains.switch_gain,
                boundary: sw.get_ref().boundary.as_ref().map_or(0.0, |b| *b.get_ref()),
            })
        }
    };
    Ok(switching)
}

/// The law as text, for the run's report.
fn describe(cs: &ControlSpec, u: &str, u_ref: f64, gains: &Gains, schedule: &[[f64; 3]]) -> String {
    let (feedback, integral_gains, surface) = (&gains.feedback, &gains.integral, &gains.surface);
    let switch_gain = gains.switch_gain;
    let mut text = format!("{u} = {u_ref:.6} − Σ k (y − y*), k = {}", show_gains(feedback));
    if !integral_gains.is_empty() {
        text += &format!(", − Σ kᵢ ∫ (y − y*), kᵢ = {}", show_gains(integral_gains));
    }
    if let Some(sw) = &cs.switching {
        text += &format!(
            ", − {} sat(σ/{}), σ = Σ c (y − y*), c = {}",
            show_number(switch_gain),
            sw.get_ref().boundary.as_ref().map_or(0.0, |b| *b.get_ref()),
            show_gains(surface)
        );
    }
    if !schedule.is_empty() {
        text += &format!(", plus the schedule {schedule:?}");
    }
    text
}
