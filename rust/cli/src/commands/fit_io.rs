//! What the fitting subcommands (`inbetween`, `denoise`; the prior choice also `fill`, `track`, `lift2d`) share: reading the
//! input onto the canonical skeleton, choosing the prior, progress, writing
//! the result back onto the input's own skeleton, and the diagnostics JSON.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use phasemp_fit::learned::{Mode, Network, Start};
use phasemp_fit::stage3::Schedule;
use phasemp_fit::tasks::FitOutput;
use phasemp_fit::Models;
use phasemp_motion::bvh::{self, WriteOptions};
use phasemp_motion::retarget;
use phasemp_motion::Motion;
use phasemp_prior::embedded::Shipped;

use crate::input::read_motion;
use crate::progress;

/// Options every fitting subcommand takes.
#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// Input BVH file (.bvh or .bvh.gz), or an ASF/AMC take (.amc, .amc.gz), on
    /// any skeleton a bone-map preset knows, at 30 fps.
    pub input: PathBuf,
    /// The ASF skeleton of an .amc input (default: the one beside it, as CMU
    /// lays them out: 01/01.asf beside 01/01_01.amc).
    #[arg(long, value_name = "FILE.asf")]
    pub skeleton: Option<PathBuf>,
    /// Output BVH file, on the input's skeleton (the input is never changed).
    #[arg(long, short)]
    pub out: PathBuf,
    #[command(flatten)]
    pub prior: PriorArgs,
    /// Write per-frame diagnostics (contacts, per-clip energies) as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Input length unit in metres (0.01 for centimetres); default: the preset's unit.
    #[arg(long)]
    pub scale: Option<f32>,
}

/// The input on the canonical skeleton, the original and its unit.
pub struct Input {
    pub original: Motion,
    pub canonical: Motion,
    pub unit: f32,
}

pub fn read(a: &FitArgs) -> Result<Input> {
    if a.out == a.input {
        bail!(
            "--out must not be the input file ({}): the input is never overwritten",
            a.input.display()
        );
    }
    writable(&a.out)?;
    if let Some(json) = &a.json {
        writable(json)?;
    }
    let input = read_motion(&a.input, a.skeleton.as_deref(), a.scale)?;
    let original = input.motion;
    let canonical = retarget::to_canonical(&original)
        .with_context(|| format!("mapping {} onto the canonical skeleton", a.input.display()))?;
    if (canonical.fps - 30.0).abs() > 1e-3 {
        bail!(
            "{} runs at {} fps; the networks work at 30 fps: resample it first (phasemp convert {} clip30.bvh --fps 30)",
            a.input.display(),
            canonical.fps,
            a.input.display()
        );
    }
    let unit = input.unit;
    Ok(Input {
        original,
        canonical,
        unit,
    })
}

/// Checks, before any work, that `path` can be written: its folder exists and
/// it is not itself a folder. (A fit that only fails when it writes wastes the
/// user's time.)
pub fn writable(path: &Path) -> Result<()> {
    if path.is_dir() {
        bail!("{} is a folder; give a file name to write", path.display());
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => return Ok(()),
    };
    if !parent.is_dir() {
        bail!(
            "cannot write {}: the folder {} does not exist (create it first)",
            path.display(),
            parent.display()
        );
    }
    Ok(())
}

/// How a fitting subcommand fits: the mode, the networks, how long stage 3 runs.
#[derive(clap::Args, Debug)]
pub struct PriorArgs {
    /// fast: the completion network alone (keys exact, planted feet);
    /// quality: PhaseMP's stage 3 from the network's answer and from the
    /// classical start, the lower-energy result kept (slower).
    #[arg(long, default_value = "fast", value_parser = parse_mode)]
    pub mode: Mode,
    /// A completion network folder from `phasemp train completion` (OUT/best,
    /// e.g. fine-tuned on your library) instead of the embedded one.
    #[arg(long, value_name = "DIR")]
    pub model: Option<PathBuf>,
    /// Quality mode: a prior folder from `phasemp train prior` (OUT/best)
    /// instead of the embedded one.
    #[arg(long, value_name = "DIR")]
    pub prior: Option<PathBuf>,
    /// Quality mode: the prior trained without phase (the ablation).
    #[arg(long)]
    pub nophase: bool,
    /// Quality mode: stage-3 iterations per 90-frame clip (default: the
    /// seed's 70). Fewer is faster: on val 35 fits as well as 70 (docs/fit.md).
    #[arg(long)]
    pub iterations: Option<usize>,
}

fn parse_mode(s: &str) -> std::result::Result<Mode, String> {
    s.parse().map_err(|e: phasemp_fit::FitError| e.to_string())
}

/// `schedule` with an `--iterations` option applied (every command that takes one).
pub fn with_iterations(schedule: Schedule, iterations: Option<usize>) -> Result<Schedule> {
    match iterations {
        None => Ok(schedule),
        Some(0) => bail!("--iterations must be at least 1"),
        Some(n) => Ok(schedule.with_iterations(n)),
    }
}

impl PriorArgs {
    /// `schedule` with `--iterations` applied.
    pub fn schedule(&self, schedule: Schedule) -> Result<Schedule> {
        with_iterations(schedule, self.iterations)
    }

