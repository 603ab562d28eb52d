//! The exact analyses of [`crate::analysis`] over a common denominator: the matrices of the
//! linear model are brought to polynomial matrices over one denominator each (`A = N_A / d_A`),
//! the characteristic polynomials (Berkowitz), Krylov matrices and determinants are computed
//! division-free on polynomials, and a result is put in lowest terms once, at the end, by one
//! gcd against the known denominator (`det(sI − N/d) = Σ e_k(N) sᵏ / d^(n−k)`). The expression
//! path put every intermediate in lowest terms from its expression instead, which converted
//! the same fractions to polynomials again at every step.
//!
//! Same results, same expressions: every output is the rational function the expression path
//! computes, in the normal form of `expr::ratfun` over the same variables in the same
//! (structural) order, and is turned into an expression by the same `from_ratfun`; the display
//! forms divide out the same known factors. A test runs both paths on every shipped model in
//! one pool and compares the ids. Models whose entries have roots (or other atoms that carry
//! relations) go the expression way.

use crate::analysis_parts::{fresh, transfer_parts, Analysis, KnownFactors, Transfer};
use crate::linear::LinearModel;
use crate::system::System;
use expr::{lowest_terms, ExprId, Matrix, Poly, Pool, RatFun, Q};

/// A rational function over the analysis's variables, in lowest terms.
#[derive(Clone, Debug)]
struct Frac {
    num: Poly,
    den: Poly,
}

/// Which lines of a matrix share a denominator.
#[derive(Clone, Copy)]
enum Lines {
    Rows,
    Columns,
}

/// A matrix of polynomials over one denominator.
#[derive(Clone)]
struct PMat {
    rows: usize,
    cols: usize,
    data: Vec<Poly>,
    den: Poly,
}

impl PMat {
    fn get(&self, i: usize, j: usize) -> &Poly {
        &self.data[i * self.cols + j]
    }
}

/// The variables (every atom of the model's matrices, `s` and the gains, in structural
/// order) and the conversions.
struct Ctx {
    vars: Vec<ExprId>,
    nv: usize,
    /// `(i, j)` with `vars[i] = sin u`, `vars[j] = cos u`: the exact zero test reduces by
    /// `sin² u + cos² u = 1`, as `Pool::is_zero_exact` does.
    pairs: Vec<(usize, usize)>,
}

impl Ctx {
    fn zero(&self) -> Poly {
        Poly::zero(self.nv)
    }
    fn one(&self) -> Poly {
        Poly::one(self.nv)
    }
    fn var(&self, v: ExprId) -> Poly {
        let i = self.vars.iter().position(|w| *w == v).expect("variable listed");
        Poly::var(self.nv, i)
    }

    /// Is the polynomial `p` exactly zero (modulo the Pythagorean relations)?
    fn is_zero(&self, p: &Poly) -> bool {
        p.is_zero() || (!self.pairs.is_empty() && expr::reduce_pythagoras(p, &self.pairs).is_zero())
    }

    /// The rank of a polynomial matrix (row-major) over the rational functions, exactly. The
    /// matrix evaluated at a rational point (each `sin u`, `cos u` pair on the unit circle, so
    /// the Pythagorean relation holds there) has an exact rank `r` and a non-zero `r × r`
    /// minor, which is then non-zero as a polynomial: the rank is at least `r`. It is exactly
    /// `r` when every `(r+1) × (r+1)` minor bordering that one is exactly zero (the bordering
    /// theorem); `full_det` is the determinant of a square matrix if already known. An
    /// unlucky point (a bordering minor not zero) falls back to trying every minor.
    fn rank(&self, data: &[Poly], rows: usize, cols: usize, full_det: Option<&Poly>) -> usize {
        let k = rows.min(cols);
        if k == 0 {
            return 0;
        }
        let minor = |rs: &[usize], cs: &[usize]| -> Poly {
            if rs.len() == rows && cs.len() == cols {
                if let Some(d) = full_det {
                    return d.clone();
                }
            }
            let sub: Vec<Poly> = rs
                .iter()
                .flat_map(|r| cs.iter().map(move |c| data[r * cols + c].clone()))
                .collect();
            det(&sub, rs.len(), self.nv)
        };
        let by_minors = |hi: usize, lo: usize| -> usize {
            for r in (lo..=hi).rev() {
                for rs in expr::matrix::combinations(rows, r) {
                    for cs in expr::matrix::combinations(cols, r) {
                        if !self.is_zero(&minor(&rs, &cs)) {
                            return r;
                        }
                    }
                }
            }
            lo.saturating_sub(1)
        };
        let point = self.rational_point();
        let values: Vec<Q> = data.iter().map(|p| p.eval(&point)).collect();
        let (r, rs, cs) = exact_rank(values, rows, cols);
        if r == k {
            return r;
        }
        for i in (0..rows).filter(|i| !rs.contains(i)) {
            for j in (0..cols).filter(|j| !cs.contains(j)) {
                let mut rr = rs.clone();
                rr.push(i);
                rr.sort_unstable();
                let mut cc = cs.clone();
                cc.push(j);
                cc.sort_unstable();
                if !self.is_zero(&minor(&rr, &cc)) {
                    return by_minors(k, r + 1);
                }
            }
        }
        r
    }

