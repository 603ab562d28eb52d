//! One snapshot per model spec of its derived equations (`rollgen derive` text report).

use crate::common::*;
use rollgen_derive::report::{report, Format};

#[test]
fn every_spec_derives_and_matches_its_snapshot() {
    for path in specs() {
        let (mut sys, eqs) = derive(&path);
        let text = report(&mut sys, &eqs, Format::Text);
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        insta::with_settings!({ snapshot_suffix => name.clone(), prepend_module_to_snapshot => false }, {
            insta::assert_snapshot!("derive", text);
        });
    }
}

#[test]
fn derivation_is_deterministic() {
    for path in specs() {
        let (mut s1, e1) = derive(&path);
        let (mut s2, e2) = derive(&path);
        assert_eq!(
            report(&mut s1, &e1, Format::Json),
            report(&mut s2, &e2, Format::Json),
            "{}",
            path.display()
        );
    }
}

/// One snapshot per spec with linear models: `rollgen linearize` and `rollgen analyze` text.
#[test]
fn every_linear_model_matches_its_snapshot() {
    use rollgen_derive::{control, linear_report};
    let mut n = 0;
    for path in specs() {
        let (mut sys, eqs) = derive(&path);
        let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap_or_else(|d| panic!("{}", d.render()));
        if la.linearization.models.is_empty() && la.steady.is_empty() && la.relations.is_empty() {
            continue;
        }
        n += 1;
        let b = control::bindings(&sys, &[]).unwrap();
        let mut text = String::new();
        if !la.linearization.models.is_empty() {
            text += &linear_report::linearize_text(&mut sys, &la.linearization, &b);
            text += "\n";
        }
        text += &linear_report::analyze_text(&mut sys, &la, &b);
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        insta::with_settings!({ snapshot_suffix => name.clone(), prepend_module_to_snapshot => false }, {
            insta::assert_snapshot!("linear", text);
        });
    }
    assert!(n >= 3);
}

#[test]
fn linear_analysis_is_deterministic() {
    use rollgen_derive::{control, linear_report};
    for name in ["gyrover_system1", "gyrover_system2", "disk_ground"] {
        let path = root().join(format!("model-specs/{name}.toml"));
        let mut outs = Vec::new();
        for _ in 0..2 {
            let (mut sys, eqs) = derive(&path);
            let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
            let b = control::bindings(&sys, &[]).unwrap();
            outs.push(linear_report::analyze_json(&mut sys, &la, &b).to_string());
        }
        assert_eq!(outs[0], outs[1], "{name}");
    }
}
