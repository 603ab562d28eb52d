//! Published versus derived: the thesis's printed forms, transcribed in
//! `model-specs/published/*.toml`, compared with the derived equations by the exact zero test.
//!
//! Each item has a status:
//! - `match`: the published form equals the derived one (a difference fails the check);
//! - `erratum`: the published form is wrong; it must differ from the derived one, the
//!   `corrected` form (if given) must equal it, and `evidence` says how a reader can see it;
//! - `garbled`: the source text is unreadable; `published` is our reading, compared for
//!   information only.
//!
//! A quantity names what is compared: `M[alpha, beta]`, `N[beta]`, `N[beta] @ alphad*gammad`
//! (the coefficient of a velocity product in N̄ collected as the report prints it),
//! `B[gamma, u1]`, `R[beta]`, `velocity[X]`, `T`, `V`, `energy`; for the linear models
//! `linear.NAME.A[betad, beta]` and the rest listed at [`linear_quantity`]; `steady.NAME`; `relation.NAME` (or `relation.NAME[k]` for the k-th root); `force.NAME`.
//! A published file may name derived quantities under `[abbreviations]` (the thesis's
//! a21 … b) and write its forms in them.

/// The budget of one published item's comparison (see [`expr::limits::MAX_CHECK_WORK`]).
const CHECK_LIMITS: expr::budget::Limits = expr::budget::Limits {
    max_work: expr::limits::MAX_CHECK_WORK,
    ..expr::budget::Limits::ANALYSIS
};

use crate::analysis::poly_in;
use crate::diag::{Diagnostic, Diagnostics, FileId, Sources};
use crate::equations::Equations;
use crate::linear::LinearModel;
use crate::report::velocity_symbols;
use crate::system::{StateVar, System};
use crate::LinearAnalysis;
use expr::ExprId;
use serde::Deserialize;
use std::path::Path;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PublishedFile {
    /// The model spec (file stem in `model-specs/`) these forms belong to.
    pub model: String,
    #[serde(default)]
    pub source: String,
    /// Names for derived quantities the published forms are written in (`a21 =
    /// "linear.roll.A[betad, beta]"`): the thesis writes its matrices in its own coefficients.
    #[serde(default)]
    pub abbreviations: indexmap::IndexMap<String, Spanned<String>>,
    #[serde(default, rename = "item")]
    pub items: Vec<Spanned<Item>>,
}

#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Item {
    pub id: Spanned<String>,
    /// Section and equation number in the source.
    #[serde(rename = "where")]
    pub location: String,
    pub quantity: Spanned<String>,
    /// The published form in spec expression syntax (our transcription or reading).
    pub published: Spanned<String>,
    /// The OCR text as it stands in the seed, for the reader.
    #[serde(default)]
    pub ocr: String,
    pub status: Spanned<String>,
    #[serde(default)]
    pub corrected: Option<Spanned<String>>,
    #[serde(default)]
    pub evidence: String,
    #[serde(default)]
    pub note: String,
    /// Compare numerically, to this relative tolerance (relative to the larger of the two
    /// values and of the largest entry of the matrix the quantity belongs to), at the spec's
    /// parameter values and at each of `at`: for forms published as rounded numbers.
    #[serde(default)]
    pub tolerance: Option<Spanned<f64>>,
    /// Parameter values to compare at, each table overriding the spec's (`[{ v = 0 }, { v = 1 }]`).
    #[serde(default)]
    pub at: Vec<indexmap::IndexMap<String, f64>>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Match,
    Erratum,
    Garbled,
}

/// The outcome of one item.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// Where the item is written: `file:line:col`.
    pub at: String,
    pub model: String,
    pub id: String,
    pub location: String,
    pub quantity: String,
    pub status: Status,
    /// `None` when the item holds; otherwise why it failed.
    pub failure: Option<String>,
    /// For garbled items: does our reading agree with the derivation?
    pub reading_agrees: Option<bool>,
    pub published: String,
    pub derived: String,
    pub corrected: Option<String>,
    pub evidence: String,
    pub note: String,
    pub ocr: String,
}