    /// A rational point for the variables: distinct values, and for every `sin u`, `cos u`
    /// pair the point `(2t/(1+t²), (1−t²)/(1+t²))` of the unit circle.
    fn rational_point(&self) -> Vec<Q> {
        let mut p: Vec<Q> = (0..self.nv)
            .map(|i| Q::frac(2 * i as i64 + 3, i as i64 + 2))
            .collect();
        for (k, &(si, ci)) in self.pairs.iter().enumerate() {
            let t = Q::frac(1, k as i64 + 2);
            let t2 = &t * &t;
            let den = &Q::one() + &t2;
            p[si] = &(&Q::int(2) * &t) / &den;
            p[ci] = &(&Q::one() - &t2) / &den;
        }
        p
    }

    /// The determinant of a square matrix of fractions in lowest terms (row-major), and whether
    /// it is exactly zero: each column (or row) over the lcm of its denominators, the
    /// polynomial determinant over their product, then in lowest terms factor by factor.
    /// (Smaller than the Krylov numerators over `d_A^j`: the entries have cancelled first.)
    fn det_of_fracs(&self, fr: &[Frac], n: usize, lines: Lines) -> (Frac, bool) {
        let at = |line: usize, k: usize| match lines {
            Lines::Columns => k * n + line,
            Lines::Rows => line * n + k,
        };
        let mut data = vec![self.zero(); n * n];
        let mut dens = Vec::with_capacity(n);
        for line in 0..n {
            let mut l = self.one();
            for k in 0..n {
                let d = &fr[at(line, k)].den;
                if !d.is_one() && *d != l {
                    l = if l.is_one() { d.clone() } else { l.lcm(d) };
                }
            }
            for k in 0..n {
                let f = &fr[at(line, k)];
                data[at(line, k)] = if f.den == l {
                    f.num.clone()
                } else {
                    f.num.mul(&l.div_exact(&f.den).expect("lcm"))
                };
            }
            dens.push(l);
        }
        let d = det(&data, n, self.nv);
        let zero = self.is_zero(&d);
        let factors: Vec<&Poly> = dens.iter().collect();
        (self.frac_over(d, &factors), zero)
    }

    fn frac(&self, num: Poly, den: Poly) -> Frac {
        let (num, den) = lowest_terms(num, den);
        Frac { num, den }
    }

    /// `num / Π factors` in lowest terms with one gcd per factor instead of one against the
    /// product: `g = gcd(num, φ)`, `num /= g`, `φ /= g` in turn leaves `num` coprime to every
    /// `φ` (each `gcd(a/g, b/g) = 1`, and `num` only loses factors afterwards), then the
    /// denominator is normalised as `lowest_terms` does, so the result is the same normal form.
    fn frac_over(&self, mut num: Poly, factors: &[&Poly]) -> Frac {
        if num.is_zero() {
            return Frac { num, den: self.one() };
        }
        let mut den = self.one();
        for f in factors {
            if f.is_constant() {
                den = den.mul(f);
                continue;
            }
            // A factor that divides outright (the usual case for a power of d_A) needs no gcd.
            if let Some(q) = num.div_exact(f) {
                num = q;
                continue;
            }
            let g = num.gcd(f);
            if g.is_one() {
                den = den.mul(f);
            } else {
                num = num.div_exact(&g).expect("gcd divides");
                den = den.mul(&f.div_exact(&g).expect("gcd divides"));
            }
        }
        let c = den.num_content();
        if c.is_one() {
            Frac { num, den }
        } else {
            let inv = c.recip();
            Frac {
                num: num.scale(&inv),
                den: den.scale(&inv),
            }
        }
    }

    fn expr(&self, pool: &mut Pool, f: &Frac) -> ExprId {
        pool.from_ratfun(&RatFun {
            vars: self.vars.clone(),
            num: f.num.clone(),
            den: f.den.clone(),
        })
    }

    fn add(&self, a: &Frac, b: &Frac) -> Frac {
        if a.den == b.den {
            return self.frac(a.num.add(&b.num), a.den.clone());
        }
        self.frac(a.num.mul(&b.den).add(&b.num.mul(&a.den)), a.den.mul(&b.den))
    }
    fn sub(&self, a: &Frac, b: &Frac) -> Frac {
        let nb = Frac {
            num: b.num.neg(),
            den: b.den.clone(),
        };
        self.add(a, &nb)
    }
    fn mul(&self, a: &Frac, b: &Frac) -> Frac {
        self.frac(a.num.mul(&b.num), a.den.mul(&b.den))
    }

