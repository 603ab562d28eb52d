//! Determinism and CSE.

use crate::common::*;
use expr::Pool;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// The same construction in two pools gives the same node structure (same ids).
    #[test]
    fn construction_is_deterministic(t in tree()) {
        let mut p1 = Pool::new();
        let mut p2 = Pool::new();
        let e1 = t.build(&mut p1);
        let e2 = t.build(&mut p2);
        prop_assert_eq!(e1, e2);
        let n1 = p1.trig_normal(e1);
        let n2 = p2.trig_normal(e2);
        prop_assert_eq!(n1, n2);
        prop_assert_eq!(p1.len(), p2.len());
    }

    /// CSE temporaries are in topological order and never cost more than the tree.
    #[test]
    fn cse_is_topological_and_saves_work(t in tree(), u in tree()) {
        let mut p = Pool::new();
        let a = t.build(&mut p);
        let b = u.build(&mut p);
        let outs = [p.expand(a), p.trig_normal(b), a];
        let cse = p.cse(&outs);
        for w in cse.temps.windows(2) {
            prop_assert!(w[0] < w[1]);
        }
        for &tmp in &cse.temps {
            for c in p.args(tmp) {
                prop_assert!(c < tmp);
            }
        }
        prop_assert!(p.op_count(&cse).total() <= p.op_count_tree(&outs).total());
    }
}

#[test]
fn cse_shares_repeated_subexpressions() {
    let mut p = Pool::new();
    let (x, y, z) = (p.sym("x"), p.sym("y"), p.sym("z"));
    let s = p.add2(x, y);
    let c = p.cos(s);
    let e1 = p.mul2(c, z);
    let sq = p.powi(s, 2);
    let e2 = p.add2(c, sq);
    let cse = p.cse(&[e1, e2]);
    assert!(cse.temp_index(s).is_some(), "x + y is used twice");
    assert!(cse.temp_index(c).is_some(), "cosines are always temporaries");
    let with = p.op_count(&cse);
    let without = p.op_count_tree(&[e1, e2]);
    assert!(with.total() < without.total(), "{with} vs {without}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// The text printer round-trips through the parser: parse(print(e)) = e.
    #[test]
    fn parse_print_round_trips(t in tree()) {
        let mut p = Pool::new();
        let e = t.build(&mut p);
        let text = p.to_text(e);
        let back = p.parse(&text).unwrap();
        prop_assert_eq!(back, e, "{}", text);
        let n = p.trig_normal(e);
        let text = p.to_text(n);
        prop_assert_eq!(p.parse(&text).unwrap(), n, "{}", text);
    }
}