/// Look up a derived quantity by name.
pub fn quantity(sys: &mut System, eqs: &Equations, la: &LinearAnalysis, q: &str) -> Result<ExprId, String> {
    let q = q.trim();
    // `point(Q)`: Q at the operating point; `slope(Q, x)`: ∂Q/∂x there (the coefficient of δx
    // in a paper's linearised equation).
    if let Some(inner) = q.strip_prefix("point(").and_then(|r| r.strip_suffix(')')) {
        return point_quantity(sys, eqs, la, inner);
    }
    if let Some(inner) = q.strip_prefix("slope(").and_then(|r| r.strip_suffix(')')) {
        return slope_quantity(sys, eqs, la, inner);
    }
    if let Some(rest) = q.strip_prefix("linear.") {
        return linear_quantity(sys, la, rest);
    }
    if let Some(name) = q.strip_prefix("steady.") {
        return la
            .steady
            .iter()
            .find(|s| s.name == name.trim())
            .map(|s| s.solutions[0])
            .ok_or_else(|| format!("`{}` has no [steady.{}]", sys.name, name.trim()));
    }
    if let Some(name) = q.strip_prefix("force.") {
        let forces = crate::forces::constraint_forces(sys, eqs);
        return forces
            .iter()
            .find(|f| f.name.as_deref() == Some(name.trim()))
            .map(|f| f.value)
            .ok_or_else(|| format!("`{}` has no constraint force named `{}`", sys.name, name.trim()));
    }
    if let Some(name) = q.strip_prefix("relation.") {
        return relation_quantity(sys, la, name);
    }
    equation_quantity(sys, eqs, q)
}

/// `point(Q)`: Q at the operating point.
fn point_quantity(
    sys: &mut System,
    eqs: &Equations,
    la: &LinearAnalysis,
    inner: &str,
) -> Result<ExprId, String> {
    let e = quantity(sys, eqs, la, inner)?;
    let map = point_map(sys, la)?;
    let e = sys.pool.subs(e, &map);
    Ok(sys.pool.cancel(e))
}

/// `slope(Q, x)`: ∂Q/∂x at the operating point.
fn slope_quantity(
    sys: &mut System,
    eqs: &Equations,
    la: &LinearAnalysis,
    inner: &str,
) -> Result<ExprId, String> {
    let (inner, var) = inner
        .rsplit_once(',')
        .ok_or("slope(Q, x) needs a quantity and a coordinate or rate")?;
    let e = quantity(sys, eqs, la, inner)?;
    let var = var.trim();
    let map = point_map(sys, la)?;
    let x = map
        .iter()
        .find(|(k, _)| sys.pool.to_text(*k) == var)
        .and_then(|(k, _)| sys.pool.as_sym(*k))
        .ok_or_else(|| format!("slope: `{var}` is not a coordinate, rate or input of the operating point"))?;
    let d = sys.pool.diff(e, x);
    let d = sys.pool.subs(d, &map);
    Ok(sys.pool.cancel(d))
}

/// `relation.NAME` or `relation.NAME[k]`: a solution of a `[relation.NAME]`.
fn relation_quantity(sys: &System, la: &LinearAnalysis, name: &str) -> Result<ExprId, String> {
    let (name, k) = match name.split_once('[') {
        Some((n, rest)) => (
            n.trim(),
            rest.trim_end_matches(']')
                .trim()
                .parse::<usize>()
                .map_err(|e| e.to_string())?,
        ),
        None => (name.trim(), 0),
    };
    let rel = la
        .relations
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| format!("`{}` has no [relation.{name}]", sys.name))?;
    rel.solutions
        .get(k)
        .copied()
        .ok_or_else(|| format!("[relation.{name}] has {} solutions", rel.solutions.len()))
}

