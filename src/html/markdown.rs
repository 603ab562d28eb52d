//! The markdown rollgen's reports are written in, as HTML: headings, paragraphs, lists,
//! fenced code, tables (sortable) and images (figures with the captions their writers
//! registered). Only this subset: it is what `report.md` and the study and steady sections
//! produce, and anything else comes out as escaped text, never as markup.

use super::page::{escape, figure_html, slug};

/// `md` as HTML. `caption` gives the caption registered for a figure's stem (its path
/// without extension), if any; the image's alt text is used otherwise.
pub fn markdown(md: &str, caption: &dyn Fn(&str) -> Option<String>) -> String {
    let lines: Vec<&str> = md.lines().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i];
        if l.trim().is_empty() {
            i += 1;
        } else if let Some(rest) = l.strip_prefix("```") {
            i = code_block(&lines, i + 1, rest.trim(), &mut out);
        } else if let Some((level, text)) = heading(l) {
            out += &format!("<h{level} id=\"{}\">{}</h{level}>\n", slug(text), inline(text));
            i += 1;
        } else if l.starts_with('|') {
            i = table(&lines, i, &mut out);
        } else if l.starts_with("- ") {
            i = list(&lines, i, &mut out);
        } else if let Some((alt, src)) = image(l) {
            out += &figure_for(alt, src, caption);
            i += 1;
        } else if let Some((id, src)) = scene_marker(l) {
            let stem = src.strip_suffix(".scene.js").unwrap_or(src);
            let text = caption(stem).unwrap_or_else(|| format!("3-D view of {id}"));
            out += &super::page::scene_html(id, &text);
            i += 1;
        } else {
            i = paragraph(&lines, i, &mut out);
        }
    }
    out
}

fn heading(l: &str) -> Option<(usize, &str)> {
    let level = l.bytes().take_while(|b| *b == b'#').count();
    (1..=4)
        .contains(&level)
        .then(|| l[level..].strip_prefix(' '))
        .flatten()
        .map(|t| (level, t.trim()))
}

fn code_block(lines: &[&str], mut i: usize, lang: &str, out: &mut String) -> usize {
    let class = if lang.is_empty() {
        String::new()
    } else {
        format!(" class=\"language-{}\"", escape(lang))
    };
    *out += &format!("<pre><code{class}>");
    while i < lines.len() && !lines[i].starts_with("```") {
        *out += &escape(lines[i]);
        out.push('\n');
        i += 1;
    }
    *out += "</code></pre>\n";
    i + 1
}

fn cells(l: &str) -> Vec<&str> {
    let t = l.trim().trim_start_matches('|');
    let t = t.strip_suffix('|').unwrap_or(t);
    t.split('|').map(str::trim).collect()
}

fn table(lines: &[&str], mut i: usize, out: &mut String) -> usize {
    let head = cells(lines[i]);
    i += 1;
    if i < lines.len() && lines[i].starts_with("|-") || i < lines.len() && lines[i].starts_with("| -") {
        i += 1;
    }
    *out += "<div class=\"table-wrap\"><table class=\"sortable\">\n<thead><tr>";
    for h in head {
        *out += &format!("<th>{}</th>", inline(h));
    }
    *out += "</tr></thead>\n<tbody>\n";
    while i < lines.len() && lines[i].starts_with('|') {
        *out += "<tr>";
        for c in cells(lines[i]) {
            *out += &format!("<td>{}</td>", inline(c));
        }
        *out += "</tr>\n";
        i += 1;
    }
    *out += "</tbody></table></div>\n";
    i
}

fn list(lines: &[&str], mut i: usize, out: &mut String) -> usize {
    *out += "<ul>\n";
    while i < lines.len() && lines[i].starts_with("- ") {
        let mut item = lines[i][2..].to_string();
        i += 1;
        while i < lines.len() && lines[i].starts_with("  ") && !lines[i].trim().is_empty() {
            item.push(' ');
            item += lines[i].trim();
            i += 1;
        }
        *out += &format!("<li>{}</li>\n", inline(&item));
    }
    *out += "</ul>\n";
    i
}

fn paragraph(lines: &[&str], mut i: usize, out: &mut String) -> usize {
    let mut text = String::new();
    while i < lines.len() {
        let l = lines[i];
        let block = l.trim().is_empty() || l.starts_with("```") || l.starts_with('|') || l.starts_with("- ");
        if block || heading(l).is_some() || image(l).is_some() {
            break;
        }
        if !text.is_empty() {
            text.push(' ');
        }
        text += l.trim();
        i += 1;
    }
    *out += &format!("<p>{}</p>\n", inline(&text));
    i
}

