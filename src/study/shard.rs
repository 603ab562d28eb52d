//! Deterministic shards of a study (`rollgen study --shard K/N`) and their merge
//! (`rollgen study-merge`): a shard writes its cases' results and a manifest with the study's
//! fingerprint; the merge checks the manifests and writes the outputs of the whole study.
//!
//! Shard K of N runs the cases i (0-based, in the file's order) with i mod N = K − 1. It
//! writes `NAME.shard.json` (the manifest), `NAME.shard-cases.json` (every number of its
//! cases' results, each f64 as the shortest decimal text that reads back to the same bits)
//! and `NAME.csv` (its rows, for convenience). The fingerprint is a hash of the contents of
//! the study file, of every base scenario it or its cases name, and of every spec file those
//! read (`extends` included), never of a path or a time: the same study gives the same
//! fingerprint wherever it is run.

use super::{check_output_size, columns_of, load_base, load_bases, load_checked, Loaded, StudyResult};
use super::{Case, CaseResult};
use crate::output::OutDir;
use rollgen_derive::diag::Diagnostics;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The version of the shard files' format (`format` in both files).
pub const FORMAT: u32 = 1;

/// The ending of a shard's manifest file.
const MANIFEST_END: &str = ".shard.json";

/// `--shard K/N`: the K-th (1-based) of N interleaved slices of a study's cases.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// `K/N` with 1 ≤ K ≤ N ≤ `MAX_CASES`.
    fn from_str(s: &str) -> Result<Shard, String> {
        let max = expr::limits::MAX_CASES;
        let whole = |t: &str, what: &str| {
            t.trim().parse::<usize>().map_err(|_| {
                format!("`{s}`: {what} `{t}` is not a whole number; write K/N, e.g. 2/4 for the second of four shards")
            })
        };
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}`: write K/N, e.g. 2/4 for the second of four shards"))?;
        let (k, n) = (whole(k, "K")?, whole(n, "N")?);
        if n == 0 || n > max {
            return Err(format!("`{s}`: N must be between 1 and {max} (MAX_CASES)"));
        }
        if k == 0 || k > n {
            return Err(format!(
                "`{s}`: K must be between 1 and N = {n} (K counts from 1)"
            ));
        }
        Ok(Shard { k, n })
    }
}

impl Shard {
    /// The case indices (0-based, in the file's order) of this shard among `total` cases: the
    /// i with i mod N = K − 1.
    pub fn indices(&self, total: usize) -> Vec<usize> {
        (self.k - 1..total).step_by(self.n).collect()
    }
}

/// A shard's manifest (`NAME.shard.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    pub format: u32,
    /// The version of rollgen that ran the shard.
    pub rollgen: String,
    /// The study's name.
    pub study: String,
    /// The study file, as an absolute path: the merge reads it again from there.
    pub path: String,
    /// The study's fingerprint (32 hexadecimal digits).
    pub fingerprint: String,
    /// K of K/N.
    pub shard: usize,
    /// N of K/N.
    pub shards: usize,
    /// The number of cases of the whole study.
    pub cases: usize,
    /// The cases this shard ran (0-based, in the file's order).
    pub indices: Vec<usize>,
    /// The file of the results, in the same folder.
    pub results: String,
    /// The FNV-128 hash of the results file's bytes.
    pub results_hash: String,
}

/// A shard's results (`NAME.shard-cases.json`).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Results {
    format: u32,
    fingerprint: String,
    cases: Vec<ShardCase>,
}

/// One case's [`CaseResult`], every number exact.
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ShardCase {
    index: usize,
    name: String,
    params: BTreeMap<String, Exact>,
    x: Option<Exact>,
    values: BTreeMap<String, Exact>,
    events: Vec<(String, Exact)>,
    t_end: Exact,
    spectra: Vec<(String, Vec<(Exact, Exact)>)>,
    histories: BTreeMap<String, Vec<(Exact, Exact)>>,
}

