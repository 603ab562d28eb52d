//! The code generator's bodies lowered to instruction tapes (`runtime::tape`): the runtime
//! back end. The lowering reads the very token trees `generate` prints (parsed by `syn` as
//! rustc parses them), so a tape performs the operations of the compiled module in the same
//! order, with the same temporaries and the same elementary functions.

use super::{bodies, Bodies, Layout};
use crate::analysis::Analysis;
use crate::equations::Equations;
use crate::linear::Linearization;
use crate::system::System;
use proc_macro2::TokenStream;
use runtime::dynamic::{Layout as RuntimeLayout, Programs};
use runtime::tape::{Func, Op, Slot, Tape};
use std::collections::HashMap;

/// The programs and layout of a model, for `runtime::dynamic::RuntimeModel`.
pub fn programs(
    sys: &mut System,
    eqs: &Equations,
    lin: &Linearization,
    analyses: &[Analysis],
) -> Result<(RuntimeLayout, Programs), String> {
    let b: Bodies = bodies(sys, eqs, lin, analyses)?;
    let l = &b.layout;
    let lower =
        |body: &TokenStream, what: &str| lower(l, body).map_err(|e| format!("{}: {what}: {e}", l.model));
    let programs = Programs {
        mass: lower(&b.mass, "mass matrix")?,
        forcing: lower(&b.forcing, "forcing")?,
        velocities: lower(&b.velocities, "velocities")?,
        energy: lower(&b.energy, "energy")?,
        rhs: lower(&b.rhs, "right-hand side")?,
        linear: b
            .linear
            .iter()
            .map(|t| lower(t, "linear model"))
            .collect::<Result<_, _>>()?,
    };
    let n_generalized = sys.inputs.len();
    let layout = RuntimeLayout {
        name: l.model.clone(),
        fingerprint: b.fingerprint.clone(),
        params: l.params.iter().map(|p| p.0.clone()).collect(),
        defaults: l.params.iter().map(|p| p.1).collect(),
        state: l.state.clone(),
        inputs: l.inputs.clone(),
        kinematic: (0..l.inputs.len()).map(|j| j >= n_generalized).collect(),
        n_coords: l.n_coords,
        n_independent: l.n_independent,
        linear: lin
            .models
            .iter()
            .zip(analyses)
            .map(|(m, an)| (m.name.clone(), an.a.rows, an.b.cols, an.c.rows))
            .collect(),
    };
    Ok((layout, programs))
}

