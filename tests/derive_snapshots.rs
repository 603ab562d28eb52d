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