/// A finite f64 written as the shortest decimal text that reads back to the same bits (a JSON
/// string: JSON readers need not parse numbers exactly, Rust's `str::parse` does).
#[derive(Debug, Clone, Copy)]
pub struct Exact(pub f64);

impl Serialize for Exact {
    /// The shortest round-trip text (`{:?}`: `0.1`, `1e-7`, `-0.0`).
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{:?}", self.0))
    }
}

impl<'de> Deserialize<'de> for Exact {
    /// The text read back exactly; a non-finite value is refused.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Exact, D::Error> {
        let t = String::deserialize(d)?;
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Exact(v)),
            _ => Err(serde::de::Error::custom(format!("`{t}` is not a finite number"))),
        }
    }
}

/// A value as [`Exact`]; an error naming `what` when it is not finite.
fn exact(v: f64, what: &dyn Fn() -> String) -> Result<Exact, String> {
    if v.is_finite() {
        Ok(Exact(v))
    } else {
        Err(format!(
            "{} is {v}, not a finite number: a shard stores only finite results",
            what()
        ))
    }
}

/// A series of points as [`Exact`] pairs.
fn exact_points(pts: &[(f64, f64)], what: &dyn Fn() -> String) -> Result<Vec<(Exact, Exact)>, String> {
    pts.iter()
        .map(|&(a, b)| Ok((exact(a, what)?, exact(b, what)?)))
        .collect()
}

/// Encode the text of a shard value and decode it again (for the tests of exactness).
pub fn round_trip(v: f64) -> Result<f64, String> {
    let text = serde_json::to_string(&Exact(v)).map_err(|e| e.to_string())?;
    serde_json::from_str::<Exact>(&text)
        .map(|e| e.0)
        .map_err(|e| e.to_string())
}

impl ShardCase {
    /// A case's results, every number checked finite.
    fn of(index: usize, c: &CaseResult) -> Result<ShardCase, String> {
        let name = &c.case.name;
        let at = |field: &str| format!("case `{name}`: {field}");
        let map = |m: &BTreeMap<String, f64>, field: &str| -> Result<BTreeMap<String, Exact>, String> {
            m.iter()
                .map(|(k, v)| Ok((k.clone(), exact(*v, &|| at(&format!("{field} `{k}`")))?)))
                .collect()
        };
        Ok(ShardCase {
            index,
            name: name.clone(),
            params: map(&c.case.params, "parameter")?,
            x: c.case.x.map(|x| exact(x, &|| at("x"))).transpose()?,
            values: map(&c.values, "output")?,
            events: c
                .events
                .iter()
                .map(|(n, t)| Ok((n.clone(), exact(*t, &|| at(&format!("event `{n}`")))?)))
                .collect::<Result<_, String>>()?,
            t_end: exact(c.t_end, &|| at("t_end"))?,
            spectra: c
                .spectra
                .iter()
                .map(|(s, p)| Ok((s.clone(), exact_points(p, &|| at(&format!("spectrum of `{s}`")))?)))
                .collect::<Result<_, String>>()?,
            histories: c
                .histories
                .iter()
                .map(|(s, p)| Ok((s.clone(), exact_points(p, &|| at(&format!("history of `{s}`")))?)))
                .collect::<Result<_, String>>()?,
        })
    }

    /// The case's results as the study holds them.
    fn into_result(self) -> CaseResult {
        let plain = |m: BTreeMap<String, Exact>| m.into_iter().map(|(k, v)| (k, v.0)).collect();
        let points = |p: Vec<(Exact, Exact)>| p.into_iter().map(|(a, b)| (a.0, b.0)).collect();
        CaseResult {
            case: Case {
                name: self.name,
                params: plain(self.params),
                x: self.x.map(|x| x.0),
            },
            values: plain(self.values),
            events: self.events.into_iter().map(|(n, t)| (n, t.0)).collect(),
            t_end: self.t_end.0,
            spectra: self.spectra.into_iter().map(|(s, p)| (s, points(p))).collect(),
            histories: self.histories.into_iter().map(|(s, p)| (s, points(p))).collect(),
        }
    }
}

