//! `phasemp phase CLIP.bvh`: the PAE's per-frame phase of a clip.

use std::path::PathBuf;

use anyhow::{Context, Result};
use phasemp_motion::retarget;
use phasemp_pae::{
    embedded, plots, smooth_phase, PhaseModel, PhaseTrack, SMOOTH_BLEND, SMOOTH_PASSES,
};

use crate::input::read_bvh;

#[derive(clap::Args)]
pub struct Args {
    /// A BVH file (.bvh or .bvh.gz) on any skeleton a bone-map preset knows.
    pub file: PathBuf,
    /// Draw each channel's periodic parameters over time into this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write the phase as JSON: per frame and channel the shift (cycles),
    /// frequency (Hz), amplitude and offset, each as `[frames][channels]`.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Apply the stage-2 smoothing (Eq. 10, five passes) first.
    #[arg(long)]
    pub smooth: bool,
    /// A model folder (pae.bpk + pae.json, e.g. `phasemp train pae`'s
    /// `OUT/best`) instead of the embedded default.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Input length unit in metres (0.01 for centimetres); default: the
    /// detected preset's unit.
    #[arg(long)]
    pub scale: Option<f32>,
}

/// `[frames][channels]` rows of one parameter (`[frames * channels]`, frame-major).
fn rows(values: &[f32], channels: usize) -> Vec<&[f32]> {
    values.chunks(channels.max(1)).collect()
}

pub fn run(a: Args) -> Result<()> {
    let (motion, _) = read_bvh(&a.file, a.scale)?;
    let motion = retarget::to_canonical(&motion)
        .with_context(|| format!("mapping {} onto the canonical skeleton", a.file.display()))?;
    let model = match &a.model {
        Some(dir) => PhaseModel::load(dir)
            .with_context(|| format!("loading the PAE model from {}", dir.display()))?,
        None => embedded::default_model()?,
    };
    let mut track: PhaseTrack = model
        .extract_phase(&motion)
        .with_context(|| format!("extracting the phase of {}", a.file.display()))?;
    if a.smooth {
        smooth_phase(&mut track, SMOOTH_PASSES, SMOOTH_BLEND);
    }
    let (frames, channels) = (track.frames(), track.channels);
    println!(
        "{}: {frames} frames at {} fps, {channels} phase channels{}",
        a.file.display(),
        track.fps,
        if a.smooth { " (smoothed)" } else { "" }
    );
    let mean = |values: &[f32], c: usize| {
        rows(values, channels).iter().map(|r| r[c]).sum::<f32>() / frames.max(1) as f32
    };
    let line = |values: &[f32]| {
        (0..channels)
            .map(|c| format!("{:.2}", mean(values, c)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    println!("  mean frequency (Hz): {}", line(&track.frequency));
    println!("  mean amplitude:      {}", line(&track.amplitude));
    if let Some(path) = &a.plot {
        let title = a
            .file
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        plots::plot_channels(&track, &title, path)?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &a.json {
        let v = serde_json::json!({
            "file": a.file.display().to_string(),
            "model": a.model.as_ref().map_or("embedded".to_string(), |d| d.display().to_string()),
            "smoothed": a.smooth,
            "fps": track.fps,
            "frames": frames,
            "channels": channels,
            "shift": rows(&track.shift, channels),
            "frequency": rows(&track.frequency, channels),
            "amplitude": rows(&track.amplitude, channels),
            "offset": rows(&track.offset, channels),
        });
        std::fs::write(path, serde_json::to_vec(&v)?)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
