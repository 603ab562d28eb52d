//! Rational functions of expressions: numerator and denominator polynomials over the atoms of an
//! expression, cancellation to lowest terms, and the exact zero test.
//!
//! Atoms (the variables of a [`RatFun`]):
//! - symbols, π, function applications (`sin(u)`, `cos(u)`, `tan`, `abs`, `sign`, `exp`, `ln`)
//!   and `atan2(y, x)`, with their arguments first put in lowest terms themselves (so
//!   `sin(x (y + 1))` and `sin(x y + x)` are one atom);
//! - roots: for each base `b` raised to fractional powers, one atom `r = b^(1/q)` with `q` the
//!   lcm of those powers' denominators, and `b^(p/q)` is `r^p` (a negative `p` goes to the
//!   denominator). Each root carries the relation `r^q = b` whenever `b` is a polynomial in the
//!   atoms (numbers included: `sqrt(3)^2 = 3`), and powers `r^k` with `k ≥ q` are reduced by
//!   it, so `x^(3/2)` is `x·r` and `(1 + sqrt(2))^2` is `3 + 2 sqrt(2)`;
//! - a power with a negative exponent of something that is exactly zero (`0^-1`, or
//!   `(x y + x − x (y + 1))^-1`) is an atom as well: the pool keeps division by zero visible,
//!   and so does this module.
//!
//! Negative integer powers go to the denominator; sums are put over a common denominator
//! (Henrici's algorithm: only the gcd of the denominators and one gcd of the new numerator
//! with it are computed) and products cancel crosswise, so every intermediate result is in
//! lowest terms and shared subexpressions are converted once.
//!
//! Normal form: `num / den` with `gcd(num, den) = 1` and `den` normalised (integer coefficients
//! with gcd one, positive leading coefficient, see `poly`); `num` carries the rational factor;
//! zero is `0 / 1`. The variables are the atoms that occur, in the structural order of
//! [`Pool::cmp_structural`], so the form does not depend on the order in which nodes were made.
//! Atoms are independent variables here: `sin u` and `cos u` are related only by
//! [`reduce_pythagoras`], which the exact zero test applies. With roots the result is in lowest
//! terms over the polynomials in the atoms, not over the algebraic extension (`1/(1 + √2)` is
//! not rationalised).
//!
//! Cost: one pass over the DAG, each node converted once; a sum costs one polynomial gcd per
//! distinct denominator, a product one or two per factor with a denominator. The gcds are those
//! of `poly` (fast when the inputs are coprime or one divides the other, the usual cases).

use crate::num::Q;
use crate::poly::{Mono, Poly};
use crate::pool::order::Order;
use crate::pool::{ExprId, Func, Node, Pool};
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::{BTreeMap, BTreeSet};

/// A rational function `num / den` over the atoms `vars` (see the module docs).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RatFun {
    /// The atoms: variable `i` of the polynomials is `vars[i]`; in structural order.
    pub vars: Vec<ExprId>,
    pub num: Poly,
    pub den: Poly,
}

impl RatFun {
    pub fn is_zero(&self) -> bool {
        self.num.is_zero()
    }
    /// True when the denominator is one.
    pub fn is_polynomial(&self) -> bool {
        self.den.is_one()
    }
}

/// `p` with `x_var^q` replaced by `repl` until the degree in `x_var` is below `q`.
pub fn reduce_power(p: &Poly, var: usize, q: u32, repl: &Poly) -> Poly {
    assert!(q > 0, "reduce_power by a zeroth power");
    if p.degree(var) < q {
        return p.clone();
    }
    let n = p.nvars();
    let mut powers: Vec<Poly> = vec![Poly::one(n)];
    let mut terms: Vec<(Mono, Q)> = Vec::with_capacity(p.len());
    for (m, c) in p.terms() {
        let e = m[var];
        if e < q {
            terms.push((m.clone(), c.clone()));
            continue;
        }
        let j = (e / q) as usize;
        while powers.len() <= j {
            let next = powers[powers.len() - 1].mul(repl);
            powers.push(next);
        }
        let mut mm = m.clone();
        mm[var] = e % q;
        terms.extend(powers[j].mul_term(&mm, c).terms().iter().cloned());
    }
    Poly::from_terms(n, terms)
}

