//! The completion network as a fit of its own ([`super::Mode::Fast`]), and
//! the start of [`super::quality`]: what the network is told per task, and
//! the passes around it (planted feet for in-betweens; a classical fall-back
//! and a low-pass for denoising; stage 1's energy towards observed positions
//! and keypoints).
//!
//! Every motion is on the canonical skeleton at the network's frame rate.

use std::path::Path;
use std::sync::Arc;

use phasemp_completion::confidence::observed_displacement;
use phasemp_completion::contact::{plant_feet, PlantConfig};
use phasemp_completion::{Completer, Observed, JOINTS};
use phasemp_eval::baselines::butterworth_motion;
use phasemp_motion::blend::blend_global;
use phasemp_motion::retarget::canonical;
use phasemp_motion::Motion;

use crate::control::Control;
use crate::energy::Observations;
use crate::error::{FitError, Result};
use crate::stage1::{self, Stage1Config};
use crate::tasks::{stage1_only, Anchor, ObservedConfig, ObservedTask};

/// The passes around the network, and their settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetworkConfig {
    /// Stage 1's settings for 3D positions (refinement, the lift of an older network's input).
    pub positions: Stage1Config,
    /// Stage 1's settings for 2D keypoints (the lift the network reads, refinement).
    pub keypoints: Stage1Config,
    /// Denoising falls back to the classical filter (Butterworth, 3 Hz, order
    /// 4) where the network moves the noisy input by more than this, metres
    /// ([`observed_displacement`]): the motion is unlike anything it learned.
    pub fallback_displacement: Option<f32>,
    /// …or by more than this many times what the classical filter moves it
    /// (the same measure, on the network's answer after
    /// [`NetworkConfig::smooth_noisy_hz`]): the noise may be large, but the
    /// network should not move the motion much further than the filter does.
    pub fallback_ratio: Option<f32>,
    /// Between this ratio and [`NetworkConfig::fallback_ratio`] the answer is
    /// blended from the network's to Butterworth's (by [`blend_global`], the
    /// network's share falling linearly from 1 to 0); `None`: a hard switch
    /// at the fall-back ratio.
    pub blend_ratio: Option<f32>,
    /// The network's denoised output goes through the Butterworth filter
    /// (order 4) at this cutoff, Hz: it removes the high-frequency residue the
    /// network leaves (on val's first 60 jitter windows the acceleration error
    /// falls from 20.7 to 2.5 and MPJPE from 15.6 to 14.0 mm at 3 Hz).
    pub smooth_noisy_hz: Option<f32>,
    /// The network's answer to 3D positions and 2D keypoints is refined
    /// towards them by stage 1's energy ([`stage1::refine`]) for this many
    /// iterations, so what is observed is met on any skeleton (0: none).
    pub refine_iterations: usize,
    /// The position weight of that refinement where the positions carry
    /// noise (occlusion's markers, a lifted video), relative to clean ones.
    pub refine_noisy_weight: f32,
    /// Adam's step of that refinement's rotations, radians (the root's
    /// position moves by a tenth of it in metres).
    pub refine_rate: f32,
    /// In-betweens: planted feet held still ([`plant_feet`]); `None`: the
    /// network's feet as they are.
    pub plant: Option<PlantConfig>,
    /// Denoising: planted feet held still in the network's (or the blended)
    /// answer, not in Butterworth's fall-back; `None`: as they are. Whole val
    /// jitter MPJPE 10.86 → 10.18 mm at 2 cm per frame, val's dataset-1 part
    /// 15.00 → 14.35 (before the travel limit, 1 / 2 / 3 cm: whole val 10.20 /
    /// 10.17 / 10.20, dataset-1 14.61 / 14.30 / 14.38), foot skating 3.55 →
    /// 0.50 mm per frame (the capture's 0.64).
    pub plant_denoised: Option<PlantConfig>,
    /// Fills of 3D positions (occlusion, gaps; not a video's lift): planted
    /// feet held still where no foot or toe is observed; `None`: as they are.
    /// Whole val at 2 cm per frame: lower body 27.40 → 26.29 mm, gaps 15 / 30
    /// / 60 21.23 / 27.38 / 36.79 → 20.57 / 26.31 / 36.02.
    pub plant_fills: Option<PlantConfig>,
    /// Quality mode: stage 3 also observes the network's answer (positions
    /// and poses of every frame) with this weight, relative to an
    /// observation's 1 (0: not at all).
    pub anchor_weight: f32,
    /// Quality mode's in-betweens keep this share of the network's answer,
    /// blended ([`blend_global`]) with stage 3's result (0: stage 3's result
    /// as it is; 1: the network's answer, no stage 3; see [`QUALITY_KEEP`]).
    pub quality_keep: f32,
    /// The same for quality mode's fills of noisy 3D positions (occlusion,
    /// gaps): stage 3's result, refined towards the markers, blended with the
    /// network's answer (1, the default: the network's answer, no stage 3;
    /// see [`QUALITY_KEEP_FILLS`]). Trackers keep stage 3's result.
    pub quality_keep_fills: f32,
    /// The same for quality mode's lift of 2D keypoints (video; see
    /// [`QUALITY_KEEP_LIFT`]).
    pub quality_keep_lift: f32,
    /// In-betweens and denoising average the network's completion with that
    /// of the observation's mirror image ([`Completer::complete_mirror_averaged`];
    /// on whole val with network 2678c32: keys K = 15 / 30 13.71 → 13.31 /
    /// 22.32 → 21.91 mm, transition T = 30 L2P 1.23 → 1.20, jitter 12.29 →
    /// 11.91, for about 1.5 × the network's time). Observed positions and
    /// keypoints are completed once: there the two answers twist bones in
    /// opposite ways, and the mean's twists send quality mode's energy from
    /// the network's start to 10× (val's dataset-1 lower body: quality 132.2
    /// mm against the network's 89.4; fast alone gains 2 % on the lower body
    /// and gaps, 0.4 % on sparse trackers).
    pub mirror_average: bool,
}

