//! HTML pages: the report of `reproduce` (`OUT/index.html`) and the pages of `simulate`,
//! `study`, `analyze --html` and `view`. One page builder ([`Page`]), the markdown the
//! reports are already written in turned into HTML ([`markdown`]), formulas typeset by KaTeX
//! in the browser, and every script, style sheet and font bundled ([`assets`]).
//!
//! Invariant: a page references nothing outside the output folder: no `http(s)://` resource
//! (checked by a test here and in the browser tests, which record every request).

pub mod assets;
pub mod markdown;
mod page;
pub mod report;

pub use assets::write_assets;
pub use markdown::markdown;
pub use page::{escape, Page};