    /// A matrix of expressions over one denominator (the lcm of its entries' denominators).
    fn pmat(&self, pool: &mut Pool, m: &Matrix) -> PMat {
        let fr: Vec<(Poly, Poly)> = m
            .data
            .iter()
            .map(|e| pool.ratfun_over(*e, &self.vars).expect("atoms collected"))
            .collect();
        let mut den = self.one();
        for (_, d) in &fr {
            if !d.is_one() && *d != den {
                den = if den.is_one() { d.clone() } else { den.lcm(d) };
            }
        }
        let data = fr
            .into_iter()
            .map(|(n, d)| {
                if d == den {
                    n
                } else {
                    n.mul(&den.div_exact(&d).expect("lcm is a multiple"))
                }
            })
            .collect();
        PMat {
            rows: m.rows,
            cols: m.cols,
            data,
            den,
        }
    }

    /// `det(sI − M)` of `M = N / d`, low order first, in lowest terms.
    fn charpoly(&self, m: &PMat) -> Vec<Frac> {
        let e = berkowitz(self, m);
        let n = m.rows;
        e.into_iter()
            .enumerate()
            .map(|(k, ek)| self.frac_over(ek, &vec![&m.den; n - k]))
            .collect()
    }
}

/// The exact rank of a row-major rational matrix by Gaussian elimination, with the rows and
/// columns of a non-zero maximal minor.
fn exact_rank(mut a: Vec<Q>, rows: usize, cols: usize) -> (usize, Vec<usize>, Vec<usize>) {
    let mut row_of: Vec<usize> = (0..rows).collect();
    let (mut rs, mut cs) = (Vec::new(), Vec::new());
    let mut r = 0;
    for c in 0..cols {
        let Some(p) = (r..rows).find(|&i| !a[i * cols + c].is_zero()) else {
            continue;
        };
        if p != r {
            for j in 0..cols {
                a.swap(p * cols + j, r * cols + j);
            }
            row_of.swap(p, r);
        }
        let piv = a[r * cols + c].clone();
        for i in r + 1..rows {
            if a[i * cols + c].is_zero() {
                continue;
            }
            let f = &a[i * cols + c] / &piv;
            for j in c..cols {
                let v = &f * &a[r * cols + j];
                a[i * cols + j] = &a[i * cols + j] - &v;
            }
        }
        rs.push(row_of[r]);
        cs.push(c);
        r += 1;
        if r == rows {
            break;
        }
    }
    rs.sort_unstable();
    (r, rs, cs)
}

/// The row vector `v A` (the numerators; `A`'s denominator is the caller's).
fn vec_mat(v: &[Poly], a: &PMat, nv: usize) -> Vec<Poly> {
    (0..a.cols)
        .map(|col| {
            let mut acc = Poly::zero(nv);
            for (k, x) in v.iter().enumerate() {
                let akc = a.get(k, col);
                if !x.is_zero() && !akc.is_zero() {
                    acc = acc.add(&x.mul(akc));
                }
            }
            acc
        })
        .collect()
}

fn mat_vec(a: &PMat, v: &[Poly], nv: usize) -> Vec<Poly> {
    (0..a.rows)
        .map(|i| {
            let mut acc = Poly::zero(nv);
            for (j, x) in v.iter().enumerate() {
                let aij = a.get(i, j);
                if !aij.is_zero() && !x.is_zero() {
                    acc = acc.add(&aij.mul(x));
                }
            }
            acc
        })
        .collect()
}

/// The coefficients of `det(sI − N)`, low order first (the last is one), division-free:
/// Berkowitz's algorithm as in `Pool::charpoly`.
fn berkowitz(cx: &Ctx, a: &PMat) -> Vec<Poly> {
    let n = a.rows;
    if n == 0 {
        return vec![cx.one()];
    }
    let nv = cx.nv;
    let mut vect = vec![cx.one(), a.get(0, 0).neg()];
    for r in 1..n {
        let sub = PMat {
            rows: r,
            cols: r,
            data: (0..r)
                .flat_map(|i| (0..r).map(move |j| (i, j)))
                .map(|(i, j)| a.get(i, j).clone())
                .collect(),
            den: cx.one(),
        };
        let row: Vec<Poly> = (0..r).map(|j| a.get(r, j).clone()).collect();
        let mut colv: Vec<Poly> = (0..r).map(|i| a.get(i, r).clone()).collect();
        let mut t = vec![cx.one(), a.get(r, r).neg()];
        for k in 0..r {
            if k > 0 {
                colv = mat_vec(&sub, &colv, nv);
            }
            let mut rc = Poly::zero(nv);
            for (x, y) in row.iter().zip(&colv) {
                if !x.is_zero() && !y.is_zero() {
                    rc = rc.add(&x.mul(y));
                }
            }
            t.push(rc.neg());
        }
        let mut next = Vec::with_capacity(r + 2);
        for i in 0..r + 2 {
            let mut acc = Poly::zero(nv);
            for (j, v) in vect.iter().enumerate() {
                if j <= i && !t[i - j].is_zero() && !v.is_zero() {
                    acc = acc.add(&t[i - j].mul(v));
                }
            }
            next.push(acc);
        }
        vect = next;
    }
    vect.reverse();
    vect
}

