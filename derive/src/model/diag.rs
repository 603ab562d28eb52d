//! Diagnostics: errors in a spec, located at file, line and column, rendered for people.
//!
//! The derivation never panics on user input: every problem becomes a [`Diagnostic`] and the
//! stage returns all it found as [`Diagnostics`]. Rendering (with `miette`'s graphical handler,
//! without colour so the text is stable for snapshots) happens only at the edges: the CLI and
//! `generated/build.rs`.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Index of a source file in [`Sources`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FileId(pub u32);

#[derive(Clone, Debug)]
pub struct SourceFile {
    /// The path as shown to the user.
    pub path: PathBuf,
    pub text: String,
}

/// All files read for one model (a spec and the specs it extends).
#[derive(Clone, Debug, Default)]
pub struct Sources {
    pub files: Vec<SourceFile>,
}

impl Sources {
    pub fn add(&mut self, path: &Path, text: String) -> FileId {
        self.files.push(SourceFile {
            path: path.to_path_buf(),
            text,
        });
        FileId(self.files.len() as u32 - 1)
    }
    pub fn get(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }
}

impl Sources {
    /// Read a file the user wrote and add it: only a regular file (a directory, a device such
    /// as `/dev/zero` or a FIFO is refused before it is opened), at most
    /// [`expr::limits::MAX_FILE_BYTES`], valid UTF-8. An invalid byte is located at its line
    /// and column (the file is kept with the bad bytes replaced); every other failure is a
    /// global diagnostic naming the path, for the caller to relocate where the path was
    /// written (an `extends` line).
    pub fn read(&mut self, path: &Path, what: &str) -> Result<FileId, Diagnostic> {
        use std::io::Read;
        let max = expr::limits::MAX_FILE_BYTES;
        let fail =
            |msg: String| Diagnostic::global(format!("cannot read {what} `{}`: {msg}", path.display()));
        let meta = std::fs::metadata(path).map_err(|e| fail(e.to_string()))?;
        if meta.is_dir() {
            return Err(fail("it is a directory".into()));
        }
        if !meta.is_file() {
            return Err(fail("it is not a regular file (a device, FIFO or socket)".into()));
        }
        // The kernel's pseudo-files look regular and report size 0 whatever they hold
        // (`/proc/self/environ`): refused by place, and by a size that lies, below.
        if let Ok(real) = std::fs::canonicalize(path) {
            if ["/proc", "/sys", "/dev"].iter().any(|d| real.starts_with(d)) {
                return Err(fail(
                    "it is a special file of the system, not a file a user wrote".into(),
                ));
            }
        }
        // At most the limit and one byte more is read, whatever the file says its size is.
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(max + 1).read_to_end(&mut bytes))
            .map_err(|e| fail(e.to_string()))?;
        if meta.len() == 0 && !bytes.is_empty() {
            return Err(fail(
                "it reports a size of 0 but has content: a special file, not a file a user wrote".into(),
            ));
        }
        // Shown as written, with `folder/..` pairs taken out (an `extends` of
        // `../model-specs/x.toml` from `specs/a.toml` is `model-specs/x.toml`).
        let path = &lexical(path);
        // Too long, or binary: located at the byte where the limit is passed or the first NUL
        // (the text kept for the excerpt stops there, so nothing past it is shown).
        if bytes.len() as u64 > max {
            let size = meta.len().max(bytes.len() as u64);
            return Err(self.at_byte(
                path,
                &bytes,
                max as usize,
                what,
                format!(
                    "it has {}{size} bytes, more than the limit of {max} (MAX_FILE_BYTES)",
                    if meta.len() > max { "" } else { "at least " }
                ),
                "the limit is passed here",
                "split the file (a spec may `extends` another) or shorten it",
            ));
        }
        if let Some(at) = bytes.iter().position(|&b| b == 0) {
            return Err(self.at_byte(
                path,
                &bytes,
                at,
                what,
                "it contains NUL bytes: a binary file, not a TOML text".into(),
                "a NUL byte",
                "give a TOML text file",
            ));
        }
        match String::from_utf8(bytes) {
            Ok(text) => Ok(self.add(path, text)),
            Err(e) => {
                let at = e.utf8_error().valid_up_to();
                let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
                let id = self.add(path, text);
                Err(
                    Diagnostic::at(id, at..at + 1, format!("{what} is not valid UTF-8"))
                        .label("an invalid byte")
                        .help("save the file as UTF-8"),
                )
            }
        }
    }
}

impl Sources {
    /// A refusal of the file at `path` located at byte `at` of its content: the file is kept
    /// only up to that byte (lossily decoded), so the excerpt shows the lines before it.
    #[allow(clippy::too_many_arguments)]
    fn at_byte(
        &mut self,
        path: &Path,
        bytes: &[u8],
        at: usize,
        what: &str,
        msg: String,
        label: &str,
        help: &str,
    ) -> Diagnostic {
        let mut text = String::from_utf8_lossy(&bytes[..at]).into_owned();
        let end = text.len();
        text.push(' ');
        let id = self.add(path, text);
        Diagnostic::at(id, end..end + 1, format!("cannot read {what}: {msg}"))
            .label(label)
            .help(help)
    }
}