/// The study's fingerprint: the contents of the study file, of each base scenario (the
/// study's, then the cases' in their order, each once) and of every spec file it reads.
pub fn fingerprint(l: &Loaded) -> Result<String, Diagnostics> {
    let mut h = expr::Fnv128::new();
    h.str("rollgen study fingerprint 1");
    h.str(&l.sources.get(l.id).text);
    let names = std::iter::once(&l.file.study.base)
        .chain(l.file.cases.iter().filter_map(|c| c.get_ref().base.as_ref()));
    let mut seen: Vec<&str> = Vec::new();
    for b in names {
        if seen.contains(&b.get_ref().as_str()) {
            continue;
        }
        seen.push(b.get_ref());
        let base = load_base(l, b)?;
        let sc = &base.scenario;
        h.str(b.get_ref()).str(&sc.sources.get(sc.file).text);
        let sys = rollgen_derive::resolve::load(&sc.spec_path())?;
        h.u64(sys.sources.files.len() as u64);
        for f in &sys.sources.files {
            h.str(&f.text);
        }
    }
    Ok(h.hex())
}

/// The file names of a study's shard files: the manifest and the results.
fn file_names(study: &str) -> (String, String) {
    (
        format!("{study}{MANIFEST_END}"),
        format!("{study}.shard-cases.json"),
    )
}

/// `rollgen study FILE --shard K/N`: run the shard's cases and write its results, its CSV and
/// (last) its manifest into `out`; returns the manifest and the files written.
pub fn run_shard(
    path: &Path,
    shard: Shard,
    out: &mut OutDir,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Manifest, Vec<PathBuf>), String> {
    let l = load_checked(path).map_err(|d| d.render())?;
    let fp = fingerprint(&l).map_err(|d| d.render())?;
    let total = l.file.cases.len();
    let indices = shard.indices(total);
    let r = super::run_selected(path, Some(&indices), progress).map_err(|d| d.render())?;
    // The study and its files read again: they must not have changed while the cases ran.
    let again = load_checked(path).map_err(|d| d.render())?;
    if fingerprint(&again).map_err(|d| d.render())? != fp {
        return Err(format!(
            "{}: the study or one of its scenario or spec files changed while the shard ran; run it again",
            path.display()
        ));
    }
    let expected: Vec<&String> = indices
        .iter()
        .map(|&i| l.file.cases[i].get_ref().name.get_ref())
        .collect();
    let got: Vec<&String> = r.cases.iter().map(|c| &c.case.name).collect();
    if got != expected {
        return Err(format!(
            "{}: the shard ran cases {got:?}, not {expected:?}",
            path.display()
        ));
    }
    let cases = indices
        .iter()
        .zip(&r.cases)
        .map(|(&i, c)| ShardCase::of(i, c))
        .collect::<Result<Vec<_>, String>>()?;
    let results = Results {
        format: FORMAT,
        fingerprint: fp.clone(),
        cases,
    };
    let bytes = serde_json::to_vec(&results).map_err(|e| format!("the shard's results: {e}"))?;
    let study = l.file.study.name.get_ref().clone();
    let (mname, rname) = file_names(&study);
    let abs = std::path::absolute(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let manifest = Manifest {
        format: FORMAT,
        rollgen: env!("CARGO_PKG_VERSION").to_string(),
        study: study.clone(),
        path: abs
            .to_str()
            .ok_or_else(|| format!("{}: the study's path is not UTF-8", abs.display()))?
            .to_string(),
        fingerprint: fp,
        shard: shard.k,
        shards: shard.n,
        cases: total,
        indices,
        results: rname.clone(),
        results_hash: expr::Fnv128::new().bytes(&bytes).hex(),
    };
    let mut files = vec![out.write(&rname, &bytes)?];
    files.push(out.write(&format!("{study}.csv"), super::csv(&r).as_bytes())?);
    let mut text = serde_json::to_string_pretty(&manifest).map_err(|e| e.to_string())?;
    text.push('\n');
    files.push(out.write(&mname, text.as_bytes())?);
    Ok((manifest, files))
}

/// The bytes of a file of a shard's folder: a regular file of at most `max` bytes.
fn read_file(path: &Path, max: u64) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if !meta.is_file() {
        return Err(format!("{}: not a regular file", path.display()));
    }
    if meta.len() > max {
        return Err(format!(
            "{}: {} bytes, more than the {max} a shard's file may have",
            path.display(),
            meta.len()
        ));
    }
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// The manifest in a shard's folder: its only `*.shard.json`.
fn read_manifest(dir: &Path) -> Result<Manifest, String> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: cannot read the shard's folder: {e}", dir.display()))?;
    let mut found: Vec<String> = entries
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(MANIFEST_END))
        .collect();
    found.sort();
    let name = match found.as_slice() {
        [one] => one,
        [] => {
            return Err(format!(
                "{}: no shard manifest (NAME{MANIFEST_END}) here; give the --out folders of `rollgen study FILE --shard K/N`",
                dir.display()
            ))
        }
        many => {
            return Err(format!(
                "{}: several shard manifests ({}); give each shard its own --out folder",
                dir.display(),
                many.join(", ")
            ))
        }
    };
    let path = dir.join(name);
    let bytes = read_file(&path, expr::limits::MAX_FILE_BYTES)?;
    let m: Manifest = serde_json::from_slice(&bytes).map_err(|e| {
        format!(
            "{}: not a shard manifest of this rollgen (format {FORMAT}): {e}",
            path.display()
        )
    })?;
    if m.format != FORMAT {
        return Err(format!(
            "{}: a shard manifest of format {}; this rollgen reads format {FORMAT}",
            path.display(),
            m.format
        ));
    }
    Ok(m)
}