/// The normal form of `p` modulo `s² + c² − 1` for each `(s, c)` of `pairs`: every `s²` is
/// rewritten as `1 − c²`, leaving degree at most one in each `s`. The sine variables must be
/// distinct from the cosine variables. Since `{s² + c² − 1}` is a Gröbner basis (coprime
/// leading monomials `s²`), the result is zero exactly when `p` vanishes on every
/// `s² + c² = 1`, and equal polynomials modulo the relations get equal normal forms.
pub fn reduce_pythagoras(p: &Poly, pairs: &[(usize, usize)]) -> Poly {
    debug_assert!(pairs.iter().all(|(s, _)| pairs.iter().all(|(_, c)| s != c)));
    let n = p.nvars();
    let mut out = p.clone();
    for &(s, c) in pairs {
        let mut m = vec![0; n];
        m[c] = 2;
        let repl = Poly::one(n).sub(&Poly::monomial(n, m, Q::one()));
        out = reduce_power(&out, s, 2, &repl);
    }
    out
}

type Frac = (Poly, Poly);

/// The root atom of a base raised to fractional powers: variable `var` is `base^(1/q)`.
#[derive(Clone, Copy)]
struct Root {
    var: usize,
    q: u32,
}

/// The atoms of one conversion.
struct Atoms {
    vars: Vec<ExprId>,
    index: FxHashMap<ExprId, usize>,
    roots: FxHashMap<ExprId, Root>,
    /// Bases known to be zero, raised to negative powers: the variable of `base^-1`.
    inverses: FxHashMap<ExprId, usize>,
    /// `(var, base, q)` of every root, for the relations.
    root_list: Vec<(usize, ExprId, u32)>,
}

impl Pool {
    /// `e` as a rational function in lowest terms over its atoms (see the module docs).
    pub fn to_ratfun(&mut self, e: ExprId) -> RatFun {
        let mut canon = FxHashMap::default();
        self.ratfun_with(e, &mut canon)
    }

    /// The expression of `r`: the expanded numerator when the denominator is one, else
    /// `c · M · N / (M' · D)` with `c` rational, `M`, `M'` monomials in the atoms and `N`, `D`
    /// normalised polynomials without monomial factors. So `cancel` of a polynomial expands it.
    pub fn from_ratfun(&mut self, r: &RatFun) -> ExprId {
        if r.num.is_zero() {
            return self.zero();
        }
        if r.den.is_one() {
            return self.poly_expr(&r.num, &r.vars);
        }
        let c = r.num.num_content();
        let (mn, pn) = r.num.primitive().split_monomial();
        let (md, pd) = r.den.split_monomial();
        let mut args = vec![self.num(c)];
        for (i, (&en, &ed)) in mn.iter().zip(&md).enumerate() {
            let e = i64::from(en) - i64::from(ed);
            if e != 0 {
                args.push(self.powi(r.vars[i], e));
            }
        }
        if !pn.is_one() {
            args.push(self.poly_expr(&pn, &r.vars));
        }
        if !pd.is_one() {
            let d = self.poly_expr(&pd, &r.vars);
            args.push(self.powi(d, -1));
        }
        self.mul(&args)
    }

    /// `e` as a rational function in lowest terms, `from_ratfun(to_ratfun(e))`.
    pub fn cancel(&mut self, e: ExprId) -> ExprId {
        let mut canon = FxHashMap::default();
        self.cancel_with(e, &mut canon)
    }

    /// The numerator and denominator of `cancel(e)`, each as an expression (the denominator
    /// normalised, so `1` for polynomials).
    pub fn num_den(&mut self, e: ExprId) -> (ExprId, ExprId) {
        let r = self.to_ratfun(e);
        let n = self.poly_expr(&r.num, &r.vars);
        let d = self.poly_expr(&r.den, &r.vars);
        (n, d)
    }

