//! A model's configuration constraints f(q) = 0 (holonomic equations, rolling contact heights):
//! the dependent coordinates a user leaves out are solved from them, and a configuration that
//! violates them is refused. `simulate` (the initial state) and `eval` (the point) share this.

use expr::{Bindings, SymId};
use rollgen_derive::system::Role;
use rollgen_derive::{Equations, System};

/// The largest |f(q)| accepted as satisfied.
pub const TOLERANCE: f64 = 1e-9;

/// A violated constraint: what it is and its value.
pub struct Violation {
    pub what: String,
    pub value: f64,
}

/// Solve the dependent coordinates not named in `given` (and present in some constraint) from
/// the constraints at the bindings `b`, in place: Newton's method with least-squares steps (rows
/// that say the same thing twice do no harm), on every such coordinate at once. Returns the
/// solved coordinates' symbols, then checks every constraint to [`TOLERANCE`].
pub fn solve(
    sys: &mut System,
    eqs: &Equations,
    b: &mut Bindings,
    given: &[&str],
) -> Result<Vec<SymId>, Violation> {
    let fs: Vec<expr::ExprId> = eqs.configuration.iter().map(|(f, _)| *f).collect();
    let unknowns: Vec<SymId> = sys
        .coords
        .iter()
        .filter(|c| c.role == Role::Dependent && !given.contains(&c.name.as_str()))
        .map(|c| sys.pool.as_sym(c.q).expect("a coordinate symbol"))
        .filter(|s| fs.iter().any(|f| sys.pool.contains_sym(*f, *s)))
        .collect();
    if !unknowns.is_empty() {
        newton(sys, &fs, &unknowns, b);
    }
    check(sys, eqs, b)?;
    Ok(unknowns)
}

fn newton(sys: &mut System, fs: &[expr::ExprId], unknowns: &[SymId], b: &mut Bindings) {
    let jac: Vec<Vec<expr::ExprId>> = fs
        .iter()
        .map(|f| unknowns.iter().map(|s| sys.pool.diff(*f, *s)).collect())
        .collect();
    let eval_all = |es: &mut dyn Iterator<Item = &expr::ExprId>, b: &Bindings| {
        es.map(|f| sys.pool.eval(*f, b)).collect::<Result<Vec<f64>, _>>()
    };
    for _ in 0..50 {
        let Ok(r) = eval_all(&mut fs.iter(), b) else {
            break;
        };
        if r.iter().all(|x| x.abs() <= 1e-15) {
            break;
        }
        let Ok(jv) = eval_all(&mut jac.iter().flatten(), b) else {
            break;
        };
        let jm = nalgebra::DMatrix::from_row_slice(fs.len(), unknowns.len(), &jv);
        let Ok(step) = jm.svd(true, true).solve(&nalgebra::DVector::from_vec(r), 1e-12) else {
            break;
        };
        if !step.iter().all(|x| x.is_finite()) {
            break;
        }
        for (k, s) in unknowns.iter().enumerate() {
            b.set(*s, b.get(*s).unwrap_or(0.0) - step[k]);
        }
    }
}

/// Every configuration constraint holds at `b` to [`TOLERANCE`].
pub fn check(sys: &System, eqs: &Equations, b: &Bindings) -> Result<(), Violation> {
    for (f, what) in &eqs.configuration {
        let v = sys.pool.eval(*f, b).unwrap_or(f64::NAN);
        if !(v.abs() <= TOLERANCE) {
            return Err(Violation {
                what: what.clone(),
                value: v,
            });
        }
    }
    Ok(())
}