/// A quantity of the equations (`T`, `V`, `energy`, `M[i, j]`, `N[i]`, `R[i]`, `B[i, u]`,
/// `velocity[q]`), optionally the coefficient of a velocity monomial (`Q @ m`).
fn equation_quantity(sys: &mut System, eqs: &Equations, q: &str) -> Result<ExprId, String> {
    let coord_index = |name: &str| -> Result<usize, String> {
        let name = name.trim();
        eqs.independent
            .iter()
            .position(|c| sys.coord(*c).name == name)
            .ok_or_else(|| format!("`{name}` is not an independent coordinate of `{}`", sys.name))
    };
    let (head, args, mono) = {
        let (main, mono) = match q.split_once('@') {
            Some((a, b)) => (a.trim(), Some(b.trim())),
            None => (q, None),
        };
        match main.split_once('[') {
            Some((h, rest)) => {
                let inner = rest.strip_suffix(']').ok_or("missing `]`")?;
                (
                    h.trim(),
                    inner.split(',').map(|s| s.trim().to_string()).collect::<Vec<_>>(),
                    mono,
                )
            }
            None => (main, vec![], mono),
        }
    };
    let e = match (head, args.len()) {
        ("T", 0) => eqs.kinetic,
        ("V", 0) => eqs.potential,
        ("energy", 0) => eqs.energy,
        ("M", 2) => eqs.mass.get(coord_index(&args[0])?, coord_index(&args[1])?),
        ("N", 1) => eqs.forcing[coord_index(&args[0])?],
        ("R", 1) => eqs.remainder[coord_index(&args[0])?],
        ("B", 2) => {
            let j = eqs
                .input_names
                .iter()
                .position(|u| *u == args[1])
                .ok_or_else(|| format!("`{}` is not an input of `{}`", args[1], sys.name))?;
            eqs.input.get(coord_index(&args[0])?, j)
        }
        ("velocity", 1) => {
            let i = sys
                .coords
                .iter()
                .position(|c| c.name == args[0])
                .ok_or_else(|| format!("`{}` is not a coordinate of `{}`", args[0], sys.name))?;
            eqs.velocity_map[i]
        }
        _ => return Err(format!("unknown quantity `{q}`")),
    };
    match mono {
        None => Ok(e),
        Some(m) => monomial_coefficient(sys, e, m),
    }
}

/// The coefficient of the velocity monomial `m` in `e`.
fn monomial_coefficient(sys: &mut System, e: ExprId, m: &str) -> Result<ExprId, String> {
    let vars = velocity_symbols(sys);
    // The monomial may name only the symbols N̄ is collected by.
    let allowed: Vec<(String, ExprId)> = vars
        .iter()
        .map(|v| (sys.pool.symbol_name(*v).to_string(), sys.pool.sym_expr(*v)))
        .collect();
    let target = expr::parse(&mut sys.pool, m, &mut |n| {
        allowed.iter().find(|(k, _)| k == n).map(|(_, e)| *e)
    })
    .map_err(|e| {
        let names: Vec<&str> = allowed.iter().map(|(k, _)| k.as_str()).collect();
        format!(
            "bad monomial `{m}`: {} (velocity symbols: {})",
            e.message,
            names.join(", ")
        )
    })?;
    let terms = sys.pool.collect(e, &vars);
    Ok(terms
        .into_iter()
        .find(|(_, mm, _)| *mm == target)
        .map(|(_, _, c)| c)
        .unwrap_or_else(|| sys.pool.zero()))
}

/// The substitution of the operating point (every coordinate, independent rate and input).
fn point_map(sys: &mut System, la: &LinearAnalysis) -> Result<Vec<(ExprId, ExprId)>, String> {
    if la.linearization.point.is_empty() {
        return Err(format!("`{}` has no [operating_point]", sys.name));
    }
    la.linearization
        .point
        .iter()
        .map(|(name, v)| {
            let s = sys
                .pool
                .find_sym(name)
                .ok_or_else(|| format!("operating point names an unknown symbol `{name}`"))?;
            Ok((sys.pool.sym_expr(s), *v))
        })
        .collect()
}

/// Split `head[a, b]` into `("head", ["a", "b"])`.
fn split_index(q: &str) -> Result<(&str, Vec<String>), String> {
    match q.split_once('[') {
        Some((h, rest)) => {
            let inner = rest.strip_suffix(']').ok_or("missing `]`")?;
            Ok((h.trim(), inner.split(',').map(|s| s.trim().to_string()).collect()))
        }
        None => Ok((q.trim(), vec![])),
    }
}

