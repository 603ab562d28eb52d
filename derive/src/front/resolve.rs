//! From spec files to a [`System`]: read, follow `extends`, bind names, parse expressions.
//!
//! All problems are collected (not just the first) and returned as [`Diagnostics`] located at
//! file, line and column. This module and the CLI are the only places that do I/O.

use crate::diag::{Diagnostic, Diagnostics, FileId, Sources};
use crate::span_map::StringMap;
use crate::spec::{self, Scalar, SpecFile};
use crate::system::*;
use expr::{ExprId, Pool};
use indexmap::IndexMap;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use toml::Spanned;

mod coords;
mod geometry;
mod linear;
mod mechanics;
mod names;

/// Read the spec at `path` (and the specs it extends) and resolve it.
pub fn load(path: &Path) -> Result<System, Diagnostics> {
    let mut sources = Sources::default();
    let mut layers = Vec::new();
    let mut errors = Vec::new();
    let mut chain: Vec<PathBuf> = vec![path.to_path_buf()];
    read_layers(path, &mut sources, &mut layers, &mut errors, &mut chain);
    if !errors.is_empty() {
        return Err(Diagnostics::new(sources, errors));
    }
    resolve(sources, layers)
}

/// Resolve a spec given as text (for tests and tools); `name` is the path shown in errors.
/// `extends` is resolved relative to the current directory.
pub fn load_str(name: &str, text: &str) -> Result<System, Diagnostics> {
    let mut sources = Sources::default();
    let mut errors = Vec::new();
    let mut layers = Vec::new();
    let id = sources.add(Path::new(name), text.to_string());
    match parse_toml(id, text) {
        Ok(spec) => {
            if let Some(ext) = &spec.model.extends {
                let parent = PathBuf::from(ext.get_ref());
                read_layers(&parent, &mut sources, &mut layers, &mut errors, &mut Vec::new());
            }
            layers.push((id, spec));
        }
        Err(d) => errors.push(d),
    }
    if !errors.is_empty() {
        return Err(Diagnostics::new(sources, errors));
    }
    resolve(sources, layers)
}

fn parse_toml(id: FileId, text: &str) -> Result<SpecFile, Diagnostic> {
    toml::from_str::<SpecFile>(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        Diagnostic::at(id, span, e.message().to_string()).label("here")
    })
}

fn read_layers(
    path: &Path,
    sources: &mut Sources,
    layers: &mut Vec<(FileId, SpecFile)>,
    errors: &mut Vec<Diagnostic>,
    chain: &mut Vec<PathBuf>,
) {
    let id = match sources.read(path, "spec") {
        Ok(id) => id,
        Err(d) => {
            errors.push(d);
            return;
        }
    };
    let text = sources.get(id).text.clone();
    let spec = match parse_toml(id, &text) {
        Ok(s) => s,
        Err(d) => {
            errors.push(d);
            return;
        }
    };
    if let Some(ext) = &spec.model.extends {
        let parent = path.parent().unwrap_or(Path::new(".")).join(ext.get_ref());
        if let Err(msg) = check_extends(&parent, chain) {
            errors.push(Diagnostic::at(id, ext.span(), msg).label("this file"));
            return;
        }
        chain.push(parent.clone());
        let before = errors.len();
        read_layers(&parent, sources, layers, errors, chain);
        chain.pop();
        // A file that cannot be read is shown where it is named.
        for d in &mut errors[before..] {
            if d.at.is_none() {
                d.at = Some((id, ext.span()));
            }
        }
    }
    layers.push((id, spec));
}

/// An `extends` target must exist, not close a cycle, and not deepen the chain beyond
/// [`expr::limits::MAX_EXTENDS_DEPTH`].
fn check_extends(parent: &Path, chain: &[PathBuf]) -> Result<(), String> {
    let canon = parent
        .canonicalize()
        .map_err(|_| format!("extended spec `{}` not found", parent.display()))?;
    // The chain holds the paths as written (joined to their folders), compared as files.
    if chain.iter().any(|p| p.canonicalize().is_ok_and(|c| c == canon)) {
        return Err(format!(
            "`extends` forms a cycle: {}",
            chain
                .iter()
                .chain([&parent.to_path_buf()])
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(" -> ")
        ));
    }
    if chain.len() >= expr::limits::MAX_EXTENDS_DEPTH {
        return Err(format!(
            "`extends` chains more than {} specs (MAX_EXTENDS_DEPTH)",
            expr::limits::MAX_EXTENDS_DEPTH
        ));
    }
    Ok(())
}

