//! Units and dimensional consistency.
//!
//! In: a resolved [`System`] (every `unit` string of its parameters and inputs, its frames,
//! bodies, constraints, gravity and operating point). Out: located diagnostics, empty when the
//! spec is dimensionally consistent.
//!
//! A `unit` is parsed into a [`Dim`] (exponents of kg, m, s, A, K, mol, cd) and a scale to SI:
//! `kg m^2`, `m/s^2`, `N m s/rad`, `V s/rad`, `rpm`, `deg`. Radians are dimensionless, as in SI.
//! A parameter without a unit has an unknown dimension and is checked against nothing (it
//! matches anything); an unknown unit name (`banana`) is an error at the parameter.
//!
//! The dimensions of coordinates are not written in specs; they follow from where the
//! coordinate is used: one inside a rotation (or any sine or cosine) is an angle, one in a frame
//! origin is a length. Then every spec expression is checked against the quantity it states:
//! frame origins in m, rotation angles dimensionless, masses in kg, inertias in kg m², mass
//! centres in m, gravity in m/s², rolling radii in m, an input's generalized force per unit
//! input times the input's unit in the work unit of its coordinate (N for a length, N m for an
//! angle), operating-point values in their coordinate's unit. A sum of unlike terms is named
//! with both sides. The derivation then checks the energies T and V in J
//! ([`check_energy`]): a second path through the derived expressions.

use crate::diag::Diagnostic;
use crate::system::{Constraint, Loc, System};
use expr::{ExprId, Func, Node, Pool, SymKind};
use std::collections::HashMap;
use std::fmt;

/// Exponents of the SI base units kg, m, s, A, K, mol, cd.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dim(pub [f64; 7]);

const BASE: [&str; 7] = ["kg", "m", "s", "A", "K", "mol", "cd"];

impl Dim {
    pub const ONE: Dim = Dim([0.0; 7]);
    const fn base(k: usize) -> Dim {
        let mut d = [0.0; 7];
        d[k] = 1.0;
        Dim(d)
    }
    pub const KG: Dim = Dim::base(0);
    pub const M: Dim = Dim::base(1);
    pub const S: Dim = Dim::base(2);
    pub const A: Dim = Dim::base(3);
    pub fn mul(self, o: Dim) -> Dim {
        Dim(std::array::from_fn(|k| self.0[k] + o.0[k]))
    }
    pub fn div(self, o: Dim) -> Dim {
        Dim(std::array::from_fn(|k| self.0[k] - o.0[k]))
    }
    pub fn pow(self, e: f64) -> Dim {
        Dim(std::array::from_fn(|k| self.0[k] * e))
    }
    pub fn same(self, o: Dim) -> bool {
        (0..7).all(|k| (self.0[k] - o.0[k]).abs() < 1e-9)
    }
    /// Newtons.
    pub fn newton() -> Dim {
        Dim::KG.mul(Dim::M).div(Dim::S.pow(2.0))
    }
    /// Joules.
    pub fn joule() -> Dim {
        Dim::newton().mul(Dim::M)
    }
}

impl fmt::Display for Dim {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut parts = Vec::new();
        for (k, e) in self.0.iter().enumerate() {
            if e.abs() < 1e-9 {
                continue;
            }
            parts.push(if (e - 1.0).abs() < 1e-9 {
                BASE[k].to_string()
            } else if (e - e.round()).abs() < 1e-9 {
                format!("{}^{}", BASE[k], e.round() as i64)
            } else {
                format!("{}^({})", BASE[k], fraction(*e))
            });
        }
        if parts.is_empty() {
            f.write_str("1 (dimensionless)")
        } else {
            f.write_str(&parts.join(" "))
        }
    }
}

/// A small fraction written as `p/q`.
fn fraction(x: f64) -> String {
    for q in 2..=12 {
        let p = x * q as f64;
        if (p - p.round()).abs() < 1e-9 {
            return format!("{}/{q}", p.round() as i64);
        }
    }
    format!("{x}")
}