/// `NAME.A[row, col]`, `NAME.B[row, input]`, `NAME.E[…]`, `NAME.C[output, col]`,
/// `NAME.D[output, input]`, `NAME.dx[state]` (the row of A x + B u + E u̇ in the state, input
/// and input-rate symbols), `NAME.ctrb[i, j]` and `NAME.obsv[i, j]` (1-based),
/// `NAME.ctrb_det`, `NAME.obsv_det`, `NAME.charpoly` (in `s`), `NAME.H[output, input]` (in
/// `s`), `NAME.closed_loop` (in `s` and `k1 … kn`).
fn linear_quantity(sys: &mut System, la: &LinearAnalysis, q: &str) -> Result<ExprId, String> {
    let (name, rest) = q
        .split_once('.')
        .ok_or_else(|| format!("expected `linear.NAME.QUANTITY`, got `linear.{q}`"))?;
    let k = la
        .linearization
        .models
        .iter()
        .position(|m| m.name == name)
        .ok_or_else(|| format!("`{}` has no [linear.{name}]", sys.name))?;
    let m = &la.linearization.models[k];
    let an = &la.analyses[k];
    let (head, args) = split_index(rest)?;
    let pos = |names: &[String], n: &str, what: &str| model_position(names, n, what, name);
    let idx = one_based;
    Ok(match (head, args.len()) {
        ("A", 2) => m.a.get(
            pos(&m.state, &args[0], "a state")?,
            pos(&m.state, &args[1], "a state")?,
        ),
        ("B", 2) => m.b.get(
            pos(&m.state, &args[0], "a state")?,
            pos(&m.inputs, &args[1], "an input")?,
        ),
        ("E", 2) => m.e.get(
            pos(&m.state, &args[0], "a state")?,
            pos(&m.inputs, &args[1], "an input")?,
        ),
        ("C", 2) => m.c.get(
            pos(&m.outputs, &args[0], "an output")?,
            pos(&m.state, &args[1], "a state")?,
        ),
        ("D", 2) => m.d.get(
            pos(&m.outputs, &args[0], "an output")?,
            pos(&m.inputs, &args[1], "an input")?,
        ),
        ("dx", 1) => {
            let i = pos(&m.state, &args[0], "a state")?;
            dx_row(sys, m, i)
        }
        ("ctrb", 2) => an
            .ctrb
            .get(idx(&args[0], an.ctrb.rows)?, idx(&args[1], an.ctrb.cols)?),
        ("obsv", 2) => an
            .obsv
            .get(idx(&args[0], an.obsv.rows)?, idx(&args[1], an.obsv.cols)?),
        ("ctrb_det", 0) => an.ctrb_det.ok_or("the controllability matrix is not square")?,
        ("obsv_det", 0) => an.obsv_det.ok_or("the observability matrix is not square")?,
        ("charpoly", 0) => poly_in(&mut sys.pool, &an.charpoly, an.s),
        ("closed_loop", 0) => {
            let c = an
                .closed_loop
                .clone()
                .ok_or("the closed loop polynomial needs one input")?;
            poly_in(&mut sys.pool, &c, an.s)
        }
        ("mass" | "damping" | "stiffness", 2) => second_order_entry(sys, m, head, &args, &pos)?,
        ("H", 2) => {
            an.transfer
                .iter()
                .find(|t| t.output == args[0] && t.input == args[1])
                .ok_or_else(|| format!("no transfer function {} / {}", args[0], args[1]))?
                .h
        }
        _ => return Err(format!("unknown linear quantity `{rest}`")),
    })
}

/// The position of `n` in `names`, or the error naming what it should be in linear model `name`.
fn model_position(names: &[String], n: &str, what: &str, name: &str) -> Result<usize, String> {
    names.iter().position(|x| x == n).ok_or_else(|| {
        format!(
            "`{n}` is not {what} of linear model `{name}` ({})",
            names.join(", ")
        )
    })
}

/// The 0-based index of the 1-based index `n` in 1..`len`.
fn one_based(n: &str, len: usize) -> Result<usize, String> {
    let i: usize = n.parse().map_err(|_| format!("`{n}` is not a 1-based index"))?;
    if i == 0 || i > len {
        return Err(format!("index {i} is out of range 1..{len}"));
    }
    Ok(i - 1)
}

/// `NAME.mass[i, j]`, `NAME.damping[i, j]` or `NAME.stiffness[i, j]`: an entry of the
/// model's second-order form.
fn second_order_entry(
    sys: &mut System,
    m: &LinearModel,
    head: &str,
    args: &[String],
    pos: &dyn Fn(&[String], &str, &str) -> Result<usize, String>,
) -> Result<ExprId, String> {
    let (mm, cc, kk) = second_order(sys, m)?;
    let n = m.state.len() / 2;
    let i = pos(&m.state[..n], &args[0], "a position")?;
    let j = pos(&m.state[..n], &args[1], "a position")?;
    Ok(match head {
        "mass" => mm.get(i, j),
        "damping" => cc.get(i, j),
        _ => kk.get(i, j),
    })
}