/// The determinant of a square polynomial matrix (row-major, `n × n`): Laplace expansion
/// along the rows with the minors memoised by their column sets.
fn det(data: &[Poly], n: usize, nv: usize) -> Poly {
    fn go(
        data: &[Poly],
        n: usize,
        nv: usize,
        mask: u32,
        memo: &mut std::collections::HashMap<u32, Poly>,
    ) -> Poly {
        if mask == 0 {
            return Poly::one(nv);
        }
        if let Some(v) = memo.get(&mask) {
            return v.clone();
        }
        let row = n - mask.count_ones() as usize;
        let mut acc = Poly::zero(nv);
        let mut positive = true;
        for j in 0..n {
            if mask & (1 << j) == 0 {
                continue;
            }
            let e = &data[row * n + j];
            if !e.is_zero() {
                let sub = go(data, n, nv, mask & !(1 << j), memo);
                if !sub.is_zero() {
                    let t = e.mul(&sub);
                    acc = if positive { acc.add(&t) } else { acc.sub(&t) };
                }
            }
            positive = !positive;
        }
        memo.insert(mask, acc.clone());
        acc
    }
    assert!(n <= 20, "det is for small matrices");
    go(data, n, nv, (1u32 << n) - 1, &mut Default::default())
}

/// `a − u v` for a column `u` (over `du`) and a row `v` (over `dv`), over one denominator.
fn minus_outer(a: &PMat, u: &[Poly], du: &Poly, v: &[Poly], dv: &Poly) -> PMat {
    let duv = du.mul(dv);
    let den = if a.den == duv {
        a.den.clone()
    } else {
        a.den.lcm(&duv)
    };
    let fa = den.div_exact(&a.den).expect("lcm");
    let fuv = den.div_exact(&duv).expect("lcm");
    let mut data = Vec::with_capacity(a.rows * a.cols);
    for i in 0..a.rows {
        for j in 0..a.cols {
            let x = a.get(i, j).mul(&fa);
            let y = u[i].mul(&v[j]);
            data.push(if y.is_zero() { x } else { x.sub(&y.mul(&fuv)) });
        }
    }
    PMat {
        rows: a.rows,
        cols: a.cols,
        data,
        den,
    }
}

/// The analysis of `analysis::analyze`, over common denominators; `None` when an
/// entry has an atom with relations (a root), which the expression path handles.
pub(crate) fn analyze(sys: &mut System, model: &LinearModel) -> Option<Analysis> {
    let s = fresh(sys, "s");
    let gains: Vec<expr::SymId> = if model.b.cols == 1 {
        (1..=model.a.rows).map(|k| fresh(sys, &format!("k{k}"))).collect()
    } else {
        vec![]
    };
    let mut stages = crate::trace::Stages::new(sys);
    let pool = &mut sys.pool;
    let (a, b, c, d) = model.realization(pool);
    let n = a.rows;
    let (cx, s_var) = variables(pool, [&a, &b, &c, &d], s, &gains)?;

    let am = cx.pmat(pool, &a);
    let bm = cx.pmat(pool, &b);
    let cm = cx.pmat(pool, &c);
    let charpoly = cx.charpoly(&am);
    stages.done("  characteristic polynomial (fraction-free)", pool);

    let m = b.cols;
    let (ctrb_fr, ctrb_det, ctrb_rank) = controllability(&cx, &am, &bm, n, m);
    stages.done("  controllability (fraction-free)", pool);

    let (obsv, obsv_fr, obsv_det, obsv_rank) = observability(&cx, &am, &cm, n, c.rows);
    stages.done("  observability (fraction-free)", pool);

    let tin = TransferIn {
        cx: &cx,
        am: &am,
        bm: &bm,
        cm: &cm,
        d: &d,
        charpoly: &charpoly,
        s,
        s_var,
        n,
    };
    let transfer = tin.all(pool, model);
    stages.done("  transfer functions (fraction-free)", pool);

    let closed_loop = if b.cols == 1 {
        let k: Vec<Poly> = gains.iter().map(|g| cx.var(pool.sym_expr(*g))).collect();
        let u: Vec<Poly> = (0..n).map(|r| bm.get(r, 0).clone()).collect();
        let acl = minus_outer(&am, &u, &bm.den, &k, &cx.one());
        Some(cx.charpoly(&acl))
    } else {
        None
    };
    stages.done("  closed loop (fraction-free)", pool);

    let exact = Exact {
        charpoly,
        ctrb_fr,
        ctrb_det,
        ctrb_rank,
        obsv,
        obsv_fr,
        obsv_det,
        obsv_rank,
        transfer,
        closed_loop,
    };
    let head = Head {
        model: model.name.clone(),
        s,
        a,
        b,
        c,
        d,
        gains,
    };
    let analysis = display(pool, &cx, head, exact);
    stages.done("  display over known factors (fraction-free)", pool);
    Some(analysis)
}