/// A parsed unit: its dimension and its factor to SI (`deg` is π/180 rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub dim: Dim,
    pub scale: f64,
}

/// The unit names understood, with their dimension and factor to SI.
fn atom(name: &str) -> Option<Unit> {
    use std::f64::consts::PI;
    let u = |dim: Dim, scale: f64| Some(Unit { dim, scale });
    let (kg, m, s, a) = (Dim::KG, Dim::M, Dim::S, Dim::A);
    let n = Dim::newton();
    let j = Dim::joule();
    let w = j.div(s);
    let v = w.div(a);
    match name {
        "1" | "rad" | "sr" => u(Dim::ONE, 1.0),
        "deg" | "°" => u(Dim::ONE, PI / 180.0),
        "rev" => u(Dim::ONE, 2.0 * PI),
        "rpm" => u(Dim::ONE.div(s), 2.0 * PI / 60.0),
        "kg" => u(kg, 1.0),
        "g" => u(kg, 1e-3),
        "m" => u(m, 1.0),
        "cm" => u(m, 1e-2),
        "mm" => u(m, 1e-3),
        "km" => u(m, 1e3),
        "s" => u(s, 1.0),
        "ms" => u(s, 1e-3),
        "min" => u(s, 60.0),
        "h" => u(s, 3600.0),
        "Hz" => u(Dim::ONE.div(s), 1.0),
        "A" => u(a, 1.0),
        "mA" => u(a, 1e-3),
        "K" => u(Dim::base(4), 1.0),
        "mol" => u(Dim::base(5), 1.0),
        "cd" => u(Dim::base(6), 1.0),
        "N" => u(n, 1.0),
        "J" => u(j, 1.0),
        "W" => u(w, 1.0),
        "V" => u(v, 1.0),
        "C" => u(a.mul(s), 1.0),
        "ohm" | "Ω" => u(v.div(a), 1.0),
        "Pa" => u(n.div(m.pow(2.0)), 1.0),
        _ => None,
    }
}

/// Parse a unit string: factors separated by spaces, `*` or `·`, each a name with an optional
/// integer power (`^2`, `^-1`, `²`); `/` divides by the factor (or parenthesised group) after
/// it. `""` is `None` (no unit written).
pub fn parse(text: &str) -> Result<Option<Unit>, String> {
    let t = text.trim();
    if t.is_empty() {
        return Ok(None);
    }
    let tokens = tokenize(t)?;
    let mut pos = 0;
    let u = product(&tokens, &mut pos)?;
    if pos != tokens.len() {
        return Err(format!("unexpected `{}`", tokens[pos]));
    }
    Ok(Some(u))
}

fn tokenize(t: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut word = String::new();
    let flush = |w: &mut String, out: &mut Vec<String>| {
        if !w.is_empty() {
            out.push(std::mem::take(w));
        }
    };
    for c in t.chars() {
        match c {
            ' ' | '\t' | '*' | '·' | '⋅' => flush(&mut word, &mut out),
            '/' | '(' | ')' | '^' => {
                flush(&mut word, &mut out);
                out.push(c.to_string());
            }
            '²' | '³' | '⁻' | '¹' | '⁴' => {
                flush(&mut word, &mut out);
                out.push("^".into());
                out.push(superscript(c).into());
            }
            c if c.is_alphanumeric() || c == '°' || c == 'Ω' || c == '-' || c == '_' => word.push(c),
            c => return Err(format!("`{c}` is not part of a unit")),
        }
    }
    flush(&mut word, &mut out);
    // `⁻¹` arrives as `^ - ^ 1`: join the sign and the digit.
    let mut joined: Vec<String> = Vec::new();
    let mut k = 0;
    while k < out.len() {
        if out[k] == "^"
            && out.get(k + 1).is_some_and(|x| x == "-")
            && out.get(k + 2).is_some_and(|x| x == "^")
        {
            joined.push("^".into());
            joined.push(format!("-{}", out.get(k + 3).cloned().unwrap_or_default()));
            k += 4;
        } else {
            joined.push(out[k].clone());
            k += 1;
        }
    }
    Ok(joined)
}

