//! The val windows the diagnostic scores: `span + 1` frames with keys at both
//! ends, the capture and its `interp` curve; and the distance between two
//! motions' joints.

use phasemp_eval::baselines::interp::interp_motion;
use phasemp_fit::energy::Observations;
use phasemp_fit::tasks::full_poses;
use phasemp_motion::retarget;

pub fn joint_mm(a: &[glam::Vec3], b: &[glam::Vec3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).length() as f64)
        .sum::<f64>()
        * 1000.0
        / a.len() as f64
}

/// A val window with keys at both ends: the capture, its `interp` curve
/// (stage 1 of in-betweening) and the keys as observations.
pub struct KeyedWindow {
    pub capture: phasemp_motion::Motion,
    pub curve: phasemp_motion::Motion,
    pub keys: Observations,
}

/// The first `limit` windows of `span + 1` frames of `clips` (canonical
/// skeleton), one every `span` frames of each clip.
pub fn keyed_windows(
    clips: &[phasemp_motion::dataset::Clip],
    span: usize,
    limit: usize,
) -> Result<Vec<KeyedWindow>, Box<dyn std::error::Error>> {
    let mut known = vec![false; span + 1];
    known[0] = true;
    known[span] = true;
    let weight: Vec<f32> = known.iter().map(|k| f32::from(u8::from(*k))).collect();
    let mut out = Vec::new();
    for clip in clips {
        let motion = retarget::to_canonical(&clip.motion)?;
        let mut s = 0;
        while s + span < motion.frames() {
            if out.len() == limit {
                return Ok(out);
            }
            let capture = motion.slice(s, s + span + 1)?;
            out.push(KeyedWindow {
                curve: interp_motion(&capture, &known)?,
                keys: full_poses(&capture, &weight)?,
                capture,
            });
            s += span;
        }
    }
    Ok(out)
}