/// `path` with `.` components dropped and each `name/..` pair removed (for display only: the
/// file was read through the path as given).
fn lexical(path: &Path) -> PathBuf {
    use std::path::Component;
    let mut out: Vec<Component> = Vec::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir if matches!(out.last(), Some(Component::Normal(_))) => {
                out.pop();
            }
            c => out.push(c),
        }
    }
    if out.is_empty() {
        return PathBuf::from(".");
    }
    out.iter().collect()
}

/// Read a TOML file the user wrote (through [`Sources::read`]) and deserialize it; a syntax or
/// type error is located at its line and column. Returns the sources (for later located
/// errors), the file's id and the value.
pub fn parse_file<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
) -> Result<(Sources, FileId, T), Diagnostics> {
    let mut sources = Sources::default();
    let id = match sources.read(path, what) {
        Ok(id) => id,
        Err(d) => return Err(Diagnostics::new(sources, vec![d])),
    };
    parse_source(sources, id)
}

/// As [`parse_file`], for a text already in memory (labelled with `path` in diagnostics).
pub fn parse_text<T: serde::de::DeserializeOwned>(
    path: &Path,
    text: String,
) -> Result<(Sources, FileId, T), Diagnostics> {
    let mut sources = Sources::default();
    let id = sources.add(path, text);
    parse_source(sources, id)
}

fn parse_source<T: serde::de::DeserializeOwned>(
    sources: Sources,
    id: FileId,
) -> Result<(Sources, FileId, T), Diagnostics> {
    match toml::from_str::<T>(&sources.get(id).text) {
        Ok(v) => Ok((sources, id, v)),
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            let d = Diagnostic::at(id, span, e.message().trim().to_string()).label("here");
            Err(Diagnostics::new(sources, vec![d]))
        }
    }
}

/// One problem, optionally located in a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    pub at: Option<(FileId, Range<usize>)>,
    pub message: String,
    /// Short text shown under the highlighted span.
    pub label: String,
    pub help: Option<String>,
}

impl Diagnostic {
    pub fn at(file: FileId, span: Range<usize>, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            at: Some((file, span)),
            message: message.into(),
            label: String::new(),
            help: None,
        }
    }
    pub fn global(message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            at: None,
            message: message.into(),
            label: String::new(),
            help: None,
        }
    }
    pub fn label(mut self, l: impl Into<String>) -> Diagnostic {
        self.label = l.into();
        self
    }
    pub fn help(mut self, h: impl Into<String>) -> Diagnostic {
        self.help = Some(h.into());
        self
    }
}

/// The problems found by a stage, with the sources needed to show them.
#[derive(Clone, Debug)]
pub struct Diagnostics {
    pub sources: Sources,
    pub items: Vec<Diagnostic>,
}

impl std::error::Error for Diagnostics {}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render())
    }
}

/// The largest char boundary of `text` at or before `offset` (offsets come from user input
/// and its escapes; never slice inside a character).
pub fn floor_char_boundary(text: &str, offset: usize) -> usize {
    let mut o = offset.min(text.len());
    while !text.is_char_boundary(o) {
        o -= 1;
    }
    o
}

/// A span clamped to the text and to char boundaries.
pub fn clamp_span(text: &str, span: &Range<usize>) -> Range<usize> {
    let a = floor_char_boundary(text, span.start);
    let mut b = span.end.max(a).min(text.len());
    while !text.is_char_boundary(b) {
        b += 1;
    }
    a..b
}

/// Lines longer than this (in characters), or spans further right than [`LONG_COLUMN`], are
/// shown as a window around the span rather than through miette, whose layout pads with
/// format widths that cannot exceed 65,535.
pub const LONG_LINE: usize = 400;
/// See [`LONG_LINE`].
pub const LONG_COLUMN: usize = 200;

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = floor_char_boundary(text, offset);
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[derive(Debug)]
struct Report<'a> {
    d: &'a Diagnostic,
    src: Option<CharColumns>,
}

/// A named source whose span contents report columns in characters, as the summary line
/// does (miette's own `String` source counts bytes).
#[derive(Debug)]
struct CharColumns {
    name: String,
    text: String,
}

impl miette::SourceCode for CharColumns {
    fn read_span<'a>(
        &'a self,
        span: &miette::SourceSpan,
        context_lines_before: usize,
        context_lines_after: usize,
    ) -> Result<Box<dyn miette::SpanContents<'a> + 'a>, miette::MietteError> {
        let inner = self
            .text
            .read_span(span, context_lines_before, context_lines_after)?;
        let start = floor_char_boundary(&self.text, inner.span().offset());
        let line_start = self.text[..start].rfind('\n').map_or(0, |p| p + 1);
        let column = self.text[line_start..start].chars().count();
        Ok(Box::new(miette::MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            *inner.span(),
            inner.line(),
            column,
            inner.line_count(),
        )))
    }
}