/// The default of [`NetworkConfig::smooth_noisy_hz`], Hz.
pub const SMOOTH_NOISY_HZ: f32 = 3.0;

/// The default of [`NetworkConfig::fallback_ratio`], with
/// [`BLEND_RATIO`]. The ratio is measured on the network's low-passed answer
/// ([`NetworkConfig::smooth_noisy_hz`]). On val (`phasemp eval denoise
/// --completion-fallback-ratio HI --completion-blend-ratio LO`), jitter /
/// spikes MPJPE, whole val then its dataset-1 part: a hard switch at 1.2
/// 11.27 / 15.08, 16.14 / 24.48; blends (HI, LO) = (1.3, 1.1) 11.19 / 15.15,
/// 15.30 / 23.22; (1.25, 1.1) 11.18 / 15.24, 15.09 / 23.34; (1.3, 1.0)
/// 11.84 / 17.27, 14.76 / 23.52; (1.35, 1.05) 11.35 / 15.77, 15.06 / 23.11
/// (Butterworth 16.40 / 27.67, 15.90 / 27.11). The CMU take still falls back.
/// Before, on the unfiltered answer, a hard switch at 1.2 (the absolute
/// [`NetworkConfig::fallback_displacement`] of 6.5 cm it replaced: whole val
/// jitter 12.70 against 12.29 with network 2678c32, dataset-1 23.50 against
/// 17.90): a larger noise than val's (a wobbling root in Blender) no longer
/// falls back for its size alone.
pub const FALLBACK_RATIO: f32 = 1.3;

/// The default of [`NetworkConfig::blend_ratio`] (see [`FALLBACK_RATIO`]).
pub const BLEND_RATIO: f32 = 1.1;

/// The default of [`NetworkConfig::refine_iterations`].
pub const REFINE_ITERATIONS: usize = 80;

/// The default of [`NetworkConfig::refine_noisy_weight`].
pub const REFINE_NOISY_WEIGHT: f32 = 0.1;

/// The default of [`NetworkConfig::refine_rate`], radians.
pub const REFINE_RATE: f32 = 0.01;

