//! Exact control-theoretic analysis of a linear model: characteristic polynomial,
//! controllability and observability matrices with their determinants (or ranks), transfer
//! functions as ratios of polynomials in `s` in lowest terms, symbolic zeros where the degree
//! allows, and the closed-loop characteristic polynomial for symbolic gains `k1 … kn`.
//!
//! Every entry is a rational function of the parameters in lowest terms (`Pool::cancel`).
//! Transfer-function numerators use the determinant lemma
//! `c adj(sI − A) b = det(sI − A + b c) − det(sI − A)`, so no polynomial in `s` is inverted.

use crate::linear::LinearModel;
use crate::system::System;
use expr::{ExprId, Matrix, SymId};

pub(crate) use crate::analysis_parts::{
    charpoly_low_first, coeffs_in, det_or_rank, fresh, krylov, small_roots, transfer_parts,
};
pub use crate::analysis_parts::{poly_in, Analysis, KnownFactors, Transfer};

/// Analyse one linear model: over common denominators (`crate::fraction_free`) when its
/// entries allow, else on expressions; both give the same expressions.
pub fn analyze(sys: &mut System, model: &LinearModel) -> Analysis {
    if let Some(a) = crate::fraction_free::analyze(sys, model) {
        return a;
    }
    analyze_by_expressions(sys, model)
}

/// Analyse one linear model on expressions, every intermediate put in lowest terms (`cancel`).
pub fn analyze_by_expressions(sys: &mut System, model: &LinearModel) -> Analysis {
    let s = fresh(sys, "s");
    let gains: Vec<SymId> = if model.b.cols == 1 {
        (1..=model.a.rows).map(|k| fresh(sys, &format!("k{k}"))).collect()
    } else {
        vec![]
    };
    let mut stages = crate::trace::Stages::new(sys);
    let pool = &mut sys.pool;
    let (a, b, c, d) = model.realization(pool);
    let charpoly = charpoly_low_first(pool, &a);
    stages.done("  characteristic polynomial", pool);
    let ctrb = krylov(pool, &a, &b);
    let (ctrb_det, ctrb_rank) = det_or_rank(pool, &ctrb);
    stages.done("  controllability", pool);
    let ot = krylov(pool, &a.transpose(), &c.transpose());
    let obsv = ot.transpose();
    let (obsv_det, obsv_rank) = if c.rows == 0 {
        (None, 0)
    } else {
        det_or_rank(pool, &obsv)
    };
    stages.done("  observability", pool);

    let mut transfer = transfer_functions(pool, model, [&a, &b, &c, &d], &charpoly, s);
    stages.done("  transfer functions", pool);
    let closed_loop = closed_loop(pool, &a, &b, &gains);
    stages.done("  closed loop", pool);
    // Display forms over the model's own factors (values unchanged).
    let kf = KnownFactors::of_realization(pool, &a, &b, &c);
    let charpoly: Vec<ExprId> = charpoly.iter().map(|x| kf.tidy(pool, *x)).collect();
    let ctrb = pool.mat_map(&ctrb, |p, x| kf.tidy(p, x));
    let obsv = pool.mat_map(&obsv, |p, x| kf.tidy(p, x));
    let ctrb_det = ctrb_det.map(|x| kf.tidy(pool, x));
    let obsv_det = obsv_det.map(|x| kf.tidy(pool, x));
    for t in transfer.iter_mut() {
        t.num = t.num.iter().map(|x| kf.tidy(pool, *x)).collect();
        t.den = t.den.iter().map(|x| kf.tidy(pool, *x)).collect();
        if let Some(z) = &t.zeros {
            t.zeros = Some(z.iter().map(|x| kf.tidy(pool, *x)).collect());
        }
    }
    let closed_loop = closed_loop.map(|c| c.iter().map(|x| kf.tidy(pool, *x)).collect::<Vec<_>>());
    stages.done("  display over known factors", pool);
    Analysis {
        model: model.name.clone(),
        s,
        a,
        b,
        c,
        d,
        charpoly,
        ctrb,
        ctrb_det,
        ctrb_rank,
        obsv,
        obsv_det,
        obsv_rank,
        transfer,
        gains,
        closed_loop,
        at_values: None,
    }
}

