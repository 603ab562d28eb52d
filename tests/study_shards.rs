//! `rollgen study FILE --shard K/N` and `rollgen study-merge`: the merged outputs are the
//! unsharded run's byte for byte; the slicing rule; the refusals (a missing or duplicated
//! shard, shards of different studies or splits, a study file changed since the shards ran,
//! results changed after they were written); the exactness of the stored numbers.

use crate::common::{root, Lcg};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh folder under the system's temporary directory.
fn tempdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rollgen-shards-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run the binary: (exit status, stdout, stderr).
fn rollgen(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_rollgen"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Run the binary and require success; its stdout.
fn ok(args: &[&std::ffi::OsStr]) -> String {
    let (code, out, err) = rollgen(args);
    assert_eq!(code, 0, "rollgen {args:?} failed:\n{out}\n{err}");
    out
}

/// `rollgen study FILE --shard K/N --out DIR`.
fn shard(study: &Path, k: usize, n: usize, dir: &Path) -> String {
    let s = format!("{k}/{n}");
    ok(&[
        "study".as_ref(),
        study.as_os_str(),
        "--shard".as_ref(),
        s.as_ref(),
        "--out".as_ref(),
        dir.as_os_str(),
    ])
}

/// `rollgen study-merge DIRS… --out OUT`: (exit status, stdout, stderr).
fn merge(dirs: &[&Path], out: &Path) -> (i32, String, String) {
    let mut args: Vec<&std::ffi::OsStr> = vec!["study-merge".as_ref()];
    args.extend(dirs.iter().map(|d| d.as_os_str()));
    args.extend(["--out".as_ref(), out.as_os_str()]);
    rollgen(&args)
}

/// Every file under `dir` (relative path → bytes), but the lock file.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().unwrap() != ".rollgen-lock" {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// The markdown table a run printed: its stdout before the `wrote …` lines.
fn table(stdout: &str) -> &str {
    &stdout[..stdout.find("\nwrote ").expect("a wrote line") + 1]
}

/// The manifest of a shard's folder, as JSON.
fn manifest(dir: &Path, study: &str) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join(format!("{study}.shard.json"))).unwrap()).unwrap()
}

/// Shards of `name` (a shipped study) with each N of `slices`, merged: every file and the
/// printed table those of the unsharded run; each shard's indices those given (by hand).
fn merged_equals_unsharded(name: &str, cases: u64, slices: &[(usize, Vec<Vec<u64>>)]) {
    let study = root().join(format!("model-specs/studies/{name}.toml"));
    let t = tempdir(name);
    let full = t.join("full");
    let whole = ok(&[
        "study".as_ref(),
        study.as_os_str(),
        "--out".as_ref(),
        full.as_os_str(),
    ]);
    let want = files(&full);
    assert!(want.keys().any(|f| f.ends_with(".png")) && want.keys().any(|f| f.ends_with(".svg")));
    assert!(want.len() > 5, "{:?}", want.keys());
    for (n, expected) in slices {
        let n = *n;
        let dirs: Vec<PathBuf> = (1..=n).map(|k| t.join(format!("n{n}-s{k}"))).collect();
        // Run in reverse order: the order of the shards' runs and of the merge's
        // arguments does not matter.
        for k in (1..=n).rev() {
            let out = shard(&study, k, n, &dirs[k - 1]);
            assert!(out.contains(&format!("shard {k}/{n}")), "{out}");
            let m = manifest(&dirs[k - 1], name);
            let ix: Vec<u64> = m["indices"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap())
                .collect();
            assert_eq!(ix, expected[k - 1], "shard {k}/{n}");
            let kn = (m["shard"].as_u64(), m["shards"].as_u64(), m["cases"].as_u64());
            assert_eq!(kn, (Some(k as u64), Some(n as u64), Some(cases)));
            assert_eq!(m["study"], name);
        }
        // Every shard of the same study has the same fingerprint.
        let fps: Vec<serde_json::Value> = dirs
            .iter()
            .map(|d| manifest(d, name)["fingerprint"].clone())
            .collect();
        assert!(
            fps.iter()
                .all(|f| f == &fps[0] && f.as_str().unwrap().len() == 32),
            "{fps:?}"
        );
        let merged = t.join(format!("n{n}-merged"));
        let mut given: Vec<&Path> = dirs.iter().map(|d| d.as_path()).collect();
        given.reverse();
        let (code, out, err) = merge(&given, &merged);
        assert_eq!(code, 0, "{out}\n{err}");
        let got = files(&merged);
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>(),
            "N = {n}: the file names"
        );
        for (file, bytes) in &want {
            assert!(
                &got[file] == bytes,
                "N = {n}: {file} differs from the unsharded run's"
            );
        }
        assert_eq!(table(&out), table(&whole), "N = {n}: the printed table");
    }
    let _ = std::fs::remove_dir_all(&t);
}

#[test]
fn shards_merged_are_the_unsharded_study_byte_for_byte() {
    // radius_ratio has 4 cases (a-1 … a-4): case i in shard i mod N + 1, by hand.
    let slices = [
        (2, vec![vec![0, 2], vec![1, 3]]),
        (3, vec![vec![0, 3], vec![1], vec![2]]),
    ];
    merged_equals_unsharded("radius_ratio", 4, &slices);
    // twip_fig3: 2 cases on two base scenarios; with N = 3 the third shard is empty.
    merged_equals_unsharded("twip_fig3", 2, &[(3, vec![vec![0], vec![1], vec![]])]);
}

