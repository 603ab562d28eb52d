//! The arena of hash-consed expression nodes and the canonical constructors.
//!
//! Invariant: every `ExprId` names a node in canonical form, children have smaller ids than their
//! parents, and structurally equal nodes have equal ids. The public constructors (`add`, `mul`,
//! `pow`, `sin`, ...) are the only way to make nodes, and they build the canonical form:
//! - a sum is a rational constant plus `(term, coefficient)` pairs sorted by term id, no term a
//!   number, a sum, or a product with a coefficient other than one, no zero coefficient;
//! - a product is a rational coefficient times `(base, exponent)` pairs sorted by base id with
//!   rational non-zero exponents, no base a product or a number raised to an integer;
//! - a numeric coefficient times a single sum is distributed (`2(x + y)` is `2x + 2y`), so that
//!   negation of a sum is again a sum;
//! - a sum with one term and no constant is a product, a product with one factor to the first
//!   power and coefficient one is that factor.

pub(crate) mod order;

use crate::num::Q;
use rustc_hash::FxHashMap;
use std::fmt;

/// An expression: a small index into a [`Pool`]. Equal ids mean structurally equal expressions.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct ExprId(pub(crate) u32);

impl ExprId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A symbol: a parameter, a coordinate or one of its time derivatives.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct SymId(pub(crate) u32);

impl SymId {
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Elementary functions of one argument.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub enum Func {
    Sin,
    Cos,
    Tan,
    Abs,
    Sign,
    Exp,
    Ln,
}

impl Func {
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Abs => "abs",
            Func::Sign => "sign",
            Func::Exp => "exp",
            Func::Ln => "ln",
        }
    }
    pub fn from_name(s: &str) -> Option<Func> {
        Some(match s {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "abs" => Func::Abs,
            "sign" => Func::Sign,
            "exp" => Func::Exp,
            "ln" => Func::Ln,
            _ => return None,
        })
    }
}

/// One node of the DAG. Use [`Pool::node`] to inspect, the constructors to build.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    Num(Q),
    Sym(SymId),
    /// The constant π.
    Pi,
    Add {
        constant: Q,
        terms: Box<[(ExprId, Q)]>,
    },
    Mul {
        coeff: Q,
        factors: Box<[(ExprId, Q)]>,
    },
    Func(Func, ExprId),
    /// `atan2(y, x)`.
    Atan2(ExprId, ExprId),
}

/// How a symbol depends on time.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SymKind {
    /// Constant in time (a parameter).
    Const,
    /// The `order`-th time derivative of the coordinate `base` (order 0 is the coordinate).
    Time { base: SymId, order: u8 },
}

#[derive(Clone, Debug)]
pub struct Symbol {
    pub name: String,
    pub kind: SymKind,
}

/// The expression arena. Not `Sync`-shared: each derivation owns one.
#[derive(Clone)]
pub struct Pool {
    nodes: Vec<Node>,
    /// Hash-consing: ids of `nodes` by the node's hash (the node is stored once, in `nodes`).
    memo: hashbrown::HashTable<ExprId>,
    syms: Vec<Symbol>,
    sym_by_name: FxHashMap<String, SymId>,
    /// `deriv[s]` is the symbol of the time derivative of `s`, if `s` is time-dependent.
    deriv: Vec<Option<SymId>>,
    /// `primitive` of each sum seen so far (content and primitive part).
    primitive_cache: FxHashMap<ExprId, (Q, ExprId)>,
    /// LaTeX for symbols whose name does not say how to typeset them.
    latex: FxHashMap<SymId, String>,
    /// Trig normal forms computed so far.
    trig_cache: FxHashMap<ExprId, ExprId>,
    /// The structural order's degrees and sorted children, kept for the pool's life: a node
    /// never changes, so neither do they (the canonical constructors ask for leading terms).
    pub(crate) order_cache: std::cell::RefCell<order::OrderCache>,
}

/// The hash the arena's hash-consing table keys a node by.
fn node_hash(n: &Node) -> u64 {
    use std::hash::BuildHasher;
    rustc_hash::FxBuildHasher.hash_one(n)
}

impl Default for Pool {
    fn default() -> Self {
        Self::new()
    }
}

impl fmt::Debug for Pool {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Pool({} nodes, {} symbols)", self.nodes.len(), self.syms.len())
    }
}

impl Pool {
    pub fn new() -> Pool {
        Pool {
            nodes: Vec::new(),
            memo: hashbrown::HashTable::new(),
            syms: Vec::new(),
            sym_by_name: FxHashMap::default(),
            deriv: Vec::new(),
            primitive_cache: FxHashMap::default(),
            latex: FxHashMap::default(),
            trig_cache: FxHashMap::default(),
            order_cache: Default::default(),
        }
    }

