//! The mutation test: mutants of the shipped specs, scenarios, studies and published forms
//! (byte flips, deleted, duplicated and swapped lines, extreme numbers, hostile expressions and
//! names, truncation), each run through the command line in process with the invariants of
//! `hostile.rs`: no panic, no hang, exit status consistent with the messages, no non-finite
//! number without an error, no file written outside the output folder, every error located.
//!
//! `every_mutant_is_handled` runs 2,000 mutants with a fixed seed in the test suite;
//! `many_mutants` (ignored; `ROLLGEN_MUTANTS=100000 cargo test --release --test integration
//! many_mutants -- --ignored --nocapture`) runs as many as asked and prints the counts per
//! outcome class.

use crate::common::{root, Lcg};
use crate::hostile::{located, non_finite_word, run};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The files mutated, by what runs them.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Spec,
    Scenario,
    Study,
    Published,
}

/// The seeds: every shipped file of each kind except the slow ones (long simulations), which
/// a mutant would make slower still.
fn seeds() -> Vec<(Kind, PathBuf)> {
    let ms = root().join("model-specs");
    let list = |dir: &Path| -> Vec<PathBuf> { rollgen::toml_files(dir).unwrap() };
    let mut out = Vec::new();
    for p in list(&ms) {
        out.push((Kind::Spec, p));
    }
    let fast_scenarios = [
        "disk_roll_down",
        "wheel_rolling_down",
        "method_ii_climb",
        "sphere_roll_open_loop",
        "sphere_roll_smc",
        "coin_roll_up",
        "incline_state_feedback",
        "twip_smc",
    ];
    for p in list(&ms.join("scenarios")) {
        let stem = p.file_stem().unwrap().to_string_lossy().to_string();
        if fast_scenarios.contains(&stem.as_str()) {
            out.push((Kind::Scenario, p));
        }
    }
    for p in list(&ms.join("studies")) {
        let stem = p.file_stem().unwrap().to_string_lossy().to_string();
        if ["terminal_velocity", "guarantee_region"].contains(&stem.as_str()) {
            out.push((Kind::Study, p));
        }
    }
    for p in list(&ms.join("published")) {
        out.push((Kind::Published, p));
    }
    out
}

const NUMBERS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-1",
    "1e-308",
    "9223372036854775807",
    "4294967296",
    "1e1000",
    "0.0",
    "-0.0",
    "1e-1000",
];
const EXPRESSIONS: &[&str] = &[
    "1000*beta",
    "sin(b)^10000",
    "(x + 1)^1000",
    "1/0",
    "tan(pi/2)",
    "ln(0)",
    "sqrt(-1)",
    "sin(sin(sin(sin(sin(sin(sin(sin(x))))))))",
    "\\t\u{3000}q",
    "1e-1000*m",
    "(2*beta)^20",
    "m*1e1000",
    "x^10001",
    "((((((((((((((((x))))))))))))))))",
    "",
    "+",
    "pi/0",
    "atan2(0, 0)",
];
const NAMES: &[&str] = &[
    "../escaped",
    "a b",
    ".hidden",
    "notes",
    "/dev/zero",
    "",
    "x/../../y",
    "\u{3000}",
];

/// One mutant of `text`, deterministic in `rng`.
fn mutate(text: &str, rng: &mut Lcg) -> Vec<u8> {
    let pick = |rng: &mut Lcg, n: usize| ((rng.next_f64() * n as f64) as usize).min(n.saturating_sub(1));
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    if lines.is_empty() {
        return text.as_bytes().to_vec();
    }
    let k = pick(rng, lines.len());
    match pick(rng, 9) {
        0 => {
            // A byte flipped somewhere.
            let mut b = text.as_bytes().to_vec();
            let i = pick(rng, b.len());
            b[i] = (rng.next_f64() * 256.0) as u8;
            return b;
        }
        1 => {
            lines.remove(k);
        }
        2 => {
            let l = lines[k].clone();
            lines.insert(k, l);
        }
        3 => {
            let j = pick(rng, lines.len());
            lines.swap(k, j);
        }
        4 | 5 => {
            // A number replaced by an extreme one.
            let l = &lines[k];
            let nums: Vec<(usize, usize)> = number_spans(l);
            if let Some(&(a, b)) = nums.get(pick(rng, nums.len().max(1))) {
                let v = NUMBERS[pick(rng, NUMBERS.len())];
                lines[k] = format!("{}{v}{}", &l[..a], &l[b..]);
            } else {
                lines[k] = format!("{l} = {}", NUMBERS[pick(rng, NUMBERS.len())]);
            }
        }
        6 | 7 => {
            // A string replaced by a hostile expression or name.
            let l = &lines[k];
            if let Some((a, b)) = string_span(l, pick(rng, 4)) {
                let v = if rng.next_f64() < 0.7 {
                    EXPRESSIONS[pick(rng, EXPRESSIONS.len())]
                } else {
                    NAMES[pick(rng, NAMES.len())]
                };
                lines[k] = format!("{}{v}{}", &l[..a], &l[b..]);
            } else {
                lines[k].push_str(" # \u{3000}");
            }
        }
        _ => {
            // Truncated.
            let cut = pick(rng, text.len());
            let mut c = cut;
            while !text.is_char_boundary(c) {
                c -= 1;
            }
            return text[..c].as_bytes().to_vec();
        }
    }
    let mut s = lines.join("\n");
    s.push('\n');
    s.into_bytes()
}

