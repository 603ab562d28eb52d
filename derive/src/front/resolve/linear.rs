//! Resolution of `[operating_point]`, `[linear.NAME]` and `[steady.NAME]`: names bound to
//! coordinates, rates and inputs, with a diagnostic at the offending item.

use super::{merge, Resolver};
use crate::diag::FileId;
use crate::spec::{self, SpecFile};
use crate::system::*;
use expr::ExprId;
use toml::Spanned;

/// What the linear sections may name.
pub(super) struct Scope<'a> {
    pub coords: &'a [Coord],
    /// (name, input symbol) of every input, generalized then kinematic.
    pub inputs: Vec<(String, ExprId)>,
}

impl Scope<'_> {
    fn coord(&self, name: &str) -> Option<usize> {
        self.coords.iter().position(|c| c.name == name)
    }
    fn rate_of(&self, r: &Resolver, name: &str) -> Option<usize> {
        self.coords.iter().position(|c| r.pool.to_text(c.qd) == name)
    }
    fn input(&self, name: &str) -> Option<ExprId> {
        self.inputs.iter().find(|(n, _)| n == name).map(|(_, e)| *e)
    }
    fn input_names(&self) -> String {
        self.inputs
            .iter()
            .map(|(n, _)| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

type Resolved = (Option<OperatingPoint>, Vec<LinearRequest>, Vec<SteadyRequest>);

pub(super) fn resolve(r: &mut Resolver, layers: &[(FileId, SpecFile)], scope: &Scope) -> Resolved {
    let op = layers
        .iter()
        .rev()
        .find_map(|(f, s)| s.operating_point.as_ref().map(|o| (*f, o.clone())))
        .map(|(f, o)| operating_point(r, f, &o, scope));
    let removed: Vec<String> = layers
        .iter()
        .filter_map(|(_, s)| s.variant.as_ref())
        .flat_map(|v| v.remove_linear.iter().map(|n| n.get_ref().clone()))
        .collect();
    let merged = merge(layers, |s| &s.linear);
    for (f, s) in layers {
        for n in s.variant.iter().flat_map(|v| v.remove_linear.iter()) {
            if !merged.contains_key(n.get_ref()) {
                let d = r.err(
                    *f,
                    n.span(),
                    format!(
                        "variant removes linear model `{}`, which is not defined",
                        n.get_ref()
                    ),
                );
                r.errors.push(d.label("unknown linear model"));
            }
        }
    }
    let mut linear = Vec::new();
    for (name, (f, l)) in merged {
        if removed.contains(&name) {
            continue;
        }
        if op.is_none() {
            let d = r.err(
                f,
                l.span(),
                format!("linear model `{name}` needs an [operating_point]"),
            );
            r.errors.push(d.help(
                "state the steady motion: [operating_point] at = { beta = \"pi/2\" }, rates = { gamma = \"Omega0\" }",
            ));
            continue;
        }
        if let Some(req) = linear_request(r, f, &name, &l, scope) {
            linear.push(req);
        }
    }
    let mut steady = Vec::new();
    for (name, (f, s)) in merge(layers, |s| &s.steady) {
        if let Some(req) = steady_request(r, f, &name, &s, scope) {
            steady.push(req);
        }
    }
    (op, linear, steady)
}

/// `[relation.NAME]`: the expression and the unknown are parsed with every name in scope
/// (constraint forces included); `zero` lists rates and inputs.
pub(super) fn relations(
    r: &mut Resolver,
    layers: &[(FileId, SpecFile)],
    scope: &Scope,
) -> Vec<RelationRequest> {
    let mut out = Vec::new();
    for (name, (f, s)) in merge(layers, |s| &s.relation) {
        let spec = s.get_ref();
        let expression = r.expr(f, &spec.expression);
        let unknown = r.expr(f, &spec.solve_for);
        let mut zero = Vec::new();
        let mut ok = true;
        for z in &spec.zero {
            let n = z.get_ref();
            if let Some(i) = scope.rate_of(r, n) {
                zero.push(scope.coords[i].qd);
            } else if let Some(u) = scope.input(n) {
                zero.push(u);
            } else {
                let d = r.err(f, z.span(), format!("`{n}` is neither a rate nor an input"));
                r.errors.push(d.label("cannot be set to zero"));
                ok = false;
            }
        }
        if *spec.order.get_ref() == 0 || *spec.order.get_ref() > 2 {
            let d = r.err(f, spec.order.span(), "order must be 1 or 2");
            r.errors.push(d);
            ok = false;
        }
        if let (Some(expression), Some(unknown), true) = (expression, unknown, ok) {
            if r.pool.as_num(unknown).is_some() {
                let d = r.err(
                    f,
                    spec.solve_for.span(),
                    "`solve_for` must name a symbol or an expression in one",
                );
                r.errors
                    .push(d.help("an input (`C`), a parameter (`mu_s`) or a function of one (`sin(phi)`)"));
                continue;
            }
            out.push(RelationRequest {
                name,
                source: spec.source.clone(),
                description: spec.description.clone(),
                expression,
                unknown,
                zero,
                order: *spec.order.get_ref(),
                at: (f, s.span()),
            });
        }
    }
    out
}

fn operating_point(
    r: &mut Resolver,
    f: FileId,
    o: &Spanned<spec::OperatingPointSpec>,
    scope: &Scope,
) -> OperatingPoint {
    let spec = o.get_ref();
    // The point is a configuration, not a motion: its values are constants (numbers and
    // parameters), never coordinates, rates or inputs.
    let constant = |r: &mut Resolver, x: expr::ExprId, e: &spec::Expr| -> bool {
        let timed = r
            .pool
            .symbols(x)
            .into_iter()
            .find(|s| r.pool.is_time_dependent(*s));
        if let Some(s) = timed {
            let name = r.pool.symbol_name(s).to_string();
            let d = r.err(
                f,
                e.span(),
                format!("an operating-point value depends on `{name}`"),
            );
            r.errors.push(
                d.label("not a constant")
                    .help("values are numbers or expressions in the parameters"),
            );
            return false;
        }
        true
    };
    let values = point_values(r, f, spec, scope, &constant);
    let rates = point_rates(r, f, spec, scope, &constant);
    let inputs = point_inputs(r, f, spec, scope, &constant);
    let unbalanced = point_unbalanced(r, f, spec, scope);
    let steady = steady_point(r, f, spec, scope, &values, &rates, &inputs, &constant);
    OperatingPoint {
        unbalanced,
        description: spec.description.clone(),
        values,
        rates,
        inputs,
        at: (f, o.span()),
        steady,
        solved: false,
    }
}

/// The point's coordinate values (`at`).
fn point_values(
    r: &mut Resolver,
    f: FileId,
    spec: &spec::OperatingPointSpec,
    scope: &Scope,
    constant: &dyn Fn(&mut Resolver, expr::ExprId, &spec::Expr) -> bool,
) -> Vec<(CoordId, expr::ExprId)> {
    let mut values = Vec::new();
    for (name, e) in &spec.at {
        match scope.coord(name) {
            Some(i) => {
                if let Some(x) = r.expr(f, e) {
                    if constant(r, x, e) {
                        values.push((CoordId(i as u32), x));
                    }
                }
            }
            None => {
                let d = r.err(
                    f,
                    e.span(),
                    format!("operating point sets `{name}`, which is not a coordinate"),
                );
                r.errors.push(d.label("unknown coordinate"));
            }
        }
    }
    values
}

/// The point's rates of independent coordinates (`rates`).
fn point_rates(
    r: &mut Resolver,
    f: FileId,
    spec: &spec::OperatingPointSpec,
    scope: &Scope,
    constant: &dyn Fn(&mut Resolver, expr::ExprId, &spec::Expr) -> bool,
) -> Vec<(CoordId, expr::ExprId)> {
    let mut rates = Vec::new();
    for (name, e) in &spec.rates {
        match scope.coord(name) {
            Some(i) if scope.coords[i].role == Role::Independent => {
                if let Some(x) = r.expr(f, e) {
                    if constant(r, x, e) {
                        rates.push((CoordId(i as u32), x));
                    }
                }
            }
            Some(_) => {
                let d = r.err(
                    f,
                    e.span(),
                    format!(
                        "operating point sets the rate of `{name}`, which is not an independent coordinate"
                    ),
                );
                r.errors.push(d.help("rates of dependent coordinates follow from the constraints; prescribed rates are parameters"));
            }
            None => {
                let d = r.err(
                    f,
                    e.span(),
                    format!("operating point sets the rate of `{name}`, which is not a coordinate"),
                );
                r.errors.push(
                    d.help("write the coordinate's name (`gamma = \"Omega0\"` sets the rate of gamma)"),
                );
            }
        }
    }
    rates
}

/// The point's steady inputs (`inputs`).
fn point_inputs(
    r: &mut Resolver,
    f: FileId,
    spec: &spec::OperatingPointSpec,
    scope: &Scope,
    constant: &dyn Fn(&mut Resolver, expr::ExprId, &spec::Expr) -> bool,
) -> Vec<(expr::ExprId, expr::ExprId)> {
    let mut inputs = Vec::new();
    for (name, e) in &spec.inputs {
        match scope.input(name) {
            Some(u) => {
                if let Some(x) = r.expr(f, e) {
                    if constant(r, x, e) {
                        inputs.push((u, x));
                    }
                }
            }
            None => {
                let d = r.err(
                    f,
                    e.span(),
                    format!("operating point sets `{name}`, which is not an input"),
                );
                r.errors
                    .push(d.help(format!("the inputs are {}", scope.input_names())));
            }
        }
    }
    inputs
}

/// The equations declared unbalanced (`unbalanced`).
fn point_unbalanced(
    r: &mut Resolver,
    f: FileId,
    spec: &spec::OperatingPointSpec,
    scope: &Scope,
) -> Vec<CoordId> {
    let mut unbalanced = Vec::new();
    for u in &spec.unbalanced {
        match scope.coord(u.get_ref()) {
            Some(i) if scope.coords[i].role == Role::Independent => unbalanced.push(CoordId(i as u32)),
            _ => {
                let d = r.err(
                    f,
                    u.span(),
                    format!("`{}` is not an independent coordinate", u.get_ref()),
                );
                r.errors
                    .push(d.help("`unbalanced` names reduced equations by their coordinate"));
            }
        }
    }
    unbalanced
}
/// `kind = "steady"`: the held values by name (coordinates, rates `NAMEd`, inputs) and the
/// guesses; `None` for an operating point stated outright.
#[allow(clippy::too_many_arguments)]
fn steady_point(
    r: &mut Resolver,
    f: FileId,
    spec: &spec::OperatingPointSpec,
    scope: &Scope,
    values: &[(CoordId, expr::ExprId)],
    rates: &[(CoordId, expr::ExprId)],
    inputs: &[(expr::ExprId, expr::ExprId)],
    constant: &dyn Fn(&mut Resolver, expr::ExprId, &spec::Expr) -> bool,
) -> Option<crate::system::SteadyPoint> {
    let kind = spec.kind.as_ref()?;
    if kind.get_ref() != "steady" {
        let d = r.err(
            f,
            kind.span(),
            format!("operating point kind `{}` is not known", kind.get_ref()),
        );
        r.errors.push(
            d.label("unknown kind")
                .help("`kind = \"steady\"` solves for a steady motion; leave `kind` out to state the point"),
        );
        return None;
    }
    let coord = |c: &CoordId| scope.coords[c.0 as usize].name.clone();
    let mut fixed: Vec<(String, expr::ExprId)> = values.iter().map(|(c, e)| (coord(c), *e)).collect();
    fixed.extend(rates.iter().map(|(c, e)| (format!("{}d", coord(c)), *e)));
    fixed.extend(inputs.iter().map(|(u, e)| (r.pool.to_text(*u), *e)));
    let mut guess = Vec::new();
    for (name, e) in &spec.guess {
        if let Some(x) = r.expr(f, e) {
            if constant(r, x, e) {
                guess.push((name.clone(), x));
            }
        }
    }
    Some(crate::system::SteadyPoint { fixed, guess })
}

fn linear_request(
    r: &mut Resolver,
    f: FileId,
    name: &str,
    l: &Spanned<spec::LinearSpec>,
    scope: &Scope,
) -> Option<LinearRequest> {
    let spec = l.get_ref();
    let mut ok = true;
    let state = linear_state(r, f, spec, scope, &mut ok);
    let inputs = linear_inputs(r, f, spec, scope, &mut ok);
    let outputs = linear_outputs(r, f, spec, &mut ok);
    let input_rate = input_rate(r, f, spec, &mut ok);
    ok.then(|| LinearRequest {
        name: name.to_string(),
        title: spec.title.clone(),
        source: spec.source.clone(),
        state,
        inputs,
        outputs,
        input_rate,
        at: (f, l.span()),
    })
}

/// The linear model's states, each listed once; `ok` turns false on any error.
fn linear_state(
    r: &mut Resolver,
    f: FileId,
    spec: &spec::LinearSpec,
    scope: &Scope,
    ok: &mut bool,
) -> Vec<(StateVar, Loc)> {
    let mut state = Vec::new();
    for s in spec.state.get_ref() {
        let n = s.get_ref();
        let var = state_var(r, f, s, scope);
        match var {
            Some(v) if state.iter().any(|(w, _)| *w == v) => {
                let d = r.err(f, s.span(), format!("state `{n}` is listed twice"));
                r.errors.push(d);
                *ok = false;
            }
            Some(v) => state.push((v, (f, s.span()))),
            None => *ok = false,
        }
    }
    if state.is_empty() && *ok {
        let d = r.err(f, spec.state.span(), "a linear model needs at least one state");
        r.errors.push(d);
        *ok = false;
    }
    state
}

/// The state `s` names: an independent (or kinematically driven) coordinate, or the rate of
/// an independent one.
fn state_var(r: &mut Resolver, f: FileId, s: &Spanned<String>, scope: &Scope) -> Option<StateVar> {
    let n = s.get_ref();
    if let Some(i) = scope.coord(n) {
        match scope.coords[i].role {
            Role::Independent | Role::KinematicInput(_) => Some(StateVar::Position(CoordId(i as u32))),
            _ => {
                let d = r.err(
                    f,
                    s.span(),
                    format!(
                        "`{n}` cannot be a state: it is neither independent nor driven by a kinematic input"
                    ),
                );
                r.errors.push(
                    d.help("the path (X, Y) and prescribed angles are integrated alongside, not linearised"),
                );
                None
            }
        }
    } else if let Some(i) = scope.rate_of(r, n) {
        if scope.coords[i].role == Role::Independent {
            Some(StateVar::Rate(CoordId(i as u32)))
        } else {
            let d = r.err(
                f,
                s.span(),
                format!("`{n}` is not the rate of an independent coordinate"),
            );
            r.errors.push(d.label("not a state"));
            None
        }
    } else {
        let mut d = r.err(f, s.span(), format!("unknown state `{n}`"));
        d = match r.nearest(n) {
            Some(m) => d.help(format!(
                "did you mean `{m}`? states are coordinates and their rates (`beta`, `betad`)"
            )),
            None => d.help("states are coordinates and their rates (`beta`, `betad`)"),
        };
        r.errors.push(d);
        None
    }
}

/// The linear model's inputs by name; `ok` turns false on an unknown one.
fn linear_inputs(
    r: &mut Resolver,
    f: FileId,
    spec: &spec::LinearSpec,
    scope: &Scope,
    ok: &mut bool,
) -> Vec<(String, ExprId)> {
    let mut inputs = Vec::new();
    for u in spec.inputs.get_ref() {
        match scope.input(u.get_ref()) {
            Some(x) => inputs.push((u.get_ref().clone(), x)),
            None => {
                let d = r.err(f, u.span(), format!("unknown input `{}`", u.get_ref()));
                r.errors
                    .push(d.help(format!("the inputs are {}", scope.input_names())));
                *ok = false;
            }
        }
    }
    inputs
}

/// The linear model's outputs, parsed; `ok` turns false on one that does not parse.
fn linear_outputs(
    r: &mut Resolver,
    f: FileId,
    spec: &spec::LinearSpec,
    ok: &mut bool,
) -> Vec<(String, ExprId, Loc)> {
    let mut outputs = Vec::new();
    for e in &spec.outputs {
        let (src, _) = e.get_ref().source();
        match r.expr(f, e) {
            Some(x) => outputs.push((src, x, (f, e.span()))),
            None => *ok = false,
        }
    }
    outputs
}

/// How the input's rate is treated (`keep` unless `neglect`); `ok` turns false on another.
fn input_rate(r: &mut Resolver, f: FileId, spec: &spec::LinearSpec, ok: &mut bool) -> InputRate {
    match spec.input_rate.as_ref().map(|s| (s.get_ref().as_str(), s.span())) {
        None | Some(("keep", _)) => InputRate::Keep,
        Some(("neglect", _)) => InputRate::Neglect,
        Some((other, span)) => {
            let d = r.err(f, span, format!("unknown input_rate `{other}`"));
            r.errors.push(d.help("use \"keep\" or \"neglect\""));
            *ok = false;
            InputRate::Keep
        }
    }
}

fn steady_request(
    r: &mut Resolver,
    f: FileId,
    name: &str,
    s: &Spanned<spec::SteadySpec>,
    scope: &Scope,
) -> Option<SteadyRequest> {
    let spec = s.get_ref();
    let eq = spec.equation.get_ref();
    let equation = match scope.coord(eq) {
        Some(i) if scope.coords[i].role == Role::Independent => CoordId(i as u32),
        _ => {
            let d = r.err(
                f,
                spec.equation.span(),
                format!("`{eq}` is not an independent coordinate"),
            );
            r.errors
                .push(d.help("`equation` names the reduced equation by its coordinate (`beta`)"));
            return None;
        }
    };
    let unknown = match scope.rate_of(r, spec.solve_for.get_ref()) {
        Some(i) => scope.coords[i].qd,
        None => {
            let d = r.err(
                f,
                spec.solve_for.span(),
                format!("`{}` is not a rate", spec.solve_for.get_ref()),
            );
            r.errors.push(d.help("`solve_for` names a rate (`alphad`)"));
            return None;
        }
    };
    let mut zero = Vec::new();
    for z in &spec.zero {
        let n = z.get_ref();
        if let Some(i) = scope.rate_of(r, n) {
            zero.push(scope.coords[i].qd);
        } else if let Some(u) = scope.input(n) {
            zero.push(u);
        } else {
            let d = r.err(f, z.span(), format!("`{n}` is neither a rate nor an input"));
            r.errors.push(d.label("cannot be set to zero"));
            return None;
        }
    }
    if *spec.order.get_ref() == 0 || *spec.order.get_ref() > 2 {
        let d = r.err(
            f,
            spec.order.span(),
            "order must be 1 (drop the square of the unknown) or 2",
        );
        r.errors.push(d);
        return None;
    }
    Some(SteadyRequest {
        name: name.to_string(),
        source: spec.source.clone(),
        equation,
        unknown,
        zero,
        order: *spec.order.get_ref(),
        at: (f, s.span()),
    })
}