    /// Is `e` exactly zero? `e` is first put in trigonometric normal form ([`Pool::trig_normal`]:
    /// `tan` as `sin / cos`, everything expanded, sines and cosines of sums and multiples of
    /// angles expanded into those of single angles), then over a common denominator, and the
    /// numerator is reduced modulo `sin² u + cos² u = 1` for every pair of atoms `sin u`,
    /// `cos u`. Complete for rational functions of independent atoms and of sines and cosines
    /// of independent angles; `exp`/`ln` rules, products of different roots (`√2·√3 = √6`) and
    /// relations between angles other than sums are not seen, so `false` means "not provably
    /// zero": the test never claims zero for a non-zero expression. An undefined expression
    /// (a zero denominator) counts as zero when its numerator is.
    pub fn is_zero_exact(&mut self, e: ExprId) -> bool {
        if self.is_zero(e) {
            return true;
        }
        if self.as_num(e).is_some() {
            return false;
        }
        let mut canon = FxHashMap::default();
        let r = if self.has_trig(e) {
            // Arguments in lowest terms first, so that equal arguments written differently
            // (`(x² + 1)^(3/2)` and `x² √(x² + 1) + √(x² + 1)`) expand alike.
            let e = self.canon_args(e, &mut canon, &mut FxHashMap::default());
            let e = self.trig_normal(e);
            self.ratfun_with(e, &mut canon)
        } else {
            // Without sines, cosines and tangents the rational function is already the answer.
            self.ratfun_with(e, &mut canon)
        };
        if r.num.is_zero() {
            return true;
        }
        let pairs = self.sin_cos_pairs(&r.vars);
        !pairs.is_empty() && reduce_pythagoras(&r.num, &pairs).is_zero()
    }

    /// Does `e` contain a sine, cosine or tangent?
    fn has_trig(&self, e: ExprId) -> bool {
        let mut seen: FxHashSet<ExprId> = FxHashSet::default();
        let mut stack = vec![e];
        while let Some(x) = stack.pop() {
            if !seen.insert(x) {
                continue;
            }
            if let Node::Func(Func::Sin | Func::Cos | Func::Tan, _) = self.node(x) {
                return true;
            }
            stack.extend(self.args(x));
        }
        false
    }

    /// Indices `(i, j)` with `vars[i] = sin u` and `vars[j] = cos u` for the same `u`.
    pub fn sin_cos_pairs(&self, vars: &[ExprId]) -> Vec<(usize, usize)> {
        let mut cos_of: BTreeMap<ExprId, usize> = BTreeMap::new();
        for (j, &v) in vars.iter().enumerate() {
            if let Node::Func(Func::Cos, u) = self.node(v) {
                cos_of.insert(*u, j);
            }
        }
        let mut pairs = Vec::new();
        for (i, &v) in vars.iter().enumerate() {
            if let Node::Func(Func::Sin, u) = self.node(v) {
                if let Some(&j) = cos_of.get(u) {
                    pairs.push((i, j));
                }
            }
        }
        pairs
    }

    /// A polynomial over the atoms `vars` as an expression, `Σ c · Π vars[i]^e_i`.
    pub fn poly_expr(&mut self, p: &Poly, vars: &[ExprId]) -> ExprId {
        let mut terms = Vec::with_capacity(p.len());
        for (m, c) in p.terms() {
            let mut args = Vec::with_capacity(m.len() + 1);
            args.push(self.num(c.clone()));
            for (i, &e) in m.iter().enumerate() {
                if e > 0 {
                    args.push(self.powi(vars[i], i64::from(e)));
                }
            }
            terms.push(self.mul(&args));
        }
        self.add(&terms)
    }

    fn cancel_with(&mut self, e: ExprId, canon: &mut FxHashMap<ExprId, ExprId>) -> ExprId {
        let r = self.ratfun_with(e, canon);
        self.from_ratfun(&r)
    }

    fn ratfun_with(&mut self, e: ExprId, canon: &mut FxHashMap<ExprId, ExprId>) -> RatFun {
        let e = self.canon_args(e, canon, &mut FxHashMap::default());
        let mut zero_bases: BTreeSet<ExprId> = BTreeSet::new();
        loop {
            let atoms = self.collect_atoms(e, &zero_bases);
            let mut conv = Conv::new(self, &atoms);
            match conv.run(e) {
                Ok((num, den)) => return compact(atoms.vars, num, den),
                // A base that is exactly zero raised to a negative power: make it an atom.
                Err(base) => {
                    zero_bases.insert(base);
                }
            }
        }
    }

