//! Resolution of the names other sections refer to: `[parameters]` (with the variant's
//! `set`), `[inputs]`, and the named constraint forces.

use super::mechanics::ForceAt;
use super::{merge, Binding, Item, Resolver, Variant};
use crate::diag::FileId;
use crate::spec::{InputSpec, ParamSpec, SpecFile};
use crate::system::*;
use expr::ExprId;
use indexmap::IndexMap;

/// Parameters: declared first so every later expression can use them. A parameter that a
/// variant sets is bound to its new expression (parsed once all parameters exist).
pub(super) fn parameters(r: &mut Resolver, layers: &[(FileId, SpecFile)], variant: &Variant) -> Vec<Param> {
    let params_spec = merge(layers, |s| &s.parameters);
    let params = declare_parameters(r, &params_spec, variant);
    bind_variant_sets(r, &params_spec, variant);
    params
}

/// Declare every parameter the variant does not set, each a symbol of its own name.
fn declare_parameters(
    r: &mut Resolver,
    params_spec: &IndexMap<String, Item<ParamSpec>>,
    variant: &Variant,
) -> Vec<Param> {
    let set = &variant.set;
    let mut params = Vec::new();
    for (pname, (f, p)) in params_spec {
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
    params
}

/// Bind each parameter the variant sets to its new expression.
fn bind_variant_sets(r: &mut Resolver, params_spec: &IndexMap<String, Item<ParamSpec>>, variant: &Variant) {
    for (pname, (f, e)) in &variant.set {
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
}

/// Inputs (generalized forces), declared before frames so that expressions may use them.
pub(super) fn inputs(
    r: &mut Resolver,
    layers: &[(FileId, SpecFile)],
    variant: &Variant,
    coords: &[Coord],
) -> Vec<Input> {
    let inputs_spec = merge(layers, |s| &s.inputs);
    let mut inputs = Vec::new();
    for (iname, (f, inp)) in &inputs_spec {
        if variant.removed_inputs.contains(iname) {
            continue;
        }
        let x = r.pool.sym(iname);
        r.declare(iname, "input", Binding::Expr(x), *f, inp.span());
        let generalized = generalized(r, *f, iname, inp.get_ref(), variant, coords);
        inputs.push(Input {
            name: iname.clone(),
            sym: r.pool.as_sym(x).unwrap(),
            generalized,
            unit: inp.get_ref().unit.clone(),
            description: inp.get_ref().description.clone(),
            at: Some((*f, inp.span())),
        });
    }
    inputs
}

/// The generalized force of input `iname` on each coordinate it acts on (none on a fixed
/// coordinate).
fn generalized(
    r: &mut Resolver,
    f: FileId,
    iname: &str,
    inp: &InputSpec,
    variant: &Variant,
    coords: &[Coord],
) -> Vec<(CoordId, ExprId)> {
    let mut generalized = Vec::new();
    for (cname, e) in &inp.generalized {
        if variant.fix.contains_key(cname) {
            continue;
        }
        match coords.iter().position(|c| &c.name == cname) {
            Some(i) => {
                if let Some(x) = r.expr(f, e) {
                    generalized.push((CoordId(i as u32), x));
                }
            }
            None => {
                let d = r.err(
                    f,
                    e.span(),
                    format!("input `{iname}` acts on `{cname}`, which is not a coordinate"),
                );
                r.errors.push(d.label("unknown coordinate"));
            }
        }
    }
    generalized
}

/// (name, input symbol) of every input, generalized then kinematic.
pub(super) fn all_inputs(r: &mut Resolver, inputs: &[Input], coords: &[Coord]) -> Vec<(String, ExprId)> {
    let mut all_inputs: Vec<(String, ExprId)> = inputs
        .iter()
        .map(|i: &Input| (i.name.clone(), r.pool.sym_expr(i.sym)))
        .collect();
    for c in coords {
        if let Role::KinematicInput(u) = c.role {
            all_inputs.push((r.pool.to_text(u), u));
        }
    }
    all_inputs
}

/// Declare the named constraint forces (after everything the equations read).
pub(super) fn constraint_forces(r: &mut Resolver, force_names: Vec<ForceAt>) -> Vec<ForceName> {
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
    forces
}