    /// Number of nodes in the arena.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    pub fn node(&self, e: ExprId) -> &Node {
        &self.nodes[e.index()]
    }

    fn intern(&mut self, n: Node) -> ExprId {
        // The budget is charged before anything changes, so an unwind leaves the pool whole.
        crate::budget::charge(1 + node_size(&n));
        let hash = node_hash(&n);
        let nodes = &self.nodes;
        if let Some(&id) = self.memo.find(hash, |id| nodes[id.index()] == n) {
            return id;
        }
        crate::budget::check_nodes(self.nodes.len());
        if let Some(bits) = coefficient_bits(&n) {
            crate::budget::check_bits(bits);
        }
        let id = ExprId(u32::try_from(self.nodes.len()).expect("expression arena exceeds u32"));
        debug_assert!(self.children(&n).iter().all(|c| *c < id));
        debug_assert!(self.is_canonical(&n), "non-canonical node {n:?}");
        self.nodes.push(n);
        let nodes = &self.nodes;
        self.memo
            .insert_unique(hash, id, |id| node_hash(&nodes[id.index()]));
        id
    }

    /// The canonical-form invariant of the module docs, checked on every new node in debug builds.
    fn is_canonical(&self, n: &Node) -> bool {
        match n {
            Node::Add { constant, terms } => {
                !terms.is_empty()
                    && (terms.len() > 1 || !constant.is_zero())
                    && terms.windows(2).all(|w| w[0].0 < w[1].0)
                    && terms.iter().all(|(t, c)| {
                        !c.is_zero()
                            && match self.node(*t) {
                                Node::Num(_) | Node::Add { .. } => false,
                                Node::Mul { coeff, .. } => coeff.is_one(),
                                _ => true,
                            }
                    })
            }
            Node::Mul { coeff, factors } => {
                !coeff.is_zero()
                    && !factors.is_empty()
                    && (!coeff.is_one() || factors.len() > 1 || !factors[0].1.is_one())
                    && factors.windows(2).all(|w| w[0].0 < w[1].0)
                    && factors.iter().all(|(b, e)| {
                        !e.is_zero()
                            && match self.node(*b) {
                                Node::Mul { .. } => !e.is_integer(),
                                Node::Num(q) => num_pow(q, e).is_none(),
                                _ => true,
                            }
                    })
            }
            _ => true,
        }
    }

    fn children(&self, n: &Node) -> Vec<ExprId> {
        match n {
            Node::Num(_) | Node::Sym(_) | Node::Pi => vec![],
            Node::Add { terms, .. } => terms.iter().map(|t| t.0).collect(),
            Node::Mul { factors, .. } => factors.iter().map(|t| t.0).collect(),
            Node::Func(_, a) => vec![*a],
            Node::Atan2(a, b) => vec![*a, *b],
        }
    }

    /// The direct children of `e`.
    pub fn args(&self, e: ExprId) -> Vec<ExprId> {
        self.children(self.node(e))
    }

    // ----- symbols -----------------------------------------------------------------------

    /// The constant symbol `name`, created on first use.
    pub fn sym(&mut self, name: &str) -> ExprId {
        let s = self.sym_id(name);
        self.intern(Node::Sym(s))
    }

    fn sym_id(&mut self, name: &str) -> SymId {
        if let Some(&s) = self.sym_by_name.get(name) {
            return s;
        }
        self.new_symbol(name, SymKind::Const)
    }

    fn new_symbol(&mut self, name: &str, kind: SymKind) -> SymId {
        let s = SymId(self.syms.len() as u32);
        self.syms.push(Symbol {
            name: name.to_string(),
            kind,
        });
        self.sym_by_name.insert(name.to_string(), s);
        self.deriv.push(None);
        s
    }

    /// A time-dependent coordinate `name` with its velocity `named` and acceleration `namedd`
    /// (the thesis's `alpha`, `alphad`, `alphadd`). Returns `(q, q̇, q̈)`.
    ///
    /// Fails if `name` already exists as a constant symbol.
    pub fn coord(&mut self, name: &str) -> Result<(ExprId, ExprId, ExprId), String> {
        if let Some(&s) = self.sym_by_name.get(name) {
            if self.syms[s.index()].kind == SymKind::Const {
                return Err(format!("`{name}` is already a constant symbol"));
            }
            let q = self.intern(Node::Sym(s));
            let qd = self.dt_sym(s);
            let qd = self.intern(Node::Sym(qd));
            let qdd = self.dt(qd);
            return Ok((q, qd, qdd));
        }
        let s = self.new_symbol(
            name,
            SymKind::Time {
                base: SymId(0),
                order: 0,
            },
        );
        self.syms[s.index()].kind = SymKind::Time { base: s, order: 0 };
        let q = self.intern(Node::Sym(s));
        let qd = self.dt(q);
        let qdd = self.dt(qd);
        Ok((q, qd, qdd))
    }

    /// The symbol of the time derivative of the time-dependent symbol `s` (created on demand).
    pub(crate) fn dt_sym(&mut self, s: SymId) -> SymId {
        if let Some(d) = self.deriv[s.index()] {
            return d;
        }
        let (base, order) = match self.syms[s.index()].kind {
            SymKind::Time { base, order } => (base, order),
            SymKind::Const => panic!("dt_sym of a constant symbol"),
        };
        let name = format!("{}d", self.syms[s.index()].name);
        let d = if let Some(&d) = self.sym_by_name.get(&name) {
            // A constant of that name was made first: keep it distinct by a suffix.
            let _ = d;
            self.new_symbol(
                &format!("{name}_dt"),
                SymKind::Time {
                    base,
                    order: order + 1,
                },
            )
        } else {
            self.new_symbol(
                &name,
                SymKind::Time {
                    base,
                    order: order + 1,
                },
            )
        };
        self.deriv[s.index()] = Some(d);
        d
    }

    /// Typeset `s` as `latex` in the LaTeX printer (`Omega0` as `\Omega_0`, say, when its
    /// name alone would not say it).
    pub fn set_latex(&mut self, s: SymId, latex: &str) {
        self.latex.insert(s, latex.to_string());
    }
    pub(crate) fn trig_cache_get(&self, e: ExprId) -> Option<ExprId> {
        self.trig_cache.get(&e).copied()
    }
    pub(crate) fn trig_cache_put(&mut self, e: ExprId, r: ExprId) {
        self.trig_cache.insert(e, r);
    }
    pub fn latex_override(&self, s: SymId) -> Option<&str> {
        self.latex.get(&s).map(|x| x.as_str())
    }

    pub fn symbol(&self, s: SymId) -> &Symbol {
        &self.syms[s.index()]
    }
    pub fn symbol_name(&self, s: SymId) -> &str {
        &self.syms[s.index()].name
    }
    /// Look up a symbol by name without creating it.
    pub fn find_sym(&self, name: &str) -> Option<SymId> {
        self.sym_by_name.get(name).copied()
    }
    /// The expression of an existing symbol.
    pub fn sym_expr(&mut self, s: SymId) -> ExprId {
        self.intern(Node::Sym(s))
    }
    /// Every symbol of the pool, in creation order.
    pub fn symbol_ids(&self) -> impl Iterator<Item = SymId> {
        (0..self.syms.len() as u32).map(SymId)
    }
    pub fn num_symbols(&self) -> usize {
        self.syms.len()
    }
    /// The symbol id if `e` is a symbol.
    pub fn as_sym(&self, e: ExprId) -> Option<SymId> {
        match self.node(e) {
            Node::Sym(s) => Some(*s),
            _ => None,
        }
    }
    /// The time derivative symbol of `s`, if `s` is time-dependent and it exists already.
    pub fn existing_dt(&self, s: SymId) -> Option<SymId> {
        self.deriv[s.index()]
    }
    pub fn is_time_dependent(&self, s: SymId) -> bool {
        matches!(self.syms[s.index()].kind, SymKind::Time { .. })
    }

    // ----- numbers -----------------------------------------------------------------------

    pub fn num(&mut self, q: Q) -> ExprId {
        self.intern(Node::Num(q))
    }
    pub fn int(&mut self, n: i64) -> ExprId {
        self.num(Q::int(n))
    }
    pub fn frac(&mut self, n: i64, d: i64) -> ExprId {
        self.num(Q::frac(n, d))
    }
    pub fn zero(&mut self) -> ExprId {
        self.int(0)
    }
    pub fn one(&mut self) -> ExprId {
        self.int(1)
    }
    pub fn pi(&mut self) -> ExprId {
        self.intern(Node::Pi)
    }
    pub fn as_num(&self, e: ExprId) -> Option<&Q> {
        match self.node(e) {
            Node::Num(q) => Some(q),
            _ => None,
        }
    }
    pub fn is_zero(&self, e: ExprId) -> bool {
        self.as_num(e).is_some_and(|q| q.is_zero())
    }
    pub fn is_one(&self, e: ExprId) -> bool {
        self.as_num(e).is_some_and(|q| q.is_one())
    }

    // ----- sums --------------------------------------------------------------------------

    pub fn add2(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.add(&[a, b])
    }
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let nb = self.neg(b);
        self.add(&[a, nb])
    }
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.scale(a, &Q::int(-1))
    }

    /// The canonical sum of `args`.
    pub fn add(&mut self, args: &[ExprId]) -> ExprId {
        let mut constant = Q::zero();
        let mut terms: Vec<(ExprId, Q)> = Vec::with_capacity(args.len());
        for &a in args {
            match self.node(a) {
                Node::Num(q) => constant += q,
                Node::Add {
                    constant: c,
                    terms: t,
                } => {
                    constant += c;
                    terms.extend(t.iter().cloned());
                }
                _ => {
                    let (t, c) = self.split_coeff(a);
                    terms.push((t, c));
                }
            }
        }
        self.add_terms(constant, terms)
    }

    /// A term and its numeric coefficient: `3 x y` → `(x y, 3)`, `x` → `(x, 1)`. The term is
    /// never a number or a product with a coefficient (rebuilding the factors may pull a
    /// content out of a root, `sqrt(x^2/4 + 1)` → `1/2 sqrt(x^2 + 4)`, so this loops).
    pub fn split_coeff(&mut self, a: ExprId) -> (ExprId, Q) {
        let mut t = a;
        let mut c = Q::one();
        loop {
            match self.node(t).clone() {
                Node::Mul { coeff, factors } if !coeff.is_one() => {
                    c *= &coeff;
                    t = if factors.len() == 1 && factors[0].1.is_one() {
                        factors[0].0
                    } else {
                        self.intern(Node::Mul {
                            coeff: Q::one(),
                            factors,
                        })
                    };
                }
                Node::Num(q) => return (self.one(), &c * &q),
                _ => return (t, c),
            }
        }
    }

    /// Build a sum from a constant and (term, coefficient) pairs; terms must already be
    /// coefficient-free non-sums (as produced by `split_coeff`).
    pub(crate) fn add_terms(&mut self, constant: Q, mut terms: Vec<(ExprId, Q)>) -> ExprId {
        terms.sort_by_key(|t| t.0);
        let mut merged: Vec<(ExprId, Q)> = Vec::with_capacity(terms.len());
        for (t, c) in terms {
            match merged.last_mut() {
                Some(last) if last.0 == t => last.1 += &c,
                _ => merged.push((t, c)),
            }
        }
        merged.retain(|t| !t.1.is_zero());
        match (merged.len(), constant.is_zero()) {
            (0, _) => self.num(constant),
            (1, true) => {
                let (t, c) = merged.pop().unwrap();
                self.scale(t, &c)
            }
            _ => self.intern(Node::Add {
                constant,
                terms: merged.into_boxed_slice(),
            }),
        }
    }

    /// `c * a`, distributing over a sum.
    pub fn scale(&mut self, a: ExprId, c: &Q) -> ExprId {
        if c.is_one() {
            return a;
        }
        if c.is_zero() {
            return self.zero();
        }
        match self.node(a).clone() {
            Node::Num(q) => self.num(&q * c),
            Node::Add { constant, terms } => {
                let terms = terms.iter().map(|(t, k)| (*t, k * c)).collect();
                self.add_terms(&constant * c, terms)
            }
            Node::Mul { coeff, factors } => {
                let coeff = &coeff * c;
                if coeff.is_one() && factors.len() == 1 && factors[0].1.is_one() {
                    return factors[0].0;
                }
                self.intern(Node::Mul { coeff, factors })
            }
            _ => self.intern(Node::Mul {
                coeff: c.clone(),
                factors: Box::new([(a, Q::one())]),
            }),
        }
    }

    // ----- products ----------------------------------------------------------------------

    pub fn mul2(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.mul(&[a, b])
    }
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let ib = self.pow(b, Q::int(-1));
        self.mul(&[a, ib])
    }
    pub fn sqrt(&mut self, a: ExprId) -> ExprId {
        self.pow(a, Q::frac(1, 2))
    }
    pub fn powi(&mut self, a: ExprId, n: i64) -> ExprId {
        self.pow(a, Q::int(n))
    }

    /// The canonical product of `args`.
    pub fn mul(&mut self, args: &[ExprId]) -> ExprId {
        let mut coeff = Q::one();
        let n: usize = args
            .iter()
            .map(|&a| match self.node(a) {
                Node::Mul { factors, .. } => factors.len(),
                _ => 1,
            })
            .sum();
        let mut factors: Vec<(ExprId, Q)> = Vec::with_capacity(n);
        for &a in args {
            match self.node(a) {
                Node::Num(q) => coeff *= q,
                Node::Mul { coeff: c, factors: f } => {
                    coeff *= c;
                    factors.extend(f.iter().cloned());
                }
                _ => factors.push((a, Q::one())),
            }
        }
        if coeff.is_zero() {
            return self.zero();
        }
        self.mul_from_factors(coeff, factors)
    }

    /// Build a product from a coefficient and (base, exponent) pairs whose bases are not
    /// products.
    pub(crate) fn mul_from_factors(&mut self, mut coeff: Q, mut factors: Vec<(ExprId, Q)>) -> ExprId {
        // Sum factors are primitive: their content moves into the coefficient (for fractional
        // exponents only a positive content, so that real roots stay real).
        for f in factors.iter_mut() {
            if matches!(self.node(f.0), Node::Add { .. }) {
                let (g, prim) = self.primitive(f.0);
                if !g.is_one() && (f.1.is_integer() || g.is_positive()) {
                    if let Some(v) = num_pow(&g, &f.1) {
                        coeff *= &v;
                        f.0 = prim;
                    }
                }
            }
        }
        factors.sort_by_key(|f| f.0);
        // Merge equal bases in place (the vector is exactly the node's storage when nothing
        // merges, so `into_boxed_slice` below does not reallocate).
        let mut merged = factors;
        let mut w = 0;
        for r in 0..merged.len() {
            if w > 0 && merged[w - 1].0 == merged[r].0 {
                let e = std::mem::replace(&mut merged[r].1, Q::zero());
                merged[w - 1].1 += &e;
            } else {
                merged.swap(w, r);
                w += 1;
            }
        }
        merged.truncate(w);
        merged.retain(|f| !f.1.is_zero());
        // A product base may only carry a fractional exponent (`sqrt(2 x)`); once merging makes
        // the exponent an integer, distribute it.
        if merged
            .iter()
            .any(|(b, e)| e.is_integer() && matches!(self.node(*b), Node::Mul { .. }))
        {
            let mut args = vec![self.num(coeff)];
            for (b, e) in merged {
                args.push(self.pow(b, e));
            }
            return self.mul(&args);
        }
        // Numeric bases (from `pow(2, 1/2)` and the like): fold integer powers and exact roots.
        let mut i = 0;
        while i < merged.len() {
            if let Node::Num(b) = self.node(merged[i].0) {
                let b = b.clone();
                let e = merged[i].1.clone();
                if let Some(v) = num_pow(&b, &e) {
                    coeff *= &v;
                    merged.remove(i);
                    continue;
                }
            }
            i += 1;
        }
        if coeff.is_zero() {
            return self.zero();
        }
        if merged.is_empty() {
            return self.num(coeff);
        }
        if merged.len() == 1 && merged[0].1.is_one() {
            let b = merged[0].0;
            return self.scale(b, &coeff);
        }
        self.intern(Node::Mul {
            coeff,
            factors: merged.into_boxed_slice(),
        })
    }

    /// A product node from factors already in canonical order (bases sorted by id, exponents
    /// non-zero, no base a number or a product, more than one factor or an exponent other than
    /// one) and coefficient one: the sparse expansion's monomials.
    pub(crate) fn mul_node(&mut self, factors: Vec<(ExprId, Q)>) -> ExprId {
        self.intern(Node::Mul {
            coeff: Q::one(),
            factors: factors.into_boxed_slice(),
        })
    }

    /// `base^e` for a rational exponent.
    ///
    /// `(x y)^n = x^n y^n` and `(x^a)^n = x^(a n)` only for integer `n` (valid for every sign of
    /// the base); a fractional power of a product stays a single factor.
    pub fn pow(&mut self, base: ExprId, e: Q) -> ExprId {
        if e.is_zero() {
            return self.one();
        }
        if e.is_one() {
            return base;
        }
        match self.node(base).clone() {
            Node::Num(b) => {
                if b.is_zero() {
                    // 0^negative is a division by zero: keep it visible rather than invent a value.
                    return if e.is_negative() {
                        self.intern(Node::Mul {
                            coeff: Q::one(),
                            factors: Box::new([(base, e)]),
                        })
                    } else {
                        self.zero()
                    };
                }
                if let Some(v) = num_pow(&b, &e) {
                    return self.num(v);
                }
                self.intern(Node::Mul {
                    coeff: Q::one(),
                    factors: Box::new([(base, e)]),
                })
            }
            Node::Mul { coeff, factors } if e.is_integer() => {
                let n = e.to_i64().expect("integer exponent out of range");
                let c = coeff.powi(n);
                let fs = factors.iter().map(|(b, k)| (*b, k * &e)).collect();
                self.mul_from_factors(c, fs)
            }
            Node::Mul { coeff, factors }
                if coeff.is_one() && factors.len() == 1 && !factors[0].1.is_integer() =>
            {
                // (x^a)^e with fractional a: x is already required non-negative, so the
                // exponents multiply. (x^2)^(1/2) = |x| is not x, so integer a stays apart.
                let (b, a) = factors[0].clone();
                self.mul_from_factors(Q::one(), vec![(b, &a * &e)])
            }
            Node::Mul { .. } if !e.is_integer() => self.intern(Node::Mul {
                coeff: Q::one(),
                factors: Box::new([(base, e)]),
            }),
            _ => self.mul_from_factors(Q::one(), vec![(base, e)]),
        }
    }

    // ----- functions ---------------------------------------------------------------------

    pub fn func(&mut self, f: Func, a: ExprId) -> ExprId {
        match f {
            Func::Sin => self.sin(a),
            Func::Cos => self.cos(a),
            Func::Tan => self.tan(a),
            Func::Abs => self.abs(a),
            Func::Sign => self.sign(a),
            Func::Exp => self.exp(a),
            Func::Ln => self.ln(a),
        }
    }

    /// True when `a` has a canonical negative sign: a negative number, a product with a negative
    /// coefficient, or a sum whose leading term (the first in the structural order of
    /// [`Pool::cmp_structural`], so independent of creation order) has a negative coefficient.
    pub fn is_negative_form(&self, a: ExprId) -> bool {
        match self.node(a) {
            Node::Num(q) => q.is_negative(),
            Node::Mul { coeff, .. } => coeff.is_negative(),
            Node::Add { terms, .. } => self.leading_term(terms).1.is_negative(),
            _ => false,
        }
    }

    fn leading_term<'t>(&self, terms: &'t [(ExprId, Q)]) -> &'t (ExprId, Q) {
        let ord = order::Order::new(self);
        terms
            .iter()
            .min_by(|x, y| ord.cmp(x.0, y.0))
            .expect("sums have terms")
    }

    /// A sum as `content × primitive part`: the content is the gcd of the coefficients (and
    /// constant) with the sign of the leading term, so the primitive part has coefficients of
    /// gcd one and a positive leading term. `2 a − 4 b` → `(2, a − 2 b)`.
    pub fn primitive(&mut self, s: ExprId) -> (Q, ExprId) {
        if let Some(r) = self.primitive_cache.get(&s) {
            return r.clone();
        }
        let Node::Add { constant, terms } = self.node(s).clone() else {
            return (Q::one(), s);
        };
        let mut g = terms[0].1.abs();
        for (_, c) in terms[1..].iter() {
            g = g.gcd(c);
        }
        if !constant.is_zero() {
            g = g.gcd(&constant);
        }
        if self.leading_term(&terms).1.is_negative() {
            g = -g;
        }
        let r = if g.is_one() {
            (g, s)
        } else {
            let inv = g.recip();
            let terms: Vec<(ExprId, Q)> = terms.iter().map(|(t, c)| (*t, c * &inv)).collect();
            let p = self.intern(Node::Add {
                constant: &constant * &inv,
                terms: terms.into_boxed_slice(),
            });
            self.primitive_cache.insert(p, (Q::one(), p));
            (g, p)
        };
        self.primitive_cache.insert(s, r.clone());
        r
    }

    /// If `a` is a rational multiple of π, that multiple.
    pub fn pi_multiple(&self, a: ExprId) -> Option<Q> {
        match self.node(a) {
            Node::Num(q) if q.is_zero() => Some(Q::zero()),
            Node::Pi => Some(Q::one()),
            Node::Mul { coeff, factors } if factors.len() == 1 && factors[0].1.is_one() => {
                matches!(self.node(factors[0].0), Node::Pi).then(|| coeff.clone())
            }
            _ => None,
        }
    }

    /// `sin`, `cos` and `tan` of `atan2(y, x)`: y/√(x² + y²), x/√(x² + y²) and y/x, exact
    /// wherever atan2 is defined ((x, y) ≠ (0, 0); the quadrant is in the signs of y and x,
    /// √ is the positive root), so a leaned state written with atan2 simplifies.
    fn trig_of_atan2(&mut self, f: Func, a: ExprId) -> Option<ExprId> {
        let Node::Atan2(y, x) = *self.node(a) else {
            return None;
        };
        // Not where the ratio's denominator is exactly zero (tan at x = 0, anything at the
        // origin, where atan2 is not defined): the function stays as it is.
        if self.is_zero(x) && (f == Func::Tan || self.is_zero(y)) {
            return None;
        }
        let (x2, y2) = (self.powi(x, 2), self.powi(y, 2));
        let sum = self.add2(x2, y2);
        let r = self.sqrt(sum);
        Some(match f {
            Func::Sin => self.div(y, r),
            Func::Cos => self.div(x, r),
            _ => self.div(y, x),
        })
    }

    pub fn sin(&mut self, a: ExprId) -> ExprId {
        if let Some(v) = self.trig_of_atan2(Func::Sin, a) {
            return v;
        }
        if let Some(k) = self.pi_multiple(a) {
            if let Some(v) = self.sin_pi_multiple(&k) {
                return v;
            }
        }
        if self.is_negative_form(a) {
            let na = self.neg(a);
            let s = self.sin(na);
            return self.neg(s);
        }
        self.intern(Node::Func(Func::Sin, a))
    }

    pub fn cos(&mut self, a: ExprId) -> ExprId {
        if let Some(v) = self.trig_of_atan2(Func::Cos, a) {
            return v;
        }
        if let Some(k) = self.pi_multiple(a) {
            let shifted = &k + &Q::frac(1, 2);
            if let Some(v) = self.sin_pi_multiple(&shifted) {
                return v;
            }
        }
        if self.is_negative_form(a) {
            let na = self.neg(a);
            return self.cos(na);
        }
        self.intern(Node::Func(Func::Cos, a))
    }

    /// Exact `sin(k π)` for k a multiple of 1/6 or 1/4.
    fn sin_pi_multiple(&mut self, k: &Q) -> Option<ExprId> {
        // Reduce k modulo 2.
        let two = Q::int(2);
        let r = k - &(&two * &(k / &two).floor());
        let twelfths = (&r * &Q::int(12))
            .to_i64()
            .filter(|_| (&r * &Q::int(12)).is_integer());
        let eighths = (&r * &Q::int(4))
            .to_i64()
            .filter(|_| (&r * &Q::int(4)).is_integer());
        if let Some(t) = twelfths {
            // sin at multiples of 30°.
            let (sign, t) = if t >= 12 { (-1, t - 12) } else { (1, t) };
            let t = if t > 6 { 12 - t } else { t };
            let v = match t {
                0 => Some(self.int(0)),
                2 => Some(self.frac(1, 2)),
                6 => Some(self.int(1)),
                4 => {
                    let three = self.int(3);
                    let s = self.sqrt(three);
                    Some(self.scale(s, &Q::frac(1, 2)))
                }
                _ => None,
            };
            if let Some(v) = v {
                return Some(self.scale(v, &Q::int(sign)));
            }
        }
        if let Some(t) = eighths {
            // odd multiples of 45°.
            let sign = if t >= 4 { -1 } else { 1 };
            let two = self.int(2);
            let s = self.sqrt(two);
            return Some(self.scale(s, &Q::frac(sign, 2)));
        }
        None
    }

    pub fn tan(&mut self, a: ExprId) -> ExprId {
        if self.is_zero(a) {
            return a;
        }
        if let Some(v) = self.trig_of_atan2(Func::Tan, a) {
            return v;
        }
        if self.is_negative_form(a) {
            let na = self.neg(a);
            let t = self.tan(na);
            return self.neg(t);
        }
        self.intern(Node::Func(Func::Tan, a))
    }

    pub fn abs(&mut self, a: ExprId) -> ExprId {
        if let Node::Num(q) = self.node(a) {
            let q = q.abs();
            return self.num(q);
        }
        if matches!(self.node(a), Node::Pi) {
            return a;
        }
        if self.is_negative_form(a) {
            let na = self.neg(a);
            return self.abs(na);
        }
        if let Node::Func(Func::Abs, _) = self.node(a) {
            return a;
        }
        self.intern(Node::Func(Func::Abs, a))
    }

    pub fn sign(&mut self, a: ExprId) -> ExprId {
        if let Node::Num(q) = self.node(a) {
            let v = if q.is_zero() {
                0
            } else if q.is_negative() {
                -1
            } else {
                1
            };
            return self.int(v);
        }
        if self.is_negative_form(a) {
            let na = self.neg(a);
            let s = self.sign(na);
            return self.neg(s);
        }
        self.intern(Node::Func(Func::Sign, a))
    }

    pub fn exp(&mut self, a: ExprId) -> ExprId {
        if self.is_zero(a) {
            return self.one();
        }
        self.intern(Node::Func(Func::Exp, a))
    }

    pub fn ln(&mut self, a: ExprId) -> ExprId {
        if self.is_one(a) {
            return self.zero();
        }
        self.intern(Node::Func(Func::Ln, a))
    }

    /// `atan2(y, x)`; exact at the axes for numeric arguments.
    pub fn atan2(&mut self, y: ExprId, x: ExprId) -> ExprId {
        if let (Some(yq), Some(xq)) = (self.as_num(y).cloned(), self.as_num(x).cloned()) {
            let pi = self.pi();
            if yq.is_zero() && xq.is_positive() {
                return self.zero();
            }
            if yq.is_zero() && xq.is_negative() {
                return pi;
            }
            if xq.is_zero() && yq.is_positive() {
                return self.scale(pi, &Q::frac(1, 2));
            }
            if xq.is_zero() && yq.is_negative() {
                return self.scale(pi, &Q::frac(-1, 2));
            }
        }
        self.intern(Node::Atan2(y, x))
    }

    // ----- structure queries ----------------------------------------------------------------

    /// Does `e` contain the symbol `s`? (Memoised per call.)
    pub fn contains_sym(&self, e: ExprId, s: SymId) -> bool {
        let mut seen = vec![None; e.index() + 1];
        self.contains_rec(e, &|x| x == s, &mut seen)
    }

    /// Does `e` contain any symbol for which `pred` holds?
    pub fn contains_any(&self, e: ExprId, pred: &dyn Fn(SymId) -> bool) -> bool {
        let mut seen = vec![None; e.index() + 1];
        self.contains_rec(e, pred, &mut seen)
    }

    fn contains_rec(&self, e: ExprId, pred: &dyn Fn(SymId) -> bool, seen: &mut [Option<bool>]) -> bool {
        if let Some(v) = seen[e.index()] {
            return v;
        }
        let v = match self.node(e) {
            Node::Sym(s) => pred(*s),
            Node::Num(_) | Node::Pi => false,
            _ => self.args(e).into_iter().any(|c| self.contains_rec(c, pred, seen)),
        };
        seen[e.index()] = Some(v);
        v
    }

    /// All symbols in `e`, sorted by id.
    pub fn symbols(&self, e: ExprId) -> Vec<SymId> {
        let mut out = std::collections::BTreeSet::new();
        let mut seen = vec![false; e.index() + 1];
        let mut stack = vec![e];
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x.index()], true) {
                continue;
            }
            if let Node::Sym(s) = self.node(x) {
                out.insert(*s);
            }
            stack.extend(self.args(x));
        }
        out.into_iter().collect()
    }

    /// Number of distinct nodes reachable from `e` (its DAG size).
    pub fn dag_size(&self, e: ExprId) -> usize {
        let mut seen = vec![false; e.index() + 1];
        let mut stack = vec![e];
        let mut n = 0;
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x.index()], true) {
                continue;
            }
            n += 1;
            stack.extend(self.args(x));
        }
        n
    }
}