/// Byte ranges of the numbers in a line.
fn number_spans(l: &str) -> Vec<(usize, usize)> {
    let b = l.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) {
            let s = i;
            while i < b.len()
                && (b[i].is_ascii_alphanumeric()
                    || b[i] == b'.'
                    || b[i] == b'-' && matches!(b[i - 1], b'e' | b'E'))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

/// The byte range inside the `n`-th quoted string of a line (or the first).
fn string_span(l: &str, n: usize) -> Option<(usize, usize)> {
    let quotes: Vec<usize> = l.match_indices('"').map(|(i, _)| i).collect();
    let pairs: Vec<(usize, usize)> = quotes
        .chunks(2)
        .filter(|c| c.len() == 2)
        .map(|c| (c[0] + 1, c[1]))
        .collect();
    pairs.get(n).or(pairs.first()).copied()
}

/// Shorten a scenario's or study's run so that a mutant stays fast (a mutation of the
/// duration itself is kept).
fn shorten(text: Vec<u8>) -> Vec<u8> {
    let Ok(s) = String::from_utf8(text.clone()) else {
        return text;
    };
    let out: Vec<String> = s
        .lines()
        .map(|l| {
            match l
                .trim()
                .strip_prefix("duration = ")
                .and_then(|v| v.parse::<f64>().ok())
            {
                Some(v) if v > 0.5 => "duration = 0.5".to_string(),
                _ => l.to_string(),
            }
        })
        .collect();
    let mut r = out.join("\n");
    r.push('\n');
    r.into_bytes()
}

/// The outcome classes counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Class {
    Ok,
    LocatedError,
    UnlocatedError,
    Panic,
    Hang,
    NonFiniteOutput,
    OutsideWrite,
    /// Outputs beyond `MAX_OUTPUT_BYTES`.
    OversizeOutput,
}

/// The slowest run and the largest output of a campaign.
static SLOWEST_MS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
static LARGEST_OUTPUT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The bytes of every file under `dir`.
fn tree_bytes(dir: &Path) -> u64 {
    let Ok(rd) = std::fs::read_dir(dir) else { return 0 };
    rd.flatten()
        .map(|e| {
            let p = e.path();
            if p.is_dir() {
                tree_bytes(&p)
            } else {
                e.metadata().map(|m| m.len()).unwrap_or(0)
            }
        })
        .sum()
}

