//! Every way a BVH file can be broken gives a typed `MotionError::Bvh` with the
//! right 1-based line and a message that says what is wrong; nothing panics.

use std::path::PathBuf;

use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::MotionError;

/// A valid file: 2 joints (6 + 3 channels), 2 frames. Line numbers:
/// 1 HIERARCHY, 2 ROOT, 4 OFFSET, 5 CHANNELS, 6 JOINT, 9 CHANNELS, 10 End Site,
/// 12 OFFSET, 15 '}', 16 MOTION, 17 Frames, 18 Frame Time, 19–20 frames.
const GOOD: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 90 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
1 90 2 10 20 30 1 2 3
1.5 91 2.5 11 21 31 4 5 6
";

fn parse(text: &str) -> Result<phasemp_motion::Motion, MotionError> {
    bvh::parse(text, &ReadOptions::default())
}

/// Parses `text`, expects a BVH error, returns (line, message).
#[track_caller]
fn bvh_err(text: &str) -> (usize, String) {
    match parse(text) {
        Err(MotionError::Bvh {
            path,
            line,
            message,
        }) => {
            assert!(path.is_none());
            (line, message)
        }
        Err(other) => panic!("expected a Bvh error, got {other:?}"),
        Ok(_) => panic!("expected an error, the text parsed"),
    }
}

#[track_caller]
fn expect(text: &str, line: usize, needle: &str) {
    let (l, msg) = bvh_err(text);
    assert!(msg.contains(needle), "message {msg:?} lacks {needle:?}");
    assert_eq!(l, line, "wrong line for {msg:?}");
}

