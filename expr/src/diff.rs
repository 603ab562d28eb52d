//! Partial derivatives and the total time derivative by the chain rule.
//!
//! `dt` treats every time-dependent symbol `q` (a coordinate or one of its derivatives) as a
//! function of time with derivative `q̇`, and every constant symbol as constant:
//! `d/dt f(q, q̇) = Σ ∂f/∂q q̇ + ∂f/∂q̇ q̈`. The derivative symbols are created on demand.

use crate::num::Q;
use crate::pool::{ExprId, Func, Node, Pool, SymId};
use rustc_hash::FxHashMap;

#[derive(Clone, Copy)]
enum Leaf {
    Partial(SymId),
    Time,
}

impl Pool {
    /// `∂e/∂s`.
    pub fn diff(&mut self, e: ExprId, s: SymId) -> ExprId {
        let mut memo = FxHashMap::default();
        self.deriv_rec(e, Leaf::Partial(s), &mut memo)
    }

    /// `∂e/∂x` for an expression `x` that is a symbol. Panics if `x` is not a symbol
    /// (a programming error, never user input).
    pub fn diff_by(&mut self, e: ExprId, x: ExprId) -> ExprId {
        let s = self.as_sym(x).expect("diff_by: not a symbol");
        self.diff(e, s)
    }

    /// The total time derivative `de/dt`.
    pub fn dt(&mut self, e: ExprId) -> ExprId {
        let mut memo = FxHashMap::default();
        self.deriv_rec(e, Leaf::Time, &mut memo)
    }

    fn deriv_rec(&mut self, e: ExprId, leaf: Leaf, memo: &mut FxHashMap<ExprId, ExprId>) -> ExprId {
        if let Some(&d) = memo.get(&e) {
            return d;
        }
        let d = match self.node(e).clone() {
            Node::Num(_) | Node::Pi => self.zero(),
            Node::Sym(t) => match leaf {
                Leaf::Partial(s) => {
                    if t == s {
                        self.one()
                    } else {
                        self.zero()
                    }
                }
                Leaf::Time => {
                    if self.is_time_dependent(t) {
                        let d = self.dt_sym(t);
                        self.sym_expr(d)
                    } else {
                        self.zero()
                    }
                }
            },
            Node::Add { terms, .. } => {
                let mut parts = Vec::with_capacity(terms.len());
                for (t, c) in terms.iter() {
                    let dt = self.deriv_rec(*t, leaf, memo);
                    parts.push(self.scale(dt, c));
                }
                self.add(&parts)
            }
            Node::Mul { coeff, factors } => {
                let mut parts = Vec::with_capacity(factors.len());
                for i in 0..factors.len() {
                    let (b, k) = &factors[i];
                    let db = self.deriv_rec(*b, leaf, memo);
                    if self.is_zero(db) {
                        continue;
                    }
                    let mut args = Vec::with_capacity(factors.len() + 2);
                    args.push(self.num(&coeff * k));
                    args.push(self.pow(*b, k - &Q::one()));
                    args.push(db);
                    for (j, (bj, kj)) in factors.iter().enumerate() {
                        if j != i {
                            args.push(self.pow(*bj, kj.clone()));
                        }
                    }
                    parts.push(self.mul(&args));
                }
                self.add(&parts)
            }
            Node::Func(f, a) => {
                let da = self.deriv_rec(a, leaf, memo);
                if self.is_zero(da) {
                    self.zero()
                } else {
                    let outer = self.outer_derivative(f, a, e);
                    self.mul2(outer, da)
                }
            }
            Node::Atan2(y, x) => {
                let dy = self.deriv_rec(y, leaf, memo);
                let dx = self.deriv_rec(x, leaf, memo);
                let a = self.mul2(x, dy);
                let b = self.mul2(y, dx);
                let num = self.sub(a, b);
                let x2 = self.powi(x, 2);
                let y2 = self.powi(y, 2);
                let den = self.add2(x2, y2);
                self.div(num, den)
            }
        };
        memo.insert(e, d);
        d
    }
}

impl Pool {
    /// `f'(a)` for `fa = f(a)`: the outer factor of the chain rule.
    fn outer_derivative(&mut self, f: Func, a: ExprId, fa: ExprId) -> ExprId {
        match f {
            Func::Sin => self.cos(a),
            Func::Cos => {
                let s = self.sin(a);
                self.neg(s)
            }
            Func::Tan => {
                let t2 = self.powi(fa, 2);
                let one = self.one();
                self.add2(one, t2)
            }
            Func::Abs => self.sign(a),
            Func::Sign => self.zero(),
            Func::Exp => fa,
            Func::Ln => self.powi(a, -1),
        }
    }

