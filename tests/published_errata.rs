//! Evidence for the errata of `model-specs/published/`, and the published-versus-derived check.

use crate::common::*;
use crate::numeric_checks::{energy_drift, energy_start};

#[test]
fn every_published_form_holds_its_status() {
    let outcomes = rollgen::check_all(&root().join("model-specs")).unwrap();
    let failed: Vec<String> = outcomes
        .iter()
        .filter(|o| o.failure.is_some())
        .map(|o| format!("{} {}: {}", o.model, o.id, o.failure.as_ref().unwrap()))
        .collect();
    assert!(failed.is_empty(), "{failed:#?}");
    assert!(outcomes.len() >= 20);
}

#[test]
fn errata_document_is_up_to_date() {
    let outcomes = rollgen::check_all(&root().join("model-specs")).unwrap();
    let findings = rollgen::scenario_findings(&root().join("model-specs")).unwrap();
    let want = rollgen::errata_markdown(&outcomes, &findings);
    let have = std::fs::read_to_string(root().join("docs/errata.md")).unwrap_or_default();
    assert!(
        have == want,
        "docs/errata.md is stale: run `cargo run -- check --errata docs/errata.md`"
    );
}

/// Erratum 3.1-N2-gyro: with the published coefficient (m R² + I_x) of α̇γ̇ in the lean equation
/// the rolling disk does not conserve energy; with the derived (m R² + 2 I_x) it does.
#[test]
fn published_disk_gyroscopic_term_violates_energy_balance() {
    let (mut sys, eqs) = derive(&root().join("model-specs/disk_ground.toml"));
    let beta = eqs
        .independent
        .iter()
        .position(|c| sys.coord(*c).name == "beta")
        .unwrap();
    let p = &mut sys.pool;
    let published = p.parse("(m*R^2 + I_x)*sin(beta)*alphad*gammad").unwrap();
    let derived = p.parse("(m*R^2 + 2*I_x)*sin(beta)*alphad*gammad").unwrap();
    let mut forcing = eqs.forcing.clone();
    let swap = p.sub(published, derived);
    forcing[beta] = p.add2(forcing[beta], swap);
    let start = energy_start(&sys, 7);
    let (good1, good2) = (
        energy_drift(&sys, &eqs, &eqs.forcing, &start, 1000),
        energy_drift(&sys, &eqs, &eqs.forcing, &start, 2000),
    );
    let (bad1, bad2) = (
        energy_drift(&sys, &eqs, &forcing, &start, 1000),
        energy_drift(&sys, &eqs, &forcing, &start, 2000),
    );
    eprintln!("derived: {good1:e} -> {good2:e}; published: {bad1:e} -> {bad2:e}");
    assert!(good2 < good1 / 8.0, "derived drift converges away");
    // The published version's drift does not shrink with the step: it is the model's.
    assert!(
        bad2 > 1e-4 && (bad1 - bad2).abs() < 0.05 * bad1,
        "published drift {bad1:e} -> {bad2:e}"
    );
}

/// `point(Q)` and `slope(Q, x)` of the published format against a numeric path: Q evaluated
/// at the operating point, and a central difference of Q in x there.
#[test]
fn point_and_slope_quantities_agree_with_numeric_evaluation() {
    let (mut sys, eqs) = derive(&root().join("model-specs/twip.toml"));
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap_or_else(|d| panic!("{}", d.render()));
    let q = |sys: &mut rollgen_derive::system::System, s: &str| {
        rollgen_derive::check::quantity(sys, &eqs, &la, s).unwrap_or_else(|e| panic!("{s}: {e}"))
    };
    let b = point_bindings(&sys, &la);
    let m = q(&mut sys, "M[phi, theta]");
    let p = q(&mut sys, "point(M[phi, theta])");
    assert!((eval(&sys, m, &b) - eval(&sys, p, &b)).abs() < 1e-12);
    assert!(
        sys.pool
            .symbols(p)
            .iter()
            .all(|s| sys.params.iter().any(|x| x.sym == *s)),
        "point() leaves only parameters"
    );
    let n = q(&mut sys, "N[phi] @ 1");
    let sl = q(&mut sys, "slope(N[phi] @ 1, phi)");
    let h = 1e-6;
    let at = |sys: &rollgen_derive::system::System, b: &expr::Bindings, phi: f64| {
        let mut b = b.clone();
        b.set_name(&sys.pool, "phi", phi);
        eval(sys, n, &b)
    };
    let fd = (at(&sys, &b, h) - at(&sys, &b, -h)) / (2.0 * h);
    let exact = eval(&sys, sl, &b);
    assert!((fd - exact).abs() < 1e-6 * exact.abs(), "{fd} vs {exact}");
    // −M_b g l: the pendulum's weight, from the parameter values directly.
    let val = |n: &str| sys.params.iter().find(|p| p.name == n).unwrap().value;
    let want = -val("M_b") * val("g") * val("l");
    assert!((exact - want).abs() < 1e-12 * want.abs(), "{exact} vs {want}");
    // A name that is not at the operating point is an error.
    let err = rollgen_derive::check::quantity(&mut sys, &eqs, &la, "slope(N[phi] @ 1, nope)").unwrap_err();
    assert!(err.contains("`nope` is not a coordinate"), "{err}");
}
