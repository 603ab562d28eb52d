//! Hostile input: the regression corpus of `tests/hostile/*.case` and the mutation test.
//!
//! Every case runs the command line in process (`rollgen::cli::main`, exactly what the binary
//! runs) in a scratch folder, and must: not panic; finish (the code's own limits stop it; the
//! time is asserted only as a hang detector); exit 0 with no non-finite number in its output,
//! or exit non-zero with a diagnostic that names a file, line and column or a command-line
//! argument; write nothing outside the output folder. The corpus also snapshots each case's
//! exit status and messages, so a change in how an error is reported shows up as a diff.
//!
//! A case file: `#` comments, then `$ ARGS` (the command line; `IN/` is the case's input
//! folder, `OUT` its output folder, `{ROOT}/` the repository), `@ symlink LINK TARGET`,
//! `@ fifo PATH`, `@ dir PATH`, `@ file PATH TEXT`, `@ big PATH BYTES` (set-up, relative to
//! the scratch folder), and `=== NAME` blocks
//! with the input files (in `IN/`); in a block, `{ROOT}` is the repository and `\xNN` a raw
//! byte.

use crate::common::root;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What one run of the command line did.
pub struct Outcome {
    pub code: i32,
    pub out: String,
    pub err: String,
    pub elapsed: Duration,
}

/// A scratch folder for one case: `in/`, `out/`, and a sentinel file beside them that no run
/// may touch.
pub struct Scratch {
    pub dir: PathBuf,
}

impl Scratch {
    /// A folder under `target/hostile/`, named relative to the repository (the tests run
    /// there), so that the paths in messages, and the snapshots, are the same on every machine.
    pub fn new(tag: &str) -> Scratch {
        let dir = PathBuf::from("target/hostile").join(tag);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("in")).unwrap();
        std::fs::write(dir.join("sentinel.txt"), "untouched").unwrap();
        Scratch { dir }
    }
    pub fn input(&self, name: &str) -> PathBuf {
        self.dir.join("in").join(name)
    }
    /// Every file outside `out/` and `in/` (what a run must not create or change), with its
    /// contents.
    pub fn outside(&self) -> Vec<(PathBuf, Vec<u8>)> {
        let mut v = Vec::new();
        walk(&self.dir, &mut |p| {
            let rel = p.strip_prefix(&self.dir).unwrap();
            if !rel.starts_with("out") && !rel.starts_with("in") {
                v.push((rel.to_path_buf(), std::fs::read(p).unwrap_or_default()));
            }
        });
        v.sort();
        v
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn walk(dir: &Path, f: &mut dyn FnMut(&Path)) {
    let Ok(rd) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        let Ok(m) = std::fs::symlink_metadata(&p) else {
            continue;
        };
        if m.is_dir() {
            walk(&p, f);
        } else if m.is_file() {
            f(&p);
        }
    }
}

/// Run `args` in process; a panic is caught and reported as one.
pub fn run(args: &[String]) -> Result<Outcome, String> {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let t0 = Instant::now();
    let code = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut io = rollgen::cli::Io {
            out: &mut out,
            err: &mut err,
            progress: false,
        };
        let mut argv = vec!["rollgen".to_string()];
        argv.extend(args.iter().cloned());
        rollgen::cli::main(argv.into_iter().map(Into::into), &mut io)
    }))
    .map_err(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        format!("panicked: {msg}")
    })?;
    Ok(Outcome {
        code,
        out: String::from_utf8_lossy(&out).into_owned(),
        err: String::from_utf8_lossy(&err).into_owned(),
        elapsed: t0.elapsed(),
    })
}

/// A non-finite number printed as a result (`NaN`, `inf`), as a word of the output.
pub fn non_finite_word(s: &str) -> Option<String> {
    s.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '+' || c == '.'))
        .find(|w| {
            let w = w.trim_start_matches(['-', '+']);
            matches!(w, "NaN" | "nan" | "inf" | "Inf" | "infinity" | "Infinity")
        })
        .map(String::from)
}

/// Does a failed run say where: a `file:line:col:` location, or (for a file that cannot be
/// read at all, an option's value, or a usage error) the command line itself. A message that names a file but no
/// line and column is not located.
pub fn located(err: &str, args: &[String]) -> bool {
    let has_location = err.lines().any(|l| {
        // `path:LINE:COL` anywhere on the line (after a `-->` or at its start).
        l.split(|c: char| c.is_whitespace()).any(|w| {
            let mut p = w.trim_end_matches(':').rsplitn(3, ':');
            let (c, l, f) = (p.next(), p.next(), p.next());
            let digits =
                |s: Option<&str>| s.is_some_and(|s| !s.is_empty() && s.chars().all(|c| c.is_ascii_digit()));
            digits(c) && digits(l) && f.is_some_and(|f| !f.is_empty())
        })
    });
    // A file of the command line that cannot be opened as a whole is located by the command line.
    let unreadable_argument = args.iter().filter(|a| a.contains('/')).any(|a| {
        err.lines()
            .next()
            .is_some_and(|l| l.contains("cannot read") && l.contains(a.as_str()))
    });
    let usage = err.starts_with("error: ") && err.contains("Usage:");
    // An option's value at fault: the option is its location (`--params: m is given twice`).
    let option = err.lines().any(|l| l.starts_with("--") && l.contains(':'));
    has_location || unreadable_argument || usage || option
}

