//! Common-subexpression elimination over a set of outputs, for the code generator, and
//! operation counts for `rollgen derive --stats`.
//!
//! Hash-consing already shares equal subexpressions; CSE decides which shared nodes become
//! named temporaries: every non-leaf node used by two or more parents (or by an output and a
//! parent), and every sine or cosine, so each is computed once. Temporaries come in increasing
//! id order, which is a topological order (children have smaller ids).

use crate::pool::{ExprId, Func, Node, Pool};

/// The temporaries and outputs of a straight-line program.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Cse {
    /// Nodes to compute once, in evaluation order.
    pub temps: Vec<ExprId>,
    /// The outputs as given.
    pub outputs: Vec<ExprId>,
}

/// Arithmetic operation counts of a straight-line program.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    pub adds: usize,
    pub muls: usize,
    pub divs: usize,
    pub funcs: usize,
    pub pows: usize,
}

impl OpCount {
    pub fn total(&self) -> usize {
        self.adds + self.muls + self.divs + self.funcs + self.pows
    }
}

impl std::fmt::Display for OpCount {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ops ({} add, {} mul, {} div, {} fn, {} pow)",
            self.total(),
            self.adds,
            self.muls,
            self.divs,
            self.funcs,
            self.pows
        )
    }
}

impl Cse {
    /// Is `e` a temporary? Returns its index.
    pub fn temp_index(&self, e: ExprId) -> Option<usize> {
        self.temps.binary_search(&e).ok()
    }
}

impl Pool {
    /// Choose temporaries for the given outputs.
    pub fn cse(&self, outputs: &[ExprId]) -> Cse {
        let n = outputs.iter().map(|e| e.index() + 1).max().unwrap_or(0);
        let mut uses = vec![0u32; n];
        let mut seen = vec![false; n];
        for &o in outputs {
            uses[o.index()] += 1;
        }
        // Visit in decreasing id order, so every parent is visited before its children.
        let mut reach = vec![false; n];
        for &o in outputs {
            reach[o.index()] = true;
        }
        for i in (0..n).rev() {
            if !reach[i] || seen[i] {
                continue;
            }
            seen[i] = true;
            for c in self.args(ExprId(i as u32)) {
                uses[c.index()] += 1;
                reach[c.index()] = true;
            }
        }
        let mut temps = Vec::new();
        for i in 0..n {
            if !reach[i] {
                continue;
            }
            let e = ExprId(i as u32);
            let leaf = matches!(self.node(e), Node::Num(_) | Node::Sym(_) | Node::Pi);
            let trig = matches!(self.node(e), Node::Func(Func::Sin | Func::Cos, _));
            if !leaf && (uses[i] >= 2 || trig) {
                temps.push(e);
            }
        }
        Cse {
            temps,
            outputs: outputs.to_vec(),
        }
    }

    /// Operations to evaluate a CSE program: each temporary once, temporaries as free leaves.
    pub fn op_count(&self, cse: &Cse) -> OpCount {
        let mut c = OpCount::default();
        for &t in &cse.temps {
            self.count_node(t, cse, &mut c, true);
        }
        for &o in &cse.outputs {
            if cse.temp_index(o).is_none() {
                self.count_node(o, cse, &mut c, true);
            }
        }
        c
    }

    /// Operations to evaluate the outputs as trees, without any sharing (the naive cost),
    /// counted once per node with multiplicities (a DAG's tree can be exponentially larger
    /// than the DAG); saturating.
    pub fn op_count_tree(&self, outputs: &[ExprId]) -> OpCount {
        let n = outputs.iter().map(|e| e.index() + 1).max().unwrap_or(0);
        // Paths from the outputs to each node, parents before children (decreasing ids).
        let mut paths = vec![0usize; n];
        for &o in outputs {
            paths[o.index()] = paths[o.index()].saturating_add(1);
        }
        let mut c = OpCount::default();
        for i in (0..n).rev() {
            let k = paths[i];
            if k == 0 {
                continue;
            }
            let e = ExprId(i as u32);
            let mut own = OpCount::default();
            self.node_ops(e, &mut own);
            c.adds = c.adds.saturating_add(own.adds.saturating_mul(k));
            c.muls = c.muls.saturating_add(own.muls.saturating_mul(k));
            c.divs = c.divs.saturating_add(own.divs.saturating_mul(k));
            c.funcs = c.funcs.saturating_add(own.funcs.saturating_mul(k));
            c.pows = c.pows.saturating_add(own.pows.saturating_mul(k));
            for a in self.args(e) {
                paths[a.index()] = paths[a.index()].saturating_add(k);
            }
        }
        c
    }

    /// The operations of one node, its children taken as computed.
    fn node_ops(&self, e: ExprId, c: &mut OpCount) {
        match self.node(e) {
            Node::Num(_) | Node::Sym(_) | Node::Pi => {}
            Node::Add { constant, terms } => {
                c.adds += terms.len() - 1 + usize::from(!constant.is_zero());
                c.muls += terms
                    .iter()
                    .filter(|(_, k)| !k.is_one() && !k.is_minus_one())
                    .count();
            }
            Node::Mul { coeff, factors } => {
                c.muls += factors.len() - 1 + usize::from(!coeff.is_one() && !coeff.is_minus_one());
                for (_, k) in factors.iter() {
                    match k.to_i64() {
                        Some(1) => {}
                        Some(n) if n > 0 && n <= 4 => c.muls += (n - 1) as usize,
                        Some(-1) => c.divs += 1,
                        _ => c.pows += 1,
                    }
                }
            }
            Node::Func(_, _) | Node::Atan2(_, _) => c.funcs += 1,
        }
    }