fn superscript(c: char) -> &'static str {
    match c {
        '²' => "2",
        '³' => "3",
        '¹' => "1",
        '⁴' => "4",
        _ => "-",
    }
}

fn product(tok: &[String], pos: &mut usize) -> Result<Unit, String> {
    let mut u = Unit {
        dim: Dim::ONE,
        scale: 1.0,
    };
    let mut any = false;
    while *pos < tok.len() && tok[*pos] != ")" {
        let divide = tok[*pos] == "/";
        if divide {
            *pos += 1;
            if !any {
                return Err("a unit cannot start with `/`".into());
            }
        }
        let f = factor(tok, pos)?;
        u = if divide {
            Unit {
                dim: u.dim.div(f.dim),
                scale: u.scale / f.scale,
            }
        } else {
            Unit {
                dim: u.dim.mul(f.dim),
                scale: u.scale * f.scale,
            }
        };
        any = true;
    }
    if !any {
        return Err("an empty unit".into());
    }
    Ok(u)
}

fn factor(tok: &[String], pos: &mut usize) -> Result<Unit, String> {
    let Some(t) = tok.get(*pos) else {
        return Err("a unit name is missing at the end".into());
    };
    *pos += 1;
    let base = if t == "(" {
        let u = product(tok, pos)?;
        if tok.get(*pos).map(String::as_str) != Some(")") {
            return Err("an unclosed `(`".into());
        }
        *pos += 1;
        u
    } else if t == "/" || t == "^" || t == ")" {
        return Err(format!("unexpected `{t}`"));
    } else {
        atom(t).ok_or_else(|| format!("unknown unit `{t}`"))?
    };
    if tok.get(*pos).map(String::as_str) == Some("^") {
        let e = tok.get(*pos + 1).ok_or("a power is missing after `^`")?;
        let k: i32 = e
            .parse()
            .map_err(|_| format!("the power `{e}` is not a whole number"))?;
        if k.abs() > 12 {
            return Err(format!("the power {k} is out of range (at most 12)"));
        }
        *pos += 2;
        return Ok(Unit {
            dim: base.dim.pow(k as f64),
            scale: base.scale.powi(k),
        });
    }
    Ok(base)
}

/// The dimensions known for a system's symbols: parameters and inputs from their units,
/// coordinates from their use, and each coordinate's time derivatives from it.
pub struct Dims {
    by_sym: HashMap<expr::SymId, Option<Dim>>,
}

/// A sum of unlike terms (or a function of a dimensioned argument), found while computing a
/// dimension: the two sides and their dimensions.
pub struct Mismatch {
    pub a: ExprId,
    pub da: Dim,
    pub b: Option<ExprId>,
    pub db: Dim,
    /// `None` for a sum, else the function that needs a dimensionless argument.
    pub func: Option<&'static str>,
}

impl Dims {
    /// The dimension of `e`: `Ok(None)` when it involves a symbol of unknown dimension.
    pub fn of(&self, pool: &Pool, e: ExprId) -> Result<Option<Dim>, Mismatch> {
        let mut memo = HashMap::new();
        self.walk(pool, e, &mut memo)
    }

    fn walk(
        &self,
        pool: &Pool,
        e: ExprId,
        memo: &mut HashMap<ExprId, Option<Dim>>,
    ) -> Result<Option<Dim>, Mismatch> {
        if let Some(d) = memo.get(&e) {
            return Ok(*d);
        }
        let d = match pool.node(e) {
            // A number written alone is in SI units of whatever it stands for (`origin =
            // ["0", "0", "0.3"]`): it matches any dimension. As a factor it is a pure number.
            Node::Num(_) | Node::Pi => None,
            Node::Sym(s) => self.by_sym.get(s).copied().flatten(),
            Node::Add { constant, terms } => {
                // The constant term is a number: it matches any dimension (see Num).
                let _ = constant;
                self.walk_sum(pool, e, terms, memo)?
            }
            Node::Mul { factors, .. } => self.walk_product(pool, factors, memo)?,
            Node::Func(func, arg) => self.walk_func(pool, func, *arg, memo)?,
            Node::Atan2(y, x) => self.walk_atan2(pool, *y, *x, memo)?,
        };
        memo.insert(e, d);
        Ok(d)
    }