fn replace_line(n: usize, with: &str) -> String {
    GOOD.lines()
        .enumerate()
        .map(|(i, l)| if i + 1 == n { with } else { l })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

fn first_lines(n: usize) -> String {
    GOOD.lines().take(n).collect::<Vec<_>>().join("\n") + "\n"
}

#[test]
fn the_base_file_is_valid() {
    let m = parse(GOOD).unwrap();
    assert_eq!((m.frames(), m.joints()), (2, 2));
}

#[test]
fn empty_and_garbage() {
    expect("", 1, "empty file");
    expect("\n\n  \n", 3, "empty file");
    expect("hello world", 1, "expected HIERARCHY");
    expect("HIERARCHY\n", 1, "no ROOT");
    expect(
        "HIERARCHY\nMOTION\nFrames: 1\nFrame Time: 1\n0\n",
        2,
        "before any ROOT",
    );
}

#[test]
fn truncated_files() {
    // Missing MOTION.
    expect(&first_lines(15), 15, "missing MOTION");
    // MOTION with nothing after it.
    expect(&first_lines(16), 16, "missing 'Frames:'");
    expect(&first_lines(17), 17, "missing 'Frame Time:'");
    // Frames missing: none at all, and one of two.
    expect(&first_lines(18), 18, "ends after 0 of 2 frames");
    expect(&first_lines(19), 19, "ends after 1 of 2 frames");
    // Cut inside the hierarchy.
    expect(&first_lines(9), 9, "ends inside joint 'Spine'");
    // Cut in the middle of the last frame line: a short frame.
    let cut = &GOOD[..GOOD.len() - 4];
    expect(cut, 20, "expected 9 values (one per channel), got 7");
}

#[test]
fn unbalanced_braces() {
    // A missing '}' before MOTION.
    let t = GOOD.replacen("  }\n}\nMOTION", "  }\nMOTION", 1);
    expect(&t, 15, "a '}' is missing (unbalanced braces)");
    // One '}' too many.
    let t = GOOD.replacen("}\nMOTION", "}\n}\nMOTION", 1);
    expect(&t, 16, "unbalanced braces");
    // A '{' missing after a joint name.
    expect(
        &replace_line(7, ""),
        8,
        "expected '{' after a joint name, found 'OFFSET'",
    );
    expect(
        &replace_line(11, "      OFFSET"),
        11,
        "expected '{' after End Site",
    );
    // A stray '{'.
    expect(&replace_line(8, "    OFFSET 0 10 0 {"), 8, "unexpected '{'");
}

#[test]
fn unknown_keywords() {
    expect(
        &replace_line(8, "    OFSET 0 10 0"),
        8,
        "unknown keyword 'OFSET' in joint 'Spine'",
    );
    expect(
        &replace_line(10, "    End Point"),
        10,
        "expected 'End Site', found 'End Point'",
    );
    expect(
        &replace_line(12, "      CHANNELS 0"),
        12,
        "unexpected 'CHANNELS' in End Site",
    );
    expect(&replace_line(1, "HIERARCH"), 1, "expected HIERARCHY");
    expect(&replace_line(2, "BONE Hips"), 2, "unknown keyword 'BONE'");
    expect(&replace_line(2, "JOINT Hips"), 2, "JOINT outside");
}

#[test]
fn second_root_is_rejected() {
    let t = GOOD.replacen("MOTION", "ROOT Other\n{\n  OFFSET 0 0 0\n}\nMOTION", 1);
    expect(&t, 16, "a second ROOT");
}

#[test]
fn channel_errors() {
    expect(
        &replace_line(9, "    CHANNELS 3 Zrotation Xrot Yrotation"),
        9,
        "unknown channel name 'Xrot'",
    );
    expect(
        &replace_line(5, "  CHANNELS 6 Xposition Yposition Zposition"),
        5,
        "CHANNELS says 6 but lists 3 channel names",
    );
    expect(
        &replace_line(9, "    CHANNELS 2 Zrotation Xrotation Yrotation"),
        9,
        "CHANNELS says 2 but lists 3",
    );
    expect(
        &replace_line(9, "    CHANNELS three Zrotation"),
        9,
        "CHANNELS count 'three' is not a whole number",
    );
    expect(
        &replace_line(9, "    CHANNELS"),
        9,
        "CHANNELS needs a count",
    );
    expect(
        &replace_line(9, "    CHANNELS 3 Zrotation Xrotation Zrotation"),
        9,
        "channel 'Zrotation' is listed twice",
    );
    let t = replace_line(
        9,
        "    CHANNELS 3 Zrotation Xrotation Yrotation\n    CHANNELS 0",
    );
    expect(&t, 10, "second CHANNELS");
}

#[test]
fn offset_errors() {
    expect(
        &replace_line(8, "    OFFSET 0 10"),
        8,
        "OFFSET needs 3 numbers, found 2",
    );
    expect(
        &replace_line(8, "    OFFSET 0 10 0 4"),
        8,
        "OFFSET needs 3 numbers, found 4",
    );
    expect(
        &replace_line(8, "    OFFSET 0 ten 0"),
        8,
        "OFFSET value 'ten' is not a number",
    );
    expect(
        &replace_line(8, "    OFFSET 0 nan 0"),
        8,
        "OFFSET value 'nan' is not finite",
    );
    expect(&replace_line(8, "    OFFSET 0 1e999 0"), 8, "not finite");
    expect(&replace_line(8, ""), 14, "joint 'Spine' has no OFFSET");
    expect(
        &replace_line(12, ""),
        13,
        "End Site of joint 'Spine' has no OFFSET",
    );
    let t = replace_line(8, "    OFFSET 0 10 0\n    OFFSET 0 10 0");
    expect(&t, 9, "second OFFSET");
    let t = GOOD.replacen(
        "    }\n  }",
        "    }\n    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }",
        1,
    );
    expect(&t, 14, "second End Site");
}

#[test]
fn frame_line_with_wrong_count() {
    expect(
        &replace_line(19, "1 90 2 10 20 30 1 2"),
        19,
        "frame 1: expected 9 values (one per channel), got 8",
    );
    expect(
        &replace_line(20, "1 90 2 10 20 30 1 2 3 4"),
        20,
        "frame 2: expected 9 values (one per channel), got 10",
    );
}

#[test]
fn non_numeric_values_are_quoted() {
    expect(
        &replace_line(20, "1.5 91 2.5 11 abc 31 4 5 6"),
        20,
        "frame 2: value 'abc' is not a number",
    );
    expect(
        &replace_line(19, "1 90 2 10 20 30 1 2 3x"),
        19,
        "value '3x' is not a number",
    );
    expect(
        &replace_line(19, "1 90 2 10 20 30 1 2,5 3"),
        19,
        "value '2,5' is not a number",
    );
    expect(
        &replace_line(19, "1 90 2 10 - 30 1 2 3"),
        19,
        "value '-' is not a number",
    );
}

#[test]
fn nan_and_infinity_are_rejected() {
    for bad in ["nan", "NaN", "inf", "-inf", "infinity", "1e400"] {
        let t = replace_line(19, &format!("1 90 2 10 {bad} 30 1 2 3"));
        expect(&t, 19, &format!("value '{bad}' is not finite"));
    }
}

#[test]
fn frame_count_and_time() {
    expect(&replace_line(17, "Frames: 0"), 17, "'Frames: 0'");
    expect(
        &replace_line(17, "Frames: -2"),
        17,
        "frame count '-2' is not a whole number",
    );
    expect(&replace_line(17, "Frames: two"), 17, "frame count 'two'");
    expect(&replace_line(17, "Frame: 2"), 17, "expected 'Frames: N'");
    expect(
        &replace_line(18, "Frame Time: 0"),
        18,
        "Frame Time must be positive",
    );
    expect(
        &replace_line(18, "Frame Time: -0.0333"),
        18,
        "Frame Time must be positive",
    );
    expect(
        &replace_line(18, "Frame Time: nan"),
        18,
        "Frame Time must be positive",
    );
    expect(
        &replace_line(18, "Frame Time: fast"),
        18,
        "Frame Time 'fast' is not a number",
    );
    expect(
        &replace_line(18, "Frames per second: 30"),
        18,
        "expected 'Frame Time: seconds'",
    );
}

#[test]
fn more_lines_than_frames() {
    // Trailing blank lines (with spaces, CRLF) are fine, and so are blank lines
    // between frames.
    assert!(parse(&(GOOD.to_string() + "\n  \n\r\n\t\n")).is_ok());
    assert!(parse(&GOOD.replacen("3\n1.5", "3\n\n  \n1.5", 1)).is_ok());
    // An extra data line is an error that names its line.
    expect(
        &(GOOD.to_string() + "1 2 3 4 5 6 7 8 9\n"),
        21,
        "extra data after the last frame",
    );
    expect(
        &(GOOD.to_string() + "\n\n7\n"),
        23,
        "'Frames:' says 2, found '7'",
    );
}

#[test]
fn duplicate_joint_names() {
    expect(
        &replace_line(6, "  JOINT Hips"),
        6,
        "duplicate joint name 'Hips' (first defined on line 2)",
    );
    expect(&replace_line(6, "  JOINT"), 6, "JOINT needs a joint name");
}

#[test]
fn no_channels_anywhere() {
    let t =
        replace_line(5, "  CHANNELS 0").replace("    CHANNELS 3 Zrotation Xrotation Yrotation", "");
    expect(&t, 16, "no joint has CHANNELS");
}

#[test]
fn invalid_utf8_names_its_line() {
    let mut bytes = GOOD.as_bytes().to_vec();
    let at = GOOD.find("Spine").unwrap();
    bytes[at] = 0xff;
    match bvh::parse_bytes(&bytes, &ReadOptions::default()) {
        Err(MotionError::Bvh { line, message, .. }) => {
            assert_eq!(line, 6);
            assert!(message.contains("UTF-8"), "{message}");
        }
        other => panic!("{other:?}"),
    }
    assert!(bvh::parse_bytes(GOOD.as_bytes(), &ReadOptions::default()).is_ok());
}

#[test]
fn bad_scale_is_invalid() {
    for scale in [0.0, f32::NAN, f32::INFINITY] {
        assert!(matches!(
            bvh::parse(GOOD, &ReadOptions { scale }),
            Err(MotionError::Invalid(_))
        ));
    }
}

#[test]
fn positions_that_overflow_are_rejected() {
    let t = replace_line(19, "1 3e38 2 10 20 30 1 2 3");
    let (line, msg) = match bvh::parse(&t, &ReadOptions { scale: 100.0 }) {
        Err(MotionError::Bvh { line, message, .. }) => (line, message),
        other => panic!("{other:?}"),
    };
    assert_eq!(line, 19);
    assert!(msg.contains("too large"), "{msg}");
}

#[test]
fn file_errors_carry_the_path() {
    let dir = std::env::temp_dir().join(format!("phasemp-bvh-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("broken.bvh");
    std::fs::write(&p, replace_line(19, "1 90 2 10 oops 30 1 2 3")).unwrap();
    let e = bvh::read_file(&p, &ReadOptions::default()).unwrap_err();
    match &e {
        MotionError::Bvh { path, line, .. } => {
            assert_eq!(path.as_deref(), Some(p.as_path()));
            assert_eq!(*line, 19);
        }
        other => panic!("{other:?}"),
    }
    let shown = e.to_string();
    assert!(
        shown.contains("broken.bvh") && shown.contains("line 19") && shown.contains("'oops'"),
        "{shown}"
    );

    // A corrupt gzip stream and a missing file are I/O errors with the path.
    let gz = dir.join("broken.bvh.gz");
    std::fs::write(&gz, [0x1f, 0x8b, 8, 0, 1, 2, 3]).unwrap();
    assert!(
        matches!(bvh::read_file(&gz, &ReadOptions::default()), Err(MotionError::Io { path, .. }) if path == gz)
    );
    let missing = PathBuf::from("/nonexistent/clip.bvh");
    assert!(matches!(
        bvh::read_file(&missing, &ReadOptions::default()),
        Err(MotionError::Io { .. })
    ));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn lenient_syntax_is_accepted() {
    // Braces on the keyword's line, "End site", tabs and runs of spaces, CRLF,
    // a byte-order mark, comments, lower-case keywords.
    let t = "\u{feff}hierarchy\r\nROOT Hips {   # the root\r\n\tOFFSET\t0  90\t0\r\n\tchannels 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\r\n\
             \tJOINT Spine {\r\n\t\tOFFSET 0 10 0\r\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\r\n\t\tEnd site { OFFSET 0 5 0 }\r\n\t}\r\n}\r\n\r\n\
             motion\r\nFrames:\t2\r\nFrame Time:\t0.0333333\r\n1 90 2 10 20 30 1 2 3\r\n  1.5\t91 2.5 11 21 31 4 5 6  \r\n";
    assert_eq!(parse(t).unwrap(), parse(GOOD).unwrap());
}

#[test]
fn no_prefix_of_a_valid_file_panics() {
    // Cut the file at every byte (and corrupt every byte): the reader returns a
    // result, never panics.
    for cut in 0..GOOD.len() {
        let _ = parse(&GOOD[..cut]);
    }
    let bytes = GOOD.as_bytes();
    for i in 0..bytes.len() {
        for b in [b'{', b'}', b' ', b'\n', b'x', b'-', b'9', 0xc3] {
            let mut v = bytes.to_vec();
            v[i] = b;
            let _ = bvh::parse_bytes(&v, &ReadOptions::default());
        }
    }
}