    /// The program as text: `(temporary lines, output expressions)`, each temporary named
    /// `t1, t2, …` and referred to by that name; built in a fresh pool, so nothing is added
    /// to this one.
    pub fn cse_listing(&self, cse: &Cse) -> (Vec<String>, Vec<String>) {
        let (dst, temps, outs) = self.cse_program(cse);
        let temps = temps
            .iter()
            .enumerate()
            .map(|(k, &t)| format!("t{} = {}", k + 1, dst.to_text(t)))
            .collect();
        (temps, outs.iter().map(|&e| dst.to_text(e)).collect())
    }

    /// The program in LaTeX: `(temporaries' right-hand sides, outputs)`, the temporaries
    /// referred to as `t_{k}`, every symbol typeset as in this pool (`\dot{\beta}`).
    pub fn cse_listing_latex(
        &self,
        cse: &Cse,
        opts: &crate::latex::LatexOptions,
    ) -> (Vec<String>, Vec<String>) {
        let (mut dst, temps, outs) = self.cse_program(cse);
        let mut seen = rustc_hash::FxHashSet::default();
        for &o in cse.outputs.iter().chain(&cse.temps) {
            for s in self.symbols(o) {
                if seen.insert(s) {
                    if let Some(d) = dst.find_sym(self.symbol_name(s)) {
                        dst.set_latex(d, &self.symbol_tex(s, opts));
                    }
                }
            }
        }
        let temps = temps.iter().map(|&t| dst.to_latex(t, opts)).collect();
        (temps, outs.iter().map(|&e| dst.to_latex(e, opts)).collect())
    }

    /// The program in a fresh pool: the temporaries' bodies (each referring to earlier ones
    /// by the symbols `t1, t2, …`) and the outputs.
    fn cse_program(&self, cse: &Cse) -> (Pool, Vec<ExprId>, Vec<ExprId>) {
        let mut dst = Pool::new();
        let mut map: rustc_hash::FxHashMap<ExprId, ExprId> = rustc_hash::FxHashMap::default();
        let mut bodies = Vec::with_capacity(cse.temps.len());
        for (k, &t) in cse.temps.iter().enumerate() {
            bodies.push(self.copy_into(t, cse, &mut dst, &mut map, true));
            let name = dst.sym(&format!("t{}", k + 1));
            map.insert(t, name);
        }
        let outs = cse
            .outputs
            .iter()
            .map(|&o| self.copy_into(o, cse, &mut dst, &mut map, false))
            .collect();
        (dst, bodies, outs)
    }

    fn copy_into(
        &self,
        e: ExprId,
        cse: &Cse,
        dst: &mut Pool,
        map: &mut rustc_hash::FxHashMap<ExprId, ExprId>,
        root: bool,
    ) -> ExprId {
        if !root || cse.temp_index(e).is_none() {
            if let Some(&d) = map.get(&e) {
                return d;
            }
        }
        let r = match self.node(e).clone() {
            Node::Num(q) => dst.num(q),
            Node::Pi => dst.pi(),
            Node::Sym(s) => dst.sym(self.symbol_name(s)),
            Node::Add { constant, terms } => {
                let mut parts = vec![dst.num(constant)];
                for (t, c) in terms.iter() {
                    let x = self.copy_into(*t, cse, dst, map, false);
                    parts.push(dst.scale(x, c));
                }
                dst.add(&parts)
            }
            Node::Mul { coeff, factors } => {
                let mut parts = vec![dst.num(coeff)];
                for (b, k) in factors.iter() {
                    let x = self.copy_into(*b, cse, dst, map, false);
                    parts.push(dst.pow(x, k.clone()));
                }
                dst.mul(&parts)
            }
            Node::Func(f, a) => {
                let x = self.copy_into(a, cse, dst, map, false);
                dst.func(f, x)
            }
            Node::Atan2(y, x) => {
                let y = self.copy_into(y, cse, dst, map, false);
                let x = self.copy_into(x, cse, dst, map, false);
                dst.atan2(y, x)
            }
        };
        if !root {
            map.insert(e, r);
        }
        r
    }

    fn count_node(&self, e: ExprId, cse: &Cse, c: &mut OpCount, root: bool) {
        if !root && cse.temp_index(e).is_some() {
            return;
        }
        match self.node(e) {
            Node::Num(_) | Node::Sym(_) | Node::Pi => {}
            Node::Add { constant, terms } => {
                c.adds += terms.len() - 1 + usize::from(!constant.is_zero());
                for (t, k) in terms.iter() {
                    if !k.is_one() && !k.is_minus_one() {
                        c.muls += 1;
                    }
                    self.count_node(*t, cse, c, false);
                }
            }
            Node::Mul { coeff, factors } => {
                c.muls += factors.len() - 1 + usize::from(!coeff.is_one() && !coeff.is_minus_one());
                for (b, k) in factors.iter() {
                    match k.to_i64() {
                        Some(1) => {}
                        Some(n) if n > 0 && n <= 4 => c.muls += (n - 1) as usize,
                        Some(-1) => c.divs += 1,
                        _ => c.pows += 1,
                    }
                    self.count_node(*b, cse, c, false);
                }
            }
            Node::Func(_, a) => {
                c.funcs += 1;
                self.count_node(*a, cse, c, false);
            }
            Node::Atan2(y, x) => {
                c.funcs += 1;
                self.count_node(*y, cse, c, false);
                self.count_node(*x, cse, c, false);
            }
        }
    }
}