    /// The dimension of the sum `e` of `terms`: that of its terms of known dimension, which
    /// must all agree.
    fn walk_sum(
        &self,
        pool: &Pool,
        e: ExprId,
        terms: &[(ExprId, expr::Q)],
        memo: &mut HashMap<ExprId, Option<Dim>>,
    ) -> Result<Option<Dim>, Mismatch> {
        let mut known: Option<(ExprId, Dim)> = None;
        for (t, _) in terms.iter() {
            if let Some(dt) = self.walk(pool, *t, memo)? {
                match known {
                    Some((k, dk)) if !dk.same(dt) => {
                        let a = if k == e { None } else { Some(k) };
                        return Err(Mismatch {
                            a: *t,
                            da: dt,
                            b: a,
                            db: dk,
                            func: None,
                        });
                    }
                    Some(_) => {}
                    None => known = Some((*t, dt)),
                }
            }
        }
        Ok(known.map(|k| k.1))
    }

    /// The dimension of a product of powers of `factors` (numbers are pure factors).
    fn walk_product(
        &self,
        pool: &Pool,
        factors: &[(ExprId, expr::Q)],
        memo: &mut HashMap<ExprId, Option<Dim>>,
    ) -> Result<Option<Dim>, Mismatch> {
        let mut d = Some(Dim::ONE);
        for (f, x) in factors.iter() {
            let df = match pool.node(*f) {
                Node::Num(_) | Node::Pi => Some(Dim::ONE),
                _ => self.walk(pool, *f, memo)?,
            };
            d = match (d, df) {
                (Some(d), Some(df)) => Some(d.mul(df.pow(x.to_f64()))),
                _ => None,
            };
        }
        Ok(d)
    }

    /// The dimension of `func(arg)`: that of `arg` for `abs`, else none, with an argument
    /// that must be dimensionless.
    fn walk_func(
        &self,
        pool: &Pool,
        func: &Func,
        arg: ExprId,
        memo: &mut HashMap<ExprId, Option<Dim>>,
    ) -> Result<Option<Dim>, Mismatch> {
        let da = self.walk(pool, arg, memo)?;
        Ok(match func {
            Func::Abs => da,
            _ => {
                if let Some(da) = da {
                    if !da.same(Dim::ONE) {
                        return Err(Mismatch {
                            a: arg,
                            da,
                            b: None,
                            db: Dim::ONE,
                            func: Some(func.name()),
                        });
                    }
                }
                Some(Dim::ONE)
            }
        })
    }

    /// The dimension of `atan2(y, x)` (none), whose arguments must agree.
    fn walk_atan2(
        &self,
        pool: &Pool,
        y: ExprId,
        x: ExprId,
        memo: &mut HashMap<ExprId, Option<Dim>>,
    ) -> Result<Option<Dim>, Mismatch> {
        let (dy, dx) = (self.walk(pool, y, memo)?, self.walk(pool, x, memo)?);
        if let (Some(dy), Some(dx)) = (dy, dx) {
            if !dy.same(dx) {
                return Err(Mismatch {
                    a: y,
                    da: dy,
                    b: Some(x),
                    db: dx,
                    func: None,
                });
            }
        }
        Ok(Some(Dim::ONE))
    }
}

/// A checker of one system: its dimensions and the diagnostics found.
struct Checker<'a> {
    sys: &'a System,
    dims: Dims,
    errors: Vec<Diagnostic>,
}

