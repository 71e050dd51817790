//! The methods `phasemp eval` runs, by name: the classical baselines, the
//! completion network (`completion`, `completion-nophase`), database matching
//! (`match`) and the learned fits (`stage1`, `phasemp`, `quality`, `nophase`),
//! each set up from the command line's tuning.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use phasemp_completion::matching::MotionDatabase;
use phasemp_completion::Completer;
use phasemp_eval::baselines;
use phasemp_eval::task::{Method, TaskKind};
use phasemp_fit::completion_method::{CompletionMethod, MatchMethod};
use phasemp_fit::learned::Network;
use phasemp_fit::method::{FitMethod, Stage1Method};
use phasemp_fit::Models;
use phasemp_prior::embedded::Shipped;

use super::{load, resolve};

/// The project's fit: stage 1 alone, the whole fit with the shipped phase
/// prior and with the no-phase ablation, the learned fit's quality mode (the
/// fit from the completion network's start too) with either prior, the
/// network alone, and database matching.
const LEARNED: [&str; 8] = [
    "stage1",
    "phasemp",
    "nophase",
    "quality",
    "quality-nophase",
    "completion",
    "completion-nophase",
    "match",
];

/// How the learned methods' stage 3 is set up (tuning on val.txt).
#[derive(Clone, Copy)]
pub(super) struct FitTuning<'a> {
    pub(super) shooting: bool,
    pub(super) dynamics: Option<f32>,
    pub(super) prior_scale: Option<f32>,
    pub(super) iterations: Option<usize>,
    pub(super) through_network: Option<f32>,
    pub(super) lbfgs: Option<usize>,
    pub(super) clip_frames: Option<usize>,
    /// `(term, factor)` pairs from `--weight-scale`.
    pub(super) weight_scale: &'a [(String, f32)],
    /// Trained prior folders replacing the embedded `phasemp` / `nophase` priors.
    pub(super) prior: Option<&'a Path>,
    pub(super) nophase_prior: Option<&'a Path>,
    /// Completion network folders for `completion` / `completion-nophase`.
    pub(super) completion: Option<&'a Path>,
    /// Networks averaged with the `completion` method's (`--completion-ensemble`).
    pub(super) completion_ensemble: &'a [PathBuf],
    pub(super) completion_nophase: Option<&'a Path>,
    /// The completion methods' denoising fall-back (metres) and smoothing (Hz); 0: off.
    pub(super) completion_fallback: f32,
    pub(super) completion_fallback_ratio: f32,
    pub(super) completion_blend_ratio: f32,
    pub(super) completion_smooth: f32,
    /// The completion methods' refinement towards positions and keypoints.
    pub(super) completion_refine: usize,
    pub(super) completion_refine_noisy: f32,
    pub(super) completion_refine_rate: f32,
    pub(super) completion_plant_speed: f32,
    pub(super) completion_plant_denoised_speed: f32,
    pub(super) completion_plant_fills_speed: f32,
    pub(super) quality_anchor: f32,
    pub(super) quality_keep: f32,
    pub(super) quality_keep_fills: f32,
    pub(super) quality_keep_lift: f32,
    pub(super) completion_mirror: bool,
    /// The matching database's clips (`match`): the training split.
    pub(super) data: &'a Path,
    pub(super) train_list: &'a Path,
    pub(super) no_cache: bool,
}

impl FitTuning<'_> {
    fn apply(&self, m: &mut FitMethod) {
        use phasemp_fit::stage3::Formulation;
        for s in [
            &mut m.inbetween.stage3,
            &mut m.denoise.stage3,
            &mut m.positions.stage3,
            &mut m.keypoints.stage3,
        ] {
            if let Some(k) = self.prior_scale {
                s.weights.prior *= k;
            }
            if let Some(n) = self.iterations {
                s.schedule = s.schedule.with_iterations(n);
            }
            if let Some(n) = self.clip_frames {
                s.schedule.clip_frames = n;
                s.schedule.warm_frames = s.schedule.warm_frames.min(n);
            }
            if let Some(evaluations) = self.lbfgs {
                s.optimiser = phasemp_fit::stage3::Optimiser::Lbfgs { evaluations };
                s.through_network = 1.0;
            }
            if let Some(k) = self.through_network {
                s.through_network = k;
            }
            for (term, k) in self.weight_scale {
                *weight_mut(&mut s.weights, term).expect("checked by parse_weight_scales") *= k;
            }
            if self.shooting {
                s.formulation = Formulation::Shooting;
            } else if let (Some(rho), Formulation::Collocation { dynamics }) =
                (self.dynamics, &mut s.formulation)
            {
                *dynamics = rho;
            }
        }
    }
}

