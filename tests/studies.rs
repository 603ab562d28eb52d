//! Studies derive each base's spec once and bind only the cases' values: every shipped study
//! gives the very numbers of the path that derives the spec again in every case.

use crate::common::root;

#[test]
fn every_shipped_study_gives_the_same_bits_deriving_once_as_deriving_per_case() {
    let dir = root().join("model-specs/studies");
    let mut studies: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    studies.sort();
    assert!(studies.len() >= 6, "{studies:?}");
    for path in &studies {
        // Every case of the thesis's studies; the first 12 of a study at scale (a case depends
        // only on its own values, and deriving 200 bicycles again takes a minute).
        let n = rollgen::study::load_checked(path)
            .map_err(|d| d.render())
            .unwrap()
            .file
            .cases
            .len();
        let first: Vec<usize> = (0..n.min(12)).collect();
        let once = rollgen::study::run_selected(path, Some(&first), &|_, _| {})
            .unwrap_or_else(|d| panic!("{}", d.render()));
        let each =
            rollgen::study::run_rederiving(path, Some(&first)).unwrap_or_else(|d| panic!("{}", d.render()));
        assert_eq!(once.cases.len(), each.cases.len());
        for (a, b) in once.cases.iter().zip(&each.cases) {
            let name = &a.case.name;
            assert_eq!(name, &b.case.name);
            let bits = |m: &std::collections::BTreeMap<String, f64>| -> Vec<(String, u64)> {
                m.iter().map(|(k, v)| (k.clone(), v.to_bits())).collect()
            };
            assert_eq!(
                bits(&a.values),
                bits(&b.values),
                "{}: case {name}",
                path.display()
            );
            assert_eq!(
                a.t_end.to_bits(),
                b.t_end.to_bits(),
                "{}: case {name}",
                path.display()
            );
            assert_eq!(format!("{:?}", a.events), format!("{:?}", b.events));
            assert_eq!(format!("{:?}", a.spectra), format!("{:?}", b.spectra));
            assert_eq!(format!("{:?}", a.histories), format!("{:?}", b.histories));
        }
        assert_eq!(
            rollgen::study::csv(&once),
            rollgen::study::csv(&each),
            "{}",
            path.display()
        );
        assert_eq!(rollgen::study::markdown(&once), rollgen::study::markdown(&each));
    }
}
