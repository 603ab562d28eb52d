//! Simultaneous substitution and the generic bottom-up rebuild used by rewriting passes.

use crate::pool::{ExprId, Node, Pool};
use rustc_hash::FxHashMap;

impl Pool {
    /// Replace every occurrence of each `from` by its `to`, all at once: `subs(x y, [x→y, y→x])`
    /// is `y x`. Keys are usually symbols but may be any subexpression (matched by id).
    pub fn subs(&mut self, e: ExprId, map: &[(ExprId, ExprId)]) -> ExprId {
        let mut memo: FxHashMap<ExprId, ExprId> = map.iter().copied().collect();
        self.subs_rec(e, &mut memo)
    }

    /// Substitute into several expressions with one shared memo table.
    pub fn subs_many(&mut self, es: &[ExprId], map: &[(ExprId, ExprId)]) -> Vec<ExprId> {
        let mut memo: FxHashMap<ExprId, ExprId> = map.iter().copied().collect();
        es.iter().map(|&e| self.subs_rec(e, &mut memo)).collect()
    }

    fn subs_rec(&mut self, e: ExprId, memo: &mut FxHashMap<ExprId, ExprId>) -> ExprId {
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        let kids = self.args(e);
        let new: Vec<ExprId> = kids.iter().map(|&c| self.subs_rec(c, memo)).collect();
        let r = if new == kids { e } else { self.rebuild(e, &new) };
        memo.insert(e, r);
        r
    }

    /// The node `e` with its children replaced by `kids` (same order as [`Pool::args`]),
    /// rebuilt through the canonical constructors.
    pub fn rebuild(&mut self, e: ExprId, kids: &[ExprId]) -> ExprId {
        match self.node(e).clone() {
            Node::Num(_) | Node::Sym(_) | Node::Pi => e,
            Node::Add { constant, terms } => {
                let mut parts = Vec::with_capacity(terms.len() + 1);
                parts.push(self.num(constant));
                for ((_, c), &k) in terms.iter().zip(kids) {
                    parts.push(self.scale(k, c));
                }
                self.add(&parts)
            }
            Node::Mul { coeff, factors } => {
                let mut parts = Vec::with_capacity(factors.len() + 1);
                parts.push(self.num(coeff));
                for ((_, x), &k) in factors.iter().zip(kids) {
                    parts.push(self.pow(k, x.clone()));
                }
                self.mul(&parts)
            }
            Node::Func(f, _) => self.func(f, kids[0]),
            Node::Atan2(_, _) => self.atan2(kids[0], kids[1]),
        }
    }
}
