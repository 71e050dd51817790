//! `phasemp eval <task>`: the protocols of BENCHMARKS.md.

mod methods;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use phasemp_eval::metrics::PositionStats;
use phasemp_eval::protocol::{self, Protocol, Variant};
use phasemp_eval::report::{self, TaskResult};
use phasemp_eval::task::TaskKind;
use phasemp_motion::dataset::{self, default_cache_dir, Clip, LoadOptions};

use crate::progress;
use methods::{methods_for, parse_weight_scales, FitTuning};

#[derive(clap::Args)]
pub struct Args {
    /// transition, keys, denoise, occlusion, sparse, video, or all.
    pub task: String,
    /// Data folder of BVH files.
    #[arg(long, default_value = "../shared/data/bandai")]
    pub data: PathBuf,
    /// Split list, relative to the data folder unless absolute.
    #[arg(long, default_value = "val.txt")]
    pub list: PathBuf,
    /// Training split for the L2P statistics (relative to the data folder unless
    /// absolute). When it is missing, L2P is left out.
    #[arg(long, default_value = "train.txt")]
    pub train_list: PathBuf,
    /// Methods, comma separated, or `all` (every method that runs the task).
    #[arg(long, default_value = "all")]
    pub method: String,
    /// One variant (e.g. 30, jitter, gap60); default: every variant.
    #[arg(long)]
    pub variant: Option<String>,
    /// Only the clips whose file name starts with this (e.g. `dataset-1`: val's
    /// part with the unseen style; `dataset-2`).
    #[arg(long)]
    pub part: Option<String>,
    /// Keep only the first N windows (quick runs).
    #[arg(long)]
    pub limit: Option<usize>,
    /// Seed of the noise and masks.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the results as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write ground-truth and predicted global positions and rotations as .npy here.
    #[arg(long)]
    pub dump: Option<PathBuf>,
    /// Do not read or write the preprocessed clip cache.
    #[arg(long)]
    pub no_cache: bool,
    /// Stage 3 of the learned methods: `collocation` (default) or `shooting` (the seed's).
    #[arg(long, default_value = "collocation")]
    pub formulation: String,
    /// Weight of collocation's dynamics term (default: each task's).
    #[arg(long)]
    pub dynamics: Option<f32>,
    /// Multiplies each task's λ_prior (the latents under the prior) by this factor.
    #[arg(long)]
    pub prior_scale: Option<f32>,
    /// Stage-3 iterations per clip of the learned methods (default: the seed's 70).
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Share of the gradient passed back through the prior's Jacobian with
    /// respect to the previous state (1: the exact gradient; default 0).
    #[arg(long)]
    pub through_network: Option<f32>,
    /// Stage 3 of shooting runs L-BFGS (strong-Wolfe line search) with this
    /// many energy evaluations per clip, in place of Adam; the gradient is
    /// then exact unless --through-network says otherwise.
    #[arg(long, value_name = "EVALUATIONS")]
    pub lbfgs: Option<usize>,
    /// Frames per stage-3 clip of the learned methods (default: the seed's 90).
    #[arg(long)]
    pub clip_frames: Option<usize>,
    /// Multiplies one stage-3 weight of every task, `TERM=K` (repeatable; terms:
    /// obs, rotation, prior, smooth, contact, ground, phase, keypoints).
    #[arg(long = "weight-scale", value_name = "TERM=K")]
    pub weight_scale: Vec<String>,
    /// A prior folder from `phasemp train prior` for the `phasemp` method
    /// (default: the embedded one).
    #[arg(long, value_name = "DIR")]
    pub prior: Option<PathBuf>,
    /// A no-phase prior folder for the `nophase` method (default: the embedded one).
    #[arg(long, value_name = "DIR")]
    pub nophase_prior: Option<PathBuf>,
    /// A completion network folder from `phasemp train completion` for the
    /// `completion` method (default: the embedded one).
    #[arg(long, value_name = "DIR")]
    pub completion_model: Option<PathBuf>,
    /// Further completion network folders trained apart from the
    /// `completion` method's, whose answers are averaged with its answer
    /// (repeatable).
    #[arg(long = "completion-ensemble", value_name = "DIR")]
    pub completion_ensemble: Vec<PathBuf>,
    /// A no-phase completion network folder for `completion-nophase`.
    #[arg(long, value_name = "DIR")]
    pub completion_nophase_model: Option<PathBuf>,
    /// Denoising by the completion methods falls back to Butterworth where the
    /// network moves the noisy input by more than this many metres (0: never;
    /// before the ratio below replaced it, 0.065)…
    #[arg(long, value_name = "METRES", default_value_t = 0.0)]
    pub completion_fallback: f32,
    /// …or by more than this many times what Butterworth moves it (0: never).
    #[arg(long, value_name = "RATIO", default_value_t = phasemp_fit::learned::network::FALLBACK_RATIO)]
    pub completion_fallback_ratio: f32,
    /// …blended towards Butterworth's answer from this ratio on (0: a hard
    /// switch at the ratio above).
    #[arg(long, value_name = "RATIO", default_value_t = phasemp_fit::learned::network::BLEND_RATIO)]
    pub completion_blend_ratio: f32,
    /// Cutoff (Hz) of the Butterworth pass over the completion methods' denoised
    /// output (0: none).
    #[arg(long, value_name = "HZ", default_value_t = phasemp_fit::learned::network::SMOOTH_NOISY_HZ)]
    pub completion_smooth: f32,
    /// Iterations of stage 1's energy refining the completion methods' answer
    /// to 3D positions and 2D keypoints towards them (0: none).
    #[arg(long, value_name = "N", default_value_t = phasemp_fit::learned::network::REFINE_ITERATIONS)]
    pub completion_refine: usize,
    /// That refinement's position weight where the positions are noisy,
    /// relative to clean ones.
    #[arg(long, value_name = "W", default_value_t = phasemp_fit::learned::network::REFINE_NOISY_WEIGHT)]
    pub completion_refine_noisy: f32,
    /// That refinement's Adam step on rotations, radians.
    #[arg(long, value_name = "RADIANS", default_value_t = phasemp_fit::learned::network::REFINE_RATE)]
    pub completion_refine_rate: f32,
    /// The completion methods' in-betweens hold a toe still where it is near
    /// the window's floor and slower than this, metres per frame (0: never).
    #[arg(long, value_name = "M_PER_FRAME", default_value_t = phasemp_completion::contact::PlantConfig::default().speed)]
    pub completion_plant_speed: f32,
    /// …and their denoised answers where it is slower than this (0: never).
    #[arg(long, value_name = "M_PER_FRAME", default_value_t = phasemp_fit::learned::network::UNKEYED_PLANT_SPEED)]
    pub completion_plant_denoised_speed: f32,
    /// …and their fills of 3D positions where no foot is observed (0: never).
    #[arg(long, value_name = "M_PER_FRAME", default_value_t = phasemp_fit::learned::network::UNKEYED_PLANT_SPEED)]
    pub completion_plant_fills_speed: f32,
    /// `quality`: the weight with which stage 3 also observes the network's
    /// answer, relative to an observation's 1 (0: not at all).
    #[arg(long, value_name = "W", default_value_t = phasemp_fit::learned::network::ANCHOR_WEIGHT)]
    pub quality_anchor: f32,
    /// `quality`: the share of the network's answer its in-betweens keep
    /// beside stage 3's result (0: stage 3's alone; 1: the network's answer, no stage 3).
    #[arg(long, value_name = "SHARE", default_value_t = phasemp_fit::learned::network::QUALITY_KEEP)]
    pub quality_keep: f32,
    /// `quality`: the same for its fills of noisy positions (occlusion, gaps;
    /// 1: the network's answer, no stage 3).
    #[arg(long, value_name = "SHARE", default_value_t = phasemp_fit::learned::network::QUALITY_KEEP_FILLS)]
    pub quality_keep_fills: f32,
    /// `quality`: the same for its lifts of 2D keypoints (video).
    #[arg(long, value_name = "SHARE", default_value_t = phasemp_fit::learned::network::QUALITY_KEEP_LIFT)]
    pub quality_keep_lift: f32,
    /// The completion methods' in-betweens and denoising average the network's
    /// completion with that of its mirror image (`false`: one completion).
    #[arg(long, value_name = "BOOL", default_value_t = phasemp_fit::learned::network::NetworkConfig::default().mirror_average, action = clap::ArgAction::Set)]
    pub completion_mirror: bool,
}

