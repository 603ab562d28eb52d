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
                    let outer = match f {
                        Func::Sin => self.cos(a),
                        Func::Cos => {
                            let s = self.sin(a);
                            self.neg(s)
                        }
                        Func::Tan => {
                            let t = self.tan(a);
                            let t2 = self.powi(t, 2);
                            let one = self.one();
                            self.add2(one, t2)
                        }
                        Func::Abs => self.sign(a),
                        Func::Sign => self.zero(),
                        Func::Exp => e,
                        Func::Ln => self.powi(a, -1),
                    };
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