/// Every transfer function of the model, output by output and input by input (`mats`:
/// the realization `[A, B, C, D]`, `charpoly` its `det(sI − A)`).
fn transfer_functions(
    pool: &mut expr::Pool,
    model: &LinearModel,
    mats: [&Matrix; 4],
    charpoly: &[ExprId],
    s: SymId,
) -> Vec<Transfer> {
    let n = mats[0].rows;
    let mut transfer: Vec<Transfer> = Vec::new();
    for (o, oname) in model.outputs.iter().enumerate() {
        for (i, iname) in model.inputs.iter().enumerate() {
            let (numc, denc) = transfer_coeffs(pool, mats, charpoly, s, (o, i));
            let (zeros, h, cancelled) = transfer_parts(pool, s, n, &numc, &denc);
            transfer.push(Transfer {
                output: oname.clone(),
                input: iname.clone(),
                num: numc,
                den: denc,
                h,
                zeros,
                cancelled,
            });
        }
    }
    transfer
}

/// The coefficients in `s` of the numerator and the monic denominator of the transfer
/// function from input `i` to output `o`, in lowest terms (the determinant lemma).
fn transfer_coeffs(
    pool: &mut expr::Pool,
    mats: [&Matrix; 4],
    charpoly: &[ExprId],
    s: SymId,
    (o, i): (usize, usize),
) -> (Vec<ExprId>, Vec<ExprId>) {
    let [a, b, c, d] = mats;
    let n = a.rows;
    let bcol = b.select(&(0..n).collect::<Vec<_>>(), &[i]);
    let crow = c.select(&[o], &(0..n).collect::<Vec<_>>());
    let bc = pool.mat_mul(&bcol, &crow);
    let shifted = pool.mat_sub(a, &bc);
    let cp2 = charpoly_low_first(pool, &shifted);
    let dk = d.get(o, i);
    let num: Vec<ExprId> = (0..=n)
        .map(|k| {
            let diff = pool.sub(cp2[k], charpoly[k]);
            let dd = pool.mul2(dk, charpoly[k]);
            let t = pool.add2(diff, dd);
            pool.cancel(t)
        })
        .collect();
    let ne = poly_in(pool, &num, s);
    let de = poly_in(pool, charpoly, s);
    let h = pool.div(ne, de);
    let h = pool.cancel(h);
    let (hn, hd) = pool.num_den(h);
    let mut numc = coeffs_in(pool, hn, s);
    let mut denc = coeffs_in(pool, hd, s);
    // Monic denominator.
    let lead = *denc.last().unwrap();
    for x in numc.iter_mut().chain(denc.iter_mut()) {
        let q = pool.div(*x, lead);
        *x = pool.cancel(q);
    }
    if numc.iter().all(|x| pool.is_zero(*x)) {
        numc = vec![pool.zero()];
    }
    (numc, denc)
}

/// `det(sI − A + B K)` for the gain row `K = [k1 … kn]` of a single input, low order first;
/// `None` for any other number of inputs.
fn closed_loop(pool: &mut expr::Pool, a: &Matrix, b: &Matrix, gains: &[SymId]) -> Option<Vec<ExprId>> {
    let n = a.rows;
    if b.cols == 1 {
        let krow: Vec<ExprId> = gains.iter().map(|g| pool.sym_expr(*g)).collect();
        let k = Matrix::new(1, n, krow);
        let bk = pool.mat_mul(b, &k);
        let acl = pool.mat_sub(a, &bk);
        Some(charpoly_low_first(pool, &acl))
    } else {
        None
    }
}

/// The analysis of a model too large for exact analyses (derived in the DAG form): its
/// realisation only; `rollgen analyze` reports the numeric analyses at the parameter values.
pub fn numeric_only(sys: &mut System, model: &LinearModel) -> Analysis {
    let s = fresh(sys, "s");
    let pool = &mut sys.pool;
    let (a, b, c, d) = model.realization(pool);
    let empty = Matrix::zeros(pool, 0, 0);
    Analysis {
        model: model.name.clone(),
        s,
        a,
        b,
        c,
        d,
        charpoly: vec![],
        ctrb: empty.clone(),
        ctrb_det: None,
        ctrb_rank: 0,
        obsv: empty,
        obsv_det: None,
        obsv_rank: 0,
        transfer: vec![],
        gains: vec![],
        closed_loop: None,
        at_values: Some(
            "the model was derived in the DAG form: its exact analyses over the parameters are beyond the exact size budget, so they are taken numerically at the parameter values".to_string(),
        ),
    }
}