/// The number of children of a node (its cost to hash and store, beyond one).
fn node_size(n: &Node) -> u64 {
    match n {
        Node::Add { terms, .. } => terms.len() as u64,
        Node::Mul { factors, .. } => factors.len() as u64,
        _ => 0,
    }
}

/// The size in bits of a node's largest coefficient, when it has big ones (small rationals are
/// never checked).
fn coefficient_bits(n: &Node) -> Option<u64> {
    let bits = |q: &Q| q.bits();
    match n {
        Node::Num(q) if !q.is_small() => Some(bits(q)),
        Node::Add { constant, terms } => {
            let big = std::iter::once(constant)
                .chain(terms.iter().map(|t| &t.1))
                .filter(|q| !q.is_small());
            big.map(bits).max()
        }
        Node::Mul { coeff, factors } => {
            let big = std::iter::once(coeff)
                .chain(factors.iter().map(|t| &t.1))
                .filter(|q| !q.is_small());
            big.map(bits).max()
        }
        _ => None,
    }
}

/// `b^e` when it is rational: integer exponents always, fractional ones when the root is exact.
fn num_pow(b: &Q, e: &Q) -> Option<Q> {
    if e.is_integer() {
        let n = e.to_i64()?;
        if b.is_zero() && n < 0 {
            return None;
        }
        // Guard against absurd sizes: 2^(10^9) would exhaust memory.
        let bits = b.numer().bits().max(b.denom().bits()) as i64;
        if bits.saturating_mul(n.abs()) > 1_000_000 {
            return None;
        }
        return Some(b.powi(n));
    }
    let k = u32::try_from(e.denom().clone()).ok()?;
    let root = b.exact_root(k)?;
    let n = e.numer().try_into().ok().map(|n: i64| n)?;
    if root.is_zero() && n < 0 {
        return None;
    }
    Some(root.powi(n))
}