/// The variables of the analysis (every atom of the entries of `[a, b, c, d]`, `s` and the
/// gains, in structural order) and the index of `s`; `None` when an atom carries relations.
fn variables(
    pool: &mut Pool,
    mats: [&Matrix; 4],
    s: expr::SymId,
    gains: &[expr::SymId],
) -> Option<(Ctx, usize)> {
    let [a, b, c, d] = mats;
    // The variables: every atom of the entries, s and the gains, in structural order.
    let mut vars: Vec<ExprId> = Vec::new();
    for e in a.data.iter().chain(&b.data).chain(&c.data).chain(&d.data) {
        for v in pool.to_ratfun(*e).vars {
            // Roots carry relations and sines or cosines of compound angles expand in the
            // exact zero test: those models go the expression way.
            let plain = match pool.node(v) {
                expr::Node::Func(expr::Func::Sin | expr::Func::Cos, u) => {
                    matches!(pool.node(*u), expr::Node::Sym(_))
                }
                expr::Node::Func(expr::Func::Tan, _) => false,
                _ => pool.is_plain_atom(v),
            };
            if !plain {
                return None;
            }
            if !vars.contains(&v) {
                vars.push(v);
            }
        }
    }
    let se = pool.sym_expr(s);
    for v in std::iter::once(se).chain(gains.iter().map(|g| pool.sym_expr(*g))) {
        if !vars.contains(&v) {
            vars.push(v);
        }
    }
    vars.sort_by(|x, y| pool.cmp_structural(*x, *y));
    let s_var = vars.iter().position(|v| *v == se).expect("s listed");
    let pairs = pool.sin_cos_pairs(&vars);
    let cx = Ctx {
        nv: vars.len(),
        vars,
        pairs,
    };
    Some((cx, s_var))
}

/// The controllability matrix `[B, A B, …]` (`n × n m`, row-major) as fractions, its
/// determinant for one input, and its rank.
fn controllability(cx: &Ctx, am: &PMat, bm: &PMat, n: usize, m: usize) -> (Vec<Frac>, Option<Frac>, usize) {
    let nv = cx.nv;
    // Controllability: the blocks A^j B = N_A^j N_B / (d_A^j d_B).
    let mut ctrb_fr: Vec<Option<Frac>> = vec![None; n * n * m];
    let mut cur: Vec<Poly> = bm.data.clone();
    let mut kblocks: Vec<Vec<Poly>> = Vec::new();
    for j in 0..n {
        if j > 0 {
            let mut next = vec![cx.zero(); n * m];
            for col in 0..m {
                let v: Vec<Poly> = (0..n).map(|i| cur[i * m + col].clone()).collect();
                for (i, x) in mat_vec(am, &v, nv).into_iter().enumerate() {
                    next[i * m + col] = x;
                }
            }
            cur = next;
        }
        // Over d_B d_A^j.
        let mut factors = vec![&bm.den];
        factors.extend(std::iter::repeat(&am.den).take(j));
        for i in 0..n {
            for col in 0..m {
                ctrb_fr[i * (n * m) + j * m + col] = Some(cx.frac_over(cur[i * m + col].clone(), &factors));
            }
        }
        kblocks.push(cur.clone());
    }
    let ctrb_fr: Vec<Frac> = ctrb_fr.into_iter().map(|f| f.expect("filled")).collect();
    // The Krylov numerators side by side: column j m + col of the controllability matrix over
    // its non-zero denominator, so the same rank and the determinant over Π d_A^j d_B.
    let k: Vec<Poly> = (0..n)
        .flat_map(|i| {
            kblocks
                .iter()
                .flat_map(move |blk| (0..m).map(move |col| blk[i * m + col].clone()))
        })
        .collect();
    let (ctrb_det, ctrb_rank) = if m == 1 {
        let (f, zero) = cx.det_of_fracs(&ctrb_fr, n, Lines::Columns);
        (Some(f), if zero { cx.rank(&k, n, n, None) } else { n })
    } else {
        (None, cx.rank(&k, n, n * m, None))
    };
    (ctrb_fr, ctrb_det, ctrb_rank)
}

/// The observability matrix `[C; C A; …]` of `p` outputs: its shape, its entries as
/// fractions (row-major), its determinant for one output, and its rank.
fn observability(
    cx: &Ctx,
    am: &PMat,
    cm: &PMat,
    n: usize,
    p: usize,
) -> ((usize, usize), Vec<Frac>, Option<Frac>, usize) {
    let nv = cx.nv;
    // Observability: the blocks C A^j = N_C N_A^j / (d_C d_A^j).
    if p == 0 {
        ((0, n), vec![], None, 0)
    } else {
        let mut rows: Vec<Vec<Poly>> = (0..p)
            .map(|o| (0..n).map(|j| cm.get(o, j).clone()).collect())
            .collect();
        let mut fr: Vec<Frac> = Vec::with_capacity(n * p * n);
        let mut polys: Vec<Poly> = Vec::new();
        for j in 0..n {
            if j > 0 {
                // r ← r N_A
                rows = rows.iter().map(|r| vec_mat(r, am, nv)).collect();
            }
            let mut factors = vec![&cm.den];
            factors.extend(std::iter::repeat(&am.den).take(j));
            for r in &rows {
                fr.extend(r.iter().map(|x| cx.frac_over(x.clone(), &factors)));
                polys.extend(r.iter().cloned());
            }
        }
        let obsv = (n * p, n);
        if p == 1 {
            let (f, zero) = cx.det_of_fracs(&fr, n, Lines::Rows);
            let r = if zero { cx.rank(&polys, n, n, None) } else { n };
            (obsv, fr, Some(f), r)
        } else {
            let r = cx.rank(&polys, n * p, n, None);
            (obsv, fr, None, r)
        }
    }
}