    /// Values and first derivatives of `outputs` at a point, by forward differentiation over
    /// the DAG: each node reached from the outputs is visited once (children first, in id
    /// order), its value at the point built from its children's values and its derivatives by
    /// the chain rule from theirs. Nothing is built with the point's symbols still free, so
    /// where the point zeroes most of a large DAG (a vehicle upright, its angles zero) the work
    /// is a fraction of differentiating first and substituting after. `map` assigns symbols
    /// (given as expressions) their values; returns `(values, jacobian)` with
    /// `jacobian[i][j] = ∂outputs[i]/∂vars[j]` at the point. Equal to
    /// `subs(diff(e, v), map)` entry by entry.
    pub fn jacobian_at(
        &mut self,
        outputs: &[ExprId],
        vars: &[SymId],
        map: &[(ExprId, ExprId)],
    ) -> (Vec<ExprId>, Vec<Vec<ExprId>>) {
        let n = outputs.iter().map(|e| e.index() + 1).max().unwrap_or(0);
        let reach = self.reached_from(outputs, n);
        let values: FxHashMap<ExprId, ExprId> = map.iter().copied().collect();
        let nv = vars.len();
        let zero = self.zero();
        let one = self.one();
        let mut p = AtPoint {
            vars,
            values,
            nv,
            zero,
            one,
            val: vec![zero; n],
            der: vec![None; n],
        };
        for i in 0..n {
            if !reach[i] {
                continue;
            }
            let e = ExprId(i as u32);
            let (v, d) = self.forward_node(&p, e);
            p.val[i] = v;
            p.der[i] = d;
        }
        let (val, der) = (&p.val, &p.der);
        let values = outputs.iter().map(|o| val[o.index()]).collect();
        let jac = outputs
            .iter()
            .map(|o| match &der[o.index()] {
                Some(d) => d.to_vec(),
                None => vec![zero; nv],
            })
            .collect();
        (values, jac)
    }

    /// Which of the first `n` nodes the `outputs` reach (themselves included).
    fn reached_from(&self, outputs: &[ExprId], n: usize) -> Vec<bool> {
        let mut reach = vec![false; n];
        for &o in outputs {
            reach[o.index()] = true;
        }
        for i in (0..n).rev() {
            if reach[i] {
                for c in self.args(ExprId(i as u32)) {
                    reach[c.index()] = true;
                }
            }
        }
        reach
    }

    /// The value and derivatives at the point of node `e`, from its children's in `p`.
    fn forward_node(&mut self, p: &AtPoint<'_>, e: ExprId) -> (ExprId, Derivs) {
        let (val, der, zero, one, nv) = (&p.val, &p.der, p.zero, p.one, p.nv);
        match self.node(e).clone() {
            Node::Num(_) | Node::Pi => (e, None),
            Node::Sym(s) => {
                let v = p.values.get(&e).copied().unwrap_or(e);
                let d = p.vars.iter().position(|x| *x == s).map(|j| {
                    let mut d = vec![zero; nv];
                    d[j] = one;
                    d.into_boxed_slice()
                });
                (v, d)
            }
            Node::Add { constant, terms } => self.forward_add(p, constant, terms),
            Node::Mul { coeff, factors } => self.forward_mul(p, coeff, factors),
            Node::Func(f, a) => {
                let va = val[a.index()];
                let v = self.func(f, va);
                let d = match der[a.index()].clone() {
                    None => None,
                    Some(da) => {
                        let outer = self.outer_derivative(f, va, v);
                        let d: Vec<ExprId> = da.iter().map(|x| self.mul2(outer, *x)).collect();
                        Some(d.into_boxed_slice())
                    }
                };
                (v, d)
            }
            Node::Atan2(y, x) => self.forward_atan2(p, y, x),
        }
    }

    /// A sum's value and derivatives at the point.
    fn forward_add(&mut self, p: &AtPoint<'_>, constant: Q, terms: Box<[(ExprId, Q)]>) -> (ExprId, Derivs) {
        let (val, der, zero, nv) = (&p.val, &p.der, p.zero, p.nv);
        let mut parts = Vec::with_capacity(terms.len() + 1);
        parts.push(self.num(constant));
        for (t, c) in terms.iter() {
            parts.push(self.scale(val[t.index()], c));
        }
        let v = self.add(&parts);
        let d = if terms.iter().any(|(t, _)| der[t.index()].is_some()) {
            let mut d = vec![zero; nv];
            for (j, dj) in d.iter_mut().enumerate() {
                let mut parts = Vec::new();
                for (t, c) in terms.iter() {
                    if let Some(x) = &der[t.index()] {
                        if !self.is_zero(x[j]) {
                            parts.push(self.scale(x[j], c));
                        }
                    }
                }
                *dj = self.add(&parts);
            }
            Some(d.into_boxed_slice())
        } else {
            None
        };
        (v, d)
    }