/// The stage-3 weight called `term`.
fn weight_mut<'w>(w: &'w mut phasemp_fit::energy::Weights, term: &str) -> Option<&'w mut f32> {
    Some(match term {
        "obs" => &mut w.obs,
        "rotation" => &mut w.rotation,
        "prior" => &mut w.prior,
        "smooth" => &mut w.smooth,
        "contact" => &mut w.contact,
        "ground" => &mut w.ground,
        "phase" => &mut w.phase,
        "keypoints" => &mut w.keypoints,
        _ => return None,
    })
}

/// `--weight-scale TERM=K` arguments as `(term, k)`, each term known and `k ≥ 0`.
pub(super) fn parse_weight_scales(args: &[String]) -> Result<Vec<(String, f32)>> {
    let mut probe = phasemp_fit::energy::Weights {
        obs: 0.0,
        rotation: 0.0,
        prior: 0.0,
        smooth: 0.0,
        contact: 0.0,
        ground: 0.0,
        phase: 0.0,
        keypoints: 0.0,
    };
    args.iter()
        .map(|a| {
            let (term, k) = a
                .split_once('=')
                .with_context(|| format!("--weight-scale {a}: expected TERM=K, e.g. smooth=3"))?;
            if weight_mut(&mut probe, term).is_none() {
                bail!("--weight-scale {a}: unknown term '{term}' (obs, rotation, prior, smooth, contact, ground, phase, keypoints)");
            }
            let k: f32 = k
                .parse()
                .ok()
                .filter(|k: &f32| k.is_finite() && *k >= 0.0)
                .with_context(|| format!("--weight-scale {a}: K must be a number ≥ 0"))?;
            Ok((term.to_string(), k))
        })
        .collect()
}

/// Database matching against the training split's clips.
fn matching(tuning: FitTuning<'_>) -> Result<Option<Box<dyn Method>>> {
    let clips = load(
        tuning.data,
        &resolve(tuning.data, tuning.train_list),
        tuning.no_cache,
        "matching database (train split)",
    )?;
    let set = phasemp_completion::data::ClipSet::from_clips(&clips, 30.0, false)?;
    let db = MotionDatabase::new(set.motions, 30.0)?;
    Ok(Some(Box::new(MatchMethod::new(Arc::new(db)))))
}

/// The completion network `name` needs (`completion`, `quality`: the phase
/// network; `completion-nophase`), with the tuning's passes around it.
fn network(name: &str, tuning: FitTuning<'_>) -> Result<Network> {
    let want_phase = name != "completion-nophase";
    let dir = if want_phase {
        tuning.completion
    } else {
        tuning.completion_nophase
    };
    let completer = match dir {
        Some(dir) => Completer::load(dir)
            .with_context(|| format!("loading the completion network from {}", dir.display()))?,
        None if want_phase => phasemp_completion::embedded::default_model()
            .context("loading the embedded completion network")?,
        None => bail!("the `completion-nophase` method needs --completion-nophase-model DIR (a network from `phasemp train completion --no-phase`)"),
    };
    if completer.uses_phase() != want_phase {
        bail!(
            "the completion network {} {} phase; the `{name}` method needs one that {}",
            dir.map_or("embedded".to_string(), |d| d.display().to_string()),
            if completer.uses_phase() {
                "reads"
            } else {
                "does not read"
            },
            if want_phase { "does" } else { "does not" }
        );
    }
    let mut network = Network::new(Arc::new(completer));
    if want_phase {
        for dir in tuning.completion_ensemble {
            network
                .members
                .push(Arc::new(Completer::load(dir).with_context(|| {
                    format!("loading the completion network from {}", dir.display())
                })?));
        }
    }
    let c = &mut network.config;
    c.fallback_displacement =
        (tuning.completion_fallback > 0.0).then_some(tuning.completion_fallback);
    c.fallback_ratio =
        (tuning.completion_fallback_ratio > 0.0).then_some(tuning.completion_fallback_ratio);
    c.blend_ratio = (tuning.completion_blend_ratio > 0.0).then_some(tuning.completion_blend_ratio);
    c.smooth_noisy_hz = (tuning.completion_smooth > 0.0).then_some(tuning.completion_smooth);
    c.refine_iterations = tuning.completion_refine;
    c.refine_noisy_weight = tuning.completion_refine_noisy;
    c.refine_rate = tuning.completion_refine_rate;
    // A speed of 0 turns planting off.
    let plant = |speed: f32| {
        (speed > 0.0).then(|| phasemp_completion::contact::PlantConfig::at_speed(speed))
    };
    c.plant = plant(tuning.completion_plant_speed);
    c.plant_fills = plant(tuning.completion_plant_fills_speed);
    c.plant_denoised = plant(tuning.completion_plant_denoised_speed);
    c.anchor_weight = tuning.quality_anchor;
    c.quality_keep = tuning.quality_keep.clamp(0.0, 1.0);
    c.quality_keep_fills = tuning.quality_keep_fills.clamp(0.0, 1.0);
    c.quality_keep_lift = tuning.quality_keep_lift.clamp(0.0, 1.0);
    c.mirror_average = tuning.completion_mirror;
    Ok(network)
}

