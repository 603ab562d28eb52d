//! First-order (and general) Taylor expansion, for linearisation about an operating point.

use crate::num::Q;
use crate::pool::{ExprId, Pool, SymId};

impl Pool {
    /// The Taylor polynomial of `e` in the symbol `eps` about `eps = 0`, to order `n`:
    /// `Σ_{k ≤ n} e⁽ᵏ⁾(0) eps^k / k!`.
    pub fn series(&mut self, e: ExprId, eps: SymId, n: u32) -> ExprId {
        let z = self.zero();
        let x = self.sym_expr(eps);
        let mut d = e;
        let mut parts = Vec::with_capacity(n as usize + 1);
        let mut fact = Q::one();
        for k in 0..=n {
            if k > 0 {
                d = self.diff(d, eps);
                fact = &fact * &Q::int(k as i64);
            }
            let at0 = self.subs(d, &[(x, z)]);
            let xk = self.powi(x, k as i64);
            let term = self.mul2(at0, xk);
            parts.push(self.scale(term, &fact.recip()));
        }
        self.add(&parts)
    }

    /// First-order expansion of `e` about `point` (symbol ↦ value) in the deviations `deltas`
    /// (one deviation symbol per point entry): `e(x₀) + Σ ∂e/∂xᵢ(x₀) δᵢ`.
    /// Returns the constant part and the coefficient of each deviation, all evaluated at `x₀`.
    pub fn linearize(&mut self, e: ExprId, point: &[(SymId, ExprId)]) -> (ExprId, Vec<ExprId>) {
        let map: Vec<(ExprId, ExprId)> = point.iter().map(|(s, v)| (self.sym_expr(*s), *v)).collect();
        let e0 = self.subs(e, &map);
        let grads = point
            .iter()
            .map(|(s, _)| {
                let d = self.diff(e, *s);
                self.subs(d, &map)
            })
            .collect();
        (e0, grads)
    }
}