/// The default of [`NetworkConfig::quality_keep`]. Stage 3 from the
/// network's start moves each window by 1–3 % either way; on the dumps of
/// whole val (network e73d547, 35 iterations) the position mean of the two at
/// stage 3's share 0 / 0.3 / 0.5 / 0.7 / 1 gives keys K = 30 21.06 / 20.95 /
/// 20.92 / 20.94 / 21.06 mm. Measured with `phasemp eval --method quality
/// --quality-keep 0.5` (against 0 and the network alone): keys K = 30 whole
/// val 20.93 (21.06, 21.06), dataset-1 45.98 (45.39, 47.94); K = 15 12.78
/// (13.00, 12.82); transition T = 30 L2P 1.12 (1.14, 1.12).
pub const QUALITY_KEEP: f32 = 0.5;

/// The default of [`NetworkConfig::quality_keep_fills`]: the network's
/// answer. On the dumps of whole val's lower body (network e73d547), the
/// occluded joints' error of the mean of the network's answer and quality's
/// rises with stage 3's share, 28.81 / 28.87 / 28.99 / 29.17 / 29.57 mm at 0 /
/// 0.3 / 0.5 / 0.7 / 1 (picking the better per window, an oracle, 28.74);
/// quality on val's dataset-1 lower body 91.13 against 90.88, gap 30 29.08
/// against 28.40.
pub const QUALITY_KEEP_FILLS: f32 = 1.0;

/// The default of [`NetworkConfig::quality_keep_lift`]. On the dumps of val's
/// video protocol (shipped network, 35 iterations) the root-relative error
/// of the mean of the network's answer and quality's at stage 3's share 0 /
/// 0.2 / 0.3 / 0.4 / 0.5 / 1: whole val 59.71 / 58.89 / 58.53 / 58.20 / 57.91 /
/// 56.94 mm, its dataset-1 part (the unseen style) 67.91 / 67.67 / 67.74 /
/// 67.93 / 68.25 / 71.00. Measured (`phasemp eval video --method quality
/// --quality-keep-lift S --part dataset-1`, the blend of rotations): 68.01 /
/// 67.86 / 67.81 at S = 0.7 / 0.8 / 0.9 against the network's 67.91; 0.8 is
/// the smallest share measured that leaves the unseen style no worse.
pub const QUALITY_KEEP_LIFT: f32 = 0.8;

/// The default of [`NetworkConfig::anchor_weight`] (keys K = 30, val's first
/// 20 windows, 35 iterations: MPJPE 45.40 / 44.56 / 44.55 / 45.49 / 46.40 /
/// 46.18 mm at 0.01 / 0.02 / 0.03 / 0.1 / 0.3 / 1, the network alone 46.58).
pub const ANCHOR_WEIGHT: f32 = 0.03;

/// The toe speed below which a foot is planted where no frame is a key
/// ([`NetworkConfig::plant_denoised`], [`NetworkConfig::plant_fills`]),
/// metres per frame.
pub const UNKEYED_PLANT_SPEED: f32 = 0.02;

/// Foot_L, Toes_L, Foot_R, Toes_R.
const FEET: [usize; 4] = [15, 16, 19, 20];

impl Default for NetworkConfig {
    fn default() -> NetworkConfig {
        NetworkConfig {
            positions: ObservedConfig::for_task(ObservedTask::Fill).stage1,
            keypoints: ObservedConfig::for_task(ObservedTask::Lift2d).stage1,
            fallback_displacement: None,
            fallback_ratio: Some(FALLBACK_RATIO),
            blend_ratio: Some(BLEND_RATIO),
            smooth_noisy_hz: Some(SMOOTH_NOISY_HZ),
            refine_iterations: REFINE_ITERATIONS,
            refine_noisy_weight: REFINE_NOISY_WEIGHT,
            refine_rate: REFINE_RATE,
            plant: Some(PlantConfig::default()),
            plant_denoised: Some(PlantConfig::at_speed(UNKEYED_PLANT_SPEED)),
            plant_fills: Some(PlantConfig::at_speed(UNKEYED_PLANT_SPEED)),
            anchor_weight: ANCHOR_WEIGHT,
            quality_keep: QUALITY_KEEP,
            quality_keep_fills: QUALITY_KEEP_FILLS,
            quality_keep_lift: QUALITY_KEEP_LIFT,
            mirror_average: true,
        }
    }
}

