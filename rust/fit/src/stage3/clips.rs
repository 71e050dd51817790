//! What the formulations share: the clips a motion is fitted in, what stage 3
//! gives back, and how a clip's result is written into it.

use phasemp_prior::state::{Placement, States, JOINTS};

use super::config::Schedule;
use crate::energy::{Observations, Terms};
use crate::error::{FitError, Result};
use crate::kernels::{FrozenPrior, Unroll};
use crate::stage2::Initialisation;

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

/// The clips of [`clip_spans`] for a fit of `init` to `obs`, after checking
/// that both cover the same frames and that the schedule's clips are at least
/// one frame long.
pub(crate) fn clips_of(
    init: &Initialisation,
    obs: &Observations,
    schedule: &Schedule,
) -> Result<Vec<(usize, usize)>> {
    let frames = init.states.frames();
    if obs.frames() != frames {
        return Err(FitError::Input(format!(
            "observations cover {} frames, the motion has {frames}",
            obs.frames()
        )));
    }
    if schedule.clip_frames == 0 {
        return Err(FitError::Input("clip_frames must be ≥ 1".into()));
    }
    Ok(clip_spans(
        frames,
        schedule.clip_frames,
        &obs.rotation_weights,
    ))
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// The [`Stage3Result`] as it is written, clip after clip: frames no clip
/// covers keep the initialisation's states and phase.
pub(crate) struct ResultWriter {
    fps: f32,
    start: Placement,
    /// State, phase-feature and contact widths.
    sd: usize,
    p: usize,
    c: usize,
    states: Vec<f32>,
    contacts: Vec<f32>,
    phase: Vec<f32>,
    clips: Vec<ClipReport>,
    world: Vec<glam::Vec3>,
}

impl ResultWriter {
    pub(crate) fn new(net: &FrozenPrior, init: &Initialisation) -> ResultWriter {
        let frames = init.states.frames();
        ResultWriter {
            fps: init.states.fps,
            start: init.start,
            sd: net.state_dim(),
            p: net.phase_features(),
            c: net.contacts(),
            states: init.states.values.clone(),
            contacts: vec![0.0; frames * net.contacts()],
            phase: init.phase.clone(),
            clips: Vec::new(),
            world: vec![glam::Vec3::ZERO; frames * JOINTS],
        }
    }

    /// Writes the clip `report` describes (frames `first_frame …
    /// first_frame + frames − 1`) from the last forward pass of `u`, the kept
    /// iterate, with the phase features it read (`[frames * p]`, the clip's
    /// first frame first; that frame keeps what is written); the contact
    /// probabilities come from `u`'s logits (the motion's frame 0 copies
    /// frame 1). Returns where the clip's last frame stands: the next clip's
    /// start.
    pub(crate) fn write(&mut self, u: &Unroll, phase: &[f32], report: ClipReport) -> Placement {
        let (sd, p, c) = (self.sd, self.p, self.c);
        let (first, steps) = (report.first_frame, report.frames - 1);
        let last = first + steps;
        self.states[first * sd..(last + 1) * sd].copy_from_slice(&u.raw);
        self.world[first * JOINTS..(last + 1) * JOINTS].copy_from_slice(&u.world);
        self.phase[(first + 1) * p..(last + 1) * p].copy_from_slice(&phase[p..]);
        for t in 1..=steps {
            for (ci, v) in u.logits(t).iter().enumerate() {
                self.contacts[(first + t) * c + ci] = sigmoid(*v);
            }
        }
        if first == 0 {
            let (head, tail) = self.contacts.split_at_mut(c);
            head.copy_from_slice(&tail[..c]);
        }
        self.clips.push(report);
        Placement {
            ground: u.grounds[steps],
            heading: u.headings[steps],
        }
    }

    pub(crate) fn finish(self) -> Stage3Result {
        Stage3Result {
            states: States {
                fps: self.fps,
                values: self.states,
            },
            start: self.start,
            contacts: self.contacts,
            phase: self.phase,
            clips: self.clips,
            world: self.world,
        }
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