/// The second-order form `M q̈ + C q̇ + K q = u` of a linear model whose state is positions
/// then their rates (`[phi, delta, phid, deltad]`) with as many inputs as positions:
/// `M = B₂⁻¹`, `C = −M A₂₂`, `K = −M A₂₁` (A₂ₖ, B₂ the rows of the rates). Left as DAGs
/// (not brought to lowest terms): they are for numeric comparison.
pub fn second_order(
    sys: &mut System,
    m: &LinearModel,
) -> Result<(expr::Matrix, expr::Matrix, expr::Matrix), String> {
    let n = m.state.len() / 2;
    let shape = m.state.len() == 2 * n
        && (0..n).all(|i| m.state[n + i] == format!("{}d", m.state[i]))
        && m.inputs.len() == n;
    if !shape {
        return Err(format!(
            "`{}` is not in second-order form: its state must be positions then their rates ([q, qd]) with one input per position",
            m.name
        ));
    }
    let low: Vec<usize> = (n..2 * n).collect();
    let first: Vec<usize> = (0..n).collect();
    let inputs: Vec<usize> = (0..n).collect();
    let p = &mut sys.pool;
    let b2 = m.b.select(&low, &inputs);
    let det = crate::form::det(p, &b2);
    let adj = crate::form::adjugate(p, &b2);
    let mass = p.mat_map(&adj, |p, x| p.div(x, det));
    let a21 = m.a.select(&low, &first);
    let a22 = m.a.select(&low, &low);
    let k = p.mat_mul(&mass, &a21);
    let k = p.mat_map(&k, |p, x| p.neg(x));
    let c = p.mat_mul(&mass, &a22);
    let c = p.mat_map(&c, |p, x| p.neg(x));
    Ok((mass, c, k))
}

/// The largest |entry| of the matrix a linear quantity belongs to, at `b` (0 for others).
fn matrix_scale(sys: &mut System, la: &LinearAnalysis, q: &str, b: &expr::Bindings) -> f64 {
    let Some(rest) = q.trim().strip_prefix("linear.") else {
        return 0.0;
    };
    let Some((name, rest)) = rest.split_once('.') else {
        return 0.0;
    };
    let Some(m) = la.linearization.models.iter().find(|m| m.name == name).cloned() else {
        return 0.0;
    };
    let head = rest.split('[').next().unwrap_or("").trim();
    let mat = match head {
        "A" => m.a.clone(),
        "B" => m.b.clone(),
        "C" => m.c.clone(),
        "D" => m.d.clone(),
        "mass" | "damping" | "stiffness" => match second_order(sys, &m) {
            Ok((mm, cc, kk)) => match head {
                "mass" => mm,
                "damping" => cc,
                _ => kk,
            },
            Err(_) => return 0.0,
        },
        _ => return 0.0,
    };
    mat.data
        .iter()
        .filter_map(|e| sys.pool.eval(*e, b).ok())
        .fold(0.0, |a, x| a.max(x.abs()))
}

/// Row `i` of `A x + B u + E u̇`, with the state named by its coordinate and rate symbols.
fn dx_row(sys: &mut System, m: &LinearModel, i: usize) -> ExprId {
    let mut terms = Vec::new();
    for (j, v) in m.state_vars.iter().enumerate() {
        let x = match *v {
            StateVar::Position(c) => sys.coord(c).q,
            StateVar::Rate(c) => sys.coord(c).qd,
        };
        terms.push(sys.pool.mul2(m.a.get(i, j), x));
    }
    for (j, u) in m.inputs.iter().enumerate() {
        let us = sys.pool.sym(u);
        terms.push(sys.pool.mul2(m.b.get(i, j), us));
        if let Some(ud) = sys.pool.as_sym(us).and_then(|s| sys.pool.existing_dt(s)) {
            let ude = sys.pool.sym_expr(ud);
            terms.push(sys.pool.mul2(m.e.get(i, j), ude));
        }
    }
    sys.pool.add(&terms)
}

