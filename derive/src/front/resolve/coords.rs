//! Resolution of `[coordinates]`: the coordinates with their rates, the variant's fixed
//! coordinates, and each coordinate's role.

use super::{Binding, Resolver, Variant};
use crate::diag::{Diagnostic, FileId};
use crate::spec::{self, CoordSection, Scalar, SpecFile};
use crate::system::*;
use expr::ExprId;
use indexmap::IndexMap;
use toml::Spanned;

/// The resolved coordinates, where `independent` was written and the expressions assumed
/// positive.
pub(super) struct Coords {
    pub list: Vec<Coord>,
    pub independent_at: Option<Loc>,
    pub assume_positive: Vec<ExprId>,
}

/// Declare the coordinates of the last layer with a `[coordinates]` section, their rates and
/// the inputs that drive them; prescribed rates join `params`.
pub(super) fn coordinates(
    r: &mut Resolver,
    layers: &[(FileId, SpecFile)],
    variant: &Variant,
    params: &mut Vec<Param>,
    last_file: FileId,
) -> Coords {
    let coord_layer = layers
        .iter()
        .rev()
        .find_map(|(f, s)| s.coordinates.as_ref().map(|c| (*f, c.clone())));
    let mut coords = Vec::new();
    let mut independent_at = None;
    let mut assume_positive = Vec::new();
    if let Some((f, cs)) = &coord_layer {
        let section = Section {
            f: *f,
            cs,
            fix: &variant.fix,
        };
        section.fixed(r);
        section.declare(r, &mut coords);
        independent_at = Some((*f, cs.independent.span()));
        section.independent(r, &mut coords);
        // Rates: prescribed (parameters only) and kinematic inputs (new input symbols).
        section.prescribed(r, &mut coords, params);
        section.kinematic_inputs(r, &mut coords);
        assume_positive = section.assume_positive(r);
    } else {
        r.errors.push(
            Diagnostic::at(last_file, 0..0, "the spec has no [coordinates] section")
                .help("add [coordinates] with `all = [...]` and `independent = [...]`"),
        );
    }
    Coords {
        list: coords,
        independent_at,
        assume_positive,
    }
}

/// The `[coordinates]` section being resolved, with its file and the variant's fixed
/// coordinates.
struct Section<'a> {
    f: FileId,
    cs: &'a CoordSection,
    fix: &'a IndexMap<String, (FileId, spec::Expr)>,
}

impl Section<'_> {
    /// Fixed coordinates (variants): bound to their value, rates to zero.
    fn fixed(&self, r: &mut Resolver) {
        let cs = self.cs;
        for (cname, (ff, e)) in self.fix {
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
    }

    /// Declare every coordinate not fixed, with its velocity and acceleration.
    fn declare(&self, r: &mut Resolver, coords: &mut Vec<Coord>) {
        let (f, cs, fix) = (&self.f, self.cs, self.fix);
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
    }

    /// The index of the coordinate `n` names, reporting one that is neither declared nor
    /// fixed.
    fn find(&self, r: &mut Resolver, coords: &[Coord], n: &Spanned<String>, what: &str) -> Option<usize> {
        let (f, fix) = (&self.f, self.fix);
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
    }

    /// Mark the coordinates listed in `independent`.
    fn independent(&self, r: &mut Resolver, coords: &mut [Coord]) {
        for n in self.cs.independent.get_ref() {
            if let Some(i) = self.find(r, coords, n, "independent coordinate") {
                coords[i].role = Role::Independent;
            }
        }
    }

    /// Prescribed rates: the coordinate's rate becomes a parameter.
    fn prescribed(&self, r: &mut Resolver, coords: &mut [Coord], params: &mut Vec<Param>) {
        let (f, cs) = (&self.f, self.cs);
        for (cname, ps) in &cs.prescribed {
            let n = Spanned::new(ps.span(), cname.clone());
            if let Some(i) = self.find(r, coords, &n, "prescribed coordinate") {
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
    }

    /// Kinematic inputs: each driven coordinate gets a new input symbol and its rate.
    fn kinematic_inputs(&self, r: &mut Resolver, coords: &mut [Coord]) {
        let (f, cs) = (&self.f, self.cs);
        for (cname, u) in &cs.kinematic_inputs {
            let n = Spanned::new(u.span(), cname.clone());
            if let Some(i) = self.find(r, coords, &n, "kinematic-input coordinate") {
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
    }

    /// Parse the expressions listed in `assume_positive`.
    fn assume_positive(&self, r: &mut Resolver) -> Vec<ExprId> {
        let (f, cs) = (&self.f, self.cs);
        let mut assume_positive = Vec::new();
        for e in &cs.assume_positive {
            let ex = spec::Expr::new(e.span(), Scalar::Text(e.get_ref().clone()));
            if let Some(x) = r.expr(*f, &ex) {
                assume_positive.push(x);
            }
        }
        assume_positive
    }
}
