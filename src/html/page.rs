//! [`Page`]: one HTML document, built block by block.

use std::fmt::Write;

/// `s` with `&`, `<`, `>` and `"` escaped, for text and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            _ => o.push(c),
        }
    }
    o
}

/// An HTML page under construction. Its assets are found at `assets/` of the output folder,
/// `depth` folders above the page.
pub struct Page {
    title: String,
    assets: String,
    body: String,
    scenes: Vec<String>,
    formulas: usize,
}

impl Page {
    /// A page titled `title`, written `depth` folders below the output folder.
    pub fn new(title: &str, depth: usize) -> Page {
        Page {
            title: title.to_string(),
            assets: format!("{}assets/", "../".repeat(depth)),
            body: String::new(),
            scenes: Vec::new(),
            formulas: 0,
        }
    }

    /// A heading of level 1 to 4, with an anchor made from its text.
    pub fn heading(&mut self, level: u8, text: &str) {
        let l = level.clamp(1, 4);
        let _ = writeln!(self.body, "<h{l} id=\"{}\">{}</h{l}>", slug(text), escape(text));
    }

    /// HTML as it is (already escaped by the caller).
    pub fn html(&mut self, html: &str) {
        self.body.push_str(html);
        self.body.push('\n');
    }

    /// A paragraph of plain text.
    pub fn paragraph(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p>{}</p>", escape(text));
    }

    /// A displayed formula (LaTeX, typeset by KaTeX). A long one (a sum of many terms) is set
    /// in KaTeX's inline mode with `\displaystyle`, where it breaks after `+` and `=` to fit
    /// the width.
    pub fn equation(&mut self, tex: &str) {
        self.formulas += 1;
        let _ = writeln!(self.body, "<div class=\"math display\">{}</div>", escape(tex));
    }

    /// The HTML of an inline formula, counted among the page's formulas.
    pub fn inline_math(&mut self, tex: &str) -> String {
        self.formulas += 1;
        format!("<span class=\"math\">{}</span>", escape(tex))
    }

    /// A figure: the image at `src` (relative to the page), with its caption.
    pub fn figure(&mut self, src: &str, caption: &str) {
        let _ = writeln!(self.body, "{}", figure_html(src, caption));
    }

    /// A 3-D scene: the data script `data_src` (relative to the page) defines
    /// `ROLLGEN_SCENES[id]`; `scene.js` draws it into the figure.
    pub fn scene(&mut self, id: &str, data_src: &str, caption: &str) {
        self.scenes.push(data_src.to_string());
        let _ = writeln!(self.body, "{}", scene_html(id, caption));
    }

    /// Load the data script of a scene whose `<div>` came with other HTML (a report's
    /// markdown).
    pub fn scene_script(&mut self, data_src: &str) {
        self.scenes.push(data_src.to_string());
    }

    /// How many formulas the page typesets (the browser tests compare it with what KaTeX drew).
    pub fn formulas(&self) -> usize {
        self.formulas
    }

    /// Count formulas placed by [`Page::html`] (markdown that had inline math).
    pub fn add_formulas(&mut self, n: usize) {
        self.formulas += n;
    }

    /// The whole document.
    pub fn finish(self) -> String {
        let a = &self.assets;
        let mut s = String::from("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        s += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
        s += "<meta name=\"generator\" content=\"rollgen\">\n";
        let _ = writeln!(s, "<title>{}</title>", escape(&self.title));
        let _ = writeln!(
            s,
            "<link rel=\"stylesheet\" href=\"{a}vendor/katex/katex.min.css\">"
        );
        let _ = writeln!(s, "<link rel=\"stylesheet\" href=\"{a}rollgen.css\">");
        let _ = writeln!(s, "</head>\n<body data-formulas=\"{}\">\n<main>", self.formulas);
        s += &self.body;
        s += "</main>\n";
        let _ = writeln!(s, "<script src=\"{a}vendor/katex/katex.min.js\"></script>");
        if !self.scenes.is_empty() {
            let _ = writeln!(s, "<script src=\"{a}vendor/three/three.iife.min.js\"></script>");
            for d in &self.scenes {
                let _ = writeln!(s, "<script src=\"{}\"></script>", escape(d));
            }
            let _ = writeln!(s, "<script src=\"{a}scene.js\"></script>");
        }
        let _ = writeln!(s, "<script src=\"{a}rollgen.js\"></script>");
        s += "</body>\n</html>\n";
        s
    }
}

/// A figure's HTML: the image (the SVG where there is one beside the PNG is the caller's
/// choice of `src`) and its caption.
pub fn figure_html(src: &str, caption: &str) -> String {
    format!(
        "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\" loading=\"lazy\"></a><figcaption>{1}</figcaption></figure>",
        escape(src),
        escape(caption)
    )
}

/// A 3-D scene's figure: the `<div>` `scene.js` draws into, and its caption.
pub fn scene_html(id: &str, caption: &str) -> String {
    format!(
        "<figure class=\"scene-figure\"><div class=\"rollgen-scene\" data-scene=\"{}\"></div><figcaption>{}</figcaption></figure>",
        escape(id),
        escape(caption)
    )
}

/// An anchor name: lower-case letters, digits and `-`.
pub fn slug(text: &str) -> String {
    let mut s = String::new();
    for c in text.chars() {
        if c.is_ascii_alphanumeric() {
            s.push(c.to_ascii_lowercase());
        } else if !s.ends_with('-') && !s.is_empty() {
            s.push('-');
        }
    }
    s.trim_end_matches('-').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_page_references_only_its_own_assets() {
        let mut p = Page::new("t <x>", 1);
        p.heading(2, "Linear models");
        p.equation(r"\bar M = C^T M C");
        p.figure("a.svg", "A & B");
        p.scene("s", "s.scene.js", "scene");
        let h = p.finish();
        assert!(!h.contains("http://") && !h.contains("https://"));
        assert!(h.contains("href=\"../assets/rollgen.css\""));
        assert!(h.contains("<title>t &lt;x&gt;</title>"));
        assert!(h.contains("data-formulas=\"1\""));
        assert!(h.contains("A &amp; B"));
        assert!(h.contains("<h2 id=\"linear-models\">"));
    }
}