fn resolve(data: &Path, list: &Path) -> PathBuf {
    if list.is_absolute() || list.exists() && !data.join(list).exists() {
        list.to_path_buf()
    } else {
        data.join(list)
    }
}

fn load(data: &Path, list: &Path, no_cache: bool, what: &str) -> Result<Vec<Clip>> {
    let n = dataset::read_split(list)?.len();
    let pb = progress::bar(n as u64, what);
    let cb = |done: usize, _total: usize| pb.set_position(done as u64);
    let clips = dataset::load_clips(
        data,
        list,
        &LoadOptions {
            cache_dir: (!no_cache).then(default_cache_dir),
            progress: Some(&cb),
            ..LoadOptions::default()
        },
    )
    .with_context(|| format!("loading {}", list.display()))?;
    pb.finish_and_clear();
    Ok(clips)
}

/// L2P statistics of the training split, cached as JSON beside the clip cache.
fn l2p_stats(data: &Path, train: &Path, no_cache: bool) -> Result<Option<PositionStats>> {
    if !train.exists() {
        eprintln!(
            "note: {} not found; L2P is left out (pass --train-list)",
            train.display()
        );
        return Ok(None);
    }
    let text = std::fs::read(train)?;
    let key = format!(
        "{:016x}",
        text.iter()
            .chain(data.to_string_lossy().as_bytes())
            .fold(0xcbf29ce484222325u64, |h, b| (h ^ *b as u64)
                .wrapping_mul(0x100000001b3))
    );
    let cache = default_cache_dir().join(format!("l2p-stats-{key}.json"));
    if !no_cache {
        if let Some(s) = std::fs::read(&cache)
            .ok()
            .and_then(|b| serde_json::from_slice::<PositionStats>(&b).ok())
        {
            return Ok(Some(s));
        }
    }
    let clips = load(data, train, no_cache, "train split")?;
    let stats = protocol::l2p_stats(&clips)?;
    if !no_cache {
        let _ = std::fs::create_dir_all(default_cache_dir());
        let _ = std::fs::write(&cache, serde_json::to_vec(&stats)?);
    }
    Ok(Some(stats))
}

