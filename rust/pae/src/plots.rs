//! The seed's figures as PNG (plotters, bitmap backend):
//! * [`plot_channels`] — Fig. 1: each channel's periodic parameters over time;
//! * [`plot_phase_pca`] — Fig. 3: 2D PCA of the phase vectors, coloured by
//!   clip, arrows for the direction of travel;
//! * [`plot_style_embedding`] — Fig. 2: 2D PCA of per-clip phase parameters,
//!   coloured by style.
//!
//! Text needs a TrueType font: `$PHASEMP_FONT`, else DejaVu Sans or Liberation
//! Sans where the system has them (Linux), else Arial (macOS, Windows).
//! Without one (or with `PHASEMP_FONT=none`) the figures are drawn without
//! text.

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use crate::error::{PaeError, Result};
use crate::pca::Pca;
use crate::smoothing::wrap_half;
use crate::track::PhaseTrack;

/// The family name text is drawn in (registered by [`have_font`]).
pub const FONT: &str = "sans-serif";

/// Registers a font once; whether text can be drawn (other crates' figures use it too).
pub fn have_font() -> bool {
    static FOUND: OnceLock<bool> = OnceLock::new();
    *FOUND.get_or_init(|| {
        let mut candidates: Vec<String> = Vec::new();
        match std::env::var("PHASEMP_FONT") {
            Ok(v) if v == "none" => return false,
            Ok(v) => candidates.push(v),
            Err(_) => {}
        }
        candidates.extend(
            [
                "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
                "/usr/share/fonts/TTF/DejaVuSans.ttf",
                "/usr/share/fonts/dejavu/DejaVuSans.ttf",
                "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
                "/System/Library/Fonts/Supplemental/Arial.ttf",
                "/Library/Fonts/Arial.ttf",
                "C:\\Windows\\Fonts\\arial.ttf",
            ]
            .map(String::from),
        );
        for c in candidates {
            if let Ok(bytes) = std::fs::read(&c) {
                let leaked: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if register_font(FONT, FontStyle::Normal, leaked).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

fn perr<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> PaeError + '_ {
    move |e| PaeError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn range(values: impl Iterator<Item = f32>) -> std::ops::Range<f32> {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad)..(hi + pad)
}

/// The `i`-th colour of the Tableau 10 palette (other crates' figures use it too).
pub fn color(i: usize) -> RGBColor {
    // Tableau 10.
    const C: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = C[i % C.len()];
    RGBColor(r, g, b)
}

/// Fig. 1: one row per latent channel, one column per parameter (phase shift
/// `s` in cycles, frequency `f` in Hz, amplitude `A`, offset `b`) over time.
pub fn plot_channels(track: &PhaseTrack, title: &str, path: &Path) -> Result<()> {
    let text = have_font();
    let e = perr(path);
    let rows = track.channels;
    let (w, h) = (1500u32, (120 * rows as u32 + 60).max(300));
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let body = if text {
        root.titled(title, (FONT, 22)).map_err(&e)?
    } else {
        root.clone()
    };
    let cells = body.split_evenly((rows, 4));
    let names = [
        "phase shift s",
        "frequency f (Hz)",
        "amplitude A",
        "offset b",
    ];
    let frames = track.frames();
    let dur = (frames.max(2) - 1) as f32 / track.fps;
    for ch in 0..rows {
        for (col, name) in names.iter().enumerate() {
            let area = &cells[ch * 4 + col];
            let get = |t: usize| {
                let p = track.get(t, ch);
                [p.shift, p.frequency, p.amplitude, p.offset][col]
            };
            let y = if col == 0 {
                0.0..1.0
            } else {
                range((0..frames).map(get))
            };
            let mut b = ChartBuilder::on(area);
            b.margin(4);
            if text {
                b.caption(format!("ch {ch}: {name}"), (FONT, 13))
                    .x_label_area_size(18)
                    .y_label_area_size(40);
            }
            let mut chart = b.build_cartesian_2d(0f32..dur, y).map_err(&e)?;
            let mut mesh = chart.configure_mesh();
            mesh.light_line_style(WHITE);
            if text {
                mesh.x_labels(5).y_labels(3).label_style((FONT, 10));
            } else {
                mesh.x_labels(0).y_labels(0);
            }
            mesh.draw().map_err(&e)?;
            let c = color(ch);
            // Lines broken where the phase wraps from 1 to 0.
            let mut seg: Vec<(f32, f32)> = Vec::new();
            for t in 0..frames {
                let v = get(t);
                if col == 0 && t > 0 && (v - get(t - 1)).abs() > 0.5 {
                    chart
                        .draw_series(LineSeries::new(std::mem::take(&mut seg), c))
                        .map_err(&e)?;
                }
                seg.push((t as f32 / track.fps, v));
            }
            chart.draw_series(LineSeries::new(seg, c)).map_err(&e)?;
        }
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// Fig. 3: the phase vectors `(A·sin 2πs, A·cos 2πs)` of every channel (a
/// `2·channels`-vector per frame) of each clip, projected on the first two
/// principal components of all frames; one colour per clip, an arrow every
/// `arrow_every` frames pointing along the direction of travel.
pub fn plot_phase_pca(
    clips: &[(String, PhaseTrack)],
    arrow_every: usize,
    title: &str,
    path: &Path,
) -> Result<()> {
    let rows: Vec<Vec<f32>> = clips
        .iter()
        .flat_map(|(_, t)| (0..t.frames()).map(move |f| t.phase_vector(f)))
        .collect();
    if rows.is_empty() {
        return Err(PaeError::Plot {
            path: path.to_path_buf(),
            message: "no frames to draw".into(),
        });
    }
    let pca = Pca::fit(&rows, 2);
    let points: Vec<Vec<(f32, f32)>> = clips
        .iter()
        .map(|(_, t)| {
            (0..t.frames())
                .map(|f| {
                    let p = pca.project(&t.phase_vector(f));
                    (p[0] as f32, p[1] as f32)
                })
                .collect()
        })
        .collect();
    let text = have_font();
    let e = perr(path);
    let root = BitMapBackend::new(path, (1000, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let all = points.iter().flatten();
    let xr = range(all.clone().map(|p| p.0));
    let yr = range(all.map(|p| p.1));
    let mut b = ChartBuilder::on(&root);
    b.margin(15);
    if text {
        b.caption(title, (FONT, 22))
            .x_label_area_size(35)
            .y_label_area_size(50);
    }
    let mut chart = b.build_cartesian_2d(xr.clone(), yr.clone()).map_err(&e)?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("PC 1").y_desc("PC 2").label_style((FONT, 13));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(&e)?;
    let head = 0.015 * (xr.end - xr.start).max(yr.end - yr.start);
    for (i, ((name, _), pts)) in clips.iter().zip(&points).enumerate() {
        let c = color(i);
        let series = chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 2, c.mix(0.6).filled())))
            .map_err(&e)?;
        if text {
            series
                .label(name.clone())
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
        }
        let step = arrow_every.max(1);
        for t in (0..pts.len().saturating_sub(2)).step_by(step) {
            let (a, b2) = (pts[t], pts[t + 2]);
            let (dx, dy) = (b2.0 - a.0, b2.1 - a.1);
            let len = (dx * dx + dy * dy).sqrt();
            if len < 1e-6 {
                continue;
            }
            let (ux, uy) = (dx / len, dy / len);
            let tip = (a.0 + ux * head * 2.5, a.1 + uy * head * 2.5);
            let left = (
                tip.0 - head * (ux - 0.5 * uy),
                tip.1 - head * (uy + 0.5 * ux),
            );
            let right = (
                tip.0 - head * (ux + 0.5 * uy),
                tip.1 - head * (uy - 0.5 * ux),
            );
            let style = ShapeStyle::from(&BLACK.mix(0.8)).stroke_width(2);
            chart
                .draw_series([
                    PathElement::new(vec![a, tip], style),
                    PathElement::new(vec![left, tip, right], style),
                ])
                .map_err(&e)?;
        }
    }
    if text {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .draw()
            .map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// Fig. 2: per-clip feature vectors (e.g. [`PhaseTrack::mean_amplitude_frequency`])
/// standardised per feature and projected on their first two principal
/// components, one colour per style (`(style, features)` per clip).
pub fn plot_style_embedding(clips: &[(String, Vec<f32>)], title: &str, path: &Path) -> Result<()> {
    if clips.len() < 2 {
        return Err(PaeError::Plot {
            path: path.to_path_buf(),
            message: "need at least two clips".into(),
        });
    }
    let d = clips[0].1.len();
    let n = clips.len() as f32;
    let mean: Vec<f32> = (0..d)
        .map(|i| clips.iter().map(|c| c.1[i]).sum::<f32>() / n)
        .collect();
    let std: Vec<f32> = (0..d)
        .map(|i| {
            (clips
                .iter()
                .map(|c| (c.1[i] - mean[i]).powi(2))
                .sum::<f32>()
                / n)
                .sqrt()
                .max(1e-8)
        })
        .collect();
    let rows: Vec<Vec<f32>> = clips
        .iter()
        .map(|c| {
            c.1.iter()
                .enumerate()
                .map(|(i, v)| (v - mean[i]) / std[i])
                .collect()
        })
        .collect();
    let pca = Pca::fit(&rows, 2);
    let pts: Vec<(f32, f32)> = rows
        .iter()
        .map(|r| {
            let p = pca.project(r);
            (p[0] as f32, p[1] as f32)
        })
        .collect();
    let mut styles: Vec<&str> = clips.iter().map(|c| c.0.as_str()).collect();
    styles.sort();
    styles.dedup();
    let text = have_font();
    let e = perr(path);
    let root = BitMapBackend::new(path, (1100, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let xr = range(pts.iter().map(|p| p.0));
    let yr = range(pts.iter().map(|p| p.1));
    let mut b = ChartBuilder::on(&root);
    b.margin(15);
    if text {
        b.caption(title, (FONT, 22))
            .x_label_area_size(35)
            .y_label_area_size(50);
    }
    let mut chart = b.build_cartesian_2d(xr, yr).map_err(&e)?;
    let mut mesh = chart.configure_mesh();
    if text {
        mesh.x_desc("PC 1").y_desc("PC 2").label_style((FONT, 13));
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(&e)?;
    for (si, style) in styles.iter().enumerate() {
        let c = if si < 10 {
            color(si)
        } else {
            let h = Palette99::pick(si).to_rgba();
            RGBColor(h.0, h.1, h.2)
        };
        let series = chart
            .draw_series(
                clips
                    .iter()
                    .zip(&pts)
                    .filter(|(cl, _)| cl.0 == *style)
                    .map(|(_, p)| Circle::new(*p, 4, c.filled())),
            )
            .map_err(&e)?;
        if text {
            series
                .label(style.to_string())
                .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
        }
    }
    if text {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 12))
            .draw()
            .map_err(&e)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// Mean step of the phase per frame and channel, cycles, the short way round
/// (positive: the phase turns forward). `[channels]`.
pub fn mean_phase_step(track: &PhaseTrack) -> Vec<f32> {
    let c = track.channels;
    let n = track.frames();
    (0..c)
        .map(|ch| {
            let s: f32 = (1..n)
                .map(|t| wrap_half(track.get(t, ch).shift - track.get(t - 1, ch).shift))
                .sum();
            s / (n.max(2) - 1) as f32
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(frames: usize, f: f32, phase0: f32) -> PhaseTrack {
        let mut t = PhaseTrack::zeros(frames, 3, 30.0);
        for i in 0..frames {
            for c in 0..3 {
                let p = crate::track::ChannelPhase {
                    shift: (phase0 + c as f32 * 0.2 + i as f32 * f / 30.0).rem_euclid(1.0),
                    frequency: f + 0.1 * c as f32,
                    amplitude: 1.0 + 0.3 * c as f32 + 0.1 * (i as f32 * 0.1).sin(),
                    offset: 0.1 * c as f32,
                };
                t.set(i, c, p);
            }
        }
        t
    }

    #[test]
    fn the_three_figures_render() {
        let dir = std::env::temp_dir().join(format!("phasemp-pae-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t = track(120, 1.1, 0.0);
        plot_channels(&t, "synthetic", &dir.join("fig1.png")).unwrap();
        let clips = vec![
            ("a".to_string(), t.clone()),
            ("b".to_string(), track(120, 2.0, 0.5)),
        ];
        plot_phase_pca(&clips, 6, "synthetic", &dir.join("fig3.png")).unwrap();
        let per_clip: Vec<(String, Vec<f32>)> = (0..12)
            .map(|i| {
                (
                    ["x", "y", "z"][i % 3].to_string(),
                    track(60, 0.5 + (i % 3) as f32, 0.1 * i as f32).mean_amplitude_frequency(),
                )
            })
            .collect();
        plot_style_embedding(&per_clip, "synthetic", &dir.join("fig2.png")).unwrap();
        for f in ["fig1.png", "fig2.png", "fig3.png"] {
            let bytes = std::fs::read(dir.join(f)).unwrap();
            assert!(
                bytes.len() > 1000 && bytes.starts_with(&[0x89, b'P', b'N', b'G']),
                "{f}"
            );
        }
        assert!(mean_phase_step(&t)
            .iter()
            .all(|s| (s - 1.1 / 30.0).abs() < 1e-4));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