/// Check one published file against its derived model.
pub fn check_file(
    path: &Path,
    text: &str,
    sys: &mut System,
    eqs: &Equations,
    la: &LinearAnalysis,
) -> Result<Vec<Outcome>, Diagnostics> {
    let mut sources = Sources::default();
    let fid: FileId = sources.add(path, text.to_string());
    let file: PublishedFile = toml::from_str(text).map_err(|e| {
        Diagnostics::new(
            sources.clone(),
            vec![Diagnostic::at(
                fid,
                e.span().unwrap_or(0..0),
                e.message().to_string(),
            )],
        )
    })?;
    let errors = Vec::new();
    let mut out = Vec::new();
    let known = known_names(sys);
    let mut ck = FileCheck {
        path,
        text,
        fid,
        eqs,
        la,
        model: &file.model,
        known,
        errors,
    };
    // Analysis symbols (s, k1 … kn), and the abbreviations, bound to derived quantities.
    ck.bind_analysis_symbols(sys);
    ck.bind_abbreviations(sys, &file);
    let mut ids: Vec<&str> = Vec::new();
    for it in &file.items {
        let item = it.get_ref();
        if ids.contains(&item.id.get_ref().as_str()) {
            ck.errors.push(
                Diagnostic::at(
                    fid,
                    item.id.span(),
                    format!("a second item with id `{}`", item.id.get_ref()),
                )
                .label("ids must be unique in a file"),
            );
            continue;
        }
        ids.push(item.id.get_ref());
        if let Some(outcome) = ck.item(sys, item) {
            out.push(outcome);
        }
    }
    if ck.errors.is_empty() {
        Ok(out)
    } else {
        Err(Diagnostics::new(sources, ck.errors))
    }
}

/// What checking the items of one published file shares.
struct FileCheck<'a> {
    path: &'a Path,
    text: &'a str,
    fid: FileId,
    eqs: &'a Equations,
    la: &'a LinearAnalysis,
    /// The published file's `model`.
    model: &'a str,
    /// The names a published form may use, with what they stand for.
    known: Vec<(String, ExprId)>,
    errors: Vec<Diagnostic>,
}

/// The forms one item compares: the derived quantity, the published form and its correction.
struct Forms {
    derived: ExprId,
    published: ExprId,
    corrected: Option<ExprId>,
}

