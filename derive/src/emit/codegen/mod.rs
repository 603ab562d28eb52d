//! Rust code for a derived model: token trees built with `quote`, printed with `prettyplease`.
//!
//! Every function is a straight-line program over the model's expressions: common
//! subexpressions become `let` temporaries (in id order, a topological order), each
//! coordinate's sine and cosine come from one `sin_cos`, and outputs go to caller-provided
//! fixed-size arrays. Nothing allocates, nothing panics; the right-hand side solves
//! `M̄ ν̇ = F` with the runtime's fixed-size Cholesky and returns its error.
//!
//! The generated code calls only `::runtime` (the `Model` trait, `math`, `linalg`), so it is
//! `no_std` whenever the runtime is.

use crate::analysis::Analysis;
use crate::equations::Equations;
use crate::linear::{generalized_force, input_symbols, LinearModel, Linearization};
use crate::system::System;
use expr::{ExprId, Func, Node, Pool, SymId, Q};
use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};
use std::collections::{BTreeMap, BTreeSet, HashMap};

mod linear;
mod module;
pub mod tape;

/// What a symbol is in the generated code.
#[derive(Clone)]
enum Var {
    Param(usize),
    State(usize),
    Input(usize),
    InputRate(usize),
}

/// The model's names and where every symbol lives.
pub struct Layout {
    pub model: String,
    pub params: Vec<(String, f64, String, String)>,
    pub state: Vec<String>,
    pub inputs: Vec<String>,
    pub n_coords: usize,
    pub n_independent: usize,
    vars: BTreeMap<SymId, (Var, Ident)>,
}

pub(crate) fn ident(name: &str) -> Ident {
    // Keywords and the generated code's own names get a trailing underscore.
    const TAKEN: &[&str] = &[
        "p", "pp", "x", "u", "ud", "out", "dx", "mm", "f", "qd", "a", "b", "c", "d",
    ];
    // `parN` names the shared parameter products.
    let product_name = name
        .strip_prefix("par")
        .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()));
    match syn::parse_str::<Ident>(name) {
        Ok(i)
            if !TAKEN.contains(&name)
                && !product_name
                && !name.starts_with("tmp")
                && !name.starts_with("sin_")
                && !name.starts_with("cos_") =>
        {
            i
        }
        _ => format_ident!("{}_", name),
    }
}

impl Layout {
    pub fn new(sys: &mut System, eqs: &Equations) -> Layout {
        let mut vars = BTreeMap::new();
        let params = sys
            .params
            .iter()
            .map(|p| (p.name.clone(), p.value, p.unit.clone(), p.description.clone()))
            .collect::<Vec<_>>();
        for (i, p) in sys.params.iter().enumerate() {
            vars.insert(p.sym, (Var::Param(i), ident(&p.name)));
        }
        let mut state = Vec::new();
        for c in &sys.coords {
            vars.insert(sys.sym_of(c.q), (Var::State(state.len()), ident(&c.name)));
            state.push(c.name.clone());
        }
        let n_coords = state.len();
        for &c in &eqs.independent {
            let qd = sys.coord(c).qd;
            let name = sys.pool.to_text(qd);
            vars.insert(sys.sym_of(qd), (Var::State(state.len()), ident(&name)));
            state.push(name);
        }
        let us = input_symbols(sys, eqs);
        for (j, &u) in us.iter().enumerate() {
            let s = sys.sym_of(u);
            vars.insert(s, (Var::Input(j), ident(&eqs.input_names[j])));
            if let Some(ud) = sys.pool.existing_dt(s) {
                let name = sys.pool.symbol_name(ud).to_string();
                vars.insert(ud, (Var::InputRate(j), ident(&name)));
            }
        }
        Layout {
            model: sys.name.clone(),
            params,
            state,
            inputs: eqs.input_names.clone(),
            n_coords,
            n_independent: eqs.independent.len(),
            vars,
        }
    }

    /// `let` bindings for the parameters `outs` use (what the parameter-only temporaries read).
    fn param_bindings(&self, pool: &Pool, outs: &[ExprId]) -> Result<TokenStream, String> {
        self.bindings_of(pool, outs, true)
    }

    /// `let` bindings for the symbols `outs` use (parameters from `p`, state from `x`, …).
    fn bindings(&self, pool: &Pool, outs: &[ExprId]) -> Result<TokenStream, String> {
        self.bindings_of(pool, outs, false)
    }