    /// `e` with every function argument and every base of a fractional power in lowest terms.
    fn canon_args(
        &mut self,
        e: ExprId,
        canon: &mut FxHashMap<ExprId, ExprId>,
        memo: &mut FxHashMap<ExprId, ExprId>,
    ) -> ExprId {
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        let r = match self.node(e).clone() {
            Node::Num(_) | Node::Sym(_) | Node::Pi => e,
            Node::Add { constant, terms } => {
                let new: Vec<ExprId> = terms
                    .iter()
                    .map(|(t, _)| self.canon_args(*t, canon, memo))
                    .collect();
                if new.iter().zip(terms.iter()).all(|(n, t)| *n == t.0) {
                    e
                } else {
                    let mut parts = vec![self.num(constant)];
                    for (t, (_, c)) in new.into_iter().zip(terms.iter()) {
                        let c = self.num(c.clone());
                        parts.push(self.mul(&[c, t]));
                    }
                    self.add(&parts)
                }
            }
            Node::Mul { coeff, factors } => {
                let new: Vec<ExprId> = factors
                    .iter()
                    .map(|(b, k)| {
                        if k.is_integer() {
                            self.canon_args(*b, canon, memo)
                        } else {
                            self.canon_arg(*b, canon)
                        }
                    })
                    .collect();
                // `pow` keeps the content of a sum under a fractional power (`√(x²/4 + 1)`)
                // where `mul` would pull it out (`√(x² + 4)/2`): rebuild such products by `mul`.
                let sum_root = factors
                    .iter()
                    .any(|(b, k)| !k.is_integer() && matches!(self.node(*b), Node::Add { .. }));
                if !sum_root && new.iter().zip(factors.iter()).all(|(n, f)| *n == f.0) {
                    e
                } else {
                    let mut parts = vec![self.num(coeff)];
                    for (b, (_, k)) in new.into_iter().zip(factors.iter()) {
                        parts.push(self.pow(b, k.clone()));
                    }
                    self.mul(&parts)
                }
            }
            Node::Func(f, a) => {
                let ca = self.canon_arg(a, canon);
                if ca == a {
                    e
                } else {
                    self.func(f, ca)
                }
            }
            Node::Atan2(y, x) => {
                let (cy, cx) = (self.canon_arg(y, canon), self.canon_arg(x, canon));
                if (cy, cx) == (y, x) {
                    e
                } else {
                    self.atan2(cy, cx)
                }
            }
        };
        memo.insert(e, r);
        r
    }

    fn canon_arg(&mut self, a: ExprId, canon: &mut FxHashMap<ExprId, ExprId>) -> ExprId {
        if matches!(self.node(a), Node::Num(_) | Node::Sym(_) | Node::Pi) {
            return a;
        }
        if let Some(&c) = canon.get(&a) {
            return c;
        }
        let c = self.cancel_with(a, canon);
        canon.insert(a, c);
        c
    }

    /// The atoms of `e` (pass one), creating the root and inverse atoms.
    fn collect_atoms(&mut self, e: ExprId, zero_bases: &BTreeSet<ExprId>) -> Atoms {
        let mut seen: FxHashSet<ExprId> = FxHashSet::default();
        let mut plain: BTreeSet<ExprId> = BTreeSet::new();
        let mut root_q: BTreeMap<ExprId, u32> = BTreeMap::new();
        let mut inverse_bases: BTreeSet<ExprId> = BTreeSet::new();
        let mut stack = vec![e];
        while let Some(x) = stack.pop() {
            if !seen.insert(x) {
                continue;
            }
            match self.node(x) {
                Node::Num(_) => {}
                Node::Sym(_) | Node::Pi | Node::Func(..) | Node::Atan2(..) => {
                    plain.insert(x);
                }
                Node::Add { terms, .. } => stack.extend(terms.iter().map(|t| t.0)),
                Node::Mul { factors, .. } => {
                    for (b, k) in factors.iter() {
                        if k.is_integer() {
                            let zero = zero_bases.contains(b) || self.is_zero(*b);
                            if zero && k.is_negative() {
                                inverse_bases.insert(*b);
                            } else {
                                stack.push(*b);
                            }
                        } else {
                            let q = u32::try_from(k.denom().clone()).expect("root index out of range");
                            let entry = root_q.entry(*b).or_insert(1);
                            *entry = num_integer::lcm(*entry, q);
                            stack.push(*b);
                        }
                    }
                }
            }
        }
        // Root and inverse atoms are new nodes; make them now so all ids are known.
        let mut made: Vec<(ExprId, ExprId, u32)> = Vec::new();
        for (&b, &q) in &root_q {
            let r = self.pow(b, Q::frac(1, i64::from(q)));
            made.push((r, b, q));
        }
        let inverses: Vec<(ExprId, ExprId)> = inverse_bases
            .iter()
            .map(|&b| (self.pow(b, Q::int(-1)), b))
            .collect();
        let mut all: BTreeSet<ExprId> = plain;
        all.extend(made.iter().map(|m| m.0));
        all.extend(inverses.iter().map(|m| m.0));
        // The structural order, so that the variable order, hence the sign normalisation and
        // every result, is independent of id history.
        let mut vars: Vec<ExprId> = all.into_iter().collect();
        let ord = Order::new(self);
        vars.sort_by(|a, b| ord.cmp(*a, *b));
        let index: FxHashMap<ExprId, usize> = vars.iter().enumerate().map(|(i, &v)| (v, i)).collect();
        let mut roots = FxHashMap::default();
        let mut root_list = Vec::new();
        for &(r, b, q) in &made {
            let var = index[&r];
            roots.insert(b, Root { var, q });
            root_list.push((var, b, q));
        }
        let inverses = inverses.into_iter().map(|(r, b)| (b, index[&r])).collect();
        Atoms {
            vars,
            index,
            roots,
            inverses,
            root_list,
        }
    }
}