/// A transfer function over the fractions, before its display form.
struct TransferFr {
    output: String,
    input: String,
    num: Vec<Frac>,
    den: Vec<Frac>,
    h: ExprId,
    zeros: Option<Vec<ExprId>>,
    cancelled: usize,
}

/// What the transfer functions are computed from: the realization over its denominators
/// and its characteristic polynomial.
struct TransferIn<'a> {
    cx: &'a Ctx,
    am: &'a PMat,
    bm: &'a PMat,
    cm: &'a PMat,
    d: &'a Matrix,
    charpoly: &'a [Frac],
    s: expr::SymId,
    s_var: usize,
    n: usize,
}

impl TransferIn<'_> {
    /// Every transfer function, output by output and input by input.
    fn all(&self, pool: &mut Pool, model: &LinearModel) -> Vec<TransferFr> {
        // Transfer functions by the determinant lemma, then in lowest terms in s and the
        // parameters, the denominator monic.
        let mut transfer: Vec<TransferFr> = Vec::new();
        for (o, oname) in model.outputs.iter().enumerate() {
            for (i, iname) in model.inputs.iter().enumerate() {
                transfer.push(self.one(pool, o, i, oname, iname));
            }
        }
        transfer
    }

    /// The transfer function from input `i` to output `o`.
    fn one(&self, pool: &mut Pool, o: usize, i: usize, oname: &str, iname: &str) -> TransferFr {
        let (cx, n) = (self.cx, self.n);
        let u: Vec<Poly> = (0..n).map(|r| self.bm.get(r, i).clone()).collect();
        let v: Vec<Poly> = (0..n).map(|col| self.cm.get(o, col).clone()).collect();
        let shifted = minus_outer(self.am, &u, &self.bm.den, &v, &self.cm.den);
        let cp2 = cx.charpoly(&shifted);
        let (dn, dd) = pool
            .ratfun_over(self.d.get(o, i), &cx.vars)
            .expect("atoms collected");
        let dk = cx.frac(dn, dd);
        let num: Vec<Frac> = (0..=n)
            .map(|k| {
                let diff = cx.sub(&cp2[k], &self.charpoly[k]);
                let dd = cx.mul(&dk, &self.charpoly[k]);
                cx.add(&diff, &dd)
            })
            .collect();
        let (numc, denc) = self.lowest(&num);
        let numc_e: Vec<ExprId> = numc.iter().map(|f| cx.expr(pool, f)).collect();
        let denc_e: Vec<ExprId> = denc.iter().map(|f| cx.expr(pool, f)).collect();
        let (zeros, h, cancelled) = transfer_parts(pool, self.s, n, &numc_e, &denc_e);
        TransferFr {
            output: oname.to_string(),
            input: iname.to_string(),
            num: numc,
            den: denc,
            h,
            zeros,
            cancelled,
        }
    }

    /// `Σ num_k s^k / Σ charpoly_k s^k` in lowest terms in `s` and the parameters: the
    /// coefficients in `s` of the numerator and of the (monic) denominator.
    fn lowest(&self, num: &[Frac]) -> (Vec<Frac>, Vec<Frac>) {
        let (cx, nv, s_var) = (self.cx, self.cx.nv, self.s_var);
        // Σ num_k s^k and Σ charpoly_k s^k over their common denominators.
        let over = |fs: &[Frac]| -> (Poly, Poly) {
            let mut l = cx.one();
            for f in fs {
                if !f.den.is_one() && f.den != l {
                    l = if l.is_one() { f.den.clone() } else { l.lcm(&f.den) };
                }
            }
            let mut acc = cx.zero();
            for (k, f) in fs.iter().enumerate() {
                if f.num.is_zero() {
                    continue;
                }
                let scale = l.div_exact(&f.den).expect("lcm");
                let mut sk = vec![0u32; nv];
                sk[s_var] = k as u32;
                acc = acc.add(&f.num.mul(&scale).mul_term(&sk, &expr::Q::one()));
            }
            (acc, l)
        };
        let (nn, ln) = over(num);
        let (dd, ld) = over(self.charpoly);
        let (hn, hd) = lowest_terms(nn.mul(&ld), dd.mul(&ln));
        let coeffs = |p: &Poly| -> Vec<Poly> {
            let mut v = p.coeffs_in(s_var);
            while v.len() > 1 && v.last().is_some_and(|x| x.is_zero()) {
                v.pop();
            }
            v
        };
        let numc = coeffs(&hn);
        let denc = coeffs(&hd);
        let lead = denc.last().expect("non-empty").clone();
        let mut numc: Vec<Frac> = numc.into_iter().map(|x| cx.frac(x, lead.clone())).collect();
        let denc: Vec<Frac> = denc.into_iter().map(|x| cx.frac(x, lead.clone())).collect();
        if numc.iter().all(|x| x.num.is_zero()) {
            numc = vec![Frac {
                num: cx.zero(),
                den: cx.one(),
            }];
        }
        (numc, denc)
    }
}

