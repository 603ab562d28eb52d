//! From spec files to a [`System`]: read, follow `extends`, bind names, parse expressions.
//!
//! All problems are collected (not just the first) and returned as [`Diagnostics`] located at
//! file, line and column. This module and the CLI are the only places that do I/O.

use crate::diag::{Diagnostic, Diagnostics, FileId, Sources};
use crate::span_map::StringMap;
use crate::spec::{self, InertiaSpec, Scalar, SpecFile};
use crate::system::*;
use expr::{ExprId, Matrix, Pool};
use indexmap::IndexMap;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use toml::Spanned;

mod linear;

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

fn resolve(sources: Sources, layers: Vec<(FileId, SpecFile)>) -> Result<System, Diagnostics> {
    let mut r = Resolver {
        sources,
        pool: Pool::new(),
        errors: Vec::new(),
        names: IndexMap::new(),
        kinds: IndexMap::new(),
        written: Vec::new(),
    };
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
    let form = match layers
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
    };

    // Variant edits, in layer order.
    let mut fix: IndexMap<String, (FileId, spec::Expr)> = IndexMap::new();
    let mut set: IndexMap<String, (FileId, spec::Expr)> = IndexMap::new();
    let mut removed_bodies = BTreeSet::new();
    let mut removed_inputs = BTreeSet::new();
    for (f, s) in &layers {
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

    // Parameters: declared first so every later expression can use them. A parameter that a
    // variant sets is bound to its new expression (parsed once all parameters exist).
    let params_spec = merge(&layers, |s| &s.parameters);
    let mut params = Vec::new();
    for (pname, (f, p)) in &params_spec {
        if set.contains_key(pname) {
            continue;
        }
        let e = r.pool.sym(pname);
        r.declare(pname, "parameter", Binding::Expr(e), *f, p.span());
        if !p.get_ref().value.is_finite() {
            let d = r.err(
                *f,
                p.span(),
                format!("parameter `{pname}` has the value {}", p.get_ref().value),
            );
            r.errors.push(
                d.label("not a finite number")
                    .help("give a finite value, e.g. value = 1.0"),
            );
        }
        params.push(Param {
            name: pname.clone(),
            sym: r.pool.as_sym(e).unwrap(),
            value: p.get_ref().value,
            unit: p.get_ref().unit.clone(),
            description: p.get_ref().description.clone(),
            latex: p.get_ref().latex.clone(),
            at: Some((*f, p.span())),
        });
    }
    for (pname, (f, e)) in &set {
        if !params_spec.contains_key(pname) {
            let d = r.err(
                *f,
                e.span(),
                format!("variant sets `{pname}`, which is not a parameter"),
            );
            r.errors.push(d.label("unknown parameter"));
            continue;
        }
        if let Some(x) = r.expr(*f, e) {
            r.names.insert(pname.clone(), Binding::Expr(x));
            r.kinds.insert(pname.clone(), "parameter fixed by the variant");
        }
    }

    // Coordinates.
    let coord_layer = layers
        .iter()
        .rev()
        .find_map(|(f, s)| s.coordinates.as_ref().map(|c| (*f, c.clone())));
    let mut coords = Vec::new();
    let mut independent_at = None;
    let mut assume_positive = Vec::new();
    if let Some((f, cs)) = &coord_layer {
        // Fixed coordinates (variants): bound to their value, rates to zero.
        for (cname, (ff, e)) in &fix {
            if !cs.all.get_ref().iter().any(|c| c.get_ref() == cname) {
                let d = r.err(
                    *ff,
                    e.span(),
                    format!("variant fixes `{cname}`, which is not a coordinate"),
                );
                r.errors.push(d.label("unknown coordinate"));
                continue;
            }
            if let Some(x) = r.expr(*ff, e) {
                let z = r.pool.zero();
                r.declare(cname, "fixed coordinate", Binding::Expr(x), *ff, e.span());
                for suffix in ["d", "dd"] {
                    r.names.insert(format!("{cname}{suffix}"), Binding::Expr(z));
                }
            }
        }
        for c in cs.all.get_ref() {
            let cname = c.get_ref();
            if fix.contains_key(cname) {
                continue;
            }
            if let Some(prev) = r.kinds.get(cname.as_str()) {
                let d = r.err(
                    *f,
                    c.span(),
                    format!("duplicate name `{cname}`: already declared as a {prev}"),
                );
                r.errors.push(d.label("second declaration"));
                continue;
            }
            match r.pool.coord(cname) {
                Ok((q, qd, qdd)) => {
                    r.declare(cname, "coordinate", Binding::Expr(q), *f, c.span());
                    let vname = r.pool.symbol_name(r.pool.as_sym(qd).unwrap()).to_string();
                    let aname = r.pool.symbol_name(r.pool.as_sym(qdd).unwrap()).to_string();
                    r.declare(&vname, "velocity", Binding::Expr(qd), *f, c.span());
                    r.declare(&aname, "acceleration", Binding::Expr(qdd), *f, c.span());
                    coords.push(Coord {
                        name: cname.clone(),
                        q,
                        qd,
                        qdd,
                        role: Role::Dependent,
                        at: (*f, c.span()),
                    });
                }
                Err(msg) => {
                    let d = r.err(*f, c.span(), format!("duplicate name `{cname}`: {msg}"));
                    r.errors.push(d);
                }
            }
        }
        independent_at = Some((*f, cs.independent.span()));
        let find = |r: &mut Resolver, coords: &[Coord], n: &Spanned<String>, what: &str| -> Option<usize> {
            let i = coords.iter().position(|c| &c.name == n.get_ref());
            if i.is_none() && !fix.contains_key(n.get_ref()) {
                let d = r.err(
                    *f,
                    n.span(),
                    format!("{what} `{}` is not in coordinates.all", n.get_ref()),
                );
                r.errors.push(d.label("unknown coordinate"));
            }
            i
        };
        for n in cs.independent.get_ref() {
            if let Some(i) = find(&mut r, &coords, n, "independent coordinate") {
                coords[i].role = Role::Independent;
            }
        }
        // Rates: prescribed (parameters only) and kinematic inputs (new input symbols).
        for (cname, ps) in &cs.prescribed {
            let n = Spanned::new(ps.span(), cname.clone());
            if let Some(i) = find(&mut r, &coords, &n, "prescribed coordinate") {
                if coords[i].role == Role::Independent {
                    let d = r.err(
                        *f,
                        ps.span(),
                        format!("`{cname}` is both independent and prescribed"),
                    );
                    r.errors.push(d);
                }
                let qd = coords[i].qd;
                coords[i].role = Role::Prescribed(qd);
                let p = ps.get_ref();
                if !p.value.is_finite() {
                    let d = r.err(
                        *f,
                        ps.span(),
                        format!("the prescribed rate of `{cname}` is {}", p.value),
                    );
                    r.errors.push(d.label("not a finite number"));
                }
                params.push(Param {
                    name: r.pool.symbol_name(r.pool.as_sym(qd).unwrap()).to_string(),
                    sym: r.pool.as_sym(qd).unwrap(),
                    value: p.value,
                    unit: p.unit.clone(),
                    description: p.description.clone(),
                    latex: p.latex.clone(),
                    at: Some((*f, ps.span())),
                });
            }
        }
        for (cname, u) in &cs.kinematic_inputs {
            let n = Spanned::new(u.span(), cname.clone());
            if let Some(i) = find(&mut r, &coords, &n, "kinematic-input coordinate") {
                // The input is a function of time: its rate u̇ appears when β̈_a = u̇.
                let x = match r.pool.coord(u.get_ref()) {
                    Ok((x, xd, _)) => {
                        let xdn = r.pool.symbol_name(r.pool.as_sym(xd).unwrap()).to_string();
                        r.declare(&xdn, "input rate", Binding::Expr(xd), *f, u.span());
                        x
                    }
                    Err(msg) => {
                        let d = r.err(*f, u.span(), format!("duplicate name `{}`: {msg}", u.get_ref()));
                        r.errors.push(d);
                        continue;
                    }
                };
                r.declare(u.get_ref(), "input", Binding::Expr(x), *f, u.span());
                if coords[i].role == Role::Independent {
                    let d = r.err(
                        *f,
                        u.span(),
                        format!("`{cname}` is both independent and a kinematic input"),
                    );
                    r.errors.push(d);
                }
                coords[i].role = Role::KinematicInput(x);
            }
        }
        for e in &cs.assume_positive {
            let ex = spec::Expr::new(e.span(), Scalar::Text(e.get_ref().clone()));
            if let Some(x) = r.expr(*f, &ex) {
                assume_positive.push(x);
            }
        }
    } else {
        r.errors.push(
            Diagnostic::at(last_file, 0..0, "the spec has no [coordinates] section")
                .help("add [coordinates] with `all = [...]` and `independent = [...]`"),
        );
    }

    // Inputs (generalized forces), declared before frames so that expressions may use them.
    let inputs_spec = merge(&layers, |s| &s.inputs);
    let mut inputs = Vec::new();
    for (iname, (f, inp)) in &inputs_spec {
        if removed_inputs.contains(iname) {
            continue;
        }
        let x = r.pool.sym(iname);
        r.declare(iname, "input", Binding::Expr(x), *f, inp.span());
        let mut generalized = Vec::new();
        for (cname, e) in &inp.get_ref().generalized {
            if fix.contains_key(cname) {
                continue;
            }
            match coords.iter().position(|c| &c.name == cname) {
                Some(i) => {
                    if let Some(x) = r.expr(*f, e) {
                        generalized.push((CoordId(i as u32), x));
                    }
                }
                None => {
                    let d = r.err(
                        *f,
                        e.span(),
                        format!("input `{iname}` acts on `{cname}`, which is not a coordinate"),
                    );
                    r.errors.push(d.label("unknown coordinate"));
                }
            }
        }
        inputs.push(Input {
            name: iname.clone(),
            sym: r.pool.as_sym(x).unwrap(),
            generalized,
            unit: inp.get_ref().unit.clone(),
            description: inp.get_ref().description.clone(),
            at: Some((*f, inp.span())),
        });
    }

    // Frames, in dependency order from O.
    let frames_spec = merge(&layers, |s| &s.frames);
    let zero = r.pool.zero();
    let mut frames = vec![Frame {
        name: "O".into(),
        parent: None,
        rotation: vec![],
        origin: [zero; 3],
        at: None,
    }];
    let mut pending: Vec<&String> = frames_spec.keys().collect();
    if frames_spec.contains_key("O") {
        let (f, s) = &frames_spec["O"];
        let d = r.err(*f, s.span(), "`O` is the inertial frame and cannot be redefined");
        r.errors.push(d);
        pending.retain(|n| *n != "O");
    }
    loop {
        let before = pending.len();
        let mut i = 0;
        while i < pending.len() {
            let fname = pending[i];
            let (f, fs) = &frames_spec[fname];
            let parent = fs.get_ref().parent.get_ref();
            if let Some(pid) = frames.iter().position(|x: &Frame| &x.name == parent) {
                let mut rotation = Vec::new();
                for rot in &fs.get_ref().rotation {
                    if rot.get_ref().len() != 1 {
                        let d = r.err(
                            *f,
                            rot.span(),
                            "each rotation is one axis and one angle, like { z = \"alpha\" }",
                        );
                        r.errors.push(d);
                        continue;
                    }
                    let (axis, angle) = rot.get_ref().iter().next().unwrap();
                    let axis = match axis.as_str() {
                        "x" => Axis::X,
                        "y" => Axis::Y,
                        "z" => Axis::Z,
                        other => {
                            let d = r.err(*f, rot.span(), format!("unknown rotation axis `{other}`"));
                            r.errors.push(d.help("use x, y or z"));
                            continue;
                        }
                    };
                    if let Some(a) = r.expr(*f, angle) {
                        if let Some(w) = r.written.last_mut() {
                            w.angle = true;
                        }
                        rotation.push((axis, a));
                    }
                }
                let origin = match &fs.get_ref().origin {
                    Some(o) => r.vec3(*f, o, "a frame origin").unwrap_or([zero; 3]),
                    None => [zero; 3],
                };
                frames.push(Frame {
                    name: fname.clone(),
                    parent: Some(FrameId(pid as u32)),
                    rotation,
                    origin,
                    at: Some((*f, fs.span())),
                });
                pending.remove(i);
            } else {
                i += 1;
            }
        }
        if pending.is_empty() {
            break;
        }
        if pending.len() == before {
            for fname in &pending {
                let (f, fs) = &frames_spec[*fname];
                let parent = fs.get_ref().parent.get_ref();
                let msg = if frames_spec.contains_key(parent) {
                    format!("frame `{fname}` is part of a cycle of parents (through `{parent}`)")
                } else {
                    format!("frame `{fname}` has unknown parent `{parent}`")
                };
                let d = r.err(*f, fs.get_ref().parent.span(), msg).label("parent");
                r.errors.push(d);
            }
            break;
        }
    }
    let frame_of = |r: &mut Resolver, f: FileId, n: &Spanned<String>| -> Option<FrameId> {
        let i = frames.iter().position(|x| &x.name == n.get_ref());
        if i.is_none() {
            let d = r
                .err(f, n.span(), format!("unknown frame `{}`", n.get_ref()))
                .label("not defined under [frames]");
            r.errors.push(d);
        }
        i.map(|i| FrameId(i as u32))
    };

    // Bodies.
    let bodies_spec = merge(&layers, |s| &s.bodies);
    let mut bodies = Vec::new();
    for (bname, (f, bs)) in &bodies_spec {
        if removed_bodies.contains(bname) {
            continue;
        }
        let b = bs.get_ref();
        let Some(frame) = frame_of(&mut r, *f, &b.frame) else {
            continue;
        };
        // A body whose mass does not parse is still a body (with its error reported), so
        // that what refers to it does not fail too.
        let mass = r.expr(*f, &b.mass).unwrap_or(zero);
        let inertia = match &b.inertia {
            None => Matrix::zeros(&mut r.pool, 3, 3),
            Some(sp) => match sp.get_ref() {
                InertiaSpec::Diagonal(d) if d.len() == 3 => {
                    let mut m = Matrix::zeros(&mut r.pool, 3, 3);
                    for (i, e) in d.iter().enumerate() {
                        if let Some(x) = r.expr_in(*f, e, sp.span()) {
                            m.set(i, i, x);
                        }
                    }
                    m
                }
                InertiaSpec::Full(rows) if rows.len() == 3 && rows.iter().all(|x| x.len() == 3) => {
                    let mut m = Matrix::zeros(&mut r.pool, 3, 3);
                    for (i, row) in rows.iter().enumerate() {
                        for (j, e) in row.iter().enumerate() {
                            if let Some(x) = r.expr_in(*f, e, sp.span()) {
                                m.set(i, j, x);
                            }
                        }
                    }
                    for i in 0..3 {
                        for j in 0..i {
                            if m.get(i, j) != m.get(j, i) {
                                let d = r.err(*f, sp.span(), "the inertia tensor must be symmetric");
                                r.errors.push(d.label(format!(
                                    "entries ({},{}) and ({},{}) differ",
                                    i + 1,
                                    j + 1,
                                    j + 1,
                                    i + 1
                                )));
                            }
                        }
                    }
                    m
                }
                _ => {
                    let d = r.err(
                        *f,
                        sp.span(),
                        "inertia must be 3 principal moments or a 3×3 tensor",
                    );
                    r.errors.push(d.label("wrong shape"));
                    continue;
                }
            },
        };
        let center = match &b.center {
            Some(c) => r.vec3(*f, c, "a mass centre").unwrap_or([zero; 3]),
            None => [zero; 3],
        };
        bodies.push(Body {
            name: bname.clone(),
            frame,
            mass,
            inertia,
            center,
            at: (*f, bs.span()),
        });
    }

    // Constraints.
    let mut constraints = Vec::new();
    // Named constraint forces (declared after everything the equations read, so only
    // relations can name them): (file, name, span, constraint index, component).
    let mut force_names: Vec<(FileId, Spanned<String>, usize, usize)> = Vec::new();
    for (f, s) in &layers {
        for c in &s.constraints {
            let at = (*f, c.span());
            let before = constraints.len();
            let body_of = |r: &mut Resolver, n: &Spanned<String>| -> Option<BodyId> {
                let i = bodies.iter().position(|b| &b.name == n.get_ref());
                if i.is_none() {
                    let d = r.err(*f, n.span(), format!("unknown body `{}`", n.get_ref()));
                    r.errors.push(d.label("not defined under [bodies]"));
                }
                i.map(|i| BodyId(i as u32))
            };
            let cs = c.get_ref();
            let kind = cs.kind.get_ref().as_str();
            let need = |r: &mut Resolver, what: &str, present: bool| {
                if !present {
                    let d = r.err(*f, c.span(), format!("a `{kind}` constraint needs `{what}`"));
                    r.errors.push(d.label("this constraint"));
                }
                present
            };
            match kind {
                "rolling_disk" | "rolling_sphere" => {
                    let ok_b = need(&mut r, "body", cs.body.is_some());
                    let ok_r = need(&mut r, "radius", cs.radius.is_some());
                    let ok_a =
                        kind == "rolling_sphere" || need(&mut r, "axle_frame", cs.axle_frame.is_some());
                    if !(ok_b && ok_r && ok_a) {
                        continue;
                    }
                    let b = body_of(&mut r, cs.body.as_ref().unwrap());
                    let rad = r.expr(*f, cs.radius.as_ref().unwrap());
                    if kind == "rolling_disk" {
                        let ax = frame_of(&mut r, *f, cs.axle_frame.as_ref().unwrap());
                        if let (Some(body), Some(radius), Some(axle)) = (b, rad, ax) {
                            constraints.push(Constraint::RollingDisk {
                                body,
                                radius,
                                axle,
                                at,
                            });
                        }
                    } else if let (Some(body), Some(radius)) = (b, rad) {
                        constraints.push(Constraint::RollingSphere { body, radius, at });
                    }
                }
                "velocity" | "holonomic" => {
                    if !need(&mut r, "equations", !cs.equations.is_empty()) {
                        continue;
                    }
                    let eqs: Vec<_> = cs.equations.iter().filter_map(|e| r.expr(*f, e)).collect();
                    constraints.push(if kind == "velocity" {
                        Constraint::Velocity { equations: eqs, at }
                    } else {
                        Constraint::Holonomic { equations: eqs, at }
                    });
                }
                other => {
                    let d = r.err(*f, cs.kind.span(), format!("unknown constraint kind `{other}`"));
                    r.errors
                        .push(d.help("use rolling_disk, rolling_sphere, velocity or holonomic"));
                }
            }
            if constraints.len() > before && !cs.forces.is_empty() {
                let rows = match kind {
                    "velocity" | "holonomic" => cs.equations.len(),
                    _ => 3,
                };
                if cs.forces.len() > rows {
                    let what = if rows == 3 && !matches!(kind, "velocity" | "holonomic") {
                        "the 3 contact velocity components (x, y, z)".to_string()
                    } else {
                        format!("{rows} equation{}", if rows == 1 { "" } else { "s" })
                    };
                    let d = r.err(
                        *f,
                        cs.forces[rows].span(),
                        format!("{} force names for {what}", cs.forces.len()),
                    );
                    r.errors.push(d.help("name one force per equation, in order"));
                } else {
                    for (k, n) in cs.forces.iter().enumerate() {
                        force_names.push((*f, n.clone(), before, k));
                    }
                }
            }
        }
    }

    // Gravity.
    let (gravity, gravity_at) = match layers
        .iter()
        .rev()
        .find_map(|(f, s)| s.gravity.as_ref().map(|g| (*f, g.clone())))
    {
        Some((f, g)) => (
            r.vec3(f, &g.vector, "the gravity vector").unwrap_or([zero; 3]),
            Some((f, g.vector.span())),
        ),
        None => ([zero; 3], None),
    };

    // Friction.
    let mut friction = Vec::new();
    for (f, s) in &layers {
        for fr in &s.friction {
            let fr_ref = fr.get_ref();
            if fix.contains_key(fr_ref.coordinate.get_ref()) {
                continue;
            }
            let Some(i) = coords.iter().position(|c| &c.name == fr_ref.coordinate.get_ref()) else {
                let d = r.err(
                    *f,
                    fr_ref.coordinate.span(),
                    format!("friction on unknown coordinate `{}`", fr_ref.coordinate.get_ref()),
                );
                r.errors.push(d);
                continue;
            };
            let law = match fr_ref.law.get_ref().as_str() {
                "viscous" => FrictionLaw::Viscous,
                "coulomb" => FrictionLaw::Coulomb,
                other => {
                    let d = r.err(*f, fr_ref.law.span(), format!("unknown friction law `{other}`"));
                    r.errors.push(d.help("use \"viscous\" or \"coulomb\""));
                    continue;
                }
            };
            if let Some(c) = r.expr(*f, &fr_ref.coefficient) {
                friction.push(Friction {
                    coord: CoordId(i as u32),
                    law,
                    coefficient: c,
                });
            }
        }
    }

    // Operating point, linear models, steady relations.
    let mut all_inputs: Vec<(String, ExprId)> = inputs
        .iter()
        .map(|i: &Input| (i.name.clone(), r.pool.sym_expr(i.sym)))
        .collect();
    for c in &coords {
        if let Role::KinematicInput(u) = c.role {
            all_inputs.push((r.pool.to_text(u), u));
        }
    }
    let scope = linear::Scope {
        coords: &coords,
        inputs: all_inputs,
    };
    let (operating_point, linear, steady) = linear::resolve(&mut r, &layers, &scope);
    let mut forces = Vec::new();
    for (f, n, constraint, component) in force_names {
        let sym = r.pool.sym(n.get_ref());
        r.declare(n.get_ref(), "constraint force", Binding::Expr(sym), f, n.span());
        forces.push(ForceName {
            name: n.get_ref().clone(),
            sym,
            constraint,
            component,
            at: (f, n.span()),
        });
    }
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
    let sys = System {
        name,
        title,
        source,
        sources,
        pool,
        params,
        coords,
        frames,
        bodies,
        constraints,
        gravity,
        gravity_at,
        inputs,
        friction,
        assume_positive,
        independent_at,
        operating_point,
        linear,
        steady,
        forces,
        relations,
        written,
        form,
        probes: crate::form::Probes::new(),
    };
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
