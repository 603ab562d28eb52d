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

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

#[derive(Debug)]
struct Report<'a> {
    d: &'a Diagnostic,
    src: Option<miette::NamedSource<String>>,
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
        let mut out = String::new();
        for d in &self.items {
            match &d.at {
                Some((f, span)) => {
                    let sf = self.sources.get(*f);
                    let (l, c) = line_col(&sf.text, span.start);
                    out += &format!("{}:{l}:{c}: error: {}\n", sf.path.display(), d.message);
                }
                None => out += &format!("error: {}\n", d.message),
            }
        }
        out
    }

    /// The summary line of each diagnostic followed by the source excerpt with the span marked.
    pub fn render(&self) -> String {
        let handler = miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(100);
        let mut out = String::new();
        for (d, line) in self.items.iter().zip(self.summary().lines()) {
            out += line;
            out.push('\n');
            let src = d.at.as_ref().map(|(f, _)| {
                let sf = self.sources.get(*f);
                miette::NamedSource::new(sf.path.display().to_string(), sf.text.clone())
            });
            let report = Report { d, src };
            let mut s = String::new();
            if handler.render_report(&mut s, &report).is_ok() {
                out += &s;
            }
        }
        out
    }
}
