//! Fuzz target: the ASF/AMC reader on arbitrary bytes must return (never
//! panic, never hang, never allocate without bound), and whatever it accepts
//! must be a valid motion with one joint per bone and the root.
//!
//! Input: `ASF \0 AMC`, an ASF skeleton and an AMC motion separated by the
//! first NUL byte. Without a NUL byte the bytes are read both as an ASF alone
//! and as an AMC on a small fixed skeleton.
#![no_main]

use libfuzzer_sys::fuzz_target;
use phasemp_motion::asf;
use phasemp_motion::bvh::ReadOptions;

const SKELETON: &str = ":units\n  length 0.45\n  angle deg\n:root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n:bonedata\n  begin\n    name lfemur\n    direction 0.34 -0.94 0\n    length 7.2\n    axis 0 0 20 XYZ\n    dof rx ry rz\n  end\n  begin\n    name ltibia\n    direction 0.34 -0.94 0\n    length 7.5\n    axis 0 0 20 XYZ\n    dof rx l\n  end\n  begin\n    name ltoes\n    direction 0 0 1\n    length 1.2\n    axis -90 0 20 ZYX\n    dof tx rz\n  end\n:hierarchy\n  begin\n    root lfemur\n    lfemur ltibia\n    ltibia ltoes\n  end\n";

fn take(skeleton: &asf::Asf, amc: &[u8]) {
    let _ = asf::skeleton(skeleton, 0.05);
    let Ok(m) = asf::parse_amc_bytes(amc, skeleton, &ReadOptions::default()) else {
        return;
    };
    assert!(m.validate().is_ok(), "the reader returned an invalid motion");
    assert_eq!(m.joints(), skeleton.bones.len() + 1);
    assert!(m.frames() >= 1);
}

fuzz_target!(|data: &[u8]| {
    match data.iter().position(|&b| b == 0) {
        Some(i) => {
            if let Ok(s) = asf::parse_asf_bytes(&data[..i]) {
                take(&s, &data[i + 1..]);
            }
        }
        None => {
            if let Ok(s) = asf::parse_asf_bytes(data) {
                let _ = asf::skeleton(&s, 1.0);
            }
            let fixed = asf::parse_asf(SKELETON).expect("the fixed skeleton reads");
            take(&fixed, data);
        }
    }
});