/// `num / den` (`den ≠ 0`) in this module's normal form: divided by their gcd, the denominator
/// normalised (integer coefficients with gcd one, positive leading coefficient), zero as `0 / 1`.
pub fn lowest_terms(num: Poly, den: Poly) -> (Poly, Poly) {
    if num.is_zero() {
        let n = num.nvars();
        return (num, Poly::one(n));
    }
    let g = num.gcd(&den);
    let (num, den) = if g.is_one() {
        (num, den)
    } else {
        (
            num.div_exact(&g).expect("gcd divides"),
            den.div_exact(&g).expect("gcd divides"),
        )
    };
    let c = den.num_content();
    if c.is_one() {
        (num, den)
    } else {
        let inv = c.recip();
        (num.scale(&inv), den.scale(&inv))
    }
}

impl Pool {
    /// `e` as numerator and denominator polynomials over `vars` (plain atoms in structural
    /// order, as `to_ratfun` orders them), in lowest terms; `None` when `e` has an atom that is
    /// not in `vars`.
    pub fn ratfun_over(&mut self, e: ExprId, vars: &[ExprId]) -> Option<(Poly, Poly)> {
        let r = self.to_ratfun(e);
        let map: Option<Vec<usize>> = r.vars.iter().map(|v| vars.iter().position(|w| w == v)).collect();
        let map = map?;
        Some((r.num.embed(&map, vars.len()), r.den.embed(&map, vars.len())))
    }

    /// Is `v` an atom of `to_ratfun` that is a plain variable (a symbol, π, a function or
    /// `atan2`), not a root or the inverse of a zero?
    pub fn is_plain_atom(&self, v: ExprId) -> bool {
        matches!(
            self.node(v),
            Node::Sym(_) | Node::Pi | Node::Func(..) | Node::Atan2(..)
        )
    }
}

/// Drop the variables that occur in neither polynomial.
fn compact(vars: Vec<ExprId>, num: Poly, den: Poly) -> RatFun {
    let (dn, dd) = (num.degrees(), den.degrees());
    let keep: Vec<usize> = (0..vars.len()).filter(|&i| dn[i] > 0 || dd[i] > 0).collect();
    if keep.len() == vars.len() {
        return RatFun { vars, num, den };
    }
    RatFun {
        vars: keep.iter().map(|&i| vars[i]).collect(),
        num: num.select_vars(&keep),
        den: den.select_vars(&keep),
    }
}

/// Pass two: the rational function of every node, memoised.
struct Conv<'a> {
    pool: &'a Pool,
    atoms: &'a Atoms,
    n: usize,
    /// `r^q → base` relations of the roots whose bases are polynomials.
    rels: Vec<(usize, u32, Poly)>,
    memo: FxHashMap<ExprId, Frac>,
}

