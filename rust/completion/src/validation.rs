//! Validation during training: fixed windows of `val.txt`, split into its
//! dataset-1 part (the unseen style) and dataset-2 part, for four tasks —
//! keys every 30 frames, a 30-frame transition, jitter noise and the legs
//! never seen; with observed positions also the legs never seen among 3D
//! positions with 1 cm noise and six trackers — scored as MPJPE (mm) of the
//! network's poses against the capture, beside the classical fill's on the
//! same input.

use burn::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::data::{host_batch, is_dataset1, ClipSet, Sample};
use crate::error::Result;
use crate::fk::Kinematics;
use crate::masks::{add_noise, noisy_positions, LEGS, TRACKERS};
use crate::model::CompletionNet;
use crate::observed::{Observed, JOINTS};
use crate::predict::{batch_tensors, predicted_pose};
use crate::stats::InputStats;
use phasemp_pae::PhaseModel;

/// The validation tasks.
pub const TASKS: [&str; 4] = ["keys30", "transition30", "jitter", "legs"];
/// The validation tasks of a network that reads positions, after [`TASKS`].
pub const POSITION_TASKS: [&str; 2] = ["legs-positions", "sparse"];

/// Figures of one task on one part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskFigures {
    pub task: String,
    pub windows: usize,
    /// MPJPE of the network, mm, over the scored frames and joints.
    pub network_mm: f64,
    /// MPJPE of the classical fill on the same input, mm.
    pub fill_mm: f64,
}

impl TaskFigures {
    pub fn ratio(&self) -> f64 {
        self.network_mm / self.fill_mm.max(1e-9)
    }
}

/// Figures of a whole part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartFigures {
    pub part: String,
    pub tasks: Vec<TaskFigures>,
}

impl PartFigures {
    /// Mean of the network-to-fill ratios over the tasks.
    pub fn mean_ratio(&self) -> f64 {
        self.tasks.iter().map(|t| t.ratio()).sum::<f64>() / self.tasks.len().max(1) as f64
    }
}

struct ValTask {
    samples: Vec<Sample>,
    /// `[frames * JOINTS]` scored entries.
    scored: Vec<bool>,
}

/// Fixed validation windows.
pub struct ValSet {
    parts: Vec<(String, Vec<(String, ValTask)>)>,
}

fn windows_of(set: &ClipSet, frames: usize, count: usize) -> Vec<phasemp_motion::Motion> {
    // Non-mirrored clips, windows from frame 0 step `frames`, spread evenly over all.
    let mut all = Vec::new();
    for (name, m) in set.names.iter().zip(&set.motions) {
        if name.ends_with("(mirrored)") {
            continue;
        }
        let mut s = 0;
        while s + frames <= m.frames() {
            all.push(m.slice(s, s + frames).expect("inside the clip"));
            s += frames;
        }
    }
    if all.len() <= count {
        return all;
    }
    (0..count)
        .map(|i| all[i * all.len() / count].clone())
        .collect()
}