/// Lower one body: `let` bindings define registers, each assignment to a place (`out[i]`,
/// `mm[i][j]`, `let energy = …`) is the next output, in order.
pub fn lower(layout: &Layout, body: &TokenStream) -> Result<Tape, String> {
    let block: syn::Block = syn::parse2(quote::quote!({ #body })).map_err(|e| e.to_string())?;
    let params: HashMap<String, u32> = layout
        .params
        .iter()
        .enumerate()
        .map(|(i, p)| (super::ident(&p.0).to_string(), i as u32))
        .collect();
    let mut l = Lowering {
        params,
        names: HashMap::new(),
        tape: Tape::default(),
        consts: HashMap::new(),
    };
    for stmt in &block.stmts {
        match stmt {
            syn::Stmt::Local(local) => {
                let init = local.init.as_ref().ok_or("a `let` without a value")?;
                match &local.pat {
                    syn::Pat::Ident(p) => {
                        let r = l.expr(&init.expr)?;
                        let name = p.ident.to_string();
                        if name == "energy" {
                            l.tape.outputs.push(r);
                        }
                        l.names.insert(name, r);
                    }
                    syn::Pat::Tuple(t) => {
                        // `let (sin_x, cos_x) = ::runtime::math::sin_cos(arg);`
                        let syn::Expr::Call(call) = &*init.expr else {
                            return Err("a tuple `let` that is not sin_cos".into());
                        };
                        if path_name(&call.func).as_deref() != Some("sin_cos")
                            || call.args.len() != 1
                            || t.elems.len() != 2
                        {
                            return Err("a tuple `let` that is not sin_cos".into());
                        }
                        let a = l.expr(&call.args[0])?;
                        let s = l.push(Op::Call(Func::Sin, a));
                        let c = l.push(Op::Call(Func::Cos, a));
                        for (pat, r) in t.elems.iter().zip([s, c]) {
                            let syn::Pat::Ident(p) = pat else {
                                return Err("sin_cos into a pattern".into());
                            };
                            l.names.insert(p.ident.to_string(), r);
                        }
                    }
                    _ => return Err("an unexpected `let` pattern".into()),
                }
            }
            syn::Stmt::Expr(syn::Expr::Assign(a), _) => {
                let r = l.expr(&a.right)?;
                l.tape.outputs.push(r);
            }
            other => return Err(format!("an unexpected statement `{}`", quote::quote!(#other))),
        }
    }
    Ok(l.tape)
}

struct Lowering {
    params: HashMap<String, u32>,
    names: HashMap<String, u32>,
    tape: Tape,
    /// Constants already on the tape, by their bits.
    consts: HashMap<u64, u32>,
}

impl Lowering {
    fn push(&mut self, op: Op) -> u32 {
        self.tape.ops.push(op);
        (self.tape.ops.len() - 1) as u32
    }

    fn constant(&mut self, v: f64) -> u32 {
        if let Some(r) = self.consts.get(&v.to_bits()) {
            return *r;
        }
        let r = self.push(Op::Const(v));
        self.consts.insert(v.to_bits(), r);
        r
    }

    fn expr(&mut self, e: &syn::Expr) -> Result<u32, String> {
        use syn::{Expr, UnOp};
        Ok(match e {
            Expr::Paren(p) => self.expr(&p.expr)?,
            Expr::Group(g) => self.expr(&g.expr)?,
            Expr::Lit(lit) => self.literal(lit)?,
            Expr::Path(p) => self.path(p)?,
            Expr::Field(f) => self.field(f)?,
            Expr::Index(ix) => self.index(ix)?,
            Expr::Unary(u) => match u.op {
                UnOp::Neg(_) => {
                    let a = self.expr(&u.expr)?;
                    self.push(Op::Neg(a))
                }
                _ => return Err("a unary operator other than `-`".into()),
            },
            Expr::Binary(b) => self.binary(e, b)?,
            Expr::Call(c) => self.call(c)?,
            other => return Err(format!("an unexpected expression `{}`", quote::quote!(#other))),
        })
    }

    /// A float or integer literal: a constant.
    fn literal(&mut self, lit: &syn::ExprLit) -> Result<u32, String> {
        let v = match &lit.lit {
            syn::Lit::Float(f) => f.base10_parse::<f64>().map_err(|e| e.to_string())?,
            syn::Lit::Int(i) => i.base10_parse::<f64>().map_err(|e| e.to_string())?,
            other => return Err(format!("a literal `{}`", quote::quote!(#other))),
        };
        Ok(self.constant(v))
    }

    /// A path: π, or a name bound before.
    fn path(&mut self, p: &syn::ExprPath) -> Result<u32, String> {
        let text = quote::quote!(#p).to_string().replace(' ', "");
        Ok(if text == "::core::f64::consts::PI" {
            self.constant(std::f64::consts::PI)
        } else {
            *self
                .names
                .get(&text)
                .ok_or_else(|| format!("`{text}` is not bound"))?
        })
    }

    /// `p.NAME`: a load of the parameter.
    fn field(&mut self, f: &syn::ExprField) -> Result<u32, String> {
        let syn::Member::Named(name) = &f.member else {
            return Err("a tuple field".into());
        };
        let i = *self
            .params
            .get(&name.to_string())
            .ok_or_else(|| format!("`p.{name}` is not a parameter"))?;
        Ok(self.push(Op::Load(Slot::Param(i))))
    }

    /// `x[i]`, `u[i]`, `ud[i]`: a load of the state, input or input rate.
    fn index(&mut self, ix: &syn::ExprIndex) -> Result<u32, String> {
        use syn::Expr;
        let Expr::Path(p) = &*ix.expr else {
            return Err("an index into something other than x, u or ud".into());
        };
        let base = quote::quote!(#p).to_string();
        let Expr::Lit(syn::ExprLit {
            lit: syn::Lit::Int(i),
            ..
        }) = &*ix.index
        else {
            return Err("an index that is not a literal".into());
        };
        let i: u32 = i.base10_parse().map_err(|e| e.to_string())?;
        let slot = match base.as_str() {
            "x" => Slot::State(i),
            "u" => Slot::Input(i),
            "ud" => Slot::InputRate(i),
            other => return Err(format!("an index into `{other}`")),
        };
        Ok(self.push(Op::Load(slot)))
    }

    /// A binary operation `e`: a chain of `+`/`-` or of `*`, or a division.
    fn binary(&mut self, e: &syn::Expr, b: &syn::ExprBinary) -> Result<u32, String> {
        use syn::BinOp;
        // A left-nested chain `((a + b) - c) + d` or `((a * b) * c) * d` is one
        // instruction over its operands, folded in the same order (the intermediate
        // results have no other use, so nothing else changes).
        let additive = matches!(b.op, BinOp::Add(_) | BinOp::Sub(_));
        let multiplicative = matches!(b.op, BinOp::Mul(_));
        if additive || multiplicative {
            return self.chain(e, additive, multiplicative);
        }
        let l = self.expr(&b.left)?;
        let r = self.expr(&b.right)?;
        Ok(self.push(match b.op {
            BinOp::Div(_) => Op::Div(l, r),
            _ => return Err("an unexpected binary operator".into()),
        }))
    }

    /// A left-nested chain of `+`/`-` (`additive`) or of `*`: one `Add`, `Sub` or `Mul` for
    /// two operands, else one `Sum` or `Product` over the operands in order.
    fn chain(&mut self, e: &syn::Expr, additive: bool, multiplicative: bool) -> Result<u32, String> {
        use syn::{BinOp, Expr};
        let mut chain: Vec<(bool, &syn::Expr)> = Vec::new();
        let mut cur: &syn::Expr = e;
        loop {
            match strip(cur) {
                Expr::Binary(bb)
                    if (additive && matches!(bb.op, BinOp::Add(_) | BinOp::Sub(_)))
                        || (multiplicative && matches!(bb.op, BinOp::Mul(_))) =>
                {
                    chain.push((matches!(bb.op, BinOp::Sub(_)), &bb.right));
                    cur = &bb.left;
                }
                _ => break,
            }
        }
        let first = self.expr(cur)?;
        let mut rest = Vec::with_capacity(chain.len());
        for (sub, x) in chain.iter().rev() {
            rest.push((*sub, self.expr(x)?));
        }
        if rest.len() == 1 {
            let (sub, r) = rest[0];
            return Ok(self.push(match (additive, sub) {
                (true, false) => Op::Add(first, r),
                (true, true) => Op::Sub(first, r),
                _ => Op::Mul(first, r),
            }));
        }
        let start = self.tape.args.len() as u32;
        self.tape.args.push(first);
        for (sub, r) in &rest {
            self.tape
                .args
                .push(if additive { (r << 1) | u32::from(*sub) } else { *r });
        }
        let len = rest.len() as u32 + 1;
        Ok(self.push(if additive {
            Op::Sum(start, len)
        } else {
            Op::Product(start, len)
        }))
    }

    /// A call of `::runtime::math::NAME`: one instruction over its arguments.
    fn call(&mut self, c: &syn::ExprCall) -> Result<u32, String> {
        let name = path_name(&c.func).ok_or("a call of something other than ::runtime::math")?;
        let arg = |l: &mut Lowering, k: usize| -> Result<u32, String> {
            l.expr(c.args.get(k).ok_or("too few arguments")?)
        };
        let f = |f: Func, l: &mut Lowering| -> Result<u32, String> {
            let a = arg(l, 0)?;
            Ok(l.push(Op::Call(f, a)))
        };
        Ok(match name.as_str() {
            "sin" => f(Func::Sin, self)?,
            "cos" => f(Func::Cos, self)?,
            "tan" => f(Func::Tan, self)?,
            "sqrt" => f(Func::Sqrt, self)?,
            "exp" => f(Func::Exp, self)?,
            "ln" => f(Func::Ln, self)?,
            "abs" => f(Func::Abs, self)?,
            "sign" => f(Func::Sign, self)?,
            "powi" => {
                let a = arg(self, 0)?;
                let syn::Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Int(k),
                    ..
                }) = &c.args[1]
                else {
                    return Err("powi with an exponent that is not a literal".into());
                };
                let k: i32 = k.base10_parse().map_err(|e| e.to_string())?;
                self.push(Op::Powi(a, k))
            }
            "powf" => {
                let (a, b) = (arg(self, 0)?, arg(self, 1)?);
                self.push(Op::Powf(a, b))
            }
            "atan2" => {
                let (a, b) = (arg(self, 0)?, arg(self, 1)?);
                self.push(Op::Atan2(a, b))
            }
            other => return Err(format!("a call of `{other}`")),
        })
    }
}

/// An expression without its parentheses and invisible groups.
fn strip(e: &syn::Expr) -> &syn::Expr {
    match e {
        syn::Expr::Paren(p) => strip(&p.expr),
        syn::Expr::Group(g) => strip(&g.expr),
        e => e,
    }
}

/// The last segment of `::runtime::math::NAME`.
fn path_name(e: &syn::Expr) -> Option<String> {
    let syn::Expr::Path(p) = e else { return None };
    let segs: Vec<String> = p.path.segments.iter().map(|s| s.ident.to_string()).collect();
    (segs.len() == 3 && segs[0] == "runtime" && segs[1] == "math").then(|| segs[2].clone())
}
