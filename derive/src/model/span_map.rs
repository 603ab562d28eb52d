//! Where each byte of a TOML string value came from in its file.
//!
//! An expression written as a TOML string is parsed from the *decoded* string, but its errors
//! are shown in the file, where escapes (`\t`, `\u3000`), line-ending backslashes and the
//! newline after `"""` make the two differ. [`StringMap::new`] re-lexes the literal at its
//! span and maps decoded offsets back to file offsets exactly; when the literal cannot be
//! re-lexed to the same string (it never should), there is no map and the caller points at
//! the whole value instead of guessing a column.

/// Decoded byte offset → file byte offset, for one string literal.
#[derive(Clone, Debug)]
pub struct StringMap {
    /// `raw[k]` is the file offset of the source text that produced decoded byte `k`;
    /// `raw[decoded.len()]` is the offset of the closing delimiter.
    raw: Vec<usize>,
}

impl StringMap {
    /// Map the literal that starts at `start` in `file` and decodes to `decoded`.
    pub fn new(file: &str, start: usize, decoded: &str) -> Option<StringMap> {
        let text = file.get(start..)?;
        let (open, multi, literal) = delimiter(text)?;
        let bytes = text.as_bytes();
        let mut i = open;
        // A newline right after the opening delimiter of a multi-line string is not part of it.
        if multi {
            if bytes.get(i) == Some(&b'\n') {
                i += 1;
            } else if bytes.get(i..i + 2) == Some(b"\r\n") {
                i += 2;
            }
        }
        let mut lx = Relex {
            text,
            bytes,
            start,
            multi,
            literal,
            i,
            out: String::with_capacity(decoded.len()),
            raw: Vec::with_capacity(decoded.len() + 1),
        };
        loop {
            if lx.out.len() > decoded.len() {
                return None;
            }
            let rest = text.get(lx.i..)?;
            if lx.close(rest) {
                break;
            }
            let ch = rest.chars().next()?;
            if literal || ch != '\\' {
                lx.push(ch, lx.i);
                lx.i += ch.len_utf8();
                continue;
            }
            lx.escape()?;
        }
        // Line endings: TOML normalises none of them except that `\r\n` stays as written.
        (lx.out == decoded).then_some(StringMap { raw: lx.raw })
    }

    /// The file range of the decoded range `r`.
    pub fn range(&self, r: std::ops::Range<usize>) -> std::ops::Range<usize> {
        let last = self.raw.len() - 1;
        let a = self.raw[r.start.min(last)];
        let b = if r.end > r.start {
            // The end of the last decoded byte's source: the next byte's start.
            self.raw[r.end.min(last)]
        } else {
            a
        };
        a..b.max(a)
    }
}

/// The opening delimiter of the literal `text` starts with: (its length, multi-line,
/// literal); `None` when it starts with none.
fn delimiter(text: &str) -> Option<(usize, bool, bool)> {
    Some(if text.starts_with("\"\"\"") {
        (3, true, false)
    } else if text.starts_with("'''") {
        (3, true, true)
    } else if text.starts_with('"') {
        (1, false, false)
    } else if text.starts_with('\'') {
        (1, false, true)
    } else {
        return None;
    })
}

/// A string literal being re-lexed: its text from the opening delimiter, its kind, the
/// position `i` in `text`, and the decoded string and file offsets so far.
struct Relex<'a> {
    text: &'a str,
    bytes: &'a [u8],
    start: usize,
    multi: bool,
    literal: bool,
    i: usize,
    out: String,
    raw: Vec<usize>,
}

