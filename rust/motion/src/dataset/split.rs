//! Split list files.

use std::path::{Path, PathBuf};

use crate::error::{MotionError, Result};

/// Reads a split list: one clip path per line, relative to the data folder,
/// ending in `.bvh` or `.bvh.gz`. Blank lines and lines starting with `#` are
/// skipped. Returns the relative paths in list order.
pub fn read_split(list: &Path) -> Result<Vec<PathBuf>> {
    let text = std::fs::read_to_string(list).map_err(|e| MotionError::io(list, e))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if !(line.ends_with(".bvh") || line.ends_with(".bvh.gz")) {
            return Err(MotionError::Dataset(format!(
                "{} line {}: '{line}' does not end in .bvh or .bvh.gz",
                list.display(),
                i + 1
            )));
        }
        out.push(PathBuf::from(line));
    }
    if out.is_empty() {
        return Err(MotionError::Dataset(format!(
            "{} names no clips",
            list.display()
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_rejects() {
        let dir = std::env::temp_dir().join(format!("phasemp-split-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.txt");
        std::fs::write(&good, "a/x.bvh.gz\r\n\n# note\nb.bvh\n").unwrap();
        assert_eq!(
            read_split(&good).unwrap(),
            vec![PathBuf::from("a/x.bvh.gz"), PathBuf::from("b.bvh")]
        );
        let bad = dir.join("bad.txt");
        std::fs::write(&bad, "a.bvh\nnotes.txt\n").unwrap();
        let e = read_split(&bad).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("notes.txt"), "{e}");
        assert!(read_split(&dir.join("missing.txt")).is_err());
    }
}
