//! BVH (Biovision Hierarchy) reading and writing.
//!
//! * [`parse`], [`parse_bytes`], [`read_file`] read a BVH text (`.bvh`, or gzip
//!   compressed `.bvh.gz`, detected by the gzip magic bytes) into a [`Motion`].
//! * [`write_string`], [`write_file`] write a [`Motion`] back (gzip when the file
//!   name ends in `.gz`).
//!
//! # What the reader accepts
//! Any number of channels per joint (0 to 6), in any order and any mix of
//! position and rotation channels, e.g. Bandai Namco (6 channels on every joint,
//! `Zrotation Xrotation Yrotation`), LAFAN1 and CMU (6 on the root, 3 `ZYX`
//! rotations elsewhere). CRLF or LF line ends, tabs, runs of spaces, blank lines,
//! `#` comments to the end of a line, a UTF-8 byte-order mark, keywords in any
//! case (`End Site` / `End site`), and braces on the line of their keyword.
//! Exactly one `ROOT`; one frame per line. Blank lines between or after frame
//! lines are skipped.
//!
//! # Units and conventions
//! Lengths in the file are multiplied by [`ReadOptions::scale`] (default 0.01,
//! centimetres → metres); angles in the file are degrees. A joint's rotation is
//! the product of its rotation channels in file order,
//! `R = R_first · R_second · R_third` (intrinsic rotations, so `Zrotation
//! Xrotation Yrotation` means `Rz · Rx · Ry`, see [`crate::rotation::EulerOrder`]).
//! A joint's local translation is its position channels (× scale) where it has
//! them, and its `OFFSET` (× scale) on every axis that has no position channel.
//! The frame rate is `1 / Frame Time`, snapped to the nearest integer when it lies
//! within 1e-3 (relative) of one, so `0.0333333` gives exactly 30 fps.
//!
//! # Errors
//! Every problem in the text is a [`MotionError::Bvh`] with the 1-based line
//! number and a message naming what was expected and what was found; the
//! reader never panics on any input. [`read_file`] adds the path.

mod reader;
mod writer;

use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::Path;

use crate::error::{MotionError, Result};
use crate::motion::Motion;

pub use reader::parse;
pub use writer::write_string;

/// How to read a BVH file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReadOptions {
    /// Metres per file length unit: every `OFFSET` and position channel is
    /// multiplied by it. Default 0.01 (the file is in centimetres). Must be
    /// finite and non-zero.
    pub scale: f32,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions { scale: 0.01 }
    }
}

/// How to write a BVH file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WriteOptions {
    /// File length units per metre: every offset and translation is multiplied by
    /// it. Default 100.0 (the file is written in centimetres).
    pub scale: f32,
    /// Decimal places of every written value (trailing zeros are dropped, which
    /// changes no value). Default 6.
    pub precision: usize,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            scale: 100.0,
            precision: 6,
        }
    }
}

/// Parses BVH bytes: checks that they are UTF-8 (an error names the line of the
/// first invalid byte), then [`parse`]s them.
pub fn parse_bytes(bytes: &[u8], opts: &ReadOptions) -> Result<Motion> {
    match std::str::from_utf8(bytes) {
        Ok(text) => parse(text, opts),
        Err(e) => {
            let good = bytes.get(..e.valid_up_to()).unwrap_or(&[]);
            let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
            Err(MotionError::Bvh {
                path: None,
                line,
                message: format!(
                    "the file is not valid UTF-8 (invalid byte at column {})",
                    1 + good.iter().rev().take_while(|&&b| b != b'\n').count()
                ),
            })
        }
    }
}

/// Reads a `.bvh` file, or a gzip-compressed one (recognised by its magic bytes
/// `1f 8b`, whatever its name). I/O and decompression errors are
/// [`MotionError::Io`]; errors in the text are [`MotionError::Bvh`] with `path` set.
///
/// An ASF/AMC take (`.amc`, `.amc.gz`) is read too, on the skeleton found beside
/// it ([`crate::asf::skeleton_beside`]), so that every reader of motion files
/// takes CMU's own format; [`crate::formats::read`] also names the skeleton
/// and reports the file's declared unit.
pub fn read_file(path: &Path, opts: &ReadOptions) -> Result<Motion> {
    if crate::asf::is_amc_name(path) {
        return crate::formats::read(path, None, opts).map(|r| r.motion);
    }
    let bytes = read_bytes(path)?;
    parse_bytes(&bytes, opts).map_err(|e| with_path(e, path))
}

/// The bytes of a file, decompressed when they start with the gzip magic bytes.
pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    let raw = std::fs::read(path).map_err(|e| MotionError::io(path, e))?;
    if raw.starts_with(&[0x1f, 0x8b]) {
        // Mocap text compresses roughly 4–6×; start with room for that.
        let mut out = Vec::with_capacity(raw.len().saturating_mul(5));
        flate2::read::MultiGzDecoder::new(raw.as_slice())
            .read_to_end(&mut out)
            .map_err(|e| MotionError::io(path, e))?;
        Ok(out)
    } else {
        Ok(raw)
    }
}

/// Writes a motion as BVH text to `path`, gzip-compressed when the file name
/// ends in `.gz` (any case). See [`write_string`] for what is written.
pub fn write_file(path: &Path, motion: &Motion, opts: &WriteOptions) -> Result<()> {
    let text = write_string(motion, opts);
    let gz = path
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.to_ascii_lowercase().ends_with(".gz"));
    let io = |e| MotionError::io(path, e);
    let file = File::create(path).map_err(io)?;
    if gz {
        let mut enc =
            flate2::write::GzEncoder::new(BufWriter::new(file), flate2::Compression::default());
        enc.write_all(text.as_bytes()).map_err(io)?;
        let mut inner = enc.finish().map_err(io)?;
        inner.flush().map_err(io)?;
    } else {
        let mut w = BufWriter::new(file);
        w.write_all(text.as_bytes()).map_err(io)?;
        w.flush().map_err(io)?;
    }
    Ok(())
}

fn with_path(e: MotionError, p: &Path) -> MotionError {
    match e {
        MotionError::Bvh { line, message, .. } => MotionError::Bvh {
            path: Some(p.to_path_buf()),
            line,
            message,
        },
        other => other,
    }
}
