//! Steady-motion relations: one reduced equation solved for one rate with every acceleration
//! zero (`[steady.NAME]`; the thesis's steady turning rate, eq. 2.10).
//!
//! With `F = B̄ u + R − N̄` and the listed rates and inputs zero, the equation `F = 0` is a
//! polynomial in the unknown rate x: `c₀ + c₁ x + c₂ x² + …`. With `order = 1` the terms above
//! the first degree are dropped ("low yaw rate") and `x = −c₀ / c₁`; with `order = 2`, the two
//! roots of the quadratic. Coefficients of higher degree than `order` are kept in the result so
//! a reader sees what was dropped.

use crate::equations::Equations;
use crate::linear::{generalized_force, input_symbols};
use crate::system::System;
use expr::ExprId;

#[derive(Clone, Debug)]
pub struct SteadyRelation {
    pub name: String,
    pub source: String,
    /// The equation's coordinate and the unknown rate's name.
    pub equation: String,
    pub unknown: String,
    /// `c₀, c₁, …` of `F` in the unknown.
    pub coefficients: Vec<ExprId>,
    /// The solutions (one for order 1, two for order 2).
    pub solutions: Vec<ExprId>,
    pub order: u32,
}

pub fn steady_relations(sys: &mut System, eqs: &Equations) -> Vec<SteadyRelation> {
    let input_syms = input_symbols(sys, eqs);
    let force = generalized_force(sys, eqs, &input_syms);
    let mut out = Vec::new();
    for req in sys.steady.clone() {
        let row = eqs
            .independent
            .iter()
            .position(|c| *c == req.equation)
            .expect("independent");
        let zero = sys.pool.zero();
        let mut map: Vec<(ExprId, ExprId)> = req.zero.iter().map(|z| (*z, zero)).collect();
        // Input rates are zero in a steady motion.
        for &u in &input_syms {
            if let Some(ud) = sys.pool.as_sym(u).and_then(|s| sys.pool.existing_dt(s)) {
                let e = sys.pool.sym_expr(ud);
                map.push((e, zero));
            }
        }
        let f = sys.pool.subs(force[row], &map);
        let x = sys.sym_of(req.unknown);
        let terms = sys.pool.collect(f, &[x]);
        let deg = terms.iter().map(|(m, _, _)| m[0]).max().unwrap_or(0) as usize;
        let mut c = vec![zero; deg + 1];
        for (m, _, k) in terms {
            c[m[0] as usize] = sys.pool.cancel(k);
        }
        // The roots of the truncated polynomial (the same closed forms as the analysis's zeros).
        let keep = (req.order as usize + 1).min(c.len());
        let mut low = c[..keep].to_vec();
        while low.len() < 2 {
            low.push(zero);
        }
        let solutions = crate::analysis::small_roots(&mut sys.pool, &low).unwrap_or_default();
        out.push(SteadyRelation {
            name: req.name.clone(),
            source: req.source.clone(),
            equation: sys.coord(req.equation).name.clone(),
            unknown: sys.pool.to_text(req.unknown),
            coefficients: c,
            solutions,
            order: req.order,
        });
    }
    out
}
