//! Validation figures of trained priors (issue "Phase-conditioned motion
//! prior", on `val.txt`):
//! * reconstruction through encoder → decoder over 30- and 90-frame windows
//!   (closed loop: each frame decoded from the model's own previous state,
//!   latents at the posterior means): MPJPE in mm of the rebuilt motion
//!   (FK of the decoded rotations and integrated root, same start), KL per
//!   frame, contact accuracy;
//! * 10-second samples from the prior (x_0 and the phase of a val clip's
//!   first frame, the phase advanced by Eq. 10): whether the state stays in
//!   the data's range (per slice of the state, and the share of frames in
//!   it), root height range, foot skating, and a picture strip;
//! * the sensitivity of prior-mean rollouts to their start: how far two
//!   rollouts from starts 1e-3 apart (normalised units) are after 1–30 frames.
//!
//! ```text
//! cargo run --release -p phasemp-prior --example evaluate -- \
//!     --model rust/prior/model/phase --model rust/prior/model/nophase \
//!     [--data ../shared/data/bandai] [--samples 32] [--seconds 10] [--temperature 1] \
//!     [--samples-only] [--strip out.png] [--json out.json]
//! ```
//!
//! `--temperature τ` draws the sample latents as `μ_p + τ·σ_p·ε` (1 = the
//! prior as trained, 0 = its mean); `--samples-only` skips the reconstructions.

use std::path::PathBuf;

use glam::Vec3;
use phasemp_motion::dataset::{load_clips, LoadOptions};
use phasemp_motion::retarget::{self, canonical};
use phasemp_prior::data::{prepare_clip, TRIM_FRACTION};
use phasemp_prior::state::{
    decode, encode, Placement, States, CONTACTS, LOCAL_ROTATIONS, POSITIONS, ROOT_HEIGHT,
    ROOT_ROTATION, ROOT_VELOCITY, STATE_DIM, VELOCITIES, YAW_RATE,
};
use phasemp_prior::{advancing_track, strip, track_features, PriorModel};
use rand::{Rng, SeedableRng};

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// The state's slices, named as in `state.rs`.
const SLICES: [(&str, std::ops::Range<usize>); 7] = [
    ("root_height", ROOT_HEIGHT),
    ("root_velocity", ROOT_VELOCITY),
    ("yaw_rate", YAW_RATE),
    ("root_rotation", ROOT_ROTATION),
    ("local_rotations", LOCAL_ROTATIONS),
    ("positions", POSITIONS),
    ("velocities", VELOCITIES),
];

/// How far a rollout's start is moved to measure its sensitivity, and the
/// frames at which the two rollouts are compared.
const NUDGE: f32 = 1e-3;
const GROWTH_FRAMES: [usize; 4] = [1, 5, 15, 30];

/// Raises `max[k]` to the largest `|z|` in slice `k`.
fn fold_slices(z: &[f32], max: &mut [f32]) {
    for ((_, r), m) in SLICES.iter().zip(max.iter_mut()) {
        *m = z[r.clone()].iter().fold(*m, |a, v| a.max(v.abs()));
    }
}

/// Global MPJPE (mm) between two motions decoded from the same start, frames 1.. .
fn mpjpe_mm(a: &States, b: &States) -> Result<(f64, usize), Box<dyn std::error::Error>> {
    let start = Placement {
        ground: Vec3::ZERO,
        heading: 0.0,
    };
    let sk = canonical::skeleton();
    let pa = decode(a, start, sk.clone())?.global_positions();
    let pb = decode(b, start, sk)?.global_positions();
    let n = 21;
    let mut sum = 0.0f64;
    let mut count = 0usize;
    for i in n..pa.len() {
        sum += pa[i].distance(pb[i]) as f64;
        count += 1;
    }
    Ok((sum * 1000.0, count))
}

/// Mean horizontal toe speed (mm/frame) over frames where the toe is within
/// 4 cm of its planted height (`PLANTED_TOE_HEIGHT`: Bandai's toe joint rests
/// 4.2 cm above the floor), in this frame and the one before.
fn skating_mm(positions: &[Vec3], toes: &[usize]) -> (f64, usize) {
    let n = 21;
    let frames = positions.len() / n;
    let (mut sum, mut count) = (0.0f64, 0usize);
    for t in 1..frames {
        for &j in toes {
            let (p, q) = (positions[t * n + j], positions[(t - 1) * n + j]);
            let low = |y: f32| {
                y - phasemp_prior::state::PLANTED_TOE_HEIGHT
                    < phasemp_motion::contacts::CONTACT_HEIGHT
            };
            if low(p.y) && low(q.y) {
                sum += Vec3::new(p.x - q.x, 0.0, p.z - q.z).length() as f64 * 1000.0;
                count += 1;
            }
        }
    }
    (sum, count)
}