/// Whether `all` can run this learned method (a network it needs is there).
fn available(name: &str, tuning: FitTuning<'_>) -> bool {
    match name {
        "completion" | "quality" | "quality-nophase" => {
            tuning.completion.is_some() || phasemp_completion::embedded::is_embedded()
        }
        "completion-nophase" => tuning.completion_nophase.is_some(),
        // Database matching needs the training split to match against.
        "match" => resolve(tuning.data, tuning.train_list).is_file(),
        _ => true,
    }
}

fn learned(name: &str, tuning: FitTuning<'_>) -> Result<Option<Box<dyn Method>>> {
    let which = match name {
        "completion" | "completion-nophase" => {
            return Ok(Some(Box::new(CompletionMethod::new(
                name,
                network(name, tuning)?,
            ))))
        }
        "match" => return matching(tuning),
        "stage1" => return Ok(Some(Box::new(Stage1Method::new()))),
        "phasemp" | "quality" => Shipped::Phase,
        "nophase" | "quality-nophase" => Shipped::NoPhase,
        _ => return Ok(None),
    };
    let dir = match which {
        Shipped::Phase => tuning.prior,
        Shipped::NoPhase => tuning.nophase_prior,
    };
    let models = match dir {
        Some(dir) => {
            let models = Models::load(dir, None)
                .with_context(|| format!("loading the prior from {}", dir.display()))?;
            if models.uses_phase() != (which == Shipped::Phase) {
                bail!(
                    "{} holds a {} prior; the `{name}` method needs a {} one",
                    dir.display(),
                    if models.uses_phase() {
                        "phase"
                    } else {
                        "no-phase"
                    },
                    which.name()
                );
            }
            models
        }
        None => Models::embedded(which)
            .with_context(|| format!("loading the {} prior", which.name()))?,
    };
    let mut method = FitMethod::new(name, models);
    if name.starts_with("quality") {
        // Either prior from the same network's start: phase against no phase.
        method.network = Some(network(name, tuning)?);
    }
    tuning.apply(&mut method);
    Ok(Some(Box::new(method)))
}

fn by_name(name: &str, tuning: FitTuning<'_>) -> Result<Option<Box<dyn Method>>> {
    Ok(match baselines::by_name(name) {
        Some(m) => Some(m),
        None => learned(name, tuning)?,
    })
}

pub(super) fn methods_for(
    task: TaskKind,
    spec: &str,
    tuning: FitTuning<'_>,
) -> Result<Vec<Box<dyn Method>>> {
    if spec == "all" {
        let mut all: Vec<Box<dyn Method>> = baselines::all()
            .into_iter()
            .filter(|m| m.supports(task))
            .collect();
        for name in LEARNED.into_iter().filter(|n| available(n, tuning)) {
            if let Some(m) = learned(name, tuning)?.filter(|m| m.supports(task)) {
                all.push(m);
            }
        }
        return Ok(all);
    }
    let mut out = Vec::new();
    for name in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let Some(m) = by_name(name, tuning)? else {
            let mut known: Vec<String> = baselines::all()
                .iter()
                .map(|m| m.name().to_string())
                .collect();
            known.extend(LEARNED.iter().map(|s| s.to_string()));
            bail!("unknown method '{name}' (known: {})", known.join(", "));
        };
        if !m.supports(task) {
            bail!("method '{name}' does not run task '{}'", task.name());
        }
        out.push(m);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_scales_name_a_term_and_a_factor() {
        let args = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let ok = parse_weight_scales(&args(&["smooth=3", "obs=0.5"])).unwrap();
        assert_eq!(ok, vec![("smooth".into(), 3.0), ("obs".into(), 0.5)]);
        for (bad, says) in [
            ("smooth", "TERM=K"),
            ("velocity=2", "unknown term 'velocity'"),
            ("smooth=-1", "≥ 0"),
            ("smooth=lots", "≥ 0"),
        ] {
            let e = parse_weight_scales(&args(&[bad])).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
        let mut m = phasemp_fit::DenoiseConfig::default().stage3.weights;
        let before = m.smooth;
        *weight_mut(&mut m, "smooth").unwrap() *= 3.0;
        assert_eq!(m.smooth, 3.0 * before);
    }
}