/// Check the invariants of one run; returns what is wrong.
pub fn violations(o: &Outcome, before: &[(PathBuf, Vec<u8>)], after: &[(PathBuf, Vec<u8>)]) -> Vec<String> {
    let mut v = Vec::new();
    if before != after {
        v.push("a file outside the output folder was created or changed".into());
    }
    if o.code == 0 {
        if let Some(w) = non_finite_word(&o.out) {
            v.push(format!("exit 0 with `{w}` in the output"));
        }
    } else if o.err.trim().is_empty() {
        v.push(format!("exit {} without a message", o.code));
    }
    if o.elapsed > Duration::from_secs(60) {
        v.push(format!("took {:?}: the limits did not stop it", o.elapsed));
    }
    v
}

struct Case {
    args: String,
    setup: Vec<String>,
    files: Vec<(String, Vec<u8>)>,
}

fn parse_case(text: &str) -> Case {
    let mut args = String::new();
    let mut setup = Vec::new();
    let mut files: Vec<(String, Vec<u8>)> = Vec::new();
    let mut current: Option<(String, String)> = None;
    // `{ROOT}` in a file is the repository, relative to the file's folder (`target/hostile/
    // CASE/in/...`), so that every path in a message is relative and the same on every machine.
    let flush = |cur: &mut Option<(String, String)>, files: &mut Vec<(String, Vec<u8>)>| {
        if let Some((name, body)) = cur.take() {
            let depth = 4 + name.matches('/').count();
            let up = vec![".."; depth].join("/");
            files.push((name, unescape(&body.replace("{ROOT}", &up))));
        }
    };
    for line in text.split_inclusive('\n') {
        if let Some(name) = line.strip_prefix("=== ") {
            flush(&mut current, &mut files);
            current = Some((name.trim().to_string(), String::new()));
            continue;
        }
        match &mut current {
            Some((_, body)) => body.push_str(line),
            None => {
                if let Some(a) = line.strip_prefix("$ ") {
                    args = a.trim().to_string();
                } else if let Some(s) = line.strip_prefix("@ ") {
                    setup.push(s.trim().to_string());
                }
            }
        }
    }
    flush(&mut current, &mut files);
    Case { args, setup, files }
}

/// `\xNN` as a raw byte.
fn unescape(s: &str) -> Vec<u8> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'\\' && b.get(i + 1) == Some(&b'x') {
            if let Some(v) = s.get(i + 2..i + 4).and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                i += 4;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    out
}

/// Split a command line at spaces; `IN/x`, `OUT` and `{ROOT}` become paths.
fn argv(args: &str, s: &Scratch) -> Vec<String> {
    let d = s.dir.display().to_string();
    assert_eq!(
        std::env::current_dir().unwrap(),
        root(),
        "the corpus runs from the repository"
    );
    args.split_whitespace()
        .map(|a| {
            a.replace("IN/", &format!("{d}/in/"))
                .replace("OUT", &format!("{d}/out"))
                .replace("{ROOT}/", "")
        })
        .collect()
}

/// What a snapshot shows: the status and the messages, scratch and repository paths elided.
fn shown(o: &Outcome, s: &Scratch) -> String {
    let d = s.dir.display().to_string();
    let clean = |t: &str| t.replace(&d, "$DIR");
    let mut text = format!("exit {}\n", o.code);
    if o.code == 0 {
        // Successful runs print results, not worth a snapshot in full: their first lines.
        for l in clean(&o.out).lines().take(6) {
            text += &format!("out: {l}\n");
        }
    }
    text += &clean(&o.err);
    text
}

#[test]
fn the_hostile_corpus_is_rejected_with_located_diagnostics() {
    let dir = root().join("tests/hostile");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "case"))
        .collect();
    files.sort();
    assert!(files.len() >= 40, "the corpus has {} cases", files.len());
    let mut failures = Vec::new();
    for path in files {
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let case = parse_case(&std::fs::read_to_string(&path).unwrap());
        let s = Scratch::new(&name);
        for (f, bytes) in &case.files {
            let p = s.input(f);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, bytes).unwrap();
        }
        for st in &case.setup {
            let w: Vec<&str> = st.split_whitespace().collect();
            let at = |p: &str| s.dir.join(p);
            match w.as_slice() {
                ["symlink", link, target] => {
                    std::fs::create_dir_all(at(link).parent().unwrap()).unwrap();
                    std::os::unix::fs::symlink(at(target), at(link)).unwrap();
                }
                ["fifo", p] => {
                    let st = std::process::Command::new("mkfifo").arg(at(p)).status().unwrap();
                    assert!(st.success());
                }
                ["dir", p] => std::fs::create_dir_all(at(p)).unwrap(),
                ["big", p, n] => {
                    let n: usize = n.parse().unwrap();
                    std::fs::write(at(p), format!("#{}\n", "x".repeat(n.saturating_sub(2)))).unwrap();
                }
                ["file", p, text] => {
                    std::fs::create_dir_all(at(p).parent().unwrap()).unwrap();
                    std::fs::write(at(p), text).unwrap();
                }
                _ => panic!("{name}: unknown set-up `{st}`"),
            }
        }
        let before = s.outside();
        let args = argv(&case.args, &s);
        let o = match run(&args) {
            Ok(o) => o,
            Err(p) => {
                failures.push(format!("{name}: {p}"));
                continue;
            }
        };
        let after = s.outside();
        for v in violations(&o, &before, &after) {
            failures.push(format!("{name}: {v}"));
        }
        if o.code != 0 && !located(&o.err, &args) {
            failures.push(format!(
                "{name}: the error names no file, line and column:\n{}",
                o.err
            ));
        }
        let text = shown(&o, &s);
        insta::with_settings!({ snapshot_suffix => name.clone(), prepend_module_to_snapshot => false }, {
            insta::assert_snapshot!("hostile", text);
        });
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