/// A denoised motion and how much of it is the network's.
#[derive(Clone, Debug)]
pub struct Denoised {
    pub motion: Motion,
    /// The network's share of `motion` (1: its answer, low-passed; 0:
    /// Butterworth's, where the network moved the input too far —
    /// [`NetworkConfig::fallback_ratio`]; between: a blend of the two).
    pub network_share: f32,
}

impl Denoised {
    /// This is Butterworth's answer alone.
    pub fn fell_back(&self) -> bool {
        self.network_share <= 0.0
    }
}

/// A completion network with the passes around it.
#[derive(Clone)]
pub struct Network {
    pub completer: Arc<Completer>,
    /// Networks trained apart from `completer` whose answers are averaged
    /// with its answer ([`phasemp_completion::ensemble`]); none by default.
    pub members: Vec<Arc<Completer>>,
    pub config: NetworkConfig,
}

impl Network {
    pub fn new(completer: Arc<Completer>) -> Network {
        Network {
            completer,
            members: Vec::new(),
            config: NetworkConfig::default(),
        }
    }

    /// The shipped network (embedded in the binary).
    pub fn embedded() -> Result<Network> {
        Ok(Network::new(Arc::new(
            phasemp_completion::embedded::default_model()?,
        )))
    }

    /// A network saved by `phasemp train completion` (`DIR/completion.bpk`,
    /// `DIR/completion.json`; the training run's `OUT/best`).
    pub fn load(dir: &Path) -> Result<Network> {
        Ok(Network::new(Arc::new(Completer::load(dir)?)))
    }

