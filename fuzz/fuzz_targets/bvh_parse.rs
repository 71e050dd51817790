//! Fuzz target: `bvh::parse_bytes` on arbitrary bytes must return (never panic,
//! never hang, never allocate without bound), and whatever it accepts must
//! survive `write_string` → `parse` with the same shape.
#![no_main]

use libfuzzer_sys::fuzz_target;
use phasemp_motion::bvh::{self, ReadOptions, WriteOptions};

fuzz_target!(|data: &[u8]| {
    let Ok(m) = bvh::parse_bytes(data, &ReadOptions::default()) else {
        return;
    };
    assert!(
        m.validate().is_ok(),
        "the reader returned an invalid motion"
    );
    let text = bvh::write_string(&m, &WriteOptions::default());
    let back = match bvh::parse(&text, &ReadOptions::default()) {
        Ok(b) => b,
        Err(e) => panic!("written text does not read back: {e}\n{text}"),
    };
    assert_eq!(back.joints(), m.joints());
    assert_eq!(back.frames(), m.frames());
});