impl ExprId {
    /// The id with the given arena index (ids are dense: `0..pool.len()`).
    pub fn from_index(i: usize) -> ExprId {
        ExprId(i as u32)
    }
}

#[cfg(test)]
mod atan2_tests {
    use crate::{Bindings, Pool};

    #[test]
    fn sin_cos_and_tan_of_atan2_are_its_ratios_in_every_quadrant() {
        let mut p = Pool::new();
        for (f, want) in [
            ("sin(atan2(y, x))", "y/sqrt(x^2 + y^2)"),
            ("cos(atan2(y, x))", "x/sqrt(x^2 + y^2)"),
            ("tan(atan2(y, x))", "y/x"),
            ("sin(atan2(y, x))^2 + cos(atan2(y, x))^2", "1"),
        ] {
            let e = p.parse(f).unwrap();
            let w = p.parse(want).unwrap();
            let d = p.sub(e, w);
            assert!(p.is_zero_exact(d), "{f}: {}", p.to_text(e));
            // The numbers, by f64's own atan2, in all four quadrants.
            let (x, y) = (p.sym("x"), p.sym("y"));
            let (xs, ys) = (p.as_sym(x).unwrap(), p.as_sym(y).unwrap());
            let plain = match f {
                s if s.starts_with("sin(atan2(y, x))^2") => |_: f64, _: f64| 1.0,
                s if s.starts_with("sin") => |x: f64, y: f64| y.atan2(x).sin(),
                s if s.starts_with("cos") => |x: f64, y: f64| y.atan2(x).cos(),
                _ => |x: f64, y: f64| y.atan2(x).tan(),
            };
            for (xv, yv) in [(0.3, 0.7), (-0.3, 0.7), (-0.3, -0.7), (0.3, -0.7), (2.0, 1e-9)] {
                let mut b = Bindings::new();
                b.set(xs, xv);
                b.set(ys, yv);
                let v = p.eval(e, &b).unwrap();
                assert!((v - plain(xv, yv)).abs() < 1e-14, "{f} at ({xv}, {yv}): {v}");
            }
        }
        // Where the ratio would divide by an exact zero, the function stays.
        let e = p.parse("tan(atan2(y, 0))").unwrap();
        assert_eq!(p.to_text(e), "tan(atan2(y, 0))");
    }
}