impl<'a> Checker<'a> {
    /// The dimensions of the system's symbols; the units that do not parse are its first
    /// errors.
    fn new(sys: &'a System) -> Checker<'a> {
        let mut errors = Vec::new();
        let mut by_sym = HashMap::new();
        for p in &sys.params {
            by_sym.insert(p.sym, unit_of(&p.name, "parameter", &p.unit, &p.at, &mut errors));
        }
        for i in &sys.inputs {
            by_sym.insert(i.sym, unit_of(&i.name, "input", &i.unit, &i.at, &mut errors));
        }
        coordinate_dims(sys, &mut by_sym);
        Checker {
            sys,
            dims: Dims { by_sym },
            errors,
        }
    }
}

/// `u`'s factor and dimension in SI (`0.0174533 1` for `deg`, `1e-3 kg` for `g`).
pub fn si_text(u: Unit) -> String {
    if u.dim.same(Dim::ONE) {
        short(u.scale)
    } else {
        format!("{} {}", short(u.scale), u.dim)
    }
}

fn short(x: f64) -> String {
    let t = format!("{x:.6}");
    let t = t.trim_end_matches('0').trim_end_matches('.').to_string();
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e6) {
        format!("{x:.6e}")
    } else {
        t
    }
}

/// The dimension of a quantity a scenario names: a parameter (its unit), a coordinate (from
/// its use) or a coordinate's rate (`betad`, per s). `None` when it is not known.
pub fn dimension_of(sys: &System, name: &str) -> Option<Dim> {
    let c = Checker::new(sys);
    if let Some(p) = sys.param(name) {
        return c.dims.by_sym.get(&p.sym).copied().flatten();
    }
    let coord = |n: &str| {
        sys.coords
            .iter()
            .find(|c| c.name == n)
            .and_then(|k| sys.pool.as_sym(k.q))
    };
    if let Some(q) = coord(name) {
        return c.dims.by_sym.get(&q).copied().flatten();
    }
    let q = coord(name.strip_suffix('d')?)?;
    c.dims.by_sym.get(&q).copied().flatten().map(|d| d.div(Dim::S))
}

/// The unit of a named quantity as a CSV header writes it: an input's or parameter's unit as
/// declared, a coordinate's or rate's from its dimension (`rad`, `rad/s`, `m`, `m/s`), `""`
/// when not known.
pub fn unit_text(sys: &System, name: &str) -> String {
    if let Some(i) = sys.inputs.iter().find(|i| i.name == name) {
        return i.unit.clone();
    }
    if let Some(p) = sys.param(name) {
        return p.unit.clone();
    }
    let Some(d) = dimension_of(sys, name) else {
        return String::new();
    };
    let per_s = |k: i32| match k {
        0 => String::new(),
        1 => "/s".to_string(),
        k => format!("/s^{k}"),
    };
    for k in 0..3 {
        let s = Dim::S.pow(k as f64);
        if d.same(Dim::ONE.div(s)) {
            return format!("rad{}", per_s(k));
        }
        if d.same(Dim::M.div(s)) {
            return format!("m{}", per_s(k));
        }
    }
    d.to_string()
}

/// Parse every unit and check the spec's expressions against their quantities.
pub fn check(sys: &System) -> Vec<Diagnostic> {
    let mut c = Checker::new(sys);
    c.frames_and_bodies();
    c.gravity_and_constraints();
    c.inputs();
    c.operating_point();
    c.errors
}

