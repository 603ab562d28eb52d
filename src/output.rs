//! The output folder a user gives (`--out DIR`): every file rollgen writes stays inside it,
//! under a plain name; nothing is written through a symbolic link; and a file rollgen did not
//! write is never overwritten without `--force`.
//!
//! What rollgen wrote is recorded in `DIR/.rollgen-outputs`, one line per file: the hash of
//! the content it wrote (FNV-128, hexadecimal) and the relative path. A second run may replace
//! its own files, but not one the user has since changed (its content no longer has the
//! recorded hash). One run writes into a folder at a time: `DIR/.rollgen-lock` is locked
//! (`flock`, released when the run ends, however it ends) while an `OutDir` is open, and a
//! second run is refused with a message instead of racing the first for the manifest. Each file is written to a fresh temporary name in its
//! directory (created with `create_new`, which never follows a link) and renamed over the
//! target, so a reader never sees half a file and a link planted at the target is refused
//! rather than followed.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Component, Path, PathBuf};

static ALLOW_LARGE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// `--allow-large`: runs may write more than [`expr::limits::MAX_OUTPUT_BYTES`].
pub fn allow_large(on: bool) {
    ALLOW_LARGE.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// `Ok` when `bytes` are within the output cap (or `--allow-large` was given); else the
/// refusal, with the estimate, starting with `what`.
pub fn within_cap(bytes: u64, what: &str) -> Result<(), String> {
    let cap = expr::limits::MAX_OUTPUT_BYTES;
    if bytes <= cap || ALLOW_LARGE.load(std::sync::atomic::Ordering::Relaxed) {
        return Ok(());
    }
    Err(format!(
        "{what} would write about {} MB, more than the limit of {} MB (MAX_OUTPUT_BYTES)\n  help: fewer samples, plots or cases; or pass --allow-large to write it anyway",
        bytes / 1_000_000,
        cap / 1_000_000
    ))
}

/// The manifest of the files rollgen wrote in a folder.
pub const MANIFEST: &str = ".rollgen-outputs";

/// The lock file of a folder being written.
pub const LOCK: &str = ".rollgen-lock";

pub struct OutDir {
    root: PathBuf,
    force: bool,
    /// Relative path → the hash of what rollgen wrote there (`None`: an entry of an older
    /// manifest, without hashes).
    manifest: BTreeMap<String, Option<String>>,
    counter: u64,
    /// Figure stem (relative path without extension, `/`-separated) → its caption, as the
    /// writers of figures register them; the HTML pages read them.
    captions: BTreeMap<String, String>,
    /// Held (locked) for the life of the `OutDir`.
    _lock: std::fs::File,
}

/// The content hash recorded for a file.
fn content_hash(bytes: &[u8]) -> String {
    expr::Fnv128::new().bytes(bytes).hex()
}

/// Lock the folder for this run, or say which run holds it.
fn lock(root: &Path) -> Result<std::fs::File, String> {
    let path = root.join(LOCK);
    if let Ok(m) = std::fs::symlink_metadata(&path) {
        if !m.is_file() {
            return Err(format!(
                "{}: rollgen's lock file is not a regular file",
                path.display()
            ));
        }
    }
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| format!("--out {}: cannot create the lock file: {e}", root.display()))?;
    match f.try_lock() {
        Ok(()) => Ok(f),
        Err(std::fs::TryLockError::WouldBlock) => Err(format!(
            "--out {}: another rollgen run is writing into this folder; wait for it to finish, or give another --out",
            root.display()
        )),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(format!("--out {}: cannot lock the folder: {e}", root.display()))
        }
    }
}