impl FileCheck<'_> {
    /// Binds the analysis symbols (s, k1 … kn) not already known.
    fn bind_analysis_symbols(&mut self, sys: &mut System) {
        let known = &mut self.known;
        for an in &self.la.analyses {
            for s in std::iter::once(an.s).chain(an.gains.iter().copied()) {
                let name = sys.pool.symbol_name(s).to_string();
                if !known.iter().any(|(k, _)| *k == name) {
                    known.push((name, sys.pool.sym_expr(s)));
                }
            }
        }
    }

    /// Binds the file's abbreviations to the derived quantities they name.
    fn bind_abbreviations(&mut self, sys: &mut System, file: &PublishedFile) {
        let (eqs, la, fid) = (self.eqs, self.la, self.fid);
        let (known, errors) = (&mut self.known, &mut self.errors);
        for (abbr, q) in &file.abbreviations {
            match expr::budget::run(CHECK_LIMITS, || quantity(sys, eqs, la, q.get_ref())) {
                Ok(Ok(e)) => known.push((abbr.clone(), e)),
                Ok(Err(msg)) => errors.push(Diagnostic::at(fid, q.span(), msg)),
                Err(ex) => errors.push(Diagnostic::at(
                    fid,
                    q.span(),
                    format!("computing the quantity stopped: {ex}"),
                )),
            }
        }
    }

    /// Checks one item: its outcome, or `None` when it has an error (recorded in `errors`).
    fn item(&mut self, sys: &mut System, item: &Item) -> Option<Outcome> {
        let fid = self.fid;
        let status = match item.status.get_ref().as_str() {
            "match" => Status::Match,
            "erratum" => Status::Erratum,
            "garbled" => Status::Garbled,
            other => {
                self.errors.push(
                    Diagnostic::at(fid, item.status.span(), format!("unknown status `{other}`"))
                        .help("use match, erratum or garbled"),
                );
                return None;
            }
        };
        let derived = self.derived(sys, item)?;
        let published = self.parse(sys, &item.published)?;
        let corrected = match &item.corrected {
            Some(c) => match self.parse(sys, c) {
                Some(e) => Some(e),
                None => return None,
            },
            None => None,
        };
        let forms = Forms {
            derived,
            published,
            corrected,
        };
        if let Some(t) = &item.tolerance {
            let t = *t.get_ref();
            if !(t.is_finite() && t > 0.0 && t < 1.0) {
                self.errors.push(
                    Diagnostic::at(
                        fid,
                        item.tolerance.as_ref().expect("set").span(),
                        format!("tolerance {t} is not in (0, 1)"),
                    )
                    .label("a relative tolerance"),
                );
                return None;
            }
        }
        let equal = if item.tolerance.is_some() {
            self.numeric(sys, item, derived, published)?
        } else {
            self.zero(sys, derived, published, &item.published)?
        };
        let (failure, reading_agrees) = self.verdict(sys, item, status, equal, &forms)?;
        Some(self.outcome(sys, item, status, (failure, reading_agrees), &forms))
    }

    /// The derived quantity the item names, computed under the check's budget.
    fn derived(&mut self, sys: &mut System, item: &Item) -> Option<ExprId> {
        let (eqs, la, fid) = (self.eqs, self.la, self.fid);
        match expr::budget::run(CHECK_LIMITS, || quantity(sys, eqs, la, item.quantity.get_ref())) {
            Ok(Ok(e)) => Some(e),
            Ok(Err(msg)) => {
                self.errors.push(Diagnostic::at(fid, item.quantity.span(), msg));
                None
            }
            Err(ex) => {
                self.errors.push(Diagnostic::at(
                    fid,
                    item.quantity.span(),
                    format!("computing the quantity stopped: {ex}"),
                ));
                None
            }
        }
    }

    /// A published form parsed in the known names.
    fn parse(&mut self, sys: &mut System, s: &Spanned<String>) -> Option<ExprId> {
        let (text, fid, known) = (self.text, self.fid, &self.known);
        let r = expr::parse(&mut sys.pool, s.get_ref(), &mut |n| {
            known.iter().find(|(k, _)| k == n).map(|(_, e)| *e)
        });
        match r {
            Ok(e) => Some(e),
            Err(pe) => {
                // Decoded offsets go through the literal's escapes to the file.
                let span = match crate::span_map::StringMap::new(text, s.span().start, s.get_ref()) {
                    Some(m) => m.range(pe.span.clone()),
                    None => s.span(),
                };
                self.errors
                    .push(Diagnostic::at(fid, span, pe.message).label("here"));
                None
            }
        }
    }

    /// Whether `a` equals the derived form by the exact zero test.
    fn zero(&mut self, sys: &mut System, derived: ExprId, a: ExprId, at: &Spanned<String>) -> Option<bool> {
        let (fid, errors) = (self.fid, &mut self.errors);
        // The comparison runs under the engine's budget: a published form is user input.
        let r = expr::budget::run(CHECK_LIMITS, || {
            let d = sys.pool.sub(a, derived);
            sys.pool.is_zero_exact(d)
        });
        r.map_err(|ex| {
            errors.push(
                Diagnostic::at(
                    fid,
                    at.span(),
                    format!("comparing this form with the derivation stopped: {ex}"),
                )
                .label("too large to compare"),
            )
        })
        .ok()
    }

    /// A numeric item: both sides evaluated at the parameter values (and at each `at`).
    fn numeric(&mut self, sys: &mut System, item: &Item, derived: ExprId, a: ExprId) -> Option<bool> {
        let (la, fid, errors) = (self.la, self.fid, &mut self.errors);
        let tol = *item.tolerance.as_ref()?.get_ref();
        let mut points = item.at.clone();
        if points.is_empty() {
            points.push(indexmap::IndexMap::new());
        }
        let mut ok = true;
        for pt in &points {
            let over: Vec<(String, f64)> = pt.iter().map(|(k, v)| (k.clone(), *v)).collect();
            let b = match crate::control::bindings(sys, &over) {
                Ok(b) => b,
                Err(e) => {
                    errors.push(Diagnostic::at(fid, item.id.span(), e).label("in this item"));
                    return None;
                }
            };
            let (pv, dv) = match (sys.pool.eval(a, &b), sys.pool.eval(derived, &b)) {
                (Ok(p), Ok(d)) => (p, d),
                (Err(e), _) | (_, Err(e)) => {
                    errors.push(Diagnostic::at(fid, item.id.span(), e.to_string()).label("in this item"));
                    return None;
                }
            };
            // Relative to the entry; for a published zero, to the matrix's largest entry.
            let scale = if pv != 0.0 {
                pv.abs().max(dv.abs())
            } else {
                dv.abs().max(matrix_scale(sys, la, item.quantity.get_ref(), &b))
            };
            if !(pv.is_finite() && dv.is_finite()) || (pv - dv).abs() > tol * scale {
                ok = false;
            }
        }
        Some(ok)
    }

    /// The item's failure (if any) and, for a garbled item, whether our reading agrees;
    /// `None` when comparing the corrected form stopped.
    fn verdict(
        &mut self,
        sys: &mut System,
        item: &Item,
        status: Status,
        equal: bool,
        forms: &Forms,
    ) -> Option<(Option<String>, Option<bool>)> {
        let (derived, corrected) = (forms.derived, forms.corrected);
        Some(match status {
            Status::Match => (
                (!equal).then(|| "the published form differs from the derived one".to_string()),
                None,
            ),
            Status::Erratum => {
                if equal {
                    (
                        Some("marked erratum, but the published form equals the derived one".to_string()),
                        None,
                    )
                } else if item.evidence.trim().is_empty() {
                    (Some("an erratum needs evidence".to_string()), None)
                } else if let Some(c) = corrected {
                    let ok = if item.tolerance.is_some() {
                        self.numeric(sys, item, derived, c)
                    } else {
                        self.zero(sys, derived, c, item.corrected.as_ref().expect("parsed"))
                    };
                    let ok = ok?;
                    (
                        (!ok).then(|| "the corrected form differs from the derived one".to_string()),
                        None,
                    )
                } else {
                    (None, None)
                }
            }
            Status::Garbled => (None, Some(equal)),
        })
    }

    /// The item's outcome, with its forms as text.
    fn outcome(
        &self,
        sys: &mut System,
        item: &Item,
        status: Status,
        (failure, reading_agrees): (Option<String>, Option<bool>),
        forms: &Forms,
    ) -> Outcome {
        let (derived, published, corrected) = (forms.derived, forms.published, forms.corrected);
        let (line, col) = crate::diag::line_col(self.text, item.id.span().start);
        Outcome {
            at: format!("{}:{line}:{col}", self.path.display()),
            model: self.model.to_string(),
            id: item.id.get_ref().clone(),
            location: item.location.clone(),
            quantity: item.quantity.get_ref().clone(),
            status,
            failure,
            reading_agrees,
            published: sys.pool.to_text(published),
            derived: if item.tolerance.is_some() {
                // A numeric item: its value at the spec's parameter values (the form may be a
                // large unreduced DAG).
                match crate::control::bindings(sys, &[])
                    .ok()
                    .and_then(|b| sys.pool.eval(derived, &b).ok())
                {
                    Some(v) => format!("{v:.15e} (at the parameter values)"),
                    None => "(not evaluable)".to_string(),
                }
            } else {
                sys.pool.to_text(derived)
            },
            corrected: corrected.map(|c| sys.pool.to_text(c)),
            evidence: item.evidence.clone(),
            note: item.note.clone(),
            ocr: item.ocr.clone(),
        }
    }
}