impl fmt::Display for Report<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.d.message)
    }
}
impl std::error::Error for Report<'_> {}

impl miette::Diagnostic for Report<'_> {
    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.d.help.as_ref().map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.src.as_ref().map(|s| s as &dyn miette::SourceCode)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        let (_, span) = self.d.at.clone()?;
        let label = if self.d.label.is_empty() {
            None
        } else {
            Some(self.d.label.clone())
        };
        Some(Box::new(std::iter::once(miette::LabeledSpan::new(
            label,
            span.start,
            span.len().max(1),
        ))))
    }
}

impl Diagnostics {
    pub fn new(sources: Sources, items: Vec<Diagnostic>) -> Diagnostics {
        Diagnostics { sources, items }
    }

    /// `path:line:col: error: message` lines, one per diagnostic (stable, grep-able).
    pub fn summary(&self) -> String {
        self.items.iter().map(|d| self.summary_of(d)).collect()
    }

    /// One diagnostic's `FILE:LINE:COL: error: MESSAGE` (or `error: MESSAGE`), newline-ended.
    fn summary_of(&self, d: &Diagnostic) -> String {
        // A message of several lines (TOML's "invalid array\nexpected `]`") keeps its
        // continuation lines indented under the summary line.
        let message = d.message.trim_end().replace('\n', "\n  ");
        let d = &Diagnostic { message, ..d.clone() };
        match &d.at {
            Some((f, span)) => {
                let sf = self.sources.get(*f);
                let (l, c) = line_col(&sf.text, span.start);
                format!("{}:{l}:{c}: error: {}\n", sf.path.display(), d.message)
            }
            None => format!("error: {}\n", d.message),
        }
    }

    /// The summary line of each diagnostic followed by the source excerpt with the span marked.
    pub fn render(&self) -> String {
        let handler = miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(100);
        let mut out = String::new();
        for d in &self.items {
            out += &self.summary_of(d);
            let mut d = d.clone();
            let mut src = None;
            if let Some((f, span)) = &mut d.at {
                let sf = self.sources.get(*f);
                *span = clamp_span(&sf.text, span);
                if let Some(w) = window(&sf.text, span) {
                    out += &w;
                    if let Some(h) = &d.help {
                        out += &format!("  help: {h}\n");
                    }
                    continue;
                }
                src = Some(CharColumns {
                    name: sf.path.display().to_string(),
                    text: sf.text.clone(),
                });
            }
            let report = Report { d: &d, src };
            let mut s = String::new();
            if handler.render_report(&mut s, &report).is_ok() {
                out += without_header(&s);
            }
        }
        out
    }
}

/// miette's report without its `× MESSAGE` header: the summary line above it already says
/// the message, and an error is printed once. What stays is the excerpt and the help.
fn without_header(report: &str) -> &str {
    let mut at = 0;
    for line in report.split_inclusive('\n') {
        let t = line.trim_start();
        if t.starts_with('╭') || t.starts_with("help:") || t.starts_with('├') {
            return &report[at..];
        }
        at += line.len();
    }
    ""
}

/// For a span on a very long line (see [`LONG_LINE`]): the span's line cut to a window of
/// about 80 characters around it, with a caret line; `None` for ordinary lines.
fn window(text: &str, span: &Range<usize>) -> Option<String> {
    let line_start = text[..span.start].rfind('\n').map_or(0, |p| p + 1);
    let line_end = text[span.start..]
        .find('\n')
        .map_or(text.len(), |p| span.start + p);
    let line = &text[line_start..line_end];
    let col = text[line_start..span.start].chars().count();
    if line.chars().count() <= LONG_LINE && col <= LONG_COLUMN {
        return None;
    }
    let chars: Vec<char> = line.chars().collect();
    let width = text[span.start..span.end.min(line_end)]
        .chars()
        .count()
        .clamp(1, 40);
    let from = col.saturating_sub(40);
    let to = (col + width + 40).min(chars.len());
    let shown: String = chars[from..to]
        .iter()
        .map(|c| if c.is_control() { ' ' } else { *c })
        .collect();
    let lead = if from > 0 { "…" } else { "" };
    let tail = if to < chars.len() { "…" } else { "" };
    let pad = " ".repeat(col - from + lead.chars().count());
    Some(format!(
        "  │ {lead}{shown}{tail}\n  │ {pad}{}\n  (line of {} characters, shown around column {})\n",
        "^".repeat(width),
        chars.len(),
        col + 1
    ))
}

/// At most `n` characters of `s`, with an ellipsis when cut (for an expression quoted in a
/// message).
pub(crate) fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        s.chars().take(n).collect::<String>() + "…"
    }
}