impl ValSet {
    /// `count` windows per task from each part of `val` (parts without clips are left out).
    pub fn new(
        val: &ClipSet,
        count: usize,
        pae: Option<&PhaseModel>,
        positions: bool,
    ) -> Result<ValSet> {
        let tasks_of: Vec<&str> = TASKS
            .iter()
            .chain(if positions { &POSITION_TASKS[..] } else { &[] })
            .copied()
            .collect();
        let mut parts = Vec::new();
        for (part, want1) in [("dataset-1", true), ("dataset-2", false)] {
            let mut sub = ClipSet::default();
            for (n, m) in val.names.iter().zip(&val.motions) {
                if is_dataset1(n) == want1 {
                    sub.names.push(n.clone());
                    sub.motions.push(m.clone());
                }
            }
            if sub.is_empty() {
                continue;
            }
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let mut tasks = Vec::new();
            for &task in &tasks_of {
                let frames = match task {
                    "keys30" => 91,
                    "transition30" => 65,
                    _ => 120,
                };
                let mut samples = Vec::new();
                let mut scored = vec![false; frames * JOINTS];
                for clean in windows_of(&sub, frames, count) {
                    let obs = match task {
                        "keys30" => {
                            let known: Vec<bool> = (0..frames).map(|f| f % 30 == 0).collect();
                            Observed::keys(clean.clone(), &known)
                        }
                        "transition30" => {
                            let known: Vec<bool> = (0..frames).map(|f| f < 10 || f == 40).collect();
                            Observed::keys(clean.clone(), &known)
                        }
                        "jitter" => {
                            let mut m = clean.clone();
                            add_noise(&mut m, &mut rng, 4.0, 0.01, false);
                            Observed::noisy(m)
                        }
                        "legs-positions" | "sparse" => {
                            let noise = task == "legs-positions";
                            let p = if noise {
                                noisy_positions(&clean, 0.01, &mut rng)
                            } else {
                                clean.global_positions()
                            };
                            let seen = (0..frames * JOINTS)
                                .map(|i| {
                                    let j = i % JOINTS;
                                    if noise {
                                        !LEGS.contains(&j)
                                    } else {
                                        TRACKERS.contains(&j)
                                    }
                                })
                                .collect();
                            Observed::positions(p, seen, clean.fps, noise)
                        }
                        _ => {
                            let mut m = clean.clone();
                            add_noise(&mut m, &mut rng, 1.0, 0.005, false);
                            let mut o = Observed::noisy(m);
                            for f in 0..frames {
                                for &j in &LEGS {
                                    o.rotation_seen[f * JOINTS + j] = false;
                                }
                            }
                            o
                        }
                    };
                    samples.push(Sample::new(&clean, obs, pae, positions)?);
                }
                for f in 0..frames {
                    for j in 0..JOINTS {
                        scored[f * JOINTS + j] = match task {
                            "keys30" => f % 30 != 0,
                            "transition30" => (10..40).contains(&f),
                            "jitter" => true,
                            "sparse" => !TRACKERS.contains(&j),
                            _ => LEGS.contains(&j),
                        };
                    }
                }
                if !samples.is_empty() {
                    tasks.push((task.to_string(), ValTask { samples, scored }));
                }
            }
            parts.push((part.to_string(), tasks));
        }
        Ok(ValSet { parts })
    }

    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// Scores `net` (no gradients) on every part and task.
    pub fn evaluate(
        &self,
        net: &CompletionNet,
        stats: &InputStats,
        device: &Device,
    ) -> Vec<PartFigures> {
        let fk = Kinematics::canonical();
        let normalise = |r: &mut [f32]| stats.normalise(r);
        let mut out = Vec::new();
        for (part, tasks) in &self.parts {
            let mut figures = Vec::new();
            for (task, t) in tasks {
                let (mut net_sum, mut fill_sum, mut n) = (0f64, 0f64, 0usize);
                for chunk in t.samples.chunks(32) {
                    let b = host_batch(chunk, &normalise);
                    let (input, base) = batch_tensors(&b, device);
                    let [bs, frames, _] = base.dims();
                    let pose = predicted_pose(net, input, base.clone());
                    let (pos, _) =
                        fk.positions(pose.reshape([bs * frames, crate::features::OUTPUT]));
                    let (fill_pos, _) =
                        fk.positions(base.reshape([bs * frames, crate::features::OUTPUT]));
                    let pos: Vec<f32> = pos
                        .into_data()
                        .try_into_vec::<f32>()
                        .expect("f32 positions");
                    let fill_pos: Vec<f32> = fill_pos
                        .into_data()
                        .try_into_vec::<f32>()
                        .expect("f32 positions");
                    for i in 0..bs * frames * JOINTS {
                        if !t.scored[i % (frames * JOINTS)] {
                            continue;
                        }
                        let d = |p: &[f32]| {
                            let dx = p[3 * i] - b.positions[3 * i];
                            let dy = p[3 * i + 1] - b.positions[3 * i + 1];
                            let dz = p[3 * i + 2] - b.positions[3 * i + 2];
                            ((dx * dx + dy * dy + dz * dz) as f64).sqrt()
                        };
                        net_sum += d(&pos);
                        fill_sum += d(&fill_pos);
                        n += 1;
                    }
                }
                figures.push(TaskFigures {
                    task: task.clone(),
                    windows: t.samples.len(),
                    network_mm: 1000.0 * net_sum / n.max(1) as f64,
                    fill_mm: 1000.0 * fill_sum / n.max(1) as f64,
                });
            }
            out.push(PartFigures {
                part: part.clone(),
                tasks: figures,
            });
        }
        out
    }
}
