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