/// The shards' manifests agree: one study (fingerprint), one N, every K once, each shard's
/// indices those of its K. Returns them ordered by K.
fn check_manifests(dirs: &[PathBuf], ms: Vec<Manifest>) -> Result<Vec<(PathBuf, Manifest)>, String> {
    let (d0, m0) = (&dirs[0], &ms[0]);
    for (d, m) in dirs.iter().zip(&ms).skip(1) {
        if m.fingerprint != m0.fingerprint {
            return Err(format!(
                "{} and {}: shards of different studies or study files (study `{}` fingerprint {}, study `{}` fingerprint {})",
                d0.display(), d.display(), m0.study, m0.fingerprint, m.study, m.fingerprint
            ));
        }
        if m.shards != m0.shards {
            return Err(format!(
                "{} and {}: shards of different splits (N = {} and N = {}); every shard must be K/N with the same N",
                d0.display(), d.display(), m0.shards, m.shards
            ));
        }
        if m.rollgen != m0.rollgen || m.cases != m0.cases {
            return Err(format!(
                "{} and {}: shards written by rollgen {} and {} over {} and {} cases",
                d0.display(),
                d.display(),
                m0.rollgen,
                m.rollgen,
                m0.cases,
                m.cases
            ));
        }
    }
    let n = m0.shards;
    let mut by_k: BTreeMap<usize, (PathBuf, Manifest)> = BTreeMap::new();
    for (d, m) in dirs.iter().zip(ms) {
        let shard = Shard { k: m.shard, n };
        if m.shard == 0 || m.shard > n || m.indices != shard.indices(m.cases) {
            return Err(format!(
                "{}: the manifest's shard {}/{n} does not hold the cases i with i mod {n} = K − 1",
                d.display(),
                m.shard
            ));
        }
        if let Some((other, _)) = by_k.get(&m.shard) {
            return Err(format!(
                "shard {}/{n} is given twice: {} and {}; give each K once",
                m.shard,
                other.display(),
                d.display()
            ));
        }
        by_k.insert(m.shard, (d.clone(), m));
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| !by_k.contains_key(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "shard {} missing: the merge needs all {n} shards, each K in 1..={n} once",
            if missing.len() == 1 {
                format!("{} is", missing[0])
            } else {
                format!("{} are", missing.join(", "))
            }
        ));
    }
    Ok(by_k.into_values().collect())
}

