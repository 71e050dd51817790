//! Deterministic windows (BENCHMARKS.md "Common ground").

use super::clip::Clip;

/// A window: `frames` frames of clip `clip` starting at `start`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WindowRef {
    pub clip: usize,
    pub start: usize,
    pub frames: usize,
}

/// Cuts windows of `frames` frames every `step` frames from frame 0 of each
/// clip, keeping a window only if it fits, in list order. `limit` keeps the
/// first N windows.
pub fn cut_windows(
    clips: &[Clip],
    frames: usize,
    step: usize,
    limit: Option<usize>,
) -> Vec<WindowRef> {
    let step = step.max(1);
    let mut out = Vec::new();
    for (ci, clip) in clips.iter().enumerate() {
        let n = clip.motion.frames();
        let mut start = 0;
        while start + frames <= n {
            if limit.is_some_and(|l| out.len() >= l) {
                return out;
            }
            out.push(WindowRef {
                clip: ci,
                start,
                frames,
            });
            start += step;
        }
    }
    out
}