    /// Quality mode's anchor on `answer`, the network's (`None` at weight 0).
    pub fn anchor<'a>(&self, answer: &'a Motion) -> Option<Anchor<'a>> {
        (self.config.anchor_weight > 0.0).then_some(Anchor {
            motion: answer,
            weight: self.config.anchor_weight,
        })
    }

    /// The network's completion of observed rotations (mirror-averaged where
    /// [`NetworkConfig::mirror_average`] is set).
    fn complete(&self, observed: &Observed) -> Result<Motion> {
        let mirror = self.config.mirror_average;
        self.complete_by_all(observed, |c, o| {
            if mirror {
                c.complete_mirror_averaged(o)
            } else {
                c.complete(o)
            }
        })
    }

    /// `observed` completed once by each network (`complete`), the answers
    /// averaged where there are [`Network::members`].
    fn complete_by_all(
        &self,
        observed: &Observed,
        complete: impl Fn(&Completer, &Observed) -> phasemp_completion::Result<Motion>,
    ) -> Result<Motion> {
        if self.members.is_empty() {
            return Ok(complete(&self.completer, observed)?);
        }
        let all: Vec<&Completer> = std::iter::once(&*self.completer)
            .chain(self.members.iter().map(|m| &**m))
            .collect();
        Ok(phasemp_completion::ensemble::complete_averaged(
            &all, observed, complete,
        )?)
    }

    fn check_fps(&self, fps: f32) -> Result<()> {
        let want = self.completer.meta().config.fps;
        if (fps - want).abs() > 1e-3 * want {
            return Err(FitError::Input(format!(
                "the motion runs at {fps} fps; the completion network works at {want} fps (resample first)"
            )));
        }
        Ok(())
    }

    /// The frames of `motion` between and around the frames where `known` is
    /// set, which come back bit for bit; planted feet held still.
    pub fn inbetween(&self, motion: &Motion, known: &[bool]) -> Result<Motion> {
        self.check_fps(motion.fps)?;
        if known.len() != motion.frames() {
            return Err(FitError::Input(format!(
                "{} key flags for {} frames",
                known.len(),
                motion.frames()
            )));
        }
        let mut out = self.complete(&Observed::keys(motion.clone(), known))?;
        if let Some(plant) = &self.config.plant {
            plant_feet(&mut out, known, plant);
        }
        put_keys(&mut out, motion, known);
        Ok(out)
    }

    /// `motion` denoised: the network's answer low-passed, Butterworth's
    /// where the network is unsure, or a blend of the two between.
    pub fn denoise(&self, motion: &Motion) -> Result<Denoised> {
        self.check_fps(motion.fps)?;
        let observed = Observed::noisy(motion.clone());
        let out = self.complete(&observed)?;
        let butterworth = |m: &Motion, hz: f32| {
            butterworth_motion(m, hz, 4).map_err(|e| FitError::Input(e.to_string()))
        };
        let filtered = butterworth(motion, 3.0)?;
        let out = match self.config.smooth_noisy_hz {
            Some(hz) => butterworth(&out, hz)?,
            None => out,
        };
        let share = match observed_displacement(&observed, &out) {
            None => 1.0,
            Some(d)
                if self
                    .config
                    .fallback_displacement
                    .is_some_and(|limit| d > limit) =>
            {
                0.0
            }
            Some(d) => match (
                self.config.fallback_ratio,
                observed_displacement(&observed, &filtered),
            ) {
                (Some(hi), Some(b)) if b > 0.0 => network_share(d / b, self.config.blend_ratio, hi),
                _ => 1.0,
            },
        };
        if share <= 0.0 {
            return Ok(Denoised {
                motion: filtered,
                network_share: 0.0,
            });
        }
        let mut motion = out;
        if share < 1.0 {
            motion = blend_global(&motion, &filtered, 1.0 - share)?;
        }
        if let Some(plant) = &self.config.plant_denoised {
            let free = vec![false; motion.frames()];
            plant_feet(&mut motion, &free, plant);
        }
        Ok(Denoised {
            motion,
            network_share: share,
        })
    }

    /// A motion fitted to `obs` (canonical joints, `fps`): 3D positions
    /// (`noisy`: they carry noise, as markers do; trackers do not) or 2D
    /// keypoints (the network reads stage 1's lift as noisy positions).
    pub fn observed(&self, obs: &Observations, fps: f32, noisy: bool) -> Result<Motion> {
        self.observed_with_lift(obs, fps, noisy, None)
    }

    /// Stage 1's settings for what `obs` observes (keypoints or positions).
    pub fn stage1_config(&self, obs: &Observations) -> &Stage1Config {
        if obs.keypoints.is_some() {
            &self.config.keypoints
        } else {
            &self.config.positions
        }
    }

    /// [`Network::observed`] with stage 1's fit to `obs` given, where the
    /// caller has it already (by [`Network::stage1_config`]); `None`: fitted
    /// here when the network reads it.
    pub fn observed_with_lift(
        &self,
        obs: &Observations,
        fps: f32,
        noisy: bool,
        lift: Option<&Motion>,
    ) -> Result<Motion> {
        crate::tasks::check_observations(obs)?;
        self.check_fps(fps)?;
        let reads_positions = self.completer.meta().config.observed_positions;
        let complete_positions = |observed: Observed| -> Result<Motion> {
            let noisy = observed.noisy.iter().any(|&n| n);
            let out = self.complete_by_all(&observed, |c, o| c.complete(o))?;
            self.refined(out, obs, noisy)
        };
        if reads_positions && obs.keypoints.is_none() {
            let seen: Vec<bool> = obs.weights.iter().map(|&w| w > 0.0).collect();
            let mut out =
                complete_positions(Observed::positions(obs.positions.clone(), seen, fps, noisy))?;
            if let Some(plant) = &self.config.plant_fills {
                // The frames where a foot or toe is observed stay as they are.
                let feet_seen: Vec<bool> = (0..out.frames())
                    .map(|f| FEET.iter().any(|&j| obs.weights[f * JOINTS + j] > 0.0))
                    .collect();
                plant_feet(&mut out, &feet_seen, plant);
            }
            return Ok(out);
        }
        let pose = match lift {
            Some(m) => m.clone(),
            None => stage1_only(obs, fps, self.stage1_config(obs), &mut Control::none())?,
        };
        let frames = pose.frames();
        if reads_positions {
            // Video: the lifted pose's joints as noisy positions, every joint seen.
            return complete_positions(Observed::positions(
                pose.global_positions(),
                vec![true; frames * JOINTS],
                fps,
                true,
            ));
        }
        // A network that reads no positions: stage 1's pose as noisy rotations.
        let mut observed = Observed::noisy(pose);
        if obs.keypoints.is_none() {
            let visible: Vec<bool> = obs.weights.iter().map(|&w| w > 0.0).collect();
            observed.rotation_seen = rotations_seen(&visible);
            observed.root_seen = (0..frames).map(|f| visible[f * JOINTS]).collect();
            if !observed.root_seen.iter().any(|&s| s) {
                // Hips never seen: stage 1 still placed them.
                observed.root_seen = vec![true; frames];
            }
        }
        Ok(self.completer.complete(&observed)?)
    }

    /// `out` refined towards `obs` ([`NetworkConfig::refine_iterations`]).
    pub(crate) fn refined(&self, out: Motion, obs: &Observations, noisy: bool) -> Result<Motion> {
        let c = &self.config;
        if c.refine_iterations == 0 {
            return Ok(out);
        }
        let weight = if noisy { c.refine_noisy_weight } else { 1.0 };
        let config = Stage1Config {
            body_iterations: c.refine_iterations,
            position_weight: c.positions.position_weight * weight,
            keypoint_weight: c.keypoints.keypoint_weight * weight,
            rotation_rate: c.refine_rate,
            translation_rate: c.refine_rate * 0.1,
            ..c.positions
        };
        Ok(stage1::refine(&out, obs, &config, &mut Control::none())?.0)
    }
}