impl<'a> Conv<'a> {
    fn new(pool: &'a Pool, atoms: &'a Atoms) -> Conv<'a> {
        Conv {
            pool,
            atoms,
            n: atoms.vars.len(),
            rels: Vec::new(),
            memo: FxHashMap::default(),
        }
    }

    /// The rational function of `e`, or the base of a zero raised to a negative power.
    fn run(&mut self, e: ExprId) -> Result<Frac, ExprId> {
        // Relations first, so that every polynomial is reduced from the start.
        for &(var, base, q) in &self.atoms.root_list {
            let (num, den) = self.convert(base)?;
            if let Some(d) = den.as_constant() {
                self.rels.push((var, q, num.scale(&d.recip())));
            }
        }
        // Earlier results may predate a relation; the relations only matter from here on.
        if !self.rels.is_empty() {
            self.memo.clear();
        }
        self.convert(e)
    }

    fn one(&self) -> Poly {
        Poly::one(self.n)
    }

    fn convert(&mut self, e: ExprId) -> Result<Frac, ExprId> {
        if let Some(&i) = self.atoms.index.get(&e) {
            return Ok((Poly::var(self.n, i), self.one()));
        }
        if let Some(f) = self.memo.get(&e) {
            return Ok(f.clone());
        }
        let pool = self.pool;
        let f = match pool.node(e) {
            Node::Num(q) => (Poly::constant(self.n, q.clone()), self.one()),
            Node::Add { constant, terms } => self.convert_add(constant, terms)?,
            Node::Mul { coeff, factors } => self.convert_mul(coeff, factors)?,
            Node::Sym(_) | Node::Pi | Node::Func(..) | Node::Atan2(..) => {
                unreachable!("atoms are collected before conversion")
            }
        };
        self.memo.insert(e, f.clone());
        Ok(f)
    }

    /// The rational function of a sum: the polynomial terms together, the others grouped by
    /// denominator.
    fn convert_add(&mut self, constant: &Q, terms: &[(ExprId, Q)]) -> Result<Frac, ExprId> {
        let mut poly_terms: Vec<(Mono, Q)> = Vec::new();
        if !constant.is_zero() {
            poly_terms.push((vec![0; self.n], constant.clone()));
        }
        // Numerators over equal denominators are summed before any gcd is taken.
        let mut buckets: BTreeMap<Poly, Vec<(Mono, Q)>> = BTreeMap::new();
        for (t, k) in terms.iter() {
            let (num, den) = self.convert(*t)?;
            let scaled = num.terms().iter().map(|(m, c)| (m.clone(), c * k));
            if den.is_one() {
                poly_terms.extend(scaled);
            } else {
                buckets.entry(den).or_default().extend(scaled);
            }
        }
        let mut acc = (self.reduce(Poly::from_terms(self.n, poly_terms)), self.one());
        for (den, num) in buckets {
            let f = self.normalize(Poly::from_terms(self.n, num), den);
            acc = self.add_frac(acc, f);
        }
        Ok(acc)
    }

    /// The rational function of a product: the atoms' powers as one monomial over another,
    /// times the other factors' rational functions.
    fn convert_mul(&mut self, coeff: &Q, factors: &[(ExprId, Q)]) -> Result<Frac, ExprId> {
        let pool = self.pool;
        let mut c = coeff.clone();
        let mut up = vec![0u32; self.n];
        let mut down = vec![0u32; self.n];
        let mut fracs: Vec<Frac> = Vec::new();
        for (b, k) in factors.iter() {
            if k.is_integer() {
                let k = k.to_i64().expect("integer exponent out of range");
                let mag = u32::try_from(k.unsigned_abs()).expect("exponent out of range");
                let slot = if k > 0 { &mut up } else { &mut down };
                let inverse = if k < 0 { self.atoms.inverses.get(b) } else { None };
                if let Some(&i) = self.atoms.index.get(b) {
                    slot[i] += mag;
                } else if let Some(&i) = inverse {
                    // b^k with b zero and k < 0 is (b^-1)^|k|.
                    up[i] += mag;
                } else if let Node::Num(q) = pool.node(*b) {
                    c *= &q.powi(k);
                } else {
                    let (num, den) = self.convert(*b)?;
                    if k < 0 && num.is_zero() {
                        return Err(*b);
                    }
                    fracs.push(self.pow_frac(num, den, k));
                }
            } else {
                let Root { var, q } = self.atoms.roots[b];
                let e = k * &Q::int(i64::from(q));
                let e = e.to_i64().expect("root exponent out of range");
                let mag = u32::try_from(e.unsigned_abs()).expect("exponent out of range");
                if e > 0 {
                    up[var] += mag;
                } else {
                    down[var] += mag;
                }
            }
        }
        for (u, d) in up.iter_mut().zip(down.iter_mut()) {
            let m = (*u).min(*d);
            *u -= m;
            *d -= m;
        }
        let num = self.reduce(Poly::monomial(self.n, up, c));
        let mut acc = (num, self.reduce(Poly::monomial(self.n, down, Q::one())));
        if !self.rels.is_empty() {
            acc = self.normalize(acc.0, acc.1);
        }
        for f in fracs {
            acc = self.mul_frac(acc, f);
        }
        Ok(acc)
    }

    /// `p` reduced by the root relations.
    fn reduce(&self, mut p: Poly) -> Poly {
        if self.rels.is_empty() {
            return p;
        }
        // Each replacement only has atoms of smaller bases, so this terminates.
        loop {
            let mut changed = false;
            for (var, q, repl) in &self.rels {
                if p.degree(*var) >= *q {
                    p = reduce_power(&p, *var, *q, repl);
                    changed = true;
                }
            }
            if !changed {
                return p;
            }
        }
    }

    /// `num / den` in lowest terms, the denominator normalised.
    fn normalize(&self, num: Poly, den: Poly) -> Frac {
        if num.is_zero() {
            return (num, self.one());
        }
        lowest_terms(self.reduce(num), self.reduce(den))
    }

    /// After a product: with root relations, reduce by them and cancel again (reduction can
    /// create common factors); without, the caller's fraction is already in lowest terms.
    fn settle(&self, num: Poly, den: Poly) -> Frac {
        if self.rels.is_empty() {
            (num, den)
        } else {
            self.normalize(num, den)
        }
    }

    /// Sum of two fractions in lowest terms (Henrici).
    fn add_frac(&self, (a, b): Frac, (c, d): Frac) -> Frac {
        if a.is_zero() {
            return (c, d);
        }
        if c.is_zero() {
            return (a, b);
        }
        if b == d {
            return self.normalize(a.add(&c), b);
        }
        if b.is_one() {
            return self.settle(a.mul(&d).add(&c), d);
        }
        if d.is_one() {
            return self.settle(a.add(&c.mul(&b)), b);
        }
        let g = b.gcd(&d);
        if g.is_one() {
            return self.settle(a.mul(&d).add(&c.mul(&b)), b.mul(&d));
        }
        let b1 = b.div_exact(&g).expect("gcd divides");
        let d1 = d.div_exact(&g).expect("gcd divides");
        let num = a.mul(&d1).add(&c.mul(&b1));
        let den = b1.mul(&d);
        if num.is_zero() {
            return (num, self.one());
        }
        let h = num.gcd(&g);
        if h.is_one() {
            self.settle(num, den)
        } else {
            let num = num.div_exact(&h).expect("gcd divides");
            let den = den.div_exact(&h).expect("gcd divides");
            self.settle(num, den)
        }
    }

    /// Product of two fractions in lowest terms, cancelling crosswise.
    fn mul_frac(&self, (a, b): Frac, (c, d): Frac) -> Frac {
        if a.is_zero() || c.is_zero() {
            return (Poly::zero(self.n), self.one());
        }
        let g1 = a.gcd(&d);
        let g2 = c.gcd(&b);
        let div = |x: &Poly, g: &Poly| {
            if g.is_one() {
                x.clone()
            } else {
                x.div_exact(g).expect("gcd divides")
            }
        };
        let num = div(&a, &g1).mul(&div(&c, &g2));
        let den = div(&b, &g2).mul(&div(&d, &g1));
        self.settle(num, den)
    }

    /// `(num / den)^k` for a fraction in lowest terms (`num ≠ 0` when `k < 0`).
    fn pow_frac(&self, num: Poly, den: Poly, k: i64) -> Frac {
        let m = u32::try_from(k.unsigned_abs()).expect("exponent out of range");
        let (num, den) = if k >= 0 {
            (num.pow(m), den.pow(m))
        } else {
            (den.pow(m), num.pow(m))
        };
        let c = den.num_content();
        let (num, den) = if c.is_one() {
            (num, den)
        } else {
            (num.scale(&c.recip()), den.scale(&c.recip()))
        };
        self.settle(num, den)
    }
}

#[cfg(test)]
mod tests;