impl Relex<'_> {
    /// Decode `ch`, written at `at` in `text`.
    fn push(&mut self, ch: char, at: usize) {
        let n = ch.len_utf8();
        self.out.push(ch);
        self.raw.extend(std::iter::repeat(self.start + at).take(n));
    }

    /// Whether `rest` (the text at `i`) starts with the closing delimiter; if so, the extra
    /// quotes it ends with are decoded and the delimiter's offset recorded.
    fn close(&mut self, rest: &str) -> bool {
        let (multi, literal, i) = (self.multi, self.literal, self.i);
        // The closing delimiter (a multi-line string may end with up to two extra quotes
        // that belong to the content: `""""a"""""` is `"a""`).
        let close = if multi {
            if literal {
                "'''"
            } else {
                "\"\"\""
            }
        } else if literal {
            "'"
        } else {
            "\""
        };
        if rest.starts_with(close) {
            let q = close.as_bytes()[0];
            let extra = if multi {
                rest.bytes().skip(3).take_while(|b| *b == q).count().min(2)
            } else {
                0
            };
            for k in 0..extra {
                self.push(q as char, i + k);
            }
            self.raw.push(self.start + i + extra);
            return true;
        }
        false
    }

    /// An escape in a basic string, at `i`; `None` when it is not one TOML knows.
    fn escape(&mut self) -> Option<()> {
        let (text, bytes) = (self.text, self.bytes);
        let esc_at = self.i;
        let e = *bytes.get(self.i + 1)?;
        self.i += 2;
        let simple = match e {
            b'b' => Some('\u{8}'),
            b't' => Some('\t'),
            b'n' => Some('\n'),
            b'f' => Some('\u{c}'),
            b'r' => Some('\r'),
            b'e' => Some('\u{1b}'),
            b'"' => Some('"'),
            b'\\' => Some('\\'),
            _ => None,
        };
        if let Some(c) = simple {
            self.push(c, esc_at);
            return Some(());
        }
        let hex = match e {
            b'x' => 2,
            b'u' => 4,
            b'U' => 8,
            _ => 0,
        };
        if hex > 0 {
            let digits = text.get(self.i..self.i + hex)?;
            let v = u32::from_str_radix(digits, 16).ok()?;
            self.push(char::from_u32(v)?, esc_at);
            self.i += hex;
            return Some(());
        }
        // A line-ending backslash in a multi-line basic string trims the whitespace and
        // newlines that follow it.
        if self.multi && matches!(e, b' ' | b'\t' | b'\n' | b'\r') {
            return self.line_ending();
        }
        None
    }

    /// Skip the whitespace and newlines after a line-ending backslash (`i` just past the
    /// backslash and the byte after it); `None` when no newline follows.
    fn line_ending(&mut self) -> Option<()> {
        let bytes = self.bytes;
        self.i -= 1;
        let mut j = self.i;
        while matches!(bytes.get(j), Some(b' ' | b'\t')) {
            j += 1;
        }
        if !matches!(bytes.get(j), Some(b'\n' | b'\r')) {
            return None;
        }
        while matches!(bytes.get(j), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            j += 1;
        }
        self.i = j;
        Some(())
    }
}

#[cfg(test)]
mod tests {
    use super::StringMap;

    fn check(file: &str, decoded: &str, dec: std::ops::Range<usize>, want: &str) {
        let start = file.find(['"', '\'']).unwrap();
        let m = StringMap::new(file, start, decoded).expect("maps");
        let r = m.range(dec);
        assert_eq!(&file[r], want);
    }

    #[test]
    fn escapes_map_to_their_source() {
        check(r#"x = "\t\t\t\t\tq""#, "\t\t\t\t\tq", 5..6, "q");
        check("x = \"\\t\u{3000}q\"", "\t\u{3000}q", 4..5, "q");
        check("x = \"\\t\u{3000}q\"", "\t\u{3000}q", 1..4, "\u{3000}");
        check(r#"x = "a\u0041b""#, "aAb", 1..2, r"\u0041");
        check(r#"x = "a\"b""#, "a\"b", 2..3, "b");
    }

    #[test]
    fn literal_and_multiline_strings() {
        check("x = 'a\\tb'", "a\\tb", 3..4, "b");
        check("x = \"\"\"\nm + \u{3000}q\"\"\"", "m + \u{3000}q", 7..8, "q");
        check("x = \"\"\"a \\\n    b\"\"\"", "a b", 2..3, "b");
        check("x = '''\r\nab'''", "ab", 1..2, "b");
    }

    #[test]
    fn a_literal_that_does_not_decode_to_the_value_has_no_map() {
        assert!(StringMap::new("x = \"abc\"", 4, "abd").is_none());
        assert!(StringMap::new("x = abc", 4, "abc").is_none());
    }
}