/// The network's share of a denoised answer where it moved the noisy input
/// `ratio` times what Butterworth moves it: 1 up to `blend_from` (or up to
/// `fall_back` when there is no blend), 0 from `fall_back` on, linear between.
pub fn network_share(ratio: f32, blend_from: Option<f32>, fall_back: f32) -> f32 {
    match blend_from {
        Some(lo) if lo < fall_back => ((fall_back - ratio) / (fall_back - lo)).clamp(0.0, 1.0),
        _ => {
            if ratio > fall_back {
                0.0
            } else {
                1.0
            }
        }
    }
}

/// The frames of `motion` where `known` is set copied into `out` bit for bit
/// (the same skeleton and frames).
pub(crate) fn put_keys(out: &mut Motion, motion: &Motion, known: &[bool]) {
    let n = out.joints();
    for (k, _) in known.iter().enumerate().filter(|(_, k)| **k) {
        out.translations[k * n..(k + 1) * n]
            .copy_from_slice(&motion.translations[k * n..(k + 1) * n]);
        out.rotations[k * n..(k + 1) * n].copy_from_slice(&motion.rotations[k * n..(k + 1) * n]);
    }
}

/// Which local rotations stage 1 could read off visible positions: a joint's
/// rotation when it and at least one child are seen (a leaf's when it is seen).
/// `visible`: `[frames * JOINTS]` canonical → `[frames * JOINTS]`.
pub fn rotations_seen(visible: &[bool]) -> Vec<bool> {
    let frames = visible.len() / JOINTS;
    let mut out = vec![false; visible.len()];
    for f in 0..frames {
        let v = &visible[f * JOINTS..(f + 1) * JOINTS];
        for j in 0..JOINTS {
            let mut children = (0..JOINTS)
                .filter(|&c| canonical::PARENTS[c] == Some(j))
                .peekable();
            let leaf = children.peek().is_none();
            out[f * JOINTS + j] = v[j] && (leaf || children.any(|c| v[c]));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::network_share;

    #[test]
    fn the_network_share_falls_from_the_blend_ratio_to_the_fall_back() {
        assert_eq!(network_share(1.0, Some(1.1), 1.3), 1.0);
        assert!((network_share(1.2, Some(1.1), 1.3) - 0.5).abs() < 1e-5);
        assert_eq!(network_share(1.4, Some(1.1), 1.3), 0.0);
        // No blend: a hard switch.
        assert_eq!(network_share(1.29, None, 1.3), 1.0);
        assert_eq!(network_share(1.31, None, 1.3), 0.0);
    }
}