/// Where a parse error is shown: at an offset into the file (the expression's own span is
/// known), or at the enclosing item.
enum Where {
    Offset(usize),
    /// A TOML string: decoded offsets mapped through its escapes.
    Mapped(StringMap),
    Item(std::ops::Range<usize>),
}

/// What a name stands for while parsing expressions.
#[derive(Clone, Copy)]
enum Binding {
    Expr(ExprId),
}

struct Resolver {
    sources: Sources,
    pool: Pool,
    errors: Vec<Diagnostic>,
    names: IndexMap<String, Binding>,
    /// The kind of each name, for duplicate messages.
    kinds: IndexMap<String, &'static str>,
    /// Every expression parsed, in order.
    written: Vec<Written>,
}

impl Resolver {
    /// A resolver of the spec files in `sources`, with nothing declared yet.
    fn new(sources: Sources) -> Resolver {
        Resolver {
            sources,
            pool: Pool::new(),
            errors: Vec::new(),
            names: IndexMap::new(),
            kinds: IndexMap::new(),
            written: Vec::new(),
        }
    }

    fn err(&mut self, file: FileId, span: std::ops::Range<usize>, msg: impl Into<String>) -> Diagnostic {
        let _ = &self.sources;
        Diagnostic::at(file, span, msg)
    }

    fn declare(
        &mut self,
        name: &str,
        kind: &'static str,
        b: Binding,
        file: FileId,
        span: std::ops::Range<usize>,
    ) {
        if expr::parse::is_reserved(name) {
            let d = self.err(
                file,
                span,
                format!("`{name}` is a reserved name (a function or `pi`)"),
            );
            self.errors.push(d.label("rename this"));
            return;
        }
        if !is_identifier(name) {
            let d = self.err(file, span, format!("`{name}` is not a valid symbol name"));
            self.errors
                .push(d.help("names are letters, digits and `_`, starting with a letter or `_`"));
            return;
        }
        if let Some(prev) = self.kinds.get(name) {
            let d = self.err(
                file,
                span,
                format!("duplicate name `{name}`: already declared as a {prev}"),
            );
            self.errors.push(d.label("second declaration"));
            return;
        }
        self.kinds.insert(name.to_string(), kind);
        self.names.insert(name.to_string(), b);
    }

    /// Parse an expression written in the spec.
    fn expr(&mut self, file: FileId, e: &spec::Expr) -> Option<ExprId> {
        let (src, quoted) = e.get_ref().source();
        let at = if quoted {
            // Offsets in the decoded string go through the literal's escapes to the file.
            match StringMap::new(&self.sources.get(file).text, e.span().start, &src) {
                Some(m) => Where::Mapped(m),
                None => Where::Item(e.span()),
            }
        } else {
            Where::Offset(e.span().start)
        };
        self.parse_at(file, &src, at)
    }

    /// Parse an expression whose own span is unknown; errors point at `span` (the enclosing
    /// item).
    fn expr_in(&mut self, file: FileId, e: &Scalar, span: std::ops::Range<usize>) -> Option<ExprId> {
        let (src, _) = e.source();
        self.parse_at(file, &src, Where::Item(span))
    }

    fn parse_at(&mut self, file: FileId, src: &str, at: Where) -> Option<ExprId> {
        let names = &self.names;
        let mut unknown = None;
        let r = expr::parse(&mut self.pool, src, &mut |n| match names.get(n) {
            Some(Binding::Expr(x)) => Some(*x),
            None => {
                unknown = Some(n.to_string());
                None
            }
        });
        let pe = match r {
            Ok(x) => {
                let span = match &at {
                    Where::Offset(base) => *base..*base + src.len(),
                    Where::Mapped(m) => m.range(0..src.len()),
                    Where::Item(span) => span.clone(),
                };
                self.written.push(Written {
                    at: (file, span),
                    expr: x,
                    src: src.to_string(),
                    angle: false,
                    size: 0,
                });
                return Some(x);
            }
            Err(pe) => pe,
        };
        let mut d = match at {
            Where::Offset(base) => {
                Diagnostic::at(file, base + pe.span.start..base + pe.span.end, pe.message.clone())
                    .label("here")
            }
            Where::Mapped(m) => {
                Diagnostic::at(file, m.range(pe.span.clone()), pe.message.clone()).label("here")
            }
            Where::Item(span) => {
                Diagnostic::at(file, span, format!("in `{src}`: {}", pe.message)).label("in this item")
            }
        };
        if let Some(n) = unknown {
            d = match self.nearest(&n) {
                Some(s) => d.help(format!("did you mean `{s}`?")),
                None => d.help("declare it under [parameters], or as a coordinate"),
            };
        }
        self.errors.push(d);
        None
    }

