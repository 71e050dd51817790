//! The seed's Figures 1–3 from the shipped (or a given) model on Bandai clips,
//! and the BENCHMARKS `style` figure (5-NN style accuracy, train → val).
//!
//! ```text
//! cargo run --release -p phasemp-pae --example figures -- \
//!     --data ../shared/data/bandai --out rust/pae/figures [--model DIR]
//! ```

use std::path::PathBuf;

use phasemp_motion::dataset::{load_clips, Clip, LoadOptions};
use phasemp_pae::plots::{mean_phase_step, plot_channels, plot_phase_pca, plot_style_embedding};
use phasemp_pae::style::knn_accuracy;
use phasemp_pae::{smooth_phase, PhaseModel, PhaseTrack, SMOOTH_BLEND, SMOOTH_PASSES};
use rayon::prelude::*;

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn tracks(model: &PhaseModel, clips: &[Clip]) -> Vec<Option<PhaseTrack>> {
    clips
        .par_iter()
        .map(|c| model.extract_phase(&c.motion).ok())
        .collect()
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let data = PathBuf::from(get("--data").unwrap_or_else(|| "../shared/data/bandai".into()));
    let out = PathBuf::from(get("--out").unwrap_or_else(|| "rust/pae/figures".into()));
    std::fs::create_dir_all(&out)?;
    let model = match get("--model") {
        Some(d) => PhaseModel::load(&PathBuf::from(d))?,
        None => phasemp_pae::embedded::default_model()?,
    };
    let opts = LoadOptions::default();
    let val = load_clips(&data, &data.join("val.txt"), &opts)?;
    let train = load_clips(&data, &data.join("train.txt"), &opts)?;
    let val_tracks = tracks(&model, &val);
    let train_tracks = tracks(&model, &train);

    let content = |c: &Clip| {
        c.labels
            .as_ref()
            .map(|l| l.content.clone())
            .unwrap_or_default()
    };
    let style = |c: &Clip| {
        c.labels
            .as_ref()
            .map(|l| l.style.clone())
            .unwrap_or_default()
    };

    // Fig. 1: a dance and a walk (from val, else from train: val has no dance).
    for want in ["dance", "walk"] {
        let find = |clips: &[Clip], tr: &[Option<PhaseTrack>]| {
            (0..clips.len()).find(|&i| content(&clips[i]).starts_with(want) && tr[i].is_some())
        };
        let hit = find(&val, &val_tracks)
            .map(|i| (&val[i], &val_tracks[i]))
            .or_else(|| find(&train, &train_tracks).map(|i| (&train[i], &train_tracks[i])));
        if let Some((clip, Some(t))) = hit {
            let t = t.slice(0, t.frames().min(300));
            let path = out.join(format!("fig1_{want}.png"));
            plot_channels(
                &t,
                &format!("Periodic parameters per channel: {}", clip.name),
                &path,
            )?;
            println!(
                "{}: {} (mean phase step per frame {:?})",
                path.display(),
                clip.name,
                mean_phase_step(&t)
            );
        }
    }

    // Fig. 3: phase vectors of a few clips of different contents, raw and smoothed (stage 2).
    let mut picked: Vec<(String, PhaseTrack)> = Vec::new();
    let mut seen = Vec::new();
    for (c, t) in val.iter().zip(&val_tracks) {
        let (Some(t), k) = (t, content(c)) else {
            continue;
        };
        if seen.contains(&k) || t.frames() < 150 || picked.len() >= 5 {
            continue;
        }
        if [
            "walk",
            "run",
            "dance",
            "kick",
            "punch",
            "wave-both-hands",
            "jump",
        ]
        .iter()
        .any(|w| k.starts_with(w))
        {
            seen.push(k.clone());
            picked.push((format!("{k} ({})", style(c)), t.slice(30, 150)));
        }
    }
    plot_phase_pca(
        &picked,
        6,
        "2D PCA of phase vectors (val clips, 4 s each)",
        &out.join("fig3_phase_pca.png"),
    )?;
    let smoothed: Vec<(String, PhaseTrack)> = picked
        .iter()
        .map(|(n, t)| {
            let mut s = t.clone();
            smooth_phase(&mut s, SMOOTH_PASSES, SMOOTH_BLEND);
            (n.clone(), s)
        })
        .collect();
    plot_phase_pca(
        &smoothed,
        6,
        "2D PCA of phase vectors after Eq. 10 smoothing",
        &out.join("fig3_phase_pca_smoothed.png"),
    )?;
    println!(
        "{}: {:?}",
        out.join("fig3_phase_pca.png").display(),
        picked.iter().map(|p| &p.0).collect::<Vec<_>>()
    );

    // Fig. 2 and the style benchmark: per-clip mean amplitude and frequency per channel.
    let features = |clips: &[Clip], tr: &[Option<PhaseTrack>]| -> Vec<(String, Vec<f32>)> {
        clips
            .iter()
            .zip(tr)
            .filter_map(|(c, t)| t.as_ref().map(|t| (style(c), t.mean_amplitude_frequency())))
            .collect()
    };
    let val_f = features(&val, &val_tracks);
    let train_f = features(&train, &train_tracks);
    plot_style_embedding(
        &val_f,
        "Per-clip phase parameters (val), PCA, coloured by style",
        &out.join("fig2_style_embedding.png"),
    )?;
    // Styles present in both splits only (val has styles train lacks, e.g. `proud`).
    let train_styles: Vec<&str> = train_f.iter().map(|f| f.0.as_str()).collect();
    let val_known: Vec<(String, Vec<f32>)> = val_f
        .iter()
        .filter(|f| train_styles.contains(&f.0.as_str()))
        .cloned()
        .collect();
    let r = knn_accuracy(&train_f, &val_known, 5);
    println!(
        "style 5-NN (train {} clips -> val {} clips of {} styles seen in training; {} val clips of unseen styles left out): \
         accuracy {:.3}, chance {:.3} (uniform) / {:.3} (majority)",
        train_f.len(),
        r.queries,
        r.labels,
        val_f.len() - val_known.len(),
        r.accuracy,
        r.uniform_chance,
        r.majority_chance
    );
    Ok(())
}