fn unit_of(
    name: &str,
    what: &str,
    unit: &str,
    at: &Option<Loc>,
    errors: &mut Vec<Diagnostic>,
) -> Option<Dim> {
    match parse(unit) {
        // A value is taken as written: in a unit that is not SI's own (`g`, `deg`, `rpm`, `mm`)
        // it would enter the SI equations off by the unit's factor, silently.
        Ok(Some(u)) if (u.scale - 1.0).abs() > 1e-12 => {
            let msg = format!(
                "{what} `{name}`: unit `{unit}` is not an SI unit (1 {unit} = {}); rollgen takes every value as written, in SI units",
                crate::units::si_text(u)
            );
            let help = "write the value in the SI unit (a mass in kg, an angle in rad, a rate in rad/s) and give the other unit in the description";
            errors.push(match at {
                Some((f, span)) => Diagnostic::at(*f, span.clone(), msg).label("not SI").help(help),
                None => Diagnostic::global(msg).help(help),
            });
            Some(u.dim)
        }
        Ok(u) => u.map(|u| u.dim),
        Err(e) => {
            let msg = format!("{what} `{name}`: unit `{unit}`: {e}");
            let help = "SI units and the usual derived ones, e.g. `kg m^2`, `m/s^2`, `N m s/rad`, `rad/s`, `V`, `ohm`, `deg`, `rpm`; `1` for a pure number";
            errors.push(match at {
                Some((f, span)) => Diagnostic::at(*f, span.clone(), msg)
                    .label("not a unit")
                    .help(help),
                None => Diagnostic::global(msg).help(help),
            });
            None
        }
    }
}

/// A coordinate inside a rotation or a trigonometric function is an angle; one in a frame
/// origin (outside them) a length; the rest stay unknown. Its k-th rate is that per s^k.
fn coordinate_dims(sys: &System, by_sym: &mut HashMap<expr::SymId, Option<Dim>>) {
    let pool = &sys.pool;
    let coord_syms: Vec<expr::SymId> = sys.coords.iter().map(|c| pool.as_sym(c.q).unwrap()).collect();
    let mut angle = vec![false; coord_syms.len()];
    let mut length = vec![false; coord_syms.len()];
    let mark = |e: ExprId, flags: &mut Vec<bool>| {
        for s in pool.symbols(e) {
            if let Some(k) = coord_syms.iter().position(|c| *c == s) {
                flags[k] = true;
            }
        }
    };
    for f in &sys.frames {
        for (_, a) in &f.rotation {
            mark(*a, &mut angle);
        }
        for o in &f.origin {
            for arg in trig_arguments(pool, *o) {
                mark(arg, &mut angle);
            }
        }
    }
    for f in &sys.frames {
        for o in &f.origin {
            for s in pool.symbols(*o) {
                if let Some(k) = coord_syms.iter().position(|c| *c == s) {
                    if !angle[k] {
                        length[k] = true;
                    }
                }
            }
        }
    }
    for (k, s) in coord_syms.iter().enumerate() {
        let d = if angle[k] {
            Some(Dim::ONE)
        } else if length[k] {
            Some(Dim::M)
        } else {
            None
        };
        by_sym.insert(*s, d);
    }
    // Rates and accelerations of the coordinates.
    for id in pool.symbol_ids() {
        if let SymKind::Time { base, order } = pool.symbol(id).kind {
            if order > 0 && !by_sym.contains_key(&id) {
                if let Some(d) = by_sym.get(&base).copied().flatten() {
                    by_sym.insert(id, Some(d.div(Dim::S.pow(order as f64))));
                }
            }
        }
    }
}

/// The arguments of every sine, cosine and tangent inside `e`.
fn trig_arguments(pool: &Pool, e: ExprId) -> Vec<ExprId> {
    let mut out = Vec::new();
    let mut stack = vec![e];
    let mut seen = std::collections::HashSet::new();
    while let Some(x) = stack.pop() {
        if !seen.insert(x) {
            continue;
        }
        match pool.node(x) {
            Node::Func(Func::Sin | Func::Cos | Func::Tan, a) => out.push(*a),
            Node::Func(_, a) => stack.push(*a),
            Node::Add { terms, .. } => stack.extend(terms.iter().map(|t| t.0)),
            Node::Mul { factors, .. } => stack.extend(factors.iter().map(|t| t.0)),
            Node::Atan2(y, x) => stack.extend([*y, *x]),
            _ => {}
        }
    }
    out
}