/// A copy of the shipped study terminal_velocity.toml in `dir`, its base scenario by absolute
/// path, with `extra` appended.
fn study_copy(dir: &Path, file: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("model-specs/studies/terminal_velocity.toml")).unwrap();
    let scenarios = root().join("model-specs/scenarios");
    let text = text.replace("\"../scenarios/", &format!("\"{}/", scenarios.display()));
    assert!(text.contains(&scenarios.display().to_string()));
    let p = dir.join(file);
    std::fs::write(&p, format!("{text}{extra}")).unwrap();
    p
}

#[test]
fn merge_refuses_missing_duplicated_and_foreign_shards_and_a_changed_study() {
    let t = tempdir("refusals");
    let a = study_copy(&t, "a.toml", "");
    let b = study_copy(&t, "b.toml", "\n# the same cases, another file content\n");
    let (a1, a2, b2) = (t.join("a1"), t.join("a2"), t.join("b2"));
    shard(&a, 1, 2, &a1);
    shard(&a, 2, 2, &a2);
    shard(&b, 2, 2, &b2);
    let out = t.join("merged");
    let fails = |dirs: &[&Path]| {
        let (code, o, err) = merge(dirs, &out);
        assert_eq!(code, 1, "{dirs:?} merged:\n{o}\n{err}");
        err
    };
    let err = fails(&[&a1]);
    assert!(err.contains("shard 2/2 is missing"), "{err}");
    let err = fails(&[&a1, &a1, &a2]);
    assert!(err.contains("shard 1/2 is given twice"), "{err}");
    let err = fails(&[&a1, &b2]);
    assert!(
        err.contains("shards of different studies or study files"),
        "{err}"
    );
    assert!(
        err.contains(&a1.display().to_string()) && err.contains(&b2.display().to_string()),
        "{err}"
    );
    // Another split: 1/2 beside 2/3 (and 3/3).
    let (c2, c3) = (t.join("c2"), t.join("c3"));
    shard(&a, 2, 3, &c2);
    shard(&a, 3, 3, &c3);
    let err = fails(&[&a1, &c2, &c3]);
    assert!(err.contains("N = 2 and N = 3"), "{err}");
    // The study file changed after the shards ran: refused; restored (a new mtime, the same
    // content): merged.
    let original = std::fs::read(&a).unwrap();
    std::fs::write(&a, [original.as_slice(), b"\n# edited\n"].concat()).unwrap();
    let err = fails(&[&a1, &a2]);
    assert!(err.contains("changed since the shards ran"), "{err}");
    std::fs::write(&a, &original).unwrap();
    let (code, o, err) = merge(&[&a2, &a1], &out);
    assert_eq!(code, 0, "{o}\n{err}");
    assert!(o.contains("terminal_velocity"), "{o}");
    // A shard's results edited after the shard wrote them: refused.
    let r = a1.join("terminal_velocity.shard-cases.json");
    let text = std::fs::read_to_string(&r).unwrap();
    std::fs::write(&r, text.replacen("\"t_end\":\"", "\"t_end\":\"1", 1)).unwrap();
    let err = fails(&[&a1, &a2]);
    assert!(err.contains("not what the shard wrote"), "{err}");
    // A folder without a shard.
    let err = fails(&[&a2, &t]);
    assert!(err.contains("no shard manifest"), "{err}");
    let _ = std::fs::remove_dir_all(&t);
}

#[test]
fn shard_flag_is_checked() {
    let study = root().join("model-specs/studies/terminal_velocity.toml");
    let t = tempdir("flag");
    for (bad, says) in [
        ("0/3", "K must be between 1 and N = 3"),
        ("4/3", "K must be between 1 and N = 3"),
        ("1/0", "N must be between 1 and"),
        ("3", "write K/N"),
        ("a/3", "K `a` is not a whole number"),
        ("1/-2", "N `-2` is not a whole number"),
    ] {
        let (code, out, err) = rollgen(&[
            "study".as_ref(),
            study.as_os_str(),
            "--shard".as_ref(),
            bad.as_ref(),
            "--out".as_ref(),
            t.as_os_str(),
        ]);
        assert_eq!(code, 2, "--shard {bad}: {out}\n{err}");
        assert!(err.contains(says), "--shard {bad}: {err}");
    }
    let _ = std::fs::remove_dir_all(&t);
}

#[test]
fn shard_numbers_read_back_to_the_same_bits() {
    let hard = [
        0.1,
        1.0 / 3.0,
        0.1 + 0.2,
        -0.0,
        0.0,
        5e-324,
        f64::MIN_POSITIVE,
        f64::MIN_POSITIVE / 3.0,
        f64::MAX,
        -f64::MAX,
        f64::EPSILON,
        9007199254740993.0,
        1e23,
        8.98846567431158e307,
        2.2250738585072011e-308,
    ];
    let mut rng = Lcg(0x5eed);
    let mut tested = 0;
    let random = (0..200_000).map(|_| {
        rng.next_f64();
        f64::from_bits(rng.0)
    });
    for v in hard.into_iter().chain(random).filter(|v| v.is_finite()) {
        let back = rollgen::study::shard::round_trip(v).unwrap();
        assert_eq!(back.to_bits(), v.to_bits(), "{v:e}");
        tested += 1;
    }
    assert!(tested > 190_000);
    for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(rollgen::study::shard::round_trip(v).is_err(), "{v}");
    }
}