    /// The prior (`--prior`, `--nophase`) and the completion network (`--model`).
    pub fn models(&self) -> Result<Models> {
        let models = match &self.prior {
            Some(dir) => Models::load(dir, None)
                .with_context(|| format!("loading the prior from {}", dir.display()))?,
            None => Models::embedded(if self.nophase {
                Shipped::NoPhase
            } else {
                Shipped::Phase
            })?,
        };
        Ok(match &self.model {
            Some(dir) => models.with_network(Network::load(dir).with_context(|| {
                format!("loading the completion network from {}", dir.display())
            })?),
            None => models,
        })
    }

    /// What the fit ran with, for its report line.
    pub fn describe(&self, models: &Models) -> String {
        let network = match &self.model {
            Some(dir) => format!("network {}", dir.display()),
            None => "embedded network".into(),
        };
        match self.mode {
            Mode::Fast => format!("fast: {network}"),
            Mode::Quality => format!(
                "quality: {network}, {} prior",
                if models.uses_phase() {
                    "phase"
                } else {
                    "no-phase"
                }
            ),
        }
    }
}

/// A progress bar over the fit's iterations.
pub fn bar(what: &str) -> impl FnMut(usize, usize) {
    let mut bar: Option<indicatif::ProgressBar> = None;
    let what = what.to_string();
    move |done, total| {
        let b = bar.get_or_insert_with(|| progress::bar(total as u64, &what));
        b.set_position(done as u64);
        if done >= total {
            b.finish_and_clear();
        }
    }
}

/// Writes `fitted` (canonical) onto the input's skeleton, in the input's unit.
pub fn write(fitted: &Motion, input: &Input, path: &Path) -> Result<()> {
    let out = retarget::from_canonical(fitted, input.original.skeleton.clone())?;
    bvh::write_file(
        path,
        &out,
        &WriteOptions {
            scale: 1.0 / input.unit,
            ..WriteOptions::default()
        },
    )?;
    println!(
        "wrote {} ({} frames at {} fps, {} joints)",
        path.display(),
        out.frames(),
        out.fps,
        out.joints()
    );
    Ok(())
}

/// Prints the per-clip energies and which start won, and writes the
/// diagnostics JSON.
pub fn report(out: &FitOutput, json: Option<&Path>, seconds: f64) -> Result<()> {
    for c in &out.clips {
        println!(
            "  frames {}–{}: energy {:.1} → {:.1} (obs {:.1}, prior {:.2}, smooth {:.1}, dynamics {:.1}){}",
            c.first_frame,
            c.first_frame + c.frames - 1,
            c.initial.total(),
            c.best.total(),
            c.best.obs + c.best.rotation + c.best.keypoints,
            c.best.prior,
            c.best.smooth,
            c.best.dynamics,
            if c.diverged { " — diverged, best iterate kept" } else { "" }
        );
    }
    if out.candidates.is_empty() && out.clips.is_empty() && out.start == Start::Classical {
        println!(
            "  start: classical (Butterworth's answer: the network would move the take further than the filter does)"
        );
    }
    if let Some(share) = out.network_share.filter(|s| *s > 0.0 && *s < 1.0) {
        println!(
            "  blended towards Butterworth's answer, the network's share {:.0} % (it moves the take further than the filter does)",
            100.0 * share
        );
    }
    if !out.candidates.is_empty() {
        let energies: Vec<String> = out
            .candidates
            .iter()
            .map(|c| format!("{} {:.1}", c.start.name(), c.energy))
            .collect();
        println!(
            "  start: {} (energy after stage 3: {})",
            out.start.name(),
            energies.join(", ")
        );
    }
    if out.diverged() {
        eprintln!("warning: the optimisation diverged in a clip; its best iterate was kept");
    }
    println!("fit in {seconds:.2} s");
    if let Some(path) = json {
        let clips: Vec<serde_json::Value> = out
            .clips
            .iter()
            .map(|c| {
                serde_json::json!({
                    "first_frame": c.first_frame, "frames": c.frames, "diverged": c.diverged,
                    "initial": terms(&c.initial), "best": terms(&c.best),
                })
            })
            .collect();
        let candidates: Vec<serde_json::Value> = out
            .candidates
            .iter()
            .map(|c| {
                serde_json::json!({
                    "start": c.start.name(), "energy": c.energy, "diverged": c.diverged,
                })
            })
            .collect();
        let v = serde_json::json!({
            "frames": out.motion.frames(),
            "start": out.start.name(),
            "network_share": out.network_share,
            "candidates": candidates,
            "seconds": seconds,
            "contacts": out.contacts.chunks(2).collect::<Vec<_>>(),
            "clips": clips,
        });
        std::fs::write(path, serde_json::to_string_pretty(&v)?)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn terms(t: &phasemp_fit::energy::Terms) -> serde_json::Value {
    serde_json::json!({
        "total": t.total(), "obs": t.obs, "rotation": t.rotation, "prior": t.prior,
        "smooth": t.smooth, "contact": t.contact, "ground": t.ground,
        "phase": t.phase, "keypoints": t.keypoints, "dynamics": t.dynamics,
    })
}