/// Mean joint speed (mm/frame, all 21 joints, world positions) over the last
/// `frames` frames: whether a sample still moves at its end.
fn late_speed_mm(positions: &[Vec3], frames: usize) -> (f64, usize) {
    let n = 21;
    let total = positions.len() / n;
    let (mut sum, mut count) = (0.0f64, 0usize);
    for t in total.saturating_sub(frames).max(1)..total {
        for j in 0..n {
            sum += (positions[t * n + j] - positions[(t - 1) * n + j]).length() as f64 * 1000.0;
            count += 1;
        }
    }
    (sum, count)
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let models: Vec<PathBuf> = args
        .iter()
        .enumerate()
        .filter(|(_, a)| *a == "--model")
        .filter_map(|(i, _)| args.get(i + 1).map(PathBuf::from))
        .collect();
    if models.is_empty() {
        return Err("give at least one --model DIR".into());
    }
    let data = PathBuf::from(get("--data").unwrap_or_else(|| "../shared/data/bandai".into()));
    let samples: usize = get("--samples")
        .map(|v| v.parse())
        .transpose()?
        .unwrap_or(32);
    let seconds: f32 = get("--seconds")
        .map(|v| v.parse())
        .transpose()?
        .unwrap_or(10.0);
    let temperature: f32 = get("--temperature")
        .map(|v| v.parse())
        .transpose()?
        .unwrap_or(1.0);
    let samples_only = args.iter().any(|a| a == "--samples-only");
    let val = load_clips(&data, &data.join("val.txt"), &LoadOptions::default())?;
    let pae = phasemp_pae::embedded::default_model()?;
    let toes: Vec<usize> = ["Toes_L", "Toes_R"]
        .iter()
        .map(|t| canonical::skeleton().index_of(t).unwrap())
        .collect();
    let mut report = serde_json::Map::new();

    for dir in &models {
        let model = PriorModel::load(dir)?;
        let config = model.config().clone();
        let name = if config.uses_phase() {
            "phase"
        } else {
            "nophase"
        };
        let prepared: Vec<_> = val
            .iter()
            .filter_map(|c| prepare_clip(c, &config, Some(&pae)).transpose())
            .collect::<Result<_, _>>()?;
        let mut entry = serde_json::Map::new();
        println!(
            "== {} ({name}): {} val clips",
            dir.display(),
            prepared.len()
        );

        // Reconstruction over non-overlapping windows.
        let windows: &[usize] = if samples_only { &[] } else { &[30, 90] };
        for &window in windows {
            let mut states: Vec<States> = Vec::new();
            let mut phases: Vec<Vec<f32>> = Vec::new();
            let mut labels: Vec<Vec<f32>> = Vec::new();
            let p = config.phase_features;
            for c in &prepared {
                let mut s = 0;
                while s + window <= c.frames {
                    states.push(States {
                        fps: config.fps,
                        values: c.states[s * STATE_DIM..(s + window) * STATE_DIM].to_vec(),
                    });
                    phases.push(c.phase[s * p..(s + window) * p].to_vec());
                    labels.push(c.contacts[s * CONTACTS..(s + window) * CONTACTS].to_vec());
                    s += window;
                }
            }
            let (mut err, mut n, mut kl, mut kl_n, mut right, mut lab) =
                (0.0f64, 0usize, 0.0f64, 0usize, 0usize, 0usize);
            for chunk in (0..states.len()).collect::<Vec<_>>().chunks(256) {
                let refs: Vec<&States> = chunk.iter().map(|&i| &states[i]).collect();
                let prefs: Vec<&[f32]> = chunk.iter().map(|&i| phases[i].as_slice()).collect();
                let out = model.reconstruct(&refs, &prefs)?;
                for (k, r) in chunk.iter().zip(out) {
                    let (e, c) = mpjpe_mm(&r.states, &states[*k])?;
                    err += e;
                    n += c;
                    for v in r.kl.iter().filter(|v| v.is_finite()) {
                        kl += *v as f64;
                        kl_n += 1;
                    }
                    for (pr, y) in r.contacts.iter().zip(&labels[*k]).skip(CONTACTS) {
                        right += usize::from((*pr > 0.5) == (*y > 0.5));
                        lab += 1;
                    }
                }
            }
            // The same windows rolled out with the prior's mean latents (no
            // encoder): how much the latents carry.
            let (mut err0, mut n0) = (0.0f64, 0usize);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
            for (k, s) in states.iter().enumerate() {
                let r = model.sample(s.frame(0), &phases[k], window, 0.0, &mut rng)?;
                let (e, c) = mpjpe_mm(&r.states, s)?;
                err0 += e;
                n0 += c;
            }
            let positives = labels
                .iter()
                .flat_map(|l| l.iter().skip(CONTACTS))
                .filter(|y| **y > 0.5)
                .count();
            let (mpjpe, kl, acc) = (
                err / n.max(1) as f64,
                kl / kl_n.max(1) as f64,
                right as f64 / lab.max(1) as f64,
            );
            let mpjpe0 = err0 / n0.max(1) as f64;
            println!(
                "reconstruction over {window} frames: {} windows, MPJPE {mpjpe:.1} mm (prior-mean rollout {mpjpe0:.1} mm), \
                 KL {kl:.2} nats/frame, contact accuracy {acc:.4} ({positives} of {lab} labels are contacts)",
                states.len()
            );
            entry.insert(
                format!("reconstruction_{window}"),
                serde_json::json!({"windows": states.len(), "mpjpe_mm": mpjpe, "prior_mean_rollout_mpjpe_mm": mpjpe0,
                    "kl_per_frame": kl, "contact_accuracy": acc, "contact_labels": lab, "contact_positives": positives}),
            );
        }

        // Samples.
        let frames = (seconds * config.fps).round() as usize + 1;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let (mut max_z, mut data_max_z) = (0.0f32, 0.0f32);
        // Per slice of the state: the largest |normalised value| in the samples and in the data.
        let mut slice_max = [0.0f32; SLICES.len()];
        let mut data_slice_max = [0.0f32; SLICES.len()];
        let mut sample_frames: Vec<Vec<f32>> = Vec::new();
        let mut growth: Vec<Vec<f32>> = vec![Vec::new(); GROWTH_FRAMES.len()];
        let mut nudge_rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        let (mut h_min, mut h_max) = (f32::INFINITY, f32::NEG_INFINITY);
        let (mut skate, mut skate_n, mut gt_skate, mut gt_skate_n) = (0.0, 0usize, 0.0, 0usize);
        let (mut late_speed, mut late_n, mut data_speed, mut data_n) = (0.0, 0usize, 0.0, 0usize);
        let mut finite = true;
        let mut drawn = false;
        let step = (val.len() / samples.max(1)).max(1);
        let mut done = 0;
        for clip in val.iter().step_by(step).take(samples) {
            let motion = retarget::to_canonical(&clip.motion)?;
            if motion.frames() < pae.min_frames_at(motion.fps) {
                continue;
            }
            let track = pae.extract_phase(&motion)?;
            let start = (motion.frames() as f32 * TRIM_FRACTION) as usize;
            let (states, _) = encode(&motion)?;
            let x0 = states.frame(start).to_vec();
            let first: Vec<_> = (0..track.channels).map(|c| track.get(start, c)).collect();
            let feats = if config.uses_phase() {
                track_features(&advancing_track(&first, frames, config.fps))
            } else {
                vec![]
            };
            let r = model.sample(&x0, &feats, frames, temperature, &mut rng)?;
            // Sensitivity of the prior-mean rollout to its start: x0 moved by
            // 1e-3 (normalised units) along a random direction.
            let mut nudged = x0.clone();
            model.stats().normalise_state(&mut nudged);
            let direction: Vec<f32> = (0..STATE_DIM)
                .map(|_| nudge_rng.sample::<f32, _>(rand_distr::StandardNormal))
                .collect();
            let norm = direction.iter().map(|v| v * v).sum::<f32>().sqrt();
            for (v, d) in nudged.iter_mut().zip(&direction) {
                *v += NUDGE * d / norm;
            }
            model.stats().denormalise_state(&mut nudged);
            let mut quiet = rand_chacha::ChaCha8Rng::seed_from_u64(1);
            let short = GROWTH_FRAMES[GROWTH_FRAMES.len() - 1] + 1;
            let short_feats = &feats[..short * config.phase_features];
            let base = model.sample(&x0, short_feats, short, 0.0, &mut quiet)?;
            let moved = model.sample(&nudged, short_feats, short, 0.0, &mut quiet)?;
            for (k, &t) in GROWTH_FRAMES.iter().enumerate() {
                let (mut a, mut b) = (
                    base.states.frame(t).to_vec(),
                    moved.states.frame(t).to_vec(),
                );
                model.stats().normalise_state(&mut a);
                model.stats().normalise_state(&mut b);
                let d = a
                    .iter()
                    .zip(&b)
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum::<f32>()
                    .sqrt();
                growth[k].push(d / NUDGE);
            }
            finite &= r.states.values.iter().all(|v| v.is_finite());
            for x in r.states.values.chunks(STATE_DIM) {
                let mut z = x.to_vec();
                model.stats().normalise_state(&mut z);
                max_z = z.iter().fold(max_z, |m, v| m.max(v.abs()));
                fold_slices(&z, &mut slice_max);
                sample_frames.push(z);
                h_min = h_min.min(x[0]);
                h_max = h_max.max(x[0]);
            }
            for x in states.values.chunks(STATE_DIM) {
                let mut z = x.to_vec();
                model.stats().normalise_state(&mut z);
                data_max_z = z.iter().fold(data_max_z, |m, v| m.max(v.abs()));
                fold_slices(&z, &mut data_slice_max);
            }
            let start_place = Placement {
                ground: Vec3::ZERO,
                heading: 0.0,
            };
            let m = decode(&r.states, start_place, canonical::skeleton())?;
            let (s, c) = skating_mm(&m.global_positions(), &toes);
            skate += s;
            skate_n += c;
            let (s, c) = skating_mm(&motion.global_positions(), &toes);
            gt_skate += s;
            gt_skate_n += c;
            let late = (2.0 * config.fps) as usize;
            let (s, c) = late_speed_mm(&m.global_positions(), late);
            late_speed += s;
            late_n += c;
            let (s, c) = late_speed_mm(&motion.global_positions(), motion.frames());
            data_speed += s;
            data_n += c;
            if !drawn {
                if let Some(path) = get("--strip") {
                    let path = if models.len() > 1 {
                        PathBuf::from(path.replace(".png", &format!("-{name}.png")))
                    } else {
                        PathBuf::from(path)
                    };
                    strip::draw_strip(&m, 15, &path)?;
                    println!(
                        "strip of a sample from {} (x0 at frame {start}): {}",
                        clip.name,
                        path.display()
                    );
                }
                drawn = true;
            }
            done += 1;
        }
        // A sample frame is "in range" when every slice stays within the data's largest value.
        let in_range = sample_frames
            .iter()
            .filter(|z| {
                SLICES
                    .iter()
                    .zip(&data_slice_max)
                    .all(|((_, r), m)| z[r.clone()].iter().all(|v| v.abs() <= *m))
            })
            .count() as f64
            / sample_frames.len().max(1) as f64;
        let slices: serde_json::Map<String, serde_json::Value> = SLICES
            .iter()
            .zip(slice_max.iter().zip(&data_slice_max))
            .map(|((name, _), (s, d))| {
                (
                    name.to_string(),
                    serde_json::json!({"samples": s, "val_data": d}),
                )
            })
            .collect();
        for ((name, _), (s, d)) in SLICES.iter().zip(slice_max.iter().zip(&data_slice_max)) {
            println!("  {name:<16} max |normalised| samples {s:6.1}  val data {d:6.1}");
        }
        let growth_median: Vec<f32> = growth
            .iter_mut()
            .map(|g| {
                g.sort_by(f32::total_cmp);
                g.get(g.len() / 2).copied().unwrap_or(f32::NAN)
            })
            .collect();
        println!(
            "  a start nudged by {NUDGE}: median distance / nudge after {GROWTH_FRAMES:?} frames of the prior-mean rollout: {growth_median:.3?}"
        );
        let mean_skate = skate / skate_n.max(1) as f64;
        let late_speed = late_speed / late_n.max(1) as f64;
        let data_speed = data_speed / data_n.max(1) as f64;
        println!(
            "  mean joint speed over the samples' last 2 s: {late_speed:.2} mm/frame (the val clips they start from, whole: {data_speed:.2})"
        );
        let gt = gt_skate / gt_skate_n.max(1) as f64;
        println!(
            "{done} samples of {seconds} s at temperature {temperature}: {:.1} % of frames in the data's range, finite {finite}, max |normalised state| {max_z:.1} (val data {data_max_z:.1}), \
             root height {h_min:.2}–{h_max:.2} m, foot skating {mean_skate:.2} mm/frame over {skate_n} low-toe frames (val data {gt:.2})",
            100.0 * in_range
        );
        entry.insert(
            "samples".into(),
            serde_json::json!({
                "count": done, "seconds": seconds, "temperature": temperature, "finite": finite,
                "frames_in_data_range": in_range,
                "nudge_growth": {"nudge": NUDGE, "frames": GROWTH_FRAMES, "median_growth": growth_median}, "max_abs_normalised_by_slice": slices, "max_abs_normalised_state": max_z,
                "val_data_max_abs_normalised_state": data_max_z, "root_height_m": [h_min, h_max],
                "foot_skating_mm_per_frame": mean_skate, "low_toe_frames": skate_n,
                "last_2s_joint_speed_mm_per_frame": late_speed, "val_data_joint_speed_mm_per_frame": data_speed, "val_data_foot_skating_mm_per_frame": gt,
            }),
        );
        report.insert(name.into(), serde_json::Value::Object(entry));
    }
    if let Some(path) = get("--json") {
        std::fs::write(&path, serde_json::to_string_pretty(&report)?)?;
        println!("wrote {path}");
    }
    Ok(())
}