pub fn run(a: Args) -> Result<()> {
    let tasks: Vec<TaskKind> = if a.task == "all" {
        TaskKind::ALL.to_vec()
    } else {
        vec![TaskKind::parse(&a.task).with_context(|| {
            format!(
                "unknown task '{}' (tasks: transition, keys, denoise, occlusion, sparse, video, all)",
                a.task
            )
        })?]
    };
    if a.variant.is_some() && tasks.len() > 1 {
        bail!("--variant needs a single task");
    }
    super::fit_io::with_iterations(phasemp_fit::stage3::Schedule::default(), a.iterations)?;
    if a.through_network
        .is_some_and(|k| !(k.is_finite() && (0.0..=1.0).contains(&k)))
    {
        bail!("--through-network must be between 0 and 1");
    }
    if a.lbfgs.is_some() && a.formulation != "shooting" {
        bail!("--lbfgs runs shooting's stage 3: add --formulation shooting");
    }
    if a.clip_frames == Some(0) {
        bail!("--clip-frames must be at least 1");
    }
    if a.lbfgs.is_some_and(|n| n < 3) {
        bail!("--lbfgs needs at least 3 evaluations per clip (one per part of the schedule)");
    }
    let weight_scale = parse_weight_scales(&a.weight_scale)?;
    let list = resolve(&a.data, &a.list);
    let mut clips = load(&a.data, &list, a.no_cache, "clips")?;
    let mut split = list
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if let Some(part) = &a.part {
        let before = clips.len();
        clips.retain(|c| {
            let name = c.name.rsplit('/').next().unwrap_or(&c.name);
            name.starts_with(part.as_str())
        });
        if clips.is_empty() {
            bail!("--part {part}: none of the {before} clips of {split} has a file name starting with it");
        }
        eprintln!("part {part}: {} of {before} clips of {split}", clips.len());
        split = format!("{split} ({part})");
    }
    let stats = if tasks.contains(&TaskKind::Transition) {
        l2p_stats(&a.data, &resolve(&a.data, &a.train_list), a.no_cache)?
    } else {
        None
    };

    let mut results: Vec<TaskResult> = Vec::new();
    let mut nothing_fits: Vec<String> = Vec::new();
    for task in tasks {
        let variants = match &a.variant {
            Some(v) => vec![Variant::parse(task, v)?],
            None => Variant::all(task),
        };
        let tuning = FitTuning {
            shooting: match a.formulation.as_str() {
                "collocation" => false,
                "shooting" => true,
                other => bail!("--formulation {other}: collocation or shooting"),
            },
            dynamics: a.dynamics,
            prior_scale: a.prior_scale,
            iterations: a.iterations,
            through_network: a.through_network,
            lbfgs: a.lbfgs,
            clip_frames: a.clip_frames,
            weight_scale: &weight_scale,
            prior: a.prior.as_deref(),
            nophase_prior: a.nophase_prior.as_deref(),
            completion: a.completion_model.as_deref(),
            completion_ensemble: &a.completion_ensemble,
            completion_nophase: a.completion_nophase_model.as_deref(),
            completion_fallback: a.completion_fallback,
            completion_fallback_ratio: a.completion_fallback_ratio,
            completion_blend_ratio: a.completion_blend_ratio,
            completion_smooth: a.completion_smooth,
            completion_refine: a.completion_refine,
            completion_refine_noisy: a.completion_refine_noisy,
            completion_refine_rate: a.completion_refine_rate,
            completion_plant_speed: a.completion_plant_speed,
            completion_plant_denoised_speed: a.completion_plant_denoised_speed,
            completion_plant_fills_speed: a.completion_plant_fills_speed,
            quality_anchor: a.quality_anchor,
            quality_keep: a.quality_keep,
            quality_keep_fills: a.quality_keep_fills,
            quality_keep_lift: a.quality_keep_lift,
            completion_mirror: a.completion_mirror,
            data: &a.data,
            train_list: &a.train_list,
            no_cache: a.no_cache,
        };
        let methods = methods_for(task, &a.method, tuning)?;
        if methods.is_empty() {
            eprintln!("note: no method selected runs task '{}'", task.name());
            continue;
        }
        let (variants, skipped) = fitting_variants(&clips, variants, a.limit);
        if !skipped.is_empty() {
            eprintln!("{}", skipped_line(task, &skipped, &clips, &split));
            nothing_fits.extend(
                skipped
                    .iter()
                    .map(|v| format!("{} / {}", task.name(), v.name())),
            );
        }
        for variant in variants {
            for method in &methods {
                let n = protocol::windows(&clips, variant, a.limit).len();
                let pb = progress::bar(n as u64, &format!("{} {}", method.name(), variant.name()));
                let cb = |done: usize, _: usize| pb.set_position(done as u64);
                let p = Protocol {
                    clips: &clips,
                    split: split.clone(),
                    seed: a.seed,
                    limit: a.limit,
                    l2p_stats: stats.as_ref(),
                    keep_dump: a.dump.is_some(),
                    progress: Some(&cb),
                };
                let r = protocol::run(&p, variant, method.as_ref()).with_context(|| {
                    format!("{} / {} / {}", task.name(), variant.name(), method.name())
                })?;
                pb.finish_and_clear();
                if let Some(dir) = &a.dump {
                    report::write_dump(dir, &r)?;
                }
                results.push(r);
            }
        }
    }
    if results.is_empty() && !nothing_fits.is_empty() {
        bail!(
            "no window of any variant asked for ({}) fits in a clip of {split} (its longest clip has {} frames)",
            nothing_fits.join(", "),
            longest(&clips)
        );
    }
    report::print_table(&results);
    if let Some(path) = &a.json {
        report::write_json(path, &results)?;
        println!("\nwrote {}", path.display());
    }
    Ok(())
}

/// The variants with at least one window in these clips, and those with none
/// (BENCHMARKS.md keeps a window only if it fits in its clip).
fn fitting_variants(
    clips: &[Clip],
    variants: Vec<Variant>,
    limit: Option<usize>,
) -> (Vec<Variant>, Vec<Variant>) {
    variants
        .into_iter()
        .partition(|&v| !protocol::windows(clips, v, limit).is_empty())
}

fn longest(clips: &[Clip]) -> usize {
    clips.iter().map(|c| c.motion.frames()).max().unwrap_or(0)
}

/// One line: which variants of a task are skipped and why.
fn skipped_line(task: TaskKind, skipped: &[Variant], clips: &[Clip], split: &str) -> String {
    let what: Vec<String> = skipped
        .iter()
        .map(|v| format!("{} ({} frames)", v.name(), v.window().0))
        .collect();
    format!(
        "skipped {} variant {}: no window fits in any clip of {split} (the longest has {} frames)",
        task.name(),
        what.join(", "),
        longest(clips)
    )
}