    fn nearest(&self, n: &str) -> Option<String> {
        self.names
            .keys()
            .map(|k| (edit_distance(k, n), k))
            .filter(|(d, k)| *d <= 2.max(k.len() / 3))
            .min()
            .map(|(_, k)| k.clone())
    }

    fn vec3(&mut self, file: FileId, v: &Spanned<Vec<spec::Expr>>, what: &str) -> Option<[ExprId; 3]> {
        if v.get_ref().len() != 3 {
            let d = self.err(
                file,
                v.span(),
                format!("{what} must have 3 components, found {}", v.get_ref().len()),
            );
            self.errors.push(d.label("here"));
            return None;
        }
        let parts: Vec<Option<ExprId>> = v.get_ref().iter().map(|e| self.expr(file, e)).collect();
        Some([parts[0]?, parts[1]?, parts[2]?])
    }
}

fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

/// An item with the file it came from.
type Item<T> = (FileId, Spanned<T>);

fn merge<T: Clone>(
    layers: &[(FileId, SpecFile)],
    get: impl Fn(&SpecFile) -> &IndexMap<String, Spanned<T>>,
) -> IndexMap<String, Item<T>> {
    let mut out = IndexMap::new();
    for (f, s) in layers {
        for (k, v) in get(s) {
            out.insert(k.clone(), (*f, v.clone()));
        }
    }
    out
}

/// The model's name, title, source and form, from the last layer (the form from the last
/// layer that states one).
struct Header {
    last_file: FileId,
    name: String,
    title: String,
    source: String,
    form: crate::form::Form,
}

/// Read the `[model]` section: the name must be an identifier, the form a known one.
fn model_header(r: &mut Resolver, layers: &[(FileId, SpecFile)]) -> Header {
    let (last_file, last) = layers.last().expect("at least one layer");
    let last_file = *last_file;
    let name = last.model.name.get_ref().clone();
    if !is_identifier(&name) || name.len() > 64 {
        let d = Diagnostic::at(
            last_file,
            last.model.name.span(),
            format!("the model name `{name}` is not an identifier"),
        )
        .label("it names files and generated code")
        .help("letters, digits and `_`, starting with a letter or `_`, at most 64 characters");
        r.errors.push(d);
    }
    let title = last.model.title.clone();
    let source = last.model.source.clone();
    let form = model_form(r, layers);
    Header {
        last_file,
        name,
        title,
        source,
        form,
    }
}

/// The form the last layer that names one asks for (`Auto` when none does).
fn model_form(r: &mut Resolver, layers: &[(FileId, SpecFile)]) -> crate::form::Form {
    match layers
        .iter()
        .rev()
        .find_map(|(f, l)| l.model.form.as_ref().map(|x| (*f, x)))
    {
        None => crate::form::Form::Auto,
        Some((_, x)) if x.get_ref() == "canonical" => crate::form::Form::Canonical,
        Some((_, x)) if x.get_ref() == "dag" => crate::form::Form::Dag,
        Some((f, x)) => {
            r.errors.push(
                Diagnostic::at(f, x.span(), format!("unknown form `{}`", x.get_ref()))
                    .label("the form of the derived expressions")
                    .help(
                        "`canonical` (expanded normal forms) or `dag` (shared, unexpanded; for large models)",
                    ),
            );
            crate::form::Form::Auto
        }
    }
}

