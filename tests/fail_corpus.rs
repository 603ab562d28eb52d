//! Specs that must be rejected, each with a snapshot of its rendered diagnostic.

use crate::common::*;

#[test]
fn bad_specs_are_rejected_with_located_diagnostics() {
    let dir = root().join("tests/fail-specs");
    let files = rollgen::toml_files(&dir).unwrap();
    assert!(files.len() >= 8, "the fail corpus has {} specs", files.len());
    for path in files {
        let rel = path.strip_prefix(root()).unwrap().to_path_buf();
        let result = rollgen_derive::resolve::load(&rel)
            .and_then(rollgen_derive::derive)
            .and_then(|(mut sys, eqs)| rollgen_derive::analyze(&mut sys, &eqs).map(|_| ()));
        let diag = match result {
            Ok(_) => panic!("{} was accepted", rel.display()),
            Err(d) => d,
        };
        let text = diag.render();
        // Every diagnostic names the file, line and column (or is explicitly global).
        assert!(text.contains("error:"), "{text}");
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        insta::with_settings!({ snapshot_suffix => name, prepend_module_to_snapshot => false }, {
            insta::assert_snapshot!("fail", text);
        });
    }
}