/// A 3-D scene's place in a report: `<!-- rollgen-scene ID SRC -->` alone on its line (a
/// comment to any other markdown reader). `SRC` is the scene's data script.
pub fn scene_marker(l: &str) -> Option<(&str, &str)> {
    let rest = l
        .trim()
        .strip_prefix("<!-- rollgen-scene ")?
        .strip_suffix(" -->")?;
    let (id, src) = rest.split_once(' ')?;
    let ok = |s: &str| {
        !s.is_empty()
            && s.chars().all(|c| c.is_ascii_alphanumeric() || "_-./".contains(c))
            && !s.contains("..")
    };
    (ok(id) && ok(src)).then_some((id, src))
}

/// The data scripts of every scene marker in `md`, in order.
pub fn scene_scripts(md: &str) -> Vec<String> {
    md.lines()
        .filter_map(scene_marker)
        .map(|(_, s)| s.to_string())
        .collect()
}

/// `![alt](src)` alone on its line.
fn image(l: &str) -> Option<(&str, &str)> {
    let rest = l.trim().strip_prefix("![")?;
    let (alt, rest) = rest.split_once("](")?;
    let src = rest.strip_suffix(')')?;
    (!src.contains(' ')).then_some((alt, src))
}

fn figure_for(alt: &str, src: &str, caption: &dyn Fn(&str) -> Option<String>) -> String {
    let stem = src.rsplit_once('.').map_or(src, |(s, _)| s);
    let text = caption(stem).unwrap_or_else(|| alt.to_string());
    figure_html(src, &text)
}

/// Inline markup: `code`, **bold** and [links](href); everything else escaped.
pub fn inline(s: &str) -> String {
    let mut out = String::new();
    let mut rest = s;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('`') {
            if let Some(end) = r.find('`') {
                out += &format!("<code>{}</code>", escape(&r[..end]));
                rest = &r[end + 1..];
                continue;
            }
        }
        if let Some(r) = rest.strip_prefix("**") {
            if let Some(end) = r.find("**") {
                out += &format!("<strong>{}</strong>", inline(&r[..end]));
                rest = &r[end + 2..];
                continue;
            }
        }
        if let Some((text, href, after)) = link(rest) {
            out += &format!("<a href=\"{}\">{}</a>", escape(href), inline(text));
            rest = after;
            continue;
        }
        let c = rest.chars().next().unwrap();
        out += &escape(&rest[..c.len_utf8()]);
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// `[text](href)` at the start of `s`: the text, the address and what follows. Only
/// relative addresses are links (a report never links out of its folder).
fn link(s: &str) -> Option<(&str, &str, &str)> {
    let r = s.strip_prefix('[')?;
    let close = r.find("](")?;
    let (text, r) = (&r[..close], &r[close + 2..]);
    let end = r.find(')')?;
    let href = &r[..end];
    let relative = !href.contains("://") && !href.contains(' ') && !href.is_empty();
    relative.then_some((text, href, &r[end + 1..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_report_subset_becomes_html() {
        let md = "# Title\n\nSome `x < y` and **bold** [a](b.txt).\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n- one\n- two\n\n```text\n<raw>\n```\n\n![fig](sim/x.png)\n";
        let h = markdown(md, &|s| (s == "sim/x").then(|| "Caption".to_string()));
        assert!(h.contains("<h1 id=\"title\">Title</h1>"), "{h}");
        assert!(h.contains("<code>x &lt; y</code>"));
        assert!(h.contains("<strong>bold</strong>"));
        assert!(h.contains("<a href=\"b.txt\">a</a>"));
        assert!(h.contains("<table class=\"sortable\">"));
        assert!(h.contains("<td>2</td>"));
        assert!(h.contains("<li>two</li>"));
        assert!(h.contains("&lt;raw&gt;"));
        assert!(h.contains("<figcaption>Caption</figcaption>"));
    }

    #[test]
    fn links_out_of_the_folder_and_markup_in_text_stay_text() {
        let h = markdown("see [x](https://example.com) and <script>", &|_| None);
        assert!(!h.contains("<a "), "{h}");
        assert!(!h.contains("<script>"));
    }
}