/// Variant edits, in layer order.
struct Variant {
    fix: IndexMap<String, (FileId, spec::Expr)>,
    set: IndexMap<String, (FileId, spec::Expr)>,
    removed_bodies: BTreeSet<String>,
    removed_inputs: BTreeSet<String>,
}

impl Variant {
    /// Gather the `[variant]` edits of every layer, later layers overriding earlier ones.
    fn of(layers: &[(FileId, SpecFile)]) -> Variant {
        let mut fix: IndexMap<String, (FileId, spec::Expr)> = IndexMap::new();
        let mut set: IndexMap<String, (FileId, spec::Expr)> = IndexMap::new();
        let mut removed_bodies = BTreeSet::new();
        let mut removed_inputs = BTreeSet::new();
        for (f, s) in layers {
            if let Some(v) = &s.variant {
                for (k, e) in &v.fix {
                    fix.insert(k.clone(), (*f, e.clone()));
                }
                for (k, e) in &v.set {
                    set.insert(k.clone(), (*f, e.clone()));
                }
                removed_bodies.extend(v.remove_bodies.iter().map(|b| b.get_ref().clone()));
                removed_inputs.extend(v.remove_inputs.iter().map(|b| b.get_ref().clone()));
            }
        }
        Variant {
            fix,
            set,
            removed_bodies,
            removed_inputs,
        }
    }
}

/// The resolution pipeline: every section in the order its names become visible, then the
/// checks of the whole system.
fn resolve(sources: Sources, layers: Vec<(FileId, SpecFile)>) -> Result<System, Diagnostics> {
    let mut r = Resolver::new(sources);
    let header = model_header(&mut r, &layers);
    let variant = Variant::of(&layers);
    let mut params = names::parameters(&mut r, &layers, &variant);
    let coords = coords::coordinates(&mut r, &layers, &variant, &mut params, header.last_file);
    let inputs = names::inputs(&mut r, &layers, &variant, &coords.list);
    let zero = r.pool.zero();
    let frames = geometry::frames(&mut r, &layers, zero);
    let bodies = geometry::bodies(&mut r, &layers, &variant, &frames, zero);
    let (constraints, force_names) = mechanics::constraints(&mut r, &layers, &frames, &bodies);
    let (gravity, gravity_at) = mechanics::gravity(&mut r, &layers, zero);
    let friction = mechanics::friction(&mut r, &layers, &variant, &coords.list);

    // Operating point, linear models, steady relations.
    let scope = linear::Scope {
        coords: &coords.list,
        inputs: names::all_inputs(&mut r, &inputs, &coords.list),
    };
    let (operating_point, linear, steady) = linear::resolve(&mut r, &layers, &scope);
    let forces = names::constraint_forces(&mut r, force_names);
    let relations = linear::relations(&mut r, &layers, &scope);
    check_written(&mut r);

    let Resolver {
        sources,
        pool,
        errors,
        written,
        ..
    } = r;
    if !errors.is_empty() {
        return Err(Diagnostics::new(sources, errors));
    }
    checked(System {
        name: header.name,
        title: header.title,
        source: header.source,
        sources,
        pool,
        params,
        coords: coords.list,
        frames,
        bodies,
        constraints,
        gravity,
        gravity_at,
        inputs,
        friction,
        assume_positive: coords.assume_positive,
        independent_at: coords.independent_at,
        operating_point,
        linear,
        steady,
        forces,
        relations,
        written,
        form: header.form,
        probes: crate::form::Probes::new(),
    })
}

/// The checks of a resolved system: ground contact first, then units.
fn checked(sys: System) -> Result<System, Diagnostics> {
    let mut errors = crate::constraints::check_ground(&sys);
    if errors.is_empty() {
        errors = crate::units::check(&sys);
    }
    if !errors.is_empty() {
        return Err(Diagnostics::new(sys.sources.clone(), errors));
    }
    Ok(sys)
}

