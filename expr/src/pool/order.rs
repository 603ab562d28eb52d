//! The structural order of expressions: the total order of terms in a sum and of factors in a
//! product that the canonical forms (a sum's leading sign, a primitive part) and every printer
//! use, so that a form never depends on the order in which nodes were made. Part of the pool:
//! its memo tables live in [`super::Pool`].

use super::{ExprId, Node, Pool};
use crate::num::Q;
use rustc_hash::FxHashMap;
use std::cell::RefCell;
use std::cmp::Ordering;
use std::rc::Rc;

/// A pair of `(child, rational)`: a term and its coefficient, or a base and its exponent.
pub(crate) type Pairs = Rc<[(ExprId, Q)]>;

/// The memo tables of [`Order`], kept in the pool.
#[derive(Clone, Debug, Default)]
pub(crate) struct OrderCache {
    degree: FxHashMap<ExprId, Q>,
    sorted: FxHashMap<ExprId, Pairs>,
}

/// The structural order with its memo tables, shared by the printers of one expression.
///
/// Comparison stops at the first differing pair of children, and equal children are equal ids,
/// so comparing two DAGs costs their depth, not their tree size.
pub(crate) struct Order<'p> {
    pool: &'p Pool,
    cache: &'p RefCell<OrderCache>,
}

impl<'p> Order<'p> {
    pub(crate) fn new(pool: &'p Pool) -> Self {
        Order {
            pool,
            cache: &pool.order_cache,
        }
    }

    /// Total degree: symbols and calls one, numbers and `pi` zero, a sum its largest term.
    fn degree(&self, e: ExprId) -> Q {
        if let Some(d) = self.cache.borrow().degree.get(&e) {
            return d.clone();
        }
        let d = match self.pool.node(e) {
            Node::Num(_) | Node::Pi => Q::zero(),
            Node::Sym(_) | Node::Func(..) | Node::Atan2(..) => Q::one(),
            Node::Add { terms, .. } => terms
                .iter()
                .map(|(t, _)| self.degree(*t))
                .max()
                .unwrap_or_else(Q::zero),
            Node::Mul { factors, .. } => {
                let mut d = Q::zero();
                for (b, k) in factors.iter() {
                    d += &(k * &self.degree(*b));
                }
                d
            }
        };
        self.cache.borrow_mut().degree.insert(e, d.clone());
        d
    }

    /// The numeric coefficient of `e` as a term: a product's coefficient, else one.
    fn coeff(&self, e: ExprId) -> Q {
        match self.pool.node(e) {
            Node::Mul { coeff, .. } => coeff.clone(),
            Node::Num(q) => q.clone(),
            _ => Q::one(),
        }
    }

    /// The factors of `e` in print order: a product's `(base, exponent)` pairs sorted by base,
    /// a number none, anything else itself to the first power.
    pub(crate) fn factors(&self, e: ExprId) -> Pairs {
        match self.pool.node(e) {
            Node::Mul { factors, .. } => self.sorted(e, factors, |o, a, b| o.cmp_base(a, b)),
            Node::Num(_) => Rc::new([]),
            _ => Rc::new([(e, Q::one())]),
        }
    }

    /// The `(term, coefficient)` pairs of a sum in print order.
    pub(crate) fn terms(&self, e: ExprId) -> Pairs {
        match self.pool.node(e) {
            Node::Add { terms, .. } => self.sorted(e, terms, |o, a, b| o.cmp(a, b)),
            _ => panic!("Order::terms of a non-sum"),
        }
    }

    fn sorted(&self, e: ExprId, pairs: &[(ExprId, Q)], by: fn(&Self, ExprId, ExprId) -> Ordering) -> Pairs {
        if let Some(s) = self.cache.borrow().sorted.get(&e) {
            return s.clone();
        }
        let mut v = pairs.to_vec();
        // Children within one node are distinct, so the order is strict and stability moot.
        v.sort_by(|x, y| by(self, x.0, y.0));
        let v: Pairs = v.into();
        self.cache.borrow_mut().sorted.insert(e, v.clone());
        v
    }

    /// The order of terms in a sum; see [`Pool::cmp_structural`].
    pub(crate) fn cmp(&self, a: ExprId, b: ExprId) -> Ordering {
        if a == b {
            return Ordering::Equal;
        }
        let by_degree = self.degree(b).cmp(&self.degree(a));
        if by_degree != Ordering::Equal {
            return by_degree;
        }
        match (self.pool.node(a), self.pool.node(b)) {
            (Node::Num(x), Node::Num(y)) => return x.cmp(y),
            (Node::Num(_), _) => return Ordering::Greater,
            (_, Node::Num(_)) => return Ordering::Less,
            _ => {}
        }
        let (fa, fb) = (self.factors(a), self.factors(b));
        for ((xa, ka), (xb, kb)) in fa.iter().zip(fb.iter()) {
            let c = self.cmp_base(*xa, *xb).then_with(|| kb.cmp(ka));
            if c != Ordering::Equal {
                return c;
            }
        }
        fb.len()
            .cmp(&fa.len())
            .then_with(|| self.coeff(a).cmp(&self.coeff(b)))
    }

    /// The order of the factors of a product.
    fn cmp_base(&self, a: ExprId, b: ExprId) -> Ordering {
        if a == b {
            return Ordering::Equal;
        }
        let rank = |n: &Node| match n {
            Node::Num(_) => 0,
            Node::Pi => 1,
            Node::Sym(_) => 2,
            Node::Func(..) => 3,
            Node::Atan2(..) => 4,
            Node::Add { .. } => 5,
            Node::Mul { .. } => 6,
        };
        let (na, nb) = (self.pool.node(a), self.pool.node(b));
        let by_rank = rank(na).cmp(&rank(nb));
        if by_rank != Ordering::Equal {
            return by_rank;
        }
        match (na, nb) {
            (Node::Num(x), Node::Num(y)) => x.cmp(y),
            (Node::Sym(x), Node::Sym(y)) => {
                let (sx, sy) = (self.pool.symbol_name(*x), self.pool.symbol_name(*y));
                let lower = |s: &str| s.to_ascii_lowercase();
                lower(sx)
                    .cmp(&lower(sy))
                    .then_with(|| sx.cmp(sy))
                    .then_with(|| x.cmp(y))
            }
            (Node::Func(f, x), Node::Func(g, y)) => self.cmp(*x, *y).then_with(|| f.cmp(g)),
            (Node::Atan2(y1, x1), Node::Atan2(y2, x2)) => self.cmp(*y1, *y2).then_with(|| self.cmp(*x1, *x2)),
            (Node::Add { constant: c1, .. }, Node::Add { constant: c2, .. }) => {
                let (ta, tb) = (self.terms(a), self.terms(b));
                for ((xa, ka), (xb, kb)) in ta.iter().zip(tb.iter()) {
                    let c = self.cmp(*xa, *xb).then_with(|| kb.cmp(ka));
                    if c != Ordering::Equal {
                        return c;
                    }
                }
                tb.len().cmp(&ta.len()).then_with(|| c1.cmp(c2))
            }
            (Node::Mul { .. }, Node::Mul { .. }) => self.cmp(a, b),
            _ => unreachable!("nodes of equal rank have equal kinds"),
        }
    }
}