/// The work folder: a copy of `model-specs/` so that mutants sit beside the files they refer
/// to, and an output folder per mutant.
fn workdir(tag: &str) -> PathBuf {
    let w = PathBuf::from("target/mutants").join(tag);
    let _ = std::fs::remove_dir_all(&w);
    copy_tree(&root().join("model-specs"), &w.join("model-specs"));
    w
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_tree(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// (path, length) of every file under `dir` outside `out*` folders: what no run may change.
fn listing(dir: &Path) -> Vec<(PathBuf, u64)> {
    fn walk(d: &Path, base: &Path, out: &mut Vec<(PathBuf, u64)>) {
        let Ok(rd) = std::fs::read_dir(d) else { return };
        for e in rd.flatten() {
            let p = e.path();
            let rel = p.strip_prefix(base).unwrap().to_path_buf();
            if rel.to_string_lossy().starts_with("out") {
                continue;
            }
            match std::fs::symlink_metadata(&p) {
                Ok(m) if m.is_dir() => walk(&p, base, out),
                Ok(m) => out.push((rel, m.len())),
                Err(_) => {}
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

/// Run mutant `k` of `seed` in `w`; its class and a line describing a bad outcome.
fn one(w: &Path, k: usize, kind: Kind, seed: &Path, rng_seed: u64) -> (Class, Option<String>) {
    let mut rng = Lcg(rng_seed);
    let text = std::fs::read_to_string(seed).unwrap();
    let mut bytes = mutate(&text, &mut rng);
    let ms = w.join("model-specs");
    let (file, args): (PathBuf, Vec<String>) = match kind {
        Kind::Spec => {
            let f = ms.join(format!("mutant_{k}.toml"));
            let cmd = if rng.next_f64() < 0.3 { "analyze" } else { "derive" };
            (f.clone(), vec![cmd.into(), f.display().to_string()])
        }
        Kind::Scenario => {
            bytes = shorten(bytes);
            let f = ms.join("scenarios").join(format!("mutant_{k}.toml"));
            let out = w.join(format!("out_{k}"));
            (
                f.clone(),
                vec![
                    "simulate".into(),
                    f.display().to_string(),
                    "--out".into(),
                    out.display().to_string(),
                ],
            )
        }
        Kind::Study => {
            bytes = shorten(bytes);
            let f = ms.join("studies").join(format!("mutant_{k}.toml"));
            let out = w.join(format!("out_{k}"));
            (
                f.clone(),
                vec![
                    "study".into(),
                    f.display().to_string(),
                    "--out".into(),
                    out.display().to_string(),
                ],
            )
        }
        Kind::Published => {
            // A published folder of its own, with the specs beside it.
            let specs = w.join(format!("pub_{k}"));
            std::fs::create_dir_all(specs.join("published")).unwrap();
            let name = seed.file_name().unwrap();
            let model = String::from_utf8_lossy(&bytes).lines().find_map(|l| {
                l.strip_prefix("model = \"")
                    .and_then(|r| r.split('"').next())
                    .map(String::from)
            });
            if let Some(m) = model.filter(|m| {
                crate::common::specs()
                    .iter()
                    .any(|p| p.file_stem().unwrap() == m.as_str())
            }) {
                std::fs::copy(
                    root().join(format!("model-specs/{m}.toml")),
                    specs.join(format!("{m}.toml")),
                )
                .unwrap();
            }
            let f = specs.join("published").join(name);
            (
                f,
                vec!["check".into(), "--specs".into(), specs.display().to_string()],
            )
        }
    };
    std::fs::write(&file, &bytes).unwrap();
    let before = listing(w);
    let r = std::thread::Builder::new()
        .stack_size(256 << 20)
        .spawn(move || run(&args).map(|o| (o, args)))
        .unwrap()
        .join()
        .unwrap();
    let _ = std::fs::remove_file(&file);
    let mut after = listing(w);
    after.retain(|(p, _)| !p.starts_with(format!("pub_{k}")));
    let mut before = before;
    before.retain(|(p, _)| !p.starts_with(format!("pub_{k}")) && !p.ends_with(format!("mutant_{k}.toml")));
    after.retain(|(p, _)| !p.ends_with(format!("mutant_{k}.toml")));
    let written = tree_bytes(&w.join(format!("out_{k}")));
    let _ = std::fs::remove_dir_all(w.join(format!("out_{k}")));
    let _ = std::fs::remove_dir_all(w.join(format!("pub_{k}")));
    let describe = || {
        // Kept for reproducing: target/mutants/bad/K-NAME.
        let bad = PathBuf::from("target/mutants/bad");
        let _ = std::fs::create_dir_all(&bad);
        let kept = bad.join(format!("{k}-{}", seed.file_name().unwrap().to_string_lossy()));
        let _ = std::fs::write(&kept, &bytes);
        format!(
            "mutant {k} of {} ({kind:?}, seed {rng_seed}, kept as {})",
            seed.display(),
            kept.display()
        )
    };
    let (o, args) = match r {
        Ok(x) => x,
        Err(p) => return (Class::Panic, Some(format!("{}: {p}", describe()))),
    };
    if before != after {
        return (
            Class::OutsideWrite,
            Some(format!("{}: wrote outside its output folder", describe())),
        );
    }
    SLOWEST_MS.fetch_max(o.elapsed.as_millis() as u64, std::sync::atomic::Ordering::Relaxed);
    LARGEST_OUTPUT.fetch_max(written, std::sync::atomic::Ordering::Relaxed);
    if written > expr::limits::MAX_OUTPUT_BYTES {
        return (
            Class::OversizeOutput,
            Some(format!("{}: wrote {written} bytes", describe())),
        );
    }
    if o.elapsed > Duration::from_secs(60) {
        return (Class::Hang, Some(format!("{}: took {:?}", describe(), o.elapsed)));
    }
    if o.code == 0 {
        // A word the mutant itself contains (a title saying "nan") is an echo, not a result.
        let input = String::from_utf8_lossy(&bytes);
        if let Some(wd) =
            non_finite_word(&o.out).filter(|w| !input.contains(w.trim_start_matches(['-', '+'])))
        {
            return (
                Class::NonFiniteOutput,
                Some(format!("{}: exit 0 with `{wd}`", describe())),
            );
        }
        return (Class::Ok, None);
    }
    if !o.err.trim().is_empty() && located(&o.err, &args) {
        (Class::LocatedError, None)
    } else {
        let first = o.err.lines().next().unwrap_or("").to_string();
        (
            Class::UnlocatedError,
            Some(format!("{}: exit {} unlocated: {first}", describe(), o.code)),
        )
    }
}

/// Run `n` mutants with a fixed seed, spread over the seeds; the counts per class and the
/// descriptions of the bad ones.
fn campaign(n: usize, tag: &str, parallel: bool) -> (BTreeMap<Class, usize>, Vec<String>) {
    // One work folder per thread: a run's check of what changed outside its output folder
    // must not see the other thread's mutants.
    let pool = rayon::ThreadPoolBuilder::new()
        .stack_size(256 << 20)
        .build()
        .unwrap();
    let dirs: Vec<PathBuf> = (0..pool.current_num_threads().max(1))
        .map(|i| workdir(&format!("{tag}-{i}")))
        .collect();
    let here = |dirs: &[PathBuf]| dirs[rayon::current_thread_index().unwrap_or(0) % dirs.len()].clone();
    let seeds = seeds();
    let jobs: Vec<(usize, Kind, PathBuf, u64)> = (0..n)
        .map(|k| {
            let (kind, p) = seeds[k % seeds.len()].clone();
            (k, kind, p, 0x5eed_0000 + k as u64 * 7919)
        })
        .collect();
    let results: Vec<(Class, Option<String>)> = if parallel {
        pool.install(|| {
            jobs.par_iter()
                .map(|(k, kind, p, s)| one(&here(&dirs), *k, *kind, p, *s))
                .collect()
        })
    } else {
        jobs.iter()
            .map(|(k, kind, p, s)| one(&dirs[0], *k, *kind, p, *s))
            .collect()
    };
    let mut counts = BTreeMap::new();
    let mut bad = Vec::new();
    for (c, d) in results {
        *counts.entry(c).or_insert(0) += 1;
        if let Some(d) = d {
            bad.push(d);
        }
    }
    for w in &dirs {
        let _ = std::fs::remove_dir_all(w);
    }
    (counts, bad)
}

#[test]
fn every_mutant_is_handled() {
    let (counts, bad) = campaign(2000, "suite", true);
    let total: usize = counts.values().sum();
    assert_eq!(total, 2000);
    assert!(
        counts.get(&Class::LocatedError).copied().unwrap_or(0) > 500,
        "most mutants are errors: {counts:?}"
    );
    assert!(bad.is_empty(), "{counts:?}\n{}", bad.join("\n"));
}

#[test]
#[ignore = "a long campaign: ROLLGEN_MUTANTS=100000 cargo test --release --test integration many_mutants -- --ignored --nocapture"]
fn many_mutants() {
    let n: usize = std::env::var("ROLLGEN_MUTANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let t0 = std::time::Instant::now();
    let (counts, bad) = campaign(n, "campaign", true);
    println!("{n} mutants in {:.0?}", t0.elapsed());
    println!(
        "  slowest run {:.1} s, largest output {} bytes",
        SLOWEST_MS.load(std::sync::atomic::Ordering::Relaxed) as f64 / 1e3,
        LARGEST_OUTPUT.load(std::sync::atomic::Ordering::Relaxed)
    );
    for (c, k) in &counts {
        println!("  {c:?}: {k}");
    }
    for b in bad.iter().take(50) {
        println!("  {b}");
    }
    assert!(bad.is_empty(), "{} bad outcomes", bad.len());
}