/// The study file the shards record, read again; refused when its fingerprint (its content
/// or that of its scenarios and specs) is no longer the shards'.
fn reload_study(m: &Manifest) -> Result<Loaded, String> {
    let path = Path::new(&m.path);
    let l = load_checked(path).map_err(|d| {
        format!(
            "the study file {} that the shards ran cannot be read again:\n{}",
            path.display(),
            d.render()
        )
    })?;
    let fp = fingerprint(&l).map_err(|d| d.render())?;
    if fp != m.fingerprint {
        return Err(format!(
            "{}: the study file, or a scenario or spec file it reads, changed since the shards ran (fingerprint {fp}, the shards' {}); run the shards again",
            path.display(),
            m.fingerprint
        ));
    }
    Ok(l)
}

/// A shard's results, checked against its manifest (hash, fingerprint, cases).
fn read_results(dir: &Path, m: &Manifest, l: &Loaded) -> Result<Vec<CaseResult>, String> {
    let path = dir.join(&m.results);
    if Path::new(&m.results).file_name() != Some(std::ffi::OsStr::new(&m.results)) {
        return Err(format!("{}: the results file is not a plain name", dir.display()));
    }
    let bytes = read_file(&path, expr::limits::MAX_SHARD_BYTES)?;
    if expr::Fnv128::new().bytes(&bytes).hex() != m.results_hash {
        return Err(format!(
            "{}: its content is not what the shard wrote (the manifest's hash differs); run the shard again",
            path.display()
        ));
    }
    let r: Results = serde_json::from_slice(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    let indices: Vec<usize> = r.cases.iter().map(|c| c.index).collect();
    if r.format != FORMAT || r.fingerprint != m.fingerprint || indices != m.indices {
        return Err(format!(
            "{}: the results do not match the manifest",
            path.display()
        ));
    }
    let mut out = Vec::new();
    for c in r.cases {
        let want = l.file.cases[c.index].get_ref().name.get_ref();
        if &c.name != want {
            return Err(format!(
                "{}: case {} is `{}`, the study's is `{want}`",
                path.display(),
                c.index,
                c.name
            ));
        }
        out.push(c.into_result());
    }
    Ok(out)
}

/// `rollgen study-merge`: the study's result rebuilt from its shards' folders, in the file's
/// case order, after every check (see the module docs).
pub fn merge(dirs: &[PathBuf]) -> Result<StudyResult, String> {
    if dirs.is_empty() {
        return Err("give the shards' folders".into());
    }
    let ms = dirs
        .iter()
        .map(|d| read_manifest(d))
        .collect::<Result<Vec<_>, _>>()?;
    let shards = check_manifests(dirs, ms)?;
    let l = reload_study(&shards[0].1)?;
    if l.file.cases.len() != shards[0].1.cases {
        return Err(format!(
            "{}: the number of cases changed since the shards ran",
            l.path.display()
        ));
    }
    let columns = columns_of(&l.file);
    let bases = load_bases(&l).map_err(|d| d.render())?;
    check_output_size(&l, &bases, &columns).map_err(|d| d.render())?;
    let mut bytes = 0u64;
    for (d, m) in &shards {
        let p = d.join(&m.results);
        bytes += std::fs::metadata(&p)
            .map_err(|e| format!("{}: {e}", p.display()))?
            .len();
    }
    let max = expr::limits::MAX_SHARD_BYTES;
    if bytes > max {
        return Err(format!(
            "the shards' results are {bytes} bytes, more than {max} (MAX_SHARD_BYTES)"
        ));
    }
    let mut cases: Vec<Option<CaseResult>> = vec![None; l.file.cases.len()];
    for (d, m) in &shards {
        for (i, c) in m.indices.iter().zip(read_results(d, m, &l)?) {
            cases[*i] = Some(c);
        }
    }
    let cases = cases
        .into_iter()
        .collect::<Option<Vec<_>>>()
        .ok_or("a case is in no shard")?;
    Ok(StudyResult {
        file: l.file,
        columns,
        cases,
    })
}