/// The names a published form may use: parameters, coordinates and their rates, inputs and
/// input rates.
fn known_names(sys: &mut System) -> Vec<(String, ExprId)> {
    let mut syms = Vec::new();
    for c in &sys.coords {
        for e in [c.q, c.qd, c.qdd] {
            syms.push(sys.pool.as_sym(e).unwrap());
        }
        if let crate::system::Role::KinematicInput(u) = &c.role {
            let s = sys.pool.as_sym(*u).unwrap();
            syms.push(s);
            syms.extend(sys.pool.existing_dt(s));
        }
    }
    syms.extend(sys.params.iter().map(|p| p.sym));
    syms.extend(sys.inputs.iter().map(|i| i.sym));
    syms.into_iter()
        .map(|s| (sys.pool.symbol_name(s).to_string(), sys.pool.sym_expr(s)))
        .collect()
}

/// `published: N match, E errata, G garbled, F failed`.
pub fn summary(outcomes: &[Outcome]) -> String {
    let count = |s: Status| {
        outcomes
            .iter()
            .filter(|o| o.status == s && o.failure.is_none())
            .count()
    };
    let failed = outcomes.iter().filter(|o| o.failure.is_some()).count();
    format!(
        "published: {} match, {} errata, {} garbled, {} failed",
        count(Status::Match),
        count(Status::Erratum),
        count(Status::Garbled),
        failed
    )
}
