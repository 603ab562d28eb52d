//! Shared helpers: a random expression tree evaluated independently of the engine.

use expr::{Bindings, ExprId, Pool};
use proptest::prelude::*;

/// An expression tree built outside the engine, with its own evaluator: the independent path.
#[derive(Clone, Debug)]
pub enum Tree {
    Var(usize),
    Int(i64),
    Add(Box<Tree>, Box<Tree>),
    Sub(Box<Tree>, Box<Tree>),
    Mul(Box<Tree>, Box<Tree>),
    Pow(Box<Tree>, u32),
    Sin(Box<Tree>),
    HalfPi,
    Cos(Box<Tree>),
}

pub const VARS: [&str; 3] = ["x", "y", "z"];

impl Tree {
    pub fn eval(&self, v: &[f64]) -> f64 {
        match self {
            Tree::Var(i) => v[*i],
            Tree::Int(n) => *n as f64,
            Tree::Add(a, b) => a.eval(v) + b.eval(v),
            Tree::Sub(a, b) => a.eval(v) - b.eval(v),
            Tree::Mul(a, b) => a.eval(v) * b.eval(v),
            Tree::Pow(a, n) => a.eval(v).powi(*n as i32),
            Tree::Sin(a) => a.eval(v).sin(),
            Tree::HalfPi => std::f64::consts::FRAC_PI_2,
            Tree::Cos(a) => a.eval(v).cos(),
        }
    }
    pub fn build(&self, p: &mut Pool) -> ExprId {
        match self {
            Tree::Var(i) => p.sym(VARS[*i]),
            Tree::Int(n) => p.int(*n),
            Tree::Add(a, b) => {
                let (a, b) = (a.build(p), b.build(p));
                p.add2(a, b)
            }
            Tree::Sub(a, b) => {
                let (a, b) = (a.build(p), b.build(p));
                p.sub(a, b)
            }
            Tree::Mul(a, b) => {
                let (a, b) = (a.build(p), b.build(p));
                p.mul2(a, b)
            }
            Tree::Pow(a, n) => {
                let a = a.build(p);
                p.powi(a, *n as i64)
            }
            Tree::HalfPi => {
                let pi = p.pi();
                p.scale(pi, &expr::Q::frac(1, 2))
            }
            Tree::Sin(a) => {
                let a = a.build(p);
                p.sin(a)
            }
            Tree::Cos(a) => {
                let a = a.build(p);
                p.cos(a)
            }
        }
    }
}

/// An angle as mechanics writes them: `k₁ v₁ + k₂ v₂ (+ π/2)` with small integer multiples.
pub fn angle() -> impl Strategy<Value = Tree> {
    ((0usize..3), (-2i64..3), (0usize..3), (-2i64..3), any::<bool>()).prop_map(|(i, a, j, b, shift)| {
        let t = Tree::Add(
            Box::new(Tree::Mul(Box::new(Tree::Int(a)), Box::new(Tree::Var(i)))),
            Box::new(Tree::Mul(Box::new(Tree::Int(b)), Box::new(Tree::Var(j)))),
        );
        if shift {
            Tree::Add(Box::new(t), Box::new(Tree::HalfPi))
        } else {
            t
        }
    })
}

pub fn tree() -> impl Strategy<Value = Tree> {
    let leaf = prop_oneof![
        (0usize..3).prop_map(Tree::Var),
        (-3i64..4).prop_map(Tree::Int),
        angle().prop_map(|a| Tree::Sin(Box::new(a))),
        angle().prop_map(|a| Tree::Cos(Box::new(a))),
    ];
    leaf.prop_recursive(3, 16, 2, |inner| {
        prop_oneof![
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Add(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Sub(Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| Tree::Mul(Box::new(a), Box::new(b))),
            (inner.clone(), 0u32..4).prop_map(|(a, n)| Tree::Pow(Box::new(a), n)),
            inner.clone().prop_map(|a| a),
        ]
    })
}

pub fn point() -> impl Strategy<Value = [f64; 3]> {
    [-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0]
}

pub fn bind(p: &mut Pool, v: &[f64]) -> Bindings {
    let mut b = Bindings::new();
    for (i, name) in VARS.iter().enumerate() {
        let s = p.sym(name);
        b.set(p.as_sym(s).unwrap(), v[i]);
    }
    b
}

/// Relative-or-absolute closeness with an explicit tolerance.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}