impl OutDir {
    /// Open (create) the folder. It may already exist, and may itself be a link the user
    /// gave; it must be a directory.
    pub fn open(root: &Path, force: bool) -> Result<OutDir, String> {
        match std::fs::metadata(root) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(format!("--out {}: not a directory", root.display())),
            Err(_) => std::fs::create_dir_all(root)
                .map_err(|e| format!("--out {}: cannot create the folder: {e}", root.display()))?,
        }
        let lock = lock(root)?;
        let mut manifest = BTreeMap::new();
        let mpath = root.join(MANIFEST);
        if let Ok(meta) = std::fs::symlink_metadata(&mpath) {
            if !meta.is_file() {
                return Err(format!(
                    "{}: rollgen's record of its outputs is not a regular file (a link or folder was put there)",
                    mpath.display()
                ));
            }
            if meta.len() > expr::limits::MAX_FILE_BYTES {
                return Err(format!(
                    "{}: too large to be rollgen's record of its outputs",
                    mpath.display()
                ));
            }
            let text = std::fs::read_to_string(&mpath).map_err(|e| format!("{}: {e}", mpath.display()))?;
            for line in text.lines().filter(|l| !l.is_empty()) {
                match line.split_once(' ') {
                    Some((h, path)) if h.len() == 32 && h.bytes().all(|b| b.is_ascii_hexdigit()) => {
                        manifest.insert(path.to_string(), Some(h.to_string()));
                    }
                    _ => {
                        manifest.insert(line.to_string(), None);
                    }
                }
            }
        }
        Ok(OutDir {
            root: root.to_path_buf(),
            force,
            manifest,
            counter: 0,
            captions: BTreeMap::new(),
            _lock: lock,
        })
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Record the caption of the figure written as `stem.svg` / `stem.png` (`stem` relative
    /// to the folder, as given to [`OutDir::write`] without the extension): what it shows and
    /// the scenario, study or model it comes from. The HTML pages print it under the figure.
    pub fn caption(&mut self, stem: &str, caption: impl Into<String>) {
        self.captions.insert(stem.replace('\\', "/"), caption.into());
    }

    /// The caption recorded for a figure's stem, if any.
    pub fn caption_of(&self, stem: &str) -> Option<&str> {
        self.captions.get(stem).map(String::as_str)
    }

    /// The checked path of `rel` (a relative path of plain names), its folders created.
    fn target(&self, rel: &str) -> Result<PathBuf, String> {
        let p = Path::new(rel);
        let parts: Vec<&str> = p
            .components()
            .map(|c| match c {
                Component::Normal(s) => s.to_str().filter(|s| plain(s)).ok_or(()),
                _ => Err(()),
            })
            .collect::<Result<_, _>>()
            .map_err(|_| format!("`{rel}` is not a plain file name inside the output folder"))?;
        if parts.is_empty() {
            return Err(format!("`{rel}` is not a file name"));
        }
        let mut dir = self.root.clone();
        for d in &parts[..parts.len() - 1] {
            dir.push(d);
            match std::fs::symlink_metadata(&dir) {
                Ok(m) if m.file_type().is_symlink() => {
                    return Err(format!(
                        "{} is a symbolic link: rollgen does not write through links",
                        dir.display()
                    ))
                }
                Ok(m) if !m.is_dir() => return Err(format!("{} is not a folder", dir.display())),
                Ok(_) => {}
                Err(_) => {
                    std::fs::create_dir(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?
                }
            }
        }
        let target = dir.join(parts[parts.len() - 1]);
        match std::fs::symlink_metadata(&target) {
            Ok(m) if m.file_type().is_symlink() => Err(format!(
                "{} is a symbolic link: rollgen does not write through links (remove it)",
                target.display()
            )),
            Ok(m) if !m.is_file() => Err(format!("{} exists and is not a file", target.display())),
            Ok(_) if self.force => Ok(target),
            Ok(m) => match self.manifest.get(&parts.join("/")) {
                None => Err(format!(
                    "{} exists and was not written by rollgen: move it, or pass --force to overwrite it",
                    target.display()
                )),
                Some(Some(h)) if !same_content(&target, m.len(), h) => Err(format!(
                    "{} was written by rollgen but has been changed since: move it, or pass --force to overwrite it",
                    target.display()
                )),
                Some(_) => Ok(target),
            },
            _ => Ok(target),
        }
    }

    /// A fresh temporary file beside `target`, created with `create_new`.
    fn temporary(&mut self, target: &Path) -> Result<PathBuf, String> {
        let dir = target.parent().unwrap_or(&self.root);
        loop {
            self.counter += 1;
            let ext = target.extension().and_then(|e| e.to_str()).unwrap_or("tmp");
            let tmp = dir.join(format!(
                ".rollgen-tmp-{}-{}.{ext}",
                std::process::id(),
                self.counter
            ));
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&tmp)
            {
                Ok(_) => return Ok(tmp),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(format!("cannot write in {}: {e}", dir.display())),
            }
        }
    }

    /// Write `rel` with `fill`, which writes the file at the temporary path it is given.
    pub fn write_with(
        &mut self,
        rel: &str,
        fill: impl FnOnce(&Path) -> Result<(), String>,
    ) -> Result<PathBuf, String> {
        let target = self.target(rel).map_err(|e| format!("--out: {e}"))?;
        let tmp = self.temporary(&target)?;
        if let Err(e) = fill(&tmp) {
            let _ = std::fs::remove_file(&tmp);
            return Err(format!("{}: {e}", target.display()));
        }
        std::fs::rename(&tmp, &target).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("cannot write {}: {e}", target.display())
        })?;
        let bytes =
            std::fs::read(&target).map_err(|e| format!("cannot read back {}: {e}", target.display()))?;
        self.record(rel, content_hash(&bytes))?;
        Ok(target)
    }

    /// Write `rel` with these bytes.
    pub fn write(&mut self, rel: &str, bytes: &[u8]) -> Result<PathBuf, String> {
        self.write_with(rel, |tmp| {
            std::fs::OpenOptions::new()
                .write(true)
                .truncate(true)
                .open(tmp)
                .and_then(|mut f| f.write_all(bytes))
                .map_err(|e| e.to_string())
        })
    }

    fn record(&mut self, rel: &str, hash: String) -> Result<(), String> {
        let key = Path::new(rel)
            .components()
            .filter_map(|c| c.as_os_str().to_str())
            .collect::<Vec<_>>()
            .join("/");
        if self.manifest.insert(key, Some(hash.clone())) == Some(Some(hash)) {
            return Ok(());
        }
        let text: String = self
            .manifest
            .iter()
            .map(|(path, h)| match h {
                Some(h) => format!("{h} {path}\n"),
                None => format!("{path}\n"),
            })
            .collect();
        let target = self.root.join(MANIFEST);
        let tmp = self.temporary(&target)?;
        std::fs::write(&tmp, text)
            .and_then(|_| std::fs::rename(&tmp, &target))
            .map_err(|e| format!("cannot record the outputs in {}: {e}", target.display()))
    }
}