/// Every expression as written must expand within [`expr::limits::MAX_SPEC_TERMS`] terms
/// (an angle's sine and cosine too) and be defined: no division by an exact zero, no root or
/// logarithm of a negative constant, no constant that is not a finite number.
fn check_written(r: &mut Resolver) {
    use expr::budget::{self, Limits};
    let limit = expr::limits::MAX_SPEC_TERMS;
    // A scratch copy of the arena: the real one must see the same sequence of node creations
    // as without the check (generated code orders terms by node id).
    let mut scratch = r.pool.clone();
    for k in 0..r.written.len() {
        let (e, angle) = (r.written[k].expr, r.written[k].angle);
        let (file, span) = r.written[k].at.clone();
        let src = r.written[k].src.clone();
        let pool = &mut scratch;
        let measured = budget::run(Limits::SPEC_EXPRESSION, || {
            let n = pool.trig_normal(e);
            let mut size = term_count(pool, n);
            if angle {
                for t in [pool.sin(e), pool.cos(e)] {
                    let tn = pool.trig_normal(t);
                    size = size.max(term_count(pool, tn));
                }
            }
            (n, size)
        });
        let (normal, size) = match measured {
            Ok(v) => v,
            Err(ex) => {
                let what = if angle { "the sine and cosine of " } else { "" };
                let d = Diagnostic::at(file, span, format!("expanding {what}`{src}` stopped: {ex}"))
                    .label("too large to derive with")
                    .help(format!(
                        "a spec expression may expand to at most {limit} terms (MAX_SPEC_TERMS) within {} units of work (MAX_SPEC_WORK); see model-specs/README.md, Resource limits",
                        expr::limits::MAX_SPEC_WORK
                    ));
                r.errors.push(d);
                continue;
            }
        };
        r.written[k].size = size;
        if size > limit {
            let d = Diagnostic::at(
                file,
                span,
                format!(
                    "`{src}` expands to {size} terms, more than the limit of {limit} per spec expression"
                ),
            )
            .label("too large to derive with");
            r.errors.push(d);
            continue;
        }
        if let Some(q) = huge_number(&scratch, e) {
            let d = Diagnostic::at(file, span.clone(), format!("`{src}` contains a number beyond the range of floating point"))
                .label(format!("{}", truncate(&q, 40)))
                .help("every number a model is evaluated with is an f64: at most about 1e308, at least about 1e-308");
            r.errors.push(d);
            continue;
        }
        for x in [e, normal] {
            if let Some((sub, why)) = scratch.undefined(x) {
                let shown = scratch.to_text(sub);
                let d = Diagnostic::at(
                    file,
                    span.clone(),
                    format!("`{src}` is undefined: it contains {why}"),
                )
                .label(format!("at `{}`", truncate(&shown, 60)));
                r.errors.push(d);
                break;
            }
        }
    }
}

/// A number of the expression (a literal, or a coefficient folded from literals) whose
/// numerator or denominator is beyond f64's range, as text.
fn huge_number(pool: &Pool, e: ExprId) -> Option<String> {
    let mut stack = vec![e];
    let mut seen = std::collections::BTreeSet::new();
    while let Some(x) = stack.pop() {
        if !seen.insert(x) {
            continue;
        }
        // (number, whether it stands beside larger terms of a sum): a number whose value
        // overflows an f64 is refused; one that underflows to 0 only where it is all there
        // is (a coefficient 1e-400 in `1 + 2e-200 + 1e-400` rounds away harmlessly, as
        // `m*(1 + 1e-200)^2` expands).
        let numbers: Vec<(&expr::Q, bool)> = match pool.node(x) {
            expr::Node::Num(q) => vec![(q, false)],
            expr::Node::Add { constant, terms } => std::iter::once(constant)
                .chain(terms.iter().map(|t| &t.1))
                .map(|q| (q, true))
                .collect(),
            expr::Node::Mul { coeff, .. } => vec![(coeff, false)],
            _ => vec![],
        };
        let out_of_range = |(q, in_sum): &(&expr::Q, bool)| {
            if q.bits() <= 1023 {
                return false;
            }
            let v = q.to_f64();
            !v.is_finite() || (v == 0.0 && !q.is_zero() && !in_sum)
        };
        if let Some((q, _)) = numbers.into_iter().find(out_of_range) {
            return Some(q.to_string());
        }
        stack.extend(pool.args(x));
    }
    None
}

fn term_count(pool: &Pool, e: ExprId) -> usize {
    match pool.node(e) {
        expr::Node::Add { terms, constant } => terms.len() + usize::from(!constant.is_zero()),
        _ => 1,
    }
}

pub(crate) use crate::diag::truncate;
