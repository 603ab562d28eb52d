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

    /// Operations to evaluate the outputs as trees, without any sharing (the naive cost).
    pub fn op_count_tree(&self, outputs: &[ExprId]) -> OpCount {
        let none = Cse {
            temps: vec![],
            outputs: vec![],
        };
        let mut c = OpCount::default();
        for &o in outputs {
            self.count_node(o, &none, &mut c, true);
        }
        c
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