/// The exact results over the fractions, before their display forms.
struct Exact {
    charpoly: Vec<Frac>,
    ctrb_fr: Vec<Frac>,
    ctrb_det: Option<Frac>,
    ctrb_rank: usize,
    obsv: (usize, usize),
    obsv_fr: Vec<Frac>,
    obsv_det: Option<Frac>,
    obsv_rank: usize,
    transfer: Vec<TransferFr>,
    closed_loop: Option<Vec<Frac>>,
}

/// The model's name, symbols and realization, carried into the analysis unchanged.
struct Head {
    model: String,
    s: expr::SymId,
    a: Matrix,
    b: Matrix,
    c: Matrix,
    d: Matrix,
    gains: Vec<expr::SymId>,
}

/// The analysis with every result in its display form over the model's own factors.
fn display(pool: &mut Pool, cx: &Ctx, head: Head, ex: Exact) -> Analysis {
    let Head {
        model,
        s,
        a,
        b,
        c,
        d,
        gains,
    } = head;
    let (n, m) = (a.rows, b.cols);
    // Display forms over the model's own factors (values unchanged), as the expression path.
    let kf = KnownFactors::of_realization(pool, &a, &b, &c);
    let basis: Vec<(ExprId, Poly)> = kf
        .basis()
        .iter()
        .map(|&f| (f, pool.ratfun_over(f, &cx.vars).expect("atoms of the entries").0))
        .collect();
    let tidy = |pool: &mut Pool, f: &Frac| tidy_frac(pool, cx, &basis, f);
    let charpoly_e: Vec<ExprId> = ex.charpoly.iter().map(|f| tidy(pool, f)).collect();
    let ctrb = Matrix::new(n, n * m, ex.ctrb_fr.iter().map(|f| tidy(pool, f)).collect());
    let obsv = Matrix::new(
        ex.obsv.0,
        ex.obsv.1,
        ex.obsv_fr.iter().map(|f| tidy(pool, f)).collect(),
    );
    let ctrb_det = ex.ctrb_det.map(|f| tidy(pool, &f));
    let obsv_det = ex.obsv_det.map(|f| tidy(pool, &f));
    let transfer: Vec<Transfer> = ex
        .transfer
        .into_iter()
        .map(|t| Transfer {
            num: t.num.iter().map(|f| tidy(pool, f)).collect(),
            den: t.den.iter().map(|f| tidy(pool, f)).collect(),
            zeros: t.zeros.map(|z| z.iter().map(|x| kf.tidy(pool, *x)).collect()),
            output: t.output,
            input: t.input,
            h: t.h,
            cancelled: t.cancelled,
        })
        .collect();
    let closed_loop = ex
        .closed_loop
        .map(|c| c.iter().map(|f| tidy(pool, f)).collect::<Vec<_>>());
    Analysis {
        model,
        s,
        a,
        b,
        c,
        d,
        charpoly: charpoly_e,
        ctrb,
        ctrb_det,
        ctrb_rank: ex.ctrb_rank,
        obsv,
        obsv_det,
        obsv_rank: ex.obsv_rank,
        transfer,
        gains,
        closed_loop,
        at_values: None,
    }
}