    /// A product's value and derivatives at the point.
    fn forward_mul(&mut self, p: &AtPoint<'_>, coeff: Q, factors: Box<[(ExprId, Q)]>) -> (ExprId, Derivs) {
        let (val, der, zero, nv) = (&p.val, &p.der, p.zero, p.nv);
        let mut parts = Vec::with_capacity(factors.len() + 1);
        parts.push(self.num(coeff.clone()));
        let pw: Vec<ExprId> = factors
            .iter()
            .map(|(b, k)| self.pow(val[b.index()], k.clone()))
            .collect();
        parts.extend(&pw);
        let v = self.mul(&parts);
        let d = if factors.iter().any(|(b, _)| der[b.index()].is_some()) {
            let mut d = vec![zero; nv];
            for (i, (b, k)) in factors.iter().enumerate() {
                let Some(db) = der[b.index()].clone() else {
                    continue;
                };
                // coeff · k · b^(k−1) · Π_{l≠i} b_l^k_l, times ∂b.
                let mut args = Vec::with_capacity(factors.len() + 1);
                args.push(self.num(&coeff * k));
                args.push(self.pow(val[b.index()], k - &Q::one()));
                for (l, p) in pw.iter().enumerate() {
                    if l != i {
                        args.push(*p);
                    }
                }
                let outer = self.mul(&args);
                if self.is_zero(outer) {
                    continue;
                }
                for j in 0..nv {
                    if self.is_zero(db[j]) {
                        continue;
                    }
                    let t = self.mul2(outer, db[j]);
                    d[j] = self.add2(d[j], t);
                }
            }
            Some(d.into_boxed_slice())
        } else {
            None
        };
        (v, d)
    }

    /// `atan2(y, x)`'s value and derivatives at the point.
    fn forward_atan2(&mut self, p: &AtPoint<'_>, y: ExprId, x: ExprId) -> (ExprId, Derivs) {
        let (val, der, zero, nv) = (&p.val, &p.der, p.zero, p.nv);
        let (vy, vx) = (val[y.index()], val[x.index()]);
        let v = self.atan2(vy, vx);
        let d = if der[y.index()].is_some() || der[x.index()].is_some() {
            let x2 = self.powi(vx, 2);
            let y2 = self.powi(vy, 2);
            let den = self.add2(x2, y2);
            let mut d = vec![zero; nv];
            for (j, dj) in d.iter_mut().enumerate() {
                let dy = der[y.index()].as_ref().map_or(zero, |a| a[j]);
                let dx = der[x.index()].as_ref().map_or(zero, |a| a[j]);
                let a = self.mul2(vx, dy);
                let b = self.mul2(vy, dx);
                let num = self.sub(a, b);
                *dj = self.div(num, den);
            }
            Some(d.into_boxed_slice())
        } else {
            None
        };
        (v, d)
    }
}

/// A node's derivatives at the point, one per variable (None: every derivative zero).
type Derivs = Option<Box<[ExprId]>>;

/// The forward pass of [`Pool::jacobian_at`]: the variables, the point, and the values and
/// derivatives of the nodes visited so far (indexed by node).
struct AtPoint<'a> {
    vars: &'a [SymId],
    values: FxHashMap<ExprId, ExprId>,
    nv: usize,
    zero: ExprId,
    one: ExprId,
    val: Vec<ExprId>,
    // None: every derivative zero.
    der: Vec<Derivs>,
}

#[cfg(test)]
mod jacobian_tests {
    use crate::Pool;

    #[test]
    fn forward_differentiation_at_a_point_equals_diff_then_subs() {
        let mut p = Pool::new();
        let src = [
            "sin(x)^2*y/(1 + cos(x)) + sqrt(y^2 + 3)*atan2(x, y) - exp(x*y)",
            "x*y*(x + y)^3",
        ];
        let es: Vec<_> = src.iter().map(|s| p.parse(s).unwrap()).collect();
        let (x, y) = (p.sym("x"), p.sym("y"));
        let vars = [p.as_sym(x).unwrap(), p.as_sym(y).unwrap()];
        let half = p.frac(1, 2);
        let map = [(x, p.zero()), (y, half)];
        let (vals, jac) = p.jacobian_at(&es, &vars, &map);
        for (i, &e) in es.iter().enumerate() {
            let v = p.subs(e, &map);
            let dv = p.sub(vals[i], v);
            assert!(p.is_zero_exact(dv), "value {i}");
            for (j, &s) in vars.iter().enumerate() {
                let d = p.diff(e, s);
                let d = p.subs(d, &map);
                let dd = p.sub(jac[i][j], d);
                assert!(
                    p.is_zero_exact(dd),
                    "∂{i}/∂{j}: {} vs {}",
                    p.to_text(jac[i][j]),
                    p.to_text(d)
                );
            }
        }
    }
}