impl Checker<'_> {
    /// Where `e` was written (the first place), else `fallback`.
    fn loc(&self, e: ExprId, fallback: Option<&Loc>) -> Option<Loc> {
        self.sys
            .written
            .iter()
            .find(|w| w.expr == e)
            .map(|w| w.at.clone())
            .or_else(|| fallback.cloned())
    }

    fn text(&self, e: ExprId) -> String {
        crate::diag::truncate(&self.sys.pool.to_text(e), 60)
    }

    /// Check that `e` is `want` (the quantity named by `what`).
    fn expect(&mut self, e: ExprId, want: Dim, what: &str, fallback: Option<&Loc>) {
        if !self.errors.is_empty() {
            return; // the first inconsistency is the one to fix
        }
        let msg = match self.dims.of(&self.sys.pool, e) {
            Ok(Some(d)) if !d.same(want) => {
                format!("{what}: `{}` is in {d}, but it must be in {want}", self.text(e))
            }
            Ok(_) => return,
            Err(m) => self.mismatch(&m, what),
        };
        let help = "the units are the parameters' `unit` keys; a coordinate inside a rotation or a sine is an angle (dimensionless), one in a frame origin a length";
        self.errors.push(match self.loc(e, fallback) {
            Some((f, span)) => Diagnostic::at(f, span, msg)
                .label("dimensionally inconsistent")
                .help(help),
            None => Diagnostic::global(msg).help(help),
        });
    }

    fn mismatch(&self, m: &Mismatch, what: &str) -> String {
        match (m.func, m.b) {
            (Some(func), _) => format!(
                "in {what}, `{}` is in {}, but {func} takes a dimensionless argument",
                self.text(m.a),
                m.da
            ),
            (None, Some(b)) => format!(
                "`{}` is in {} but enters {what} beside `{}`, which is {}",
                self.text(m.a),
                m.da,
                self.text(b),
                m.db
            ),
            (None, None) => format!(
                "`{}` is in {} but enters {what} beside a pure number",
                self.text(m.a),
                m.da
            ),
        }
    }

    fn frames_and_bodies(&mut self) {
        let sys = self.sys;
        for fr in &sys.frames {
            for (k, o) in fr.origin.iter().enumerate() {
                let what = format!("the origin of frame {} ({})", fr.name, ["x", "y", "z"][k]);
                self.expect(*o, Dim::M, &what, fr.at.as_ref());
            }
            for (_, a) in &fr.rotation {
                let what = format!("a rotation angle of frame {}", fr.name);
                self.expect(*a, Dim::ONE, &what, fr.at.as_ref());
            }
        }
        for b in &sys.bodies {
            self.expect(
                b.mass,
                Dim::KG,
                &format!("the mass of body {}", b.name),
                Some(&b.at),
            );
            let inertia = Dim::KG.mul(Dim::M.pow(2.0));
            for i in 0..3 {
                for j in 0..3 {
                    let e = b.inertia.get(i, j);
                    if !self.sys.pool.is_zero(e) {
                        self.expect(
                            e,
                            inertia,
                            &format!("the inertia of body {}", b.name),
                            Some(&b.at),
                        );
                    }
                }
            }
            for c in &b.center {
                self.expect(
                    *c,
                    Dim::M,
                    &format!("the mass centre of body {}", b.name),
                    Some(&b.at),
                );
            }
        }
    }

    fn gravity_and_constraints(&mut self) {
        let sys = self.sys;
        let accel = Dim::M.div(Dim::S.pow(2.0));
        for g in &sys.gravity {
            self.expect(*g, accel, "the gravity vector", None);
        }
        for c in &sys.constraints {
            match c {
                Constraint::RollingDisk { radius, at, .. } | Constraint::RollingSphere { radius, at, .. } => {
                    self.expect(*radius, Dim::M, "a rolling radius", Some(at));
                }
                _ => {}
            }
        }
    }

    /// The work unit of a coordinate: N for a length, N m for an angle.
    fn generalized_force(&self, c: crate::system::CoordId) -> Option<Dim> {
        let q = self.sys.pool.as_sym(self.sys.coord(c).q)?;
        let dq = self.dims.by_sym.get(&q).copied().flatten()?;
        Some(Dim::joule().div(dq))
    }

    fn inputs(&mut self) {
        let sys = self.sys;
        for inp in &sys.inputs {
            let Some(du) = self.dims.by_sym.get(&inp.sym).copied().flatten() else {
                continue;
            };
            for (c, e) in &inp.generalized {
                let Some(want) = self.generalized_force(*c) else {
                    continue;
                };
                let what = format!("the force per unit `{}` on `{}`", inp.name, sys.coord(*c).name);
                self.expect(*e, want.div(du), &what, inp.at.as_ref());
            }
        }
    }

    fn operating_point(&mut self) {
        let sys = self.sys;
        let Some(op) = &sys.operating_point else {
            return;
        };
        for (c, v) in &op.values {
            let q = sys.pool.as_sym(sys.coord(*c).q).unwrap();
            if let Some(d) = self.dims.by_sym.get(&q).copied().flatten() {
                let what = format!("the operating point's `{}`", sys.coord(*c).name);
                self.expect(*v, d, &what, Some(&op.at));
            }
        }
        for (c, v) in &op.rates {
            let q = sys.pool.as_sym(sys.coord(*c).q).unwrap();
            if let Some(d) = self.dims.by_sym.get(&q).copied().flatten() {
                let what = format!("the operating point's rate of `{}`", sys.coord(*c).name);
                self.expect(*v, d.div(Dim::S), &what, Some(&op.at));
            }
        }
    }
}