/// `KnownFactors::tidy` of the expression of `f`, with the divisions by the known factors
/// taken on the polynomials.
fn tidy_frac(pool: &mut Pool, cx: &Ctx, basis: &[(ExprId, Poly)], f: &Frac) -> ExprId {
    // A number (zero included) is its own display form.
    if f.num.is_constant() && f.den.is_constant() {
        return cx.expr(pool, f);
    }
    let split = |mut p: Poly| -> (Poly, Vec<(ExprId, i64)>) {
        let mut found = Vec::new();
        if p.is_constant() {
            return (p, found);
        }
        for (fe, fp) in basis {
            let mut k = 0;
            while let Some(q) = p.div_exact(fp) {
                if q.is_zero() {
                    break;
                }
                p = q;
                k += 1;
            }
            if k > 0 {
                found.push((*fe, k));
            }
        }
        (p, found)
    };
    let (rn, fnum) = split(f.num.clone());
    let (rd, fden) = split(f.den.clone());
    if fnum.is_empty() && fden.is_empty() {
        let e = cx.expr(pool, f);
        return pool.factor_common(e);
    }
    let rn = pool.poly_expr(&rn, &cx.vars);
    let rd = pool.poly_expr(&rd, &cx.vars);
    let mut top = vec![pool.factor_common(rn)];
    for (f, k) in fnum {
        top.push(pool.powi(f, k));
    }
    let mut bottom = vec![pool.factor_common(rd)];
    for (f, k) in fden {
        bottom.push(pool.powi(f, k));
    }
    let t = pool.mul(&top);
    let b = pool.mul(&bottom);
    pool.div(t, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both paths on every linear model of every shipped spec (except those in the DAG form,
    /// which have numeric analyses only), in one pool: the expression path first, then this
    /// one must find the very same expressions (equal ids) and ranks.
    #[test]
    fn fraction_free_analysis_is_the_expression_analysis() {
        let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../model-specs");
        let specs = crate::toml_files(&dir).unwrap();
        let mut compared = 0;
        for path in specs {
            let (mut sys, eqs) = crate::derive_file(&path).unwrap();
            if sys.form == crate::form::Form::Dag {
                continue;
            }
            let lin = crate::linear::linearize(&mut sys, &eqs).unwrap();
            for m in &lin.models {
                let old = crate::analysis::analyze_by_expressions(&mut sys, m);
                let new = analyze(&mut sys, m)
                    .unwrap_or_else(|| panic!("{}: {} not fraction-free", path.display(), m.name));
                let what = format!("{} / {}", path.display(), m.name);
                assert_eq!(old.charpoly, new.charpoly, "{what}: charpoly");
                assert_eq!(old.ctrb.data, new.ctrb.data, "{what}: ctrb");
                assert_eq!((old.ctrb.rows, old.ctrb.cols), (new.ctrb.rows, new.ctrb.cols));
                assert_eq!(old.ctrb_det, new.ctrb_det, "{what}: ctrb det");
                assert_eq!(old.ctrb_rank, new.ctrb_rank, "{what}: ctrb rank");
                assert_eq!(old.obsv.data, new.obsv.data, "{what}: obsv");
                assert_eq!((old.obsv.rows, old.obsv.cols), (new.obsv.rows, new.obsv.cols));
                assert_eq!(old.obsv_det, new.obsv_det, "{what}: obsv det");
                assert_eq!(old.obsv_rank, new.obsv_rank, "{what}: obsv rank");
                assert_eq!(old.closed_loop, new.closed_loop, "{what}: closed loop");
                assert_eq!(old.transfer.len(), new.transfer.len());
                for (a, b) in old.transfer.iter().zip(&new.transfer) {
                    assert_eq!((&a.output, &a.input), (&b.output, &b.input));
                    assert_eq!(
                        a.num, b.num,
                        "{what}: transfer numerator {} / {}",
                        a.output, a.input
                    );
                    assert_eq!(a.den, b.den, "{what}: transfer denominator");
                    assert_eq!(a.h, b.h, "{what}: H(s)");
                    assert_eq!(a.zeros, b.zeros, "{what}: zeros");
                    assert_eq!(a.cancelled, b.cancelled);
                }
                compared += 1;
            }
        }
        assert!(compared >= 20, "only {compared} models compared");
    }

    /// The exact rank over the rational functions where the controllability matrix is
    /// singular, against the expression path's minors: a rank-deficient matrix, a generic
    /// one and a zero one, with a sin/cos pair whose Pythagorean relation makes a minor vanish.
    #[test]
    fn exact_rank_by_a_rational_point_and_bordering_minors() {
        let mut pool = Pool::new();
        let rows = [
            ["a", "b", "a + b"],
            ["a*c", "b*c", "(a + b)*c"],
            ["1", "c", "1 + c"],
        ];
        let m: Vec<ExprId> = rows.iter().flatten().map(|t| pool.parse(t).unwrap()).collect();
        let mut vars: Vec<ExprId> = ["a", "b", "c"].iter().map(|t| pool.parse(t).unwrap()).collect();
        vars.sort_by(|x, y| pool.cmp_structural(*x, *y));
        let cx = Ctx {
            nv: 3,
            vars: vars.clone(),
            pairs: vec![],
        };
        let polys: Vec<Poly> = m.iter().map(|e| pool.ratfun_over(*e, &vars).unwrap().0).collect();
        let expr_rank = pool.rank(&Matrix::new(3, 3, m.clone()));
        assert_eq!(expr_rank, 2);
        assert_eq!(cx.rank(&polys, 3, 3, None), 2);
        let zero = vec![Poly::zero(3); 6];
        assert_eq!(cx.rank(&zero, 2, 3, None), 0);
        // sin² x and 1 − cos² x are equal: [[sin² x, 1], [1 − cos² x, 1]] has rank 1.
        let entries = ["sin(x)^2", "1", "1 - cos(x)^2", "1"];
        let e: Vec<ExprId> = entries.iter().map(|t| pool.parse(t).unwrap()).collect();
        let (s, c) = (pool.parse("sin(x)").unwrap(), pool.parse("cos(x)").unwrap());
        let mut vars = vec![s, c];
        vars.sort_by(|x, y| pool.cmp_structural(*x, *y));
        let pairs = pool.sin_cos_pairs(&vars);
        assert_eq!(pairs.len(), 1);
        let cx = Ctx {
            nv: 2,
            vars: vars.clone(),
            pairs,
        };
        let polys: Vec<Poly> = e.iter().map(|x| pool.ratfun_over(*x, &vars).unwrap().0).collect();
        assert_eq!(pool.rank(&Matrix::new(2, 2, e)), 1);
        assert_eq!(cx.rank(&polys, 2, 2, None), 1);
    }
}