    fn bindings_of(&self, pool: &Pool, outs: &[ExprId], params_only: bool) -> Result<TokenStream, String> {
        let mut used = std::collections::BTreeSet::new();
        for &o in outs {
            for s in pool.symbols(o) {
                used.insert(s);
            }
        }
        let mut ts = TokenStream::new();
        for s in used {
            let Some((v, id)) = self.vars.get(&s) else {
                return Err(format!(
                    "`{}` of `{}` is neither a parameter, a state nor an input: cannot generate code for it",
                    pool.symbol_name(s),
                    self.model
                ));
            };
            if params_only && !matches!(v, Var::Param(_)) {
                continue;
            }
            ts.extend(match v {
                Var::Param(i) => {
                    let f = ident(&self.params[*i].0);
                    quote!(let #id = p.#f;)
                }
                Var::State(i) => {
                    let i = ix(*i);
                    quote!(let #id = x[#i];)
                }
                Var::Input(i) => {
                    let i = ix(*i);
                    quote!(let #id = u[#i];)
                }
                Var::InputRate(i) => {
                    let i = ix(*i);
                    quote!(let #id = ud[#i];)
                }
            });
        }
        Ok(ts)
    }
}

fn lit(v: f64) -> TokenStream {
    let l = Literal::f64_unsuffixed(v);
    quote!(#l)
}

fn q_lit(q: &Q) -> TokenStream {
    lit(q.to_f64())
}

/// A straight-line program for a list of outputs.
/// The `let` statements of a program: all of them in order (`all`), and the same statements
/// split into those that read parameters and constants only (`pre`, naming `hoisted`: what a
/// prepared right-hand side computes once per parameter set) and the others (`rest`), each
/// part in the original order.
#[derive(Default)]
struct Lets {
    all: TokenStream,
    pre: TokenStream,
    rest: TokenStream,
    hoisted: Vec<Ident>,
}

impl Lets {
    fn push(&mut self, names: &[&Ident], stmt: TokenStream, param_only: bool) {
        self.all.extend(stmt.clone());
        if param_only {
            self.pre.extend(stmt);
            self.hoisted.extend(names.iter().map(|n| (*n).clone()));
        } else {
            self.rest.extend(stmt);
        }
    }
}

/// Whether an expression reads parameters and constants only, memoised over the nodes seen.
struct ParamOnly<'p> {
    params: &'p std::collections::BTreeSet<ExprId>,
    memo: HashMap<ExprId, bool>,
}

impl<'p> ParamOnly<'p> {
    fn new(params: &'p std::collections::BTreeSet<ExprId>) -> Self {
        ParamOnly {
            params,
            memo: HashMap::new(),
        }
    }

    /// Iteratively (a derived DAG can be deep): a node is parameter-only when it is a
    /// parameter, has no symbol below it, or all its arguments are.
    fn test(&mut self, pool: &Pool, e: ExprId) -> bool {
        let mut stack = vec![(e, false)];
        while let Some((x, expanded)) = stack.pop() {
            if self.memo.contains_key(&x) {
                continue;
            }
            if let Node::Sym(_) = pool.node(x) {
                self.memo.insert(x, self.params.contains(&x));
                continue;
            }
            let args = pool.args(x);
            if expanded {
                let v = args.iter().all(|a| self.memo[a]);
                self.memo.insert(x, v);
            } else {
                stack.push((x, true));
                stack.extend(
                    args.into_iter()
                        .filter(|a| !self.memo.contains_key(a))
                        .map(|a| (a, false)),
                );
            }
        }
        self.memo[&e]
    }
}

struct Program<'a> {
    pool: &'a Pool,
    names: BTreeMap<ExprId, TokenStream>,
    /// Products of parameters shared by several products (`m R²`), by their factor list.
    param_products: BTreeMap<Vec<(ExprId, Q)>, TokenStream>,
    /// Integer powers (k ≥ 2) shared by several products (`cos θ²`).
    powers: BTreeMap<(ExprId, u64), TokenStream>,
    /// The parameter symbols' nodes.
    params: std::collections::BTreeSet<ExprId>,
    /// The names of the spec's symbols: a shared power's name (`theta_2`) must not shadow one.
    symbol_names: std::collections::BTreeSet<String>,
}

/// A product's parameter factors, and its integer powers (k ≥ 2) of other bases.
type ProductSplit = (Vec<(ExprId, Q)>, Vec<(ExprId, u64)>);

/// The parameter factors of a product, and its integer powers of other bases.
fn split_product(params: &std::collections::BTreeSet<ExprId>, factors: &[(ExprId, Q)]) -> ProductSplit {
    let mut pp = Vec::new();
    let mut pw = Vec::new();
    for (b, x) in factors {
        if params.contains(b) && x.is_integer() && x.is_positive() {
            pp.push((*b, x.clone()));
        } else if x.is_integer() && x.is_positive() {
            let k = x.to_i64().unwrap_or(1) as u64;
            if k >= 2 {
                pw.push((*b, k));
            }
        }
    }
    (pp, pw)
}

/// The names of the layout's symbols by their nodes, and the parameters' nodes.
fn named_symbols(pool: &mut Pool, layout: &Layout) -> (BTreeMap<ExprId, TokenStream>, BTreeSet<ExprId>) {
    let mut names = BTreeMap::new();
    let mut params = std::collections::BTreeSet::new();
    for (s, (v, id)) in &layout.vars {
        let e = pool.sym_expr(*s);
        names.insert(e, quote!(#id));
        if matches!(v, Var::Param(_)) {
            params.insert(e);
        }
    }
    (names, params)
}

/// The sines and cosines among `temps` by argument, each with both ids (the sine's and the
/// cosine's, interning the partner).
fn trig_partners(pool: &mut Pool, temps: &[ExprId]) -> BTreeMap<ExprId, (ExprId, ExprId)> {
    // Sines and cosines by argument, with the partner's id.
    let mut trig: BTreeMap<ExprId, (ExprId, ExprId)> = BTreeMap::new();
    for &t in temps {
        if let Node::Func(Func::Sin | Func::Cos, arg) = pool.node(t).clone() {
            let sn = pool.func(Func::Sin, arg);
            let cn = pool.func(Func::Cos, arg);
            trig.entry(arg).or_insert((sn, cn));
        }
    }
    trig
}

/// How often each parameter product (of degree ≥ 2, short of the whole product) and each
/// integer power (k ≥ 2) occurs in the products the outputs reach.
type SharedCounts = (BTreeMap<Vec<(ExprId, Q)>, usize>, BTreeMap<(ExprId, u64), usize>);

/// The [`SharedCounts`] of the nodes `outs` reach.
fn shared_counts(pool: &Pool, params: &BTreeSet<ExprId>, outs: &[ExprId]) -> SharedCounts {
    // Shared parameter products and powers, over the nodes the outputs reach.
    let mut pp_count: BTreeMap<Vec<(ExprId, Q)>, usize> = BTreeMap::new();
    let mut pw_count: BTreeMap<(ExprId, u64), usize> = BTreeMap::new();
    let mut seen = std::collections::BTreeSet::new();
    let mut stack: Vec<ExprId> = outs.to_vec();
    while let Some(e) = stack.pop() {
        if !seen.insert(e) {
            continue;
        }
        if let Node::Mul { factors, .. } = pool.node(e) {
            let (pp, pw) = split_product(params, factors);
            let deg: i64 = pp.iter().map(|(_, x)| x.to_i64().unwrap_or(1)).sum();
            if deg >= 2 && pp.len() < factors.len() {
                *pp_count.entry(pp).or_default() += 1;
            }
            for k in pw {
                *pw_count.entry(k).or_default() += 1;
            }
        }
        stack.extend(pool.args(e));
    }
    (pp_count, pw_count)
}

impl<'a> Program<'a> {
    /// Temporaries for `outs`: names for the symbols; products of parameters and integer
    /// powers shared by several products (`par1 = m R²`, `cos_theta_2 = cos θ²`); one
    /// `sin_cos` per angle; `tmpN` for the rest (in id order). Interning the partner of a
    /// sine or cosine may add a node to the pool; nothing else is created.
    fn new(pool: &'a mut Pool, layout: &Layout, outs: &[ExprId]) -> (Program<'a>, Lets) {
        let cse = pool.cse(outs);
        let (names, params) = named_symbols(pool, layout);
        let trig = trig_partners(pool, &cse.temps);
        let pool: &'a Pool = pool;
        let (pp_count, pw_count) = shared_counts(pool, &params, outs);
        let mut p = Program {
            pool,
            names,
            param_products: BTreeMap::new(),
            powers: BTreeMap::new(),
            params: params.clone(),
            symbol_names: layout.vars.values().map(|(_, id)| id.to_string()).collect(),
        };
        let mut body = Lets::default();
        let mut fixed = ParamOnly::new(&params);
        p.name_param_products(&mut body, pp_count);
        let pending = p.name_symbol_powers(&mut body, &mut fixed, pw_count);
        p.name_temps(&mut body, &mut fixed, &cse.temps, &trig, &pending);
        (p, body)
    }

    /// `let parK = …;` for every parameter product shared by two or more products.
    fn name_param_products(&mut self, body: &mut Lets, pp_count: BTreeMap<Vec<(ExprId, Q)>, usize>) {
        let mut k = 0;
        for (pp, c) in pp_count {
            if c < 2 {
                continue;
            }
            k += 1;
            let name = format_ident!("par{}", k as usize);
            let v = self.product(&pp);
            body.push(&[&name], quote!(let #name = #v;), true);
            self.param_products.insert(pp, quote!(#name));
        }
    }

    /// Names the powers shared by two or more products whose base is already named; returns
    /// the others, to be named after their base.
    fn name_symbol_powers(
        &mut self,
        body: &mut Lets,
        fixed: &mut ParamOnly<'_>,
        pw_count: BTreeMap<(ExprId, u64), usize>,
    ) -> Vec<(ExprId, u64)> {
        let pool = self.pool;
        let shared: Vec<(ExprId, u64)> = pw_count
            .into_iter()
            .filter(|(_, c)| *c >= 2)
            .map(|(x, _)| x)
            .collect();
        // Powers of bases that already have names (symbols) now; the others after their base.
        let mut pending: Vec<(ExprId, u64)> = Vec::new();
        for &(b, kk) in &shared {
            if self.names.contains_key(&b) {
                let only = fixed.test(pool, b);
                self.name_power(body, b, kk, only);
            } else {
                pending.push((b, kk));
            }
        }
        pending
    }

    /// Names the temporaries not named yet, in id order: one `sin_cos` per angle, `tmpN` for
    /// the rest, each followed by the pending shared powers of it.
    fn name_temps(
        &mut self,
        body: &mut Lets,
        fixed: &mut ParamOnly<'_>,
        temps: &[ExprId],
        trig: &BTreeMap<ExprId, (ExprId, ExprId)>,
        pending: &[(ExprId, u64)],
    ) {
        let pool = self.pool;
        let mut k = 0usize;
        let mut angles = 0usize;
        for &t in temps {
            if self.names.contains_key(&t) {
                continue;
            }
            if let Node::Func(Func::Sin | Func::Cos, arg) = pool.node(t).clone() {
                let (se, ce) = trig[&arg];
                let (sn, cn) = match pool.node(arg) {
                    Node::Sym(s) => (
                        format_ident!("sin_{}", pool.symbol_name(*s)),
                        format_ident!("cos_{}", pool.symbol_name(*s)),
                    ),
                    _ => {
                        angles += 1;
                        (format_ident!("sin_{}", angles), format_ident!("cos_{}", angles))
                    }
                };
                let a = self.emit(arg);
                let only = fixed.test(pool, arg);
                body.push(
                    &[&sn, &cn],
                    quote!(let (#sn, #cn) = ::runtime::math::sin_cos(#a);),
                    only,
                );
                self.names.insert(se, quote!(#sn));
                self.names.insert(ce, quote!(#cn));
                for &(b, kk) in pending {
                    if b == se || b == ce {
                        self.name_power(body, b, kk, only);
                    }
                }
                continue;
            }
            k += 1;
            let name = format_ident!("tmp{}", k);
            let v = self.emit_node(t);
            let only = fixed.test(pool, t);
            body.push(&[&name], quote!(let #name = #v;), only);
            self.names.insert(t, quote!(#name));
            for &(b, kk) in pending {
                if b == t {
                    self.name_power(body, b, kk, only);
                }
            }
        }
    }

    /// `let NAME_k = b * b …;` for a shared power of a named base.
    fn name_power(&mut self, body: &mut Lets, b: ExprId, k: u64, param_only: bool) {
        let base = self.names[&b].to_string().replace(' ', "");
        // `theta_2` is θ² unless the spec has a symbol of that name; then `theta_2_`.
        let mut text = format!("{base}_{k}");
        while self.symbol_names.contains(&text) {
            text.push('_');
        }
        let name = format_ident!("{}", text);
        let v = self.power(b, k);
        body.push(&[&name], quote!(let #name = #v;), param_only);
        self.powers.insert((b, k), quote!(#name));
    }

    /// The product of `(base, integer exponent)` factors.
    fn product(&self, factors: &[(ExprId, Q)]) -> TokenStream {
        let mut ts: Option<TokenStream> = None;
        for (b, x) in factors {
            let f = self.power(*b, x.to_i64().unwrap_or(1) as u64);
            ts = Some(match ts {
                None => f,
                Some(t) => quote!(#t * #f),
            });
        }
        ts.unwrap_or_else(|| quote!(1.0))
    }

    /// A value: a name if it has one, else the node.
    fn emit(&self, e: ExprId) -> TokenStream {
        if let Some(n) = self.names.get(&e) {
            return n.clone();
        }
        self.emit_node(e)
    }

    /// An operand of `*` or `/`: parenthesised unless atomic.
    fn factor(&self, e: ExprId) -> TokenStream {
        if self.names.contains_key(&e) {
            return self.emit(e);
        }
        match self.pool.node(e) {
            Node::Num(q) if !q.is_negative() => self.emit(e),
            Node::Func(..) | Node::Atan2(..) | Node::Pi | Node::Sym(_) => self.emit(e),
            _ => {
                let v = self.emit(e);
                quote!((#v))
            }
        }
    }

    fn power(&self, base: ExprId, k: u64) -> TokenStream {
        if k == 1 {
            return self.factor(base);
        }
        if let Some(n) = self.powers.get(&(base, k)) {
            return n.clone();
        }
        let b = self.factor(base);
        let simple = self.names.contains_key(&base) || matches!(self.pool.node(base), Node::Sym(_));
        if simple && k <= 4 {
            let mut ts = b.clone();
            for _ in 1..k {
                ts = quote!(#ts * #b);
            }
            ts
        } else {
            let v = self.emit(base);
            let ki = Literal::i32_unsuffixed(k as i32);
            quote!(::runtime::math::powi(#v, #ki))
        }
    }

    fn emit_node(&self, e: ExprId) -> TokenStream {
        match self.pool.node(e).clone() {
            Node::Num(q) => {
                let v = q_lit(&q.abs());
                if q.is_negative() {
                    quote!(-#v)
                } else {
                    v
                }
            }
            Node::Sym(_) => self.emit(e),
            Node::Pi => quote!(::core::f64::consts::PI),
            Node::Add { constant, terms } => self.emit_sum(&constant, &terms),
            Node::Mul { coeff, factors } => self.emit_product(&coeff, &factors),
            Node::Func(f, a) => {
                let v = self.emit(a);
                match f {
                    Func::Sin => quote!(::runtime::math::sin(#v)),
                    Func::Cos => quote!(::runtime::math::cos(#v)),
                    Func::Tan => quote!(::runtime::math::tan(#v)),
                    Func::Abs => quote!(::runtime::math::abs(#v)),
                    Func::Sign => quote!(::runtime::math::sign(#v)),
                    Func::Exp => quote!(::runtime::math::exp(#v)),
                    Func::Ln => quote!(::runtime::math::ln(#v)),
                }
            }
            Node::Atan2(y, x) => {
                let (y, x) = (self.emit(y), self.emit(x));
                quote!(::runtime::math::atan2(#y, #x))
            }
        }
    }

    /// A sum: the constant first, then each term with its sign and magnitude.
    fn emit_sum(&self, constant: &Q, terms: &[(ExprId, Q)]) -> TokenStream {
        let mut ts = TokenStream::new();
        let mut first = true;
        if !constant.is_zero() {
            ts = q_lit(&constant.abs());
            if constant.is_negative() {
                ts = quote!(-#ts);
            }
            first = false;
        }
        for (t, c) in terms.iter() {
            let mag = c.abs();
            // A product term needs no parentheses in a sum (* binds tighter).
            let term = if matches!(self.pool.node(*t), Node::Mul { coeff, .. } if !coeff.is_negative())
                && !self.names.contains_key(t)
            {
                self.emit(*t)
            } else {
                self.factor(*t)
            };
            let body = if mag.is_one() {
                term
            } else {
                let l = q_lit(&mag);
                quote!(#l * #term)
            };
            ts = match (first, c.is_negative()) {
                (true, false) => body,
                (true, true) => quote!(-#body),
                (false, false) => quote!(#ts + #body),
                (false, true) => quote!(#ts - #body),
            };
            first = false;
        }
        ts
    }

    /// A product: its numerator factors joined by `*`, then `/` each divisor.
    fn emit_product(&self, coeff: &Q, factors: &[(ExprId, Q)]) -> TokenStream {
        let (num, den) = self.product_factors(coeff, factors);
        let mut ts = match num.split_first() {
            Some((h, rest)) => {
                let mut t = h.clone();
                for r in rest {
                    t = quote!(#t * #r);
                }
                t
            }
            None => quote!(1.0),
        };
        for d in den {
            ts = quote!(#ts / #d);
        }
        // Unary minus binds tighter than * and /, and negation is exact: −a·b/c.
        if coeff.is_negative() {
            quote!(-#ts)
        } else {
            ts
        }
    }

    /// The numerator and denominator factors of a product (the coefficient's magnitude, a
    /// shared parameter product, the powers, square roots and real powers).
    fn product_factors(&self, coeff: &Q, factors: &[(ExprId, Q)]) -> (Vec<TokenStream>, Vec<TokenStream>) {
        let mut num: Vec<TokenStream> = Vec::new();
        let mut den: Vec<TokenStream> = Vec::new();
        if !coeff.abs().is_one() {
            num.push(q_lit(&coeff.abs()));
        }
        let (pp, _) = split_product(&self.params, factors);
        let shared = self.param_products.get(&pp).filter(|_| pp.len() < factors.len());
        if let Some(n) = shared {
            num.push(n.clone());
        }
        for (b, x) in factors.iter() {
            if shared.is_some() && pp.iter().any(|(pb, _)| pb == b) {
                continue;
            }
            let neg = x.is_negative();
            let (target, x) = if neg {
                (&mut den, x.abs())
            } else {
                (&mut num, x.clone())
            };
            if x.is_integer() {
                let k = x.to_i64().unwrap_or(1) as u64;
                let pw = self.power(*b, k);
                // `a / (r * r)`: a power written out as a product is one divisor.
                let written_out = k >= 2 && pw.to_string().contains('*');
                target.push(if neg && written_out { quote!((#pw)) } else { pw });
            } else if x == Q::frac(1, 2) {
                let v = self.emit(*b);
                target.push(quote!(::runtime::math::sqrt(#v)));
            } else {
                let v = self.emit(*b);
                let l = q_lit(&x);
                target.push(quote!(::runtime::math::powf(#v, #l)));
            }
        }
        (num, den)
    }
}

/// The body of a function computing `outs` into the places `places` (e.g. `out[0][1]`).
fn straight_line(
    pool: &mut Pool,
    layout: &Layout,
    outs: &[ExprId],
    places: &[TokenStream],
) -> Result<TokenStream, String> {
    Ok(program(pool, layout, outs, places)?.whole())
}

/// A straight-line program: the bindings of its symbols, its temporaries (split as
/// [`Lets`]) and the assignments of its outputs.
struct Straight {
    bind: TokenStream,
    lets: Lets,
    assigns: TokenStream,
}

impl Straight {
    /// Everything in one body, in order.
    fn whole(&self) -> TokenStream {
        let (bind, temps, assigns) = (&self.bind, &self.lets.all, &self.assigns);
        quote!(#bind #temps #assigns)
    }
}

fn program(
    pool: &mut Pool,
    layout: &Layout,
    outs: &[ExprId],
    places: &[TokenStream],
) -> Result<Straight, String> {
    let bind = layout.bindings(pool, outs)?;
    let (prog, lets) = Program::new(pool, layout, outs);
    let mut assigns = TokenStream::new();
    for (o, place) in outs.iter().zip(places) {
        let v = prog.emit(*o);
        assigns.extend(quote!(#place = #v;));
    }
    Ok(Straight { bind, lets, assigns })
}

fn ix(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

fn matrix_places(name: &Ident, rows: usize, cols: usize) -> Vec<TokenStream> {
    let mut v = Vec::new();
    for i in 0..rows {
        for j in 0..cols {
            let (i, j) = (ix(i), ix(j));
            v.push(quote!(#name[#i][#j]));
        }
    }
    v
}

fn vector_places(name: &Ident, n: usize, offset: usize) -> Vec<TokenStream> {
    (0..n)
        .map(|i| {
            let k = ix(i + offset);
            quote!(#name[#k])
        })
        .collect()
}

fn doc(s: &str) -> TokenStream {
    let s = format!(" {s}");
    quote!(#[doc = #s])
}

fn names_list(v: &[String]) -> String {
    v.join(", ")
}

/// The hash of the code generator itself (this file, the module's sections in `module.rs` and
/// the CSE it relies on), part of every fingerprint: a change to how code is generated
/// invalidates every compiled model.
fn generator_hash() -> u128 {
    expr::Fnv128::new()
        .str(include_str!("mod.rs"))
        .str(include_str!("module.rs"))
        .str(include_str!("linear.rs"))
        .str(include_str!("../../../../expr/src/cse.rs"))
        .finish()
}

/// The fingerprint of the code generated for a model: a structural hash of everything the
/// generated module computes (M̄, the forcing, the velocity map, the energy, the linear
/// matrices), its names and defaults, and the generator. Compiled code is used for a spec only
/// when the spec's fingerprint equals the module's `FINGERPRINT`.
pub fn fingerprint(sys: &mut System, eqs: &Equations, lin: &Linearization, analyses: &[Analysis]) -> String {
    let linear = &lin.models;
    let layout = Layout::new(sys, eqs);
    let us = input_symbols(sys, eqs);
    let force = generalized_force(sys, eqs, &us);
    let mut h = expr::Fnv128::new();
    h.str("rollgen model").u128(generator_hash()).str(&layout.model);
    for (name, value, unit, _) in &layout.params {
        h.str(name).f64(*value).str(unit);
    }
    h.u64(layout.n_coords as u64).u64(layout.n_independent as u64);
    for s in layout.state.iter().chain(&layout.inputs) {
        h.str(s);
    }
    h.u64(sys.inputs.len() as u64);
    let mut outs: Vec<ExprId> = Vec::new();
    outs.extend(&eqs.mass.data);
    outs.extend(&force);
    outs.extend(&eqs.velocity_map);
    outs.push(eqs.energy);
    for (m, an) in linear.iter().zip(analyses) {
        h.str(&m.name).str(&m.title);
        for mat in [&an.a, &an.b, &an.c, &an.d] {
            h.u64(mat.rows as u64).u64(mat.cols as u64);
            outs.extend(&mat.data);
        }
    }
    // The operating point the module's `operating_point` computes (with linear models only).
    if !linear.is_empty() {
        for (name, v) in &lin.point {
            h.str(name);
            outs.push(*v);
        }
    }
    for x in sys.pool.structural_hashes(&outs) {
        h.u128(x);
    }
    h.hex()
}

/// The straight-line bodies of a model's functions: the code generator's IR, which every back
/// end reads (`generate` prints it as Rust, `tape` lowers it to instruction tapes).
pub struct Bodies {
    pub fingerprint: String,
    pub layout: Layout,
    pub mass: TokenStream,
    pub forcing: TokenStream,
    pub velocities: TokenStream,
    pub energy: TokenStream,
    /// The fused right-hand side: q̇ into `dx`, M̄ into `mm`, the forcing into `f`.
    pub rhs: TokenStream,
    /// The same program for a prepared right-hand side: the parameter bindings and the
    /// parameter-only temporaries (computed once), their names, and the rest of the body.
    pub rhs_pre: TokenStream,
    pub rhs_hoisted: Vec<Ident>,
    pub rhs_rest: TokenStream,
    /// Per linear model: A, B, C, D into `a`, `b`, `c`, `d`.
    pub linear: Vec<TokenStream>,
}

/// The bodies of a model's functions (see [`Bodies`]).
pub fn bodies(
    sys: &mut System,
    eqs: &Equations,
    lin: &Linearization,
    analyses: &[Analysis],
) -> Result<Bodies, String> {
    let linear = &lin.models;
    let fingerprint = fingerprint(sys, eqs, lin, analyses);
    let layout = Layout::new(sys, eqs);
    let us = input_symbols(sys, eqs);
    let force = generalized_force(sys, eqs, &us);
    let rate_syms = rate_symbols(sys, &us);
    let force = collected_force(sys, &force, &rate_syms);
    let (n, nc) = (layout.n_independent, layout.n_coords);
    let pool = &mut sys.pool;
    let out = format_ident!("out");
    let mass = straight_line(pool, &layout, &eqs.mass.data, &matrix_places(&out, n, n))?;
    let forcing = straight_line(pool, &layout, &force, &vector_places(&out, n, 0))?;
    let velocities = straight_line(pool, &layout, &eqs.velocity_map, &vector_places(&out, nc, 0))?;
    let energy_ident = format_ident!("energy");
    let energy = straight_line(pool, &layout, &[eqs.energy], &[quote!(let #energy_ident)])?;
    let (rhs, rhs_pre, rhs_hoisted, rhs_rest) = rhs_bodies(pool, &layout, eqs, &force)?;
    let lin = linear_bodies(pool, &layout, analyses, linear.len())?;
    Ok(Bodies {
        fingerprint,
        layout,
        mass,
        forcing,
        velocities,
        energy,
        rhs,
        rhs_pre,
        rhs_hoisted,
        rhs_rest,
        linear: lin,
    })
}

/// The symbols the forcing is collected by: the velocity symbols, the inputs and their
/// rates, sorted and without repeats.
fn rate_symbols(sys: &System, us: &[ExprId]) -> Vec<SymId> {
    let mut rate_syms = crate::report::velocity_symbols(sys);
    for &u in us {
        let s = sys.sym_of(u);
        rate_syms.push(s);
        if let Some(d) = sys.pool.existing_dt(s) {
            rate_syms.push(d);
        }
    }
    rate_syms.sort();
    rate_syms.dedup();
    rate_syms
}

/// The forcing as the report prints N̄ (unchanged in the DAG form).
fn collected_force(sys: &mut System, force: &[ExprId], rate_syms: &[SymId]) -> Vec<ExprId> {
    // The forcing as the report prints N̄: collected by products of rates and inputs, each
    // coefficient a function of q with its common factors pulled out, so a product of rates
    // is multiplied once per monomial rather than once per term.
    // (Not in the DAG form: collecting would expand it.)
    let dag = sys.form == crate::form::Form::Dag;
    force
        .iter()
        .map(|&f| {
            if dag {
                return f;
            }
            let terms = crate::report::collected(&mut sys.pool, f, rate_syms);
            let parts: Vec<ExprId> = terms.into_iter().map(|(m, c)| sys.pool.mul2(m, c)).collect();
            sys.pool.add(&parts)
        })
        .collect()
}

/// The fused right-hand side's bodies: whole, the prepared part (parameter bindings and
/// parameter-only temporaries), the names that part hoists, and the rest.
fn rhs_bodies(
    pool: &mut Pool,
    layout: &Layout,
    eqs: &Equations,
    force: &[ExprId],
) -> Result<(TokenStream, TokenStream, Vec<Ident>, TokenStream), String> {
    let (n, nc) = (layout.n_independent, layout.n_coords);
    // The fused right-hand side: one program for q̇, M̄ and F.
    let (dx, mm, f) = (format_ident!("dx"), format_ident!("mm"), format_ident!("f"));
    let mut outs: Vec<ExprId> = eqs.velocity_map.clone();
    let mut places = vector_places(&dx, nc, 0);
    outs.extend(&eqs.mass.data);
    places.extend(matrix_places(&mm, n, n));
    outs.extend(force);
    places.extend(vector_places(&f, n, 0));
    let rhs_prog = program(pool, layout, &outs, &places)?;
    let rhs = rhs_prog.whole();
    let rhs_pre = {
        let (bind, pre) = (layout.param_bindings(pool, &outs)?, &rhs_prog.lets.pre);
        quote!(#bind #pre)
    };
    let rhs_rest = {
        let Straight { bind, lets, assigns } = &rhs_prog;
        let rest = &lets.rest;
        quote!(#bind #rest #assigns)
    };
    let rhs_hoisted = rhs_prog.lets.hoisted.clone();
    Ok((rhs, rhs_pre, rhs_hoisted, rhs_rest))
}

/// The bodies of the first `n_linear` linear models: A, B, C, D into `a`, `b`, `c`, `d`.
fn linear_bodies(
    pool: &mut Pool,
    layout: &Layout,
    analyses: &[Analysis],
    n_linear: usize,
) -> Result<Vec<TokenStream>, String> {
    let mut lin = Vec::new();
    for an in analyses.iter().take(n_linear) {
        let (k, ni, no) = (an.a.rows, an.b.cols, an.c.rows);
        let (a, b, c, d) = (
            format_ident!("a"),
            format_ident!("b"),
            format_ident!("c"),
            format_ident!("d"),
        );
        let mut outs: Vec<ExprId> = an.a.data.clone();
        let mut places = matrix_places(&a, k, k);
        for (mat, id, r, cc) in [(&an.b, &b, k, ni), (&an.c, &c, no, k), (&an.d, &d, no, ni)] {
            outs.extend(mat.data.iter().copied());
            places.extend(matrix_places(id, r, cc));
        }
        lin.push(straight_line(pool, layout, &outs, &places)?);
    }
    Ok(lin)
}

/// The generated linear models: each model's function, its `LINEAR` entry and its arm of the
/// `linear` dispatch (by name, into flat slices).
fn linear_parts(
    pool: &Pool,
    layout: &Layout,
    linear: &[LinearModel],
    analyses: &[Analysis],
    linear_bodies: Vec<TokenStream>,
) -> (TokenStream, Vec<TokenStream>, TokenStream) {
    let mut linear_items = TokenStream::new();
    let mut linear_consts = Vec::new();
    let mut linear_arms = Vec::new();
    for ((m, an), body) in linear.iter().zip(analyses).zip(linear_bodies) {
        let (k, ni, no) = (an.a.rows, an.b.cols, an.c.rows);
        let (kl, nil, nol) = (ix(k), ix(ni), ix(no));
        let fname = format_ident!("linear_{}", m.name);
        let dd = doc(&format!(
            "Linear model `{}` ({}) about the operating point: ẋ = A x + B u, y = C x + D u, with x = [{}] (deviations), u = [{}], y = [{}]{}.",
            m.name,
            m.title,
            names_list(&m.state),
            names_list(&m.inputs),
            names_list(&m.outputs),
            if m.has_input_rate(pool) {
                match m.input_rate {
                    crate::system::InputRate::Neglect => "; the u̇ term E is neglected, as the spec states",
                    crate::system::InputRate::Keep => "; the u̇ term is kept: the state is x − E u and B, D are B + A E, D + C E",
                }
            } else {
                ""
            }
        ));
        let lname = &m.name;
        let (kk, kni, nok, noni) = (ix(k * k), ix(k * ni), ix(no * k), ix(no * ni));
        linear_consts.push(quote!((#lname, #kl, #nil, #nol)));
        linear_arms.push(quote! {
            #lname => {
                check_len("A", a, #kk)?;
                check_len("B", b, #kni)?;
                check_len("C", c, #nok)?;
                check_len("D", d, #noni)?;
                let mut aa = [[0.0; #kl]; #kl];
                let mut bb = [[0.0; #nil]; #kl];
                let mut cc = [[0.0; #kl]; #nol];
                let mut dd = [[0.0; #nil]; #nol];
                #fname(p, &mut aa, &mut bb, &mut cc, &mut dd);
                ::runtime::model::flatten(&aa, a);
                ::runtime::model::flatten(&bb, b);
                ::runtime::model::flatten(&cc, c);
                ::runtime::model::flatten(&dd, d);
                Ok(true)
            }
        });
        linear_items.extend(quote! {
            #dd
            #[allow(non_snake_case, unused_variables, clippy::all)]
            pub fn #fname(p: &Params, a: &mut [[f64; #kl]; #kl], b: &mut [[f64; #nil]; #kl], c: &mut [[f64; #kl]; #nol], d: &mut [[f64; #nil]; #nol]) {
                #body
            }
        });
        linear_items.extend(linear::names_module(m, layout, k, ni, no));
    }

    let linear_dispatch = if linear_arms.is_empty() {
        quote!(Ok(false))
    } else {
        quote! {
            match name {
                #(#linear_arms)*
                _ => Ok(false),
            }
        }
    };
    (linear_items, linear_consts, linear_dispatch)
}

/// The generated module of one model, formatted, with its header.
pub fn generate(
    sys: &mut System,
    eqs: &Equations,
    lin: &Linearization,
    analyses: &[Analysis],
    spec_path: &str,
) -> Result<String, String> {
    let linear = &lin.models;
    let mut b = bodies(sys, eqs, lin, analyses)?;
    let linear_bodies = std::mem::take(&mut b.linear);
    let layout = &b.layout;
    let n = layout.n_independent;
    let nc = layout.n_coords;
    let ns = layout.state.len();
    let nu = layout.inputs.len();
    let q2: Vec<String> = eqs
        .independent
        .iter()
        .map(|c| sys.coord(*c).name.clone())
        .collect();
    let pool = &mut sys.pool;
    let (n_l, nc_l, ns_l, nu_l, nn_l) = (ix(n), ix(nc), ix(ns), ix(nu), ix(n * n));
    let (linear_items, linear_consts, linear_dispatch) =
        linear_parts(pool, layout, linear, analyses, linear_bodies);
    let operating_point = linear::operating_point(pool, layout, lin)?;
    let title = format!("{} — {}", sys.title, sys.source);
    let m = module::Module {
        b: &b,
        q2: &q2,
        title: &title,
        n_generalized: sys.inputs.len(),
        n_l,
        nc_l,
        ns_l,
        nu_l,
        nn_l,
    };
    let (params, constants, evaluations) = (m.params(), m.constants(), m.evaluations());
    let (prepared_rhs, model_impl) = (m.prepared_rhs(), m.model_impl(&linear_consts, &linear_dispatch));
    let file = quote! {
        #params
        #constants
        #evaluations
        #prepared_rhs
        #linear_items
        #operating_point
        #model_impl
    };
    let parsed: syn::File = syn::parse2(file)
        .map_err(|e| format!("generated code for `{}` does not parse: {e}", layout.model))?;
    let code = prettyplease::unparse(&parsed);
    Ok(format!(
        "// Generated by rollgen from {spec_path}; do not edit (change the spec and rebuild).\n// {title}\n\n{code}"
    ))
}

/// Derive, linearise and generate one spec file.
pub fn generate_file(path: &std::path::Path, spec_label: &str) -> Result<String, String> {
    let (mut sys, eqs) = crate::derive_file(path).map_err(|d| d.render())?;
    let la = crate::analyze(&mut sys, &eqs).map_err(|d| d.render())?;
    generate(&mut sys, &eqs, &la.linearization, &la.analyses, spec_label)
}

#[cfg(test)]
mod tests {
    use super::ident;

    #[test]
    fn names_the_generated_code_uses_itself_are_renamed() {
        // A parameter `par1` would be shadowed by the shared product `par1`, one named `pp` by
        // the prepared parameters of `rhs_prepared`; keywords cannot be names at all.
        for (name, want) in [
            ("par1", "par1_"),
            ("par12", "par12_"),
            ("pp", "pp_"),
            ("p", "p_"),
            ("tmp3", "tmp3_"),
            ("sin_a", "sin_a_"),
            ("type", "type_"),
            ("par", "par"),
            ("party", "party"),
            ("par1x", "par1x"),
            ("m_a", "m_a"),
        ] {
            assert_eq!(ident(name).to_string(), want, "{name}");
        }
    }
}
