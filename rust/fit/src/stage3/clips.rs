//! What the formulations share: the clips a motion is fitted in, what stage 3
//! gives back, and the contact probabilities of a clip's rollout.

use phasemp_prior::state::{Placement, States};

use crate::energy::Terms;
use crate::kernels::Unroll;

/// What stage 3 gives back.
#[derive(Clone, Debug)]
pub struct Stage3Result {
    /// Raw states of every frame.
    pub states: States,
    /// Where frame 0 stands (as the initialisation).
    pub start: Placement,
    /// `[frames * contacts]` contact probabilities (frame 0 copies frame 1).
    pub contacts: Vec<f32>,
    /// `[frames * phase_features]` the refined phase features the rollout read
    /// (normalised; frame 0 keeps stage 2's).
    pub phase: Vec<f32>,
    /// Per clip: energy terms at the start and at the returned iterate.
    pub clips: Vec<ClipReport>,
    /// `[frames * JOINTS]` the world joint positions the energies scored
    /// (from the states' position slices; the rotations of `states` agree
    /// with them only approximately, see [`crate::tasks::follow_positions`]).
    pub world: Vec<glam::Vec3>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClipReport {
    pub first_frame: usize,
    pub frames: usize,
    pub initial: Terms,
    pub best: Terms,
    /// The energy became non-finite or exploded; the best iterate was returned.
    pub diverged: bool,
}

/// The clips `(first, last)` (frames, `last` inclusive, each clip starting
/// where the one before ends) of a motion of `frames` frames: `clip_frames`
/// each, except that a clip ends on a frame with a full pose (a key) when it
/// can, so that what comes after it is seen:
/// * when a full pose lies in the second half of the clip's span, the clip
///   ends on the last such frame;
/// * otherwise, when the next full pose is less than `clip_frames` frames
///   further, the clip runs on to it (at most twice `clip_frames`).
///
/// Without full poses (positions, keypoints) or with one at every frame
/// (denoising), the clips are the plain `clip_frames`-frame ones.
pub fn clip_spans(frames: usize, clip_frames: usize, full_pose: &[f32]) -> Vec<(usize, usize)> {
    let end = frames.saturating_sub(1);
    let is_key = |t: usize| full_pose.get(t).is_some_and(|w| *w > 0.0);
    let mut spans = Vec::new();
    let mut first = 0;
    while first < end {
        let plain = (first + clip_frames).min(end);
        let mut last = plain;
        if plain < end {
            let second_half = first + clip_frames.div_ceil(2)..=plain;
            if let Some(k) = second_half.rev().find(|&t| is_key(t)) {
                last = k;
            } else if let Some(k) =
                (plain + 1..=(first + 2 * clip_frames).min(end)).find(|&t| is_key(t))
            {
                last = k;
            }
        }
        spans.push((first, last));
        first = last;
    }
    if spans.is_empty() {
        spans.push((0, end));
    }
    spans
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Writes the contact probabilities of a clip's frames `first + 1 … first +
/// steps` from the last forward pass of `u` into `contacts` (`[frames * c]`);
/// the motion's frame 0 copies frame 1.
pub(crate) fn write_contacts(
    u: &Unroll,
    first: usize,
    steps: usize,
    c: usize,
    contacts: &mut [f32],
) {
    for t in 1..=steps {
        for (ci, v) in u.logits(t).iter().enumerate() {
            contacts[(first + t) * c + ci] = sigmoid(*v);
        }
    }
    if first == 0 {
        let (head, tail) = contacts.split_at_mut(c);
        head.copy_from_slice(&tail[..c]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clips_end_on_keys_when_they_can() {
        let keys = |frames: usize, every: usize| -> Vec<f32> {
            (0..frames)
                .map(|t| if t % every == 0 { 1.0 } else { 0.0 })
                .collect()
        };
        // Keys 60 apart: two clips of 60 instead of 90 + 30.
        assert_eq!(
            clip_spans(121, 90, &keys(121, 60)),
            vec![(0, 60), (60, 120)]
        );
        // Keys 120 apart: one clip runs on to the far key.
        assert_eq!(clip_spans(121, 90, &keys(121, 120)), vec![(0, 120)]);
        // Keys 30 apart over 91 frames: one clip, as before.
        assert_eq!(clip_spans(91, 90, &keys(91, 30)), vec![(0, 90)]);
        // Keys 30 apart over 300 frames: clips end on the last key of their span.
        assert_eq!(
            clip_spans(300, 90, &keys(300, 30)),
            vec![(0, 90), (90, 180), (180, 270), (270, 299)]
        );
        // No full poses, or one at every frame: plain clips.
        assert_eq!(
            clip_spans(200, 90, &[]),
            vec![(0, 90), (90, 180), (180, 199)]
        );
        assert_eq!(
            clip_spans(200, 90, &vec![1.0; 200]),
            vec![(0, 90), (90, 180), (180, 199)]
        );
        // Keys 1000 apart: plain clips where no key is near.
        let far = keys(331, 1000);
        assert_eq!(
            clip_spans(331, 90, &far),
            vec![(0, 90), (90, 180), (180, 270), (270, 330)]
        );
        assert_eq!(clip_spans(1, 90, &[]), vec![(0, 0)]);
    }
}
