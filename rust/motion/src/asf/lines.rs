//! Lines and numbers of ASF and AMC text: LF or CRLF line ends, `#` comments,
//! a UTF-8 byte-order mark, whitespace-separated tokens.

use crate::error::MotionError;

/// A parse error on one line (the path is added by the caller that knows it).
pub(super) fn err(line: usize, message: impl Into<String>) -> MotionError {
    MotionError::Asf {
        path: None,
        line,
        message: message.into(),
    }
}

/// The lines of a text with their 1-based numbers, comments and line ends
/// removed, blank lines skipped.
pub(super) fn lines(text: &str) -> impl Iterator<Item = (usize, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.split('\n').enumerate().filter_map(|(i, l)| {
        let l = l.strip_suffix('\r').unwrap_or(l);
        let l = match l.find('#') {
            Some(at) => l.get(..at).unwrap_or(""),
            None => l,
        };
        let l = l.trim();
        (!l.is_empty()).then_some((i + 1, l))
    })
}

/// Checks that bytes are UTF-8; the error names the line of the first bad byte.
pub(super) fn utf8(bytes: &[u8]) -> Result<&str, MotionError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let good = bytes.get(..e.valid_up_to()).unwrap_or(&[]);
        err(
            1 + good.iter().filter(|&&b| b == b'\n').count(),
            "the file is not valid UTF-8 text",
        )
    })
}

/// A finite number, or an error naming `what` and the token.
pub(super) fn number(token: &str, line: usize, what: &str) -> Result<f64, MotionError> {
    match token.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(err(
            line,
            format!("{what}: expected a number, found '{}'", clip(token)),
        )),
    }
}

/// Exactly `N` numbers from `tokens`.
pub(super) fn numbers<const N: usize>(
    tokens: &[&str],
    line: usize,
    what: &str,
) -> Result<[f64; N], MotionError> {
    if tokens.len() < N {
        return Err(err(
            line,
            format!("{what}: expected {N} numbers, found {}", tokens.len()),
        ));
    }
    let mut out = [0.0; N];
    for (o, t) in out.iter_mut().zip(tokens) {
        *o = number(t, line, what)?;
    }
    Ok(out)
}

/// A token shortened for an error message.
pub(super) fn clip(token: &str) -> String {
    const MAX: usize = 40;
    if token.chars().count() <= MAX {
        token.to_string()
    } else {
        let head: String = token.chars().take(MAX).collect();
        format!("{head}…")
    }
}
