//! The text of a BVH file as lines and tokens: a line cursor that keeps the
//! byte position (where the frame parser takes over), the hierarchy's
//! tokenizer, and the `Label: value` lines of the MOTION header.

/// A cursor over the lines of the text that remembers the byte position, so
/// that the frame parser can take over where the header ends.
pub(super) struct Lines<'a> {
    text: &'a str,
    /// Byte offset of the start of the next line.
    pub(super) pos: usize,
    /// 1-based number of the line last returned (0 before the first).
    pub(super) line: usize,
}

impl<'a> Lines<'a> {
    pub(super) fn new(text: &'a str) -> Self {
        Lines {
            text,
            pos: 0,
            line: 0,
        }
    }

    pub(super) fn next_line(&mut self) -> Option<(usize, &'a str)> {
        let rest = self.text.get(self.pos..).filter(|r| !r.is_empty())?;
        let (l, adv) = match rest.find('\n') {
            Some(i) => (rest.get(..i).unwrap_or(""), i + 1),
            None => (rest, rest.len()),
        };
        self.pos += adv;
        self.line += 1;
        Some((self.line, l.strip_suffix('\r').unwrap_or(l)))
    }
}

/// Splits a hierarchy line into tokens: whitespace separated words, with `{`
/// and `}` always tokens of their own and `#` starting a comment.
pub(super) fn tokenize<'a>(line: &'a str, out: &mut Vec<&'a str>) {
    out.clear();
    let line = match line.find('#') {
        Some(i) => line.get(..i).unwrap_or(""),
        None => line,
    };
    for word in line.split_ascii_whitespace() {
        let mut rest = word;
        while let Some(i) = rest.find(['{', '}']) {
            if let Some(before) = rest.get(..i).filter(|b| !b.is_empty()) {
                out.push(before);
            }
            out.push(rest.get(i..i + 1).unwrap_or(""));
            rest = rest.get(i + 1..).unwrap_or("");
        }
        if !rest.is_empty() {
            out.push(rest);
        }
    }
}

pub(super) fn is_brace(t: &str) -> bool {
    t == "{" || t == "}"
}

/// If `line` is `word1 word2 … : value` (words in any case, any spacing), the value.
pub(super) fn labelled<'a>(line: &'a str, words: &[&str]) -> Option<&'a str> {
    let mut s = line.trim_start();
    for w in words {
        let head = s.get(..w.len())?;
        if !head.eq_ignore_ascii_case(w) {
            return None;
        }
        s = s.get(w.len()..)?.trim_start();
    }
    Some(s.strip_prefix(':')?.trim())
}

pub(super) fn next_nonblank<'a>(lines: &mut Lines<'a>) -> Option<(usize, &'a str)> {
    while let Some((ln, l)) = lines.next_line() {
        if !l.trim().is_empty() {
            return Some((ln, l));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokenizer_splits_braces_and_comments() {
        let mut v = Vec::new();
        tokenize("  JOINT Hips{ # a comment }", &mut v);
        assert_eq!(v, ["JOINT", "Hips", "{"]);
        tokenize("}}", &mut v);
        assert_eq!(v, ["}", "}"]);
    }

    #[test]
    fn labels() {
        assert_eq!(labelled("Frames:\t12", &["frames"]), Some("12"));
        assert_eq!(labelled("frame time : .5", &["frame", "time"]), Some(".5"));
        assert_eq!(labelled("Frame Time: 1", &["frames"]), None);
    }
}