/// The derived energies T and V are in J (a second path: the derivation's own expressions).
pub fn check_energy(sys: &System, kinetic: ExprId, potential: ExprId) -> Vec<Diagnostic> {
    let mut c = Checker::new(sys);
    // The units were checked when the spec was read (`check`).
    c.errors.clear();
    c.expect(
        kinetic,
        Dim::joule(),
        "the kinetic energy T",
        sys.independent_at.as_ref(),
    );
    c.expect(
        potential,
        Dim::joule(),
        "the potential energy V",
        sys.independent_at.as_ref(),
    );
    c.errors
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dim(s: &str) -> Dim {
        parse(s).unwrap().unwrap().dim
    }

    #[test]
    fn units_parse_to_their_dimensions() {
        assert!(dim("kg m^2").same(Dim::KG.mul(Dim::M.pow(2.0))));
        assert!(dim("m/s^2").same(Dim::M.div(Dim::S.pow(2.0))));
        assert!(dim("N m s/rad").same(Dim::joule().mul(Dim::S)));
        assert!(dim("N m").same(Dim::joule()));
        assert!(dim("V s/rad").same(dim("N m/A")));
        assert!(dim("ohm").same(dim("V/A")));
        assert!(dim("kg·m²").same(dim("kg m^2")));
        assert!(dim("rad/s").same(dim("Hz")));
        assert!(dim("J/(kg K)").same(dim("m^2 s^-2 K^-1")));
        assert!(dim("1").same(Dim::ONE));
        assert_eq!(parse("").unwrap(), None);
        let deg = parse("deg").unwrap().unwrap();
        assert!((deg.scale - std::f64::consts::PI / 180.0).abs() < 1e-15);
        assert!((parse("rpm").unwrap().unwrap().scale - std::f64::consts::PI / 30.0).abs() < 1e-15);
    }

    #[test]
    fn bad_units_are_refused() {
        for bad in ["banana", "kg m^", "/s", "m^x", "kg (m", "m^99", "kg $"] {
            assert!(parse(bad).is_err(), "{bad} accepted");
        }
        assert_eq!(parse("banana").unwrap_err(), "unknown unit `banana`");
    }
}