/// Whether the file at `path` (of `len` bytes) still has the content hash `h`.
fn same_content(path: &Path, len: u64, h: &str) -> bool {
    if len > 1 << 30 {
        return false;
    }
    std::fs::read(path).is_ok_and(|b| content_hash(&b) == h)
}

/// A plain file name: letters, digits, `_`, `-` and `.`, not starting with `.` or `-`.
fn plain(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 200
        && !s.starts_with('.')
        && !s.starts_with('-')
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rollgen-out-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn files_stay_inside_and_foreign_files_are_kept() {
        let d = scratch("inside");
        let mut o = OutDir::open(&d, false).unwrap();
        o.write("a.csv", b"1").unwrap();
        // Its own file may be replaced.
        o.write("a.csv", b"2").unwrap();
        assert_eq!(std::fs::read(d.join("a.csv")).unwrap(), b"2");
        for bad in ["../x.csv", "/etc/x", "sub/../../x", ".hidden", ""] {
            assert!(o.write(bad, b"x").is_err(), "{bad}");
        }
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        let e = o.write("notes.txt", b"x").unwrap_err();
        assert!(e.contains("was not written by rollgen"), "{e}");
        assert_eq!(std::fs::read_to_string(d.join("notes.txt")).unwrap(), "mine");
        // While a run writes, a second one is refused.
        let e = OutDir::open(&d, false).err().unwrap();
        assert!(e.contains("another rollgen run is writing"), "{e}");
        drop(o);
        // A second run remembers what rollgen wrote.
        let mut o2 = OutDir::open(&d, false).unwrap();
        o2.write("a.csv", b"3").unwrap();
        drop(o2);
        let mut forced = OutDir::open(&d, true).unwrap();
        forced.write("notes.txt", b"x").unwrap();
    }

    #[test]
    fn a_file_changed_since_rollgen_wrote_it_is_kept() {
        let d = scratch("changed");
        let mut o = OutDir::open(&d, false).unwrap();
        o.write("a.csv", b"rollgen's").unwrap();
        drop(o);
        std::fs::write(d.join("a.csv"), "the user's edit").unwrap();
        let mut o = OutDir::open(&d, false).unwrap();
        let e = o.write("a.csv", b"new").unwrap_err();
        assert!(e.contains("has been changed since"), "{e}");
        assert_eq!(
            std::fs::read_to_string(d.join("a.csv")).unwrap(),
            "the user's edit"
        );
        drop(o);
        // Unchanged, it is replaced; --force replaces the edit.
        let mut o = OutDir::open(&d, true).unwrap();
        o.write("a.csv", b"new").unwrap();
        drop(o);
        let mut o = OutDir::open(&d, false).unwrap();
        o.write("a.csv", b"newer").unwrap();
    }

    #[test]
    fn two_processes_keep_both_records() {
        // Two runs one after the other into one folder: the manifest holds both runs' files.
        let d = scratch("two");
        let mut a = OutDir::open(&d, false).unwrap();
        a.write("a.csv", b"1").unwrap();
        drop(a);
        let mut b = OutDir::open(&d, false).unwrap();
        b.write("b.csv", b"2").unwrap();
        drop(b);
        let m = std::fs::read_to_string(d.join(MANIFEST)).unwrap();
        assert!(m.contains(" a.csv\n") && m.contains(" b.csv\n"), "{m}");
    }

    #[cfg(unix)]
    #[test]
    fn links_are_never_followed() {
        let d = scratch("links");
        let victim = d.join("victim.txt");
        std::fs::write(&victim, "keep").unwrap();
        let out = d.join("out");
        std::fs::create_dir(&out).unwrap();
        std::os::unix::fs::symlink(&victim, out.join("r.csv")).unwrap();
        std::os::unix::fs::symlink(&d, out.join("sim")).unwrap();
        let mut o = OutDir::open(&out, true).unwrap();
        assert!(o.write("r.csv", b"x").unwrap_err().contains("symbolic link"));
        assert!(o.write("sim/s.csv", b"x").unwrap_err().contains("symbolic link"));
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    }
}
