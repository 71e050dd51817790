//! `phasemp bench`: speed benchmarks (`fit`: see `bench_fit`; `completion`: see `bench_completion`).
//!
//! `phasemp bench io` measures BVH parse throughput (one thread, text already
//! in memory) and the time to load a whole split from disk without the cache
//! (decompression, parsing and preprocessing on every core).

use std::io::Read;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use phasemp_motion::bvh::{self, ReadOptions};
use phasemp_motion::dataset::{self, LoadOptions};

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(clap::Subcommand)]
pub enum What {
    /// BVH parse throughput and full-split load time.
    Io {
        /// Data folder.
        #[arg(long, default_value = "../shared/data/bandai")]
        data: PathBuf,
        /// Split list (relative to the data folder unless absolute).
        #[arg(long, default_value = "train.txt")]
        list: PathBuf,
        /// Clips to use for the parse-throughput part.
        #[arg(long, default_value_t = 200)]
        parse_clips: usize,
    },
    /// Test-time optimisation: a 90-frame fit per task, kernels against burn
    /// autodiff, a long denoise, peak memory.
    Fit {
        /// A clip of at least 91 frames (any rig a preset knows).
        #[arg(long, default_value = "samples/bandai/dataset-1_walk_proud_001.bvh.gz")]
        clip: PathBuf,
        /// Runs per figure (the median is reported).
        #[arg(long, default_value_t = 5)]
        runs: usize,
        /// Frames of the long denoise.
        #[arg(long, default_value_t = 3000)]
        long_frames: usize,
        /// Stage-3 iterations per clip of every fit (default: the seed's 70).
        #[arg(long)]
        iterations: Option<usize>,
    },
    /// The completion network: one window, a batch, a long denoise, a training step, peak memory.
    Completion {
        /// A clip of at least 121 frames at 30 fps (any rig a preset knows).
        #[arg(long, default_value = "samples/bandai/dataset-1_walk_proud_001.bvh.gz")]
        clip: PathBuf,
        /// A network folder from `phasemp train completion` (default: the embedded one).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Runs per figure (the median is reported).
        #[arg(long, default_value_t = 5)]
        runs: usize,
        /// Frames of the long denoise.
        #[arg(long, default_value_t = 3000)]
        long_frames: usize,
    },
}

pub fn run(a: Args) -> Result<()> {
    match a.what {
        What::Io {
            data,
            list,
            parse_clips,
        } => io(data, list, parse_clips),
        What::Fit {
            clip,
            runs,
            long_frames,
            iterations,
        } => super::bench_fit::run(clip, runs.max(1), long_frames, iterations),
        What::Completion {
            clip,
            model,
            runs,
            long_frames,
        } => super::bench_completion::run(clip, model, runs.max(1), long_frames),
    }
}

fn io(data: PathBuf, list: PathBuf, parse_clips: usize) -> Result<()> {
    let list = if list.is_absolute() {
        list
    } else {
        data.join(list)
    };
    let entries = dataset::read_split(&list)?;
    let threads = rayon::current_num_threads();

    // 1. Parse throughput: decompress some clips into memory, then parse them on one thread.
    let mut texts = Vec::new();
    for rel in entries.iter().take(parse_clips) {
        let path = data.join(rel);
        let raw = std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?;
        let text = if raw.starts_with(&[0x1f, 0x8b]) {
            let mut s = Vec::new();
            flate2_read(&raw, &mut s)
                .with_context(|| format!("decompressing {}", path.display()))?;
            s
        } else {
            raw
        };
        texts.push(text);
    }
    let bytes: usize = texts.iter().map(|t| t.len()).sum();
    let opts = ReadOptions::default();
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t = Instant::now();
        for text in &texts {
            bvh::parse_bytes(text, &opts)?;
        }
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "parse: {} clips, {:.1} MB in {:.3} s on 1 thread = {:.1} MB/s (best of 3)",
        texts.len(),
        bytes as f64 / 1e6,
        best,
        bytes as f64 / 1e6 / best
    );

    // 2. Whole split from disk, no cache.
    let t = Instant::now();
    let clips = dataset::load_clips(
        &data,
        &list,
        &LoadOptions {
            cache_dir: None,
            ..LoadOptions::default()
        },
    )?;
    let load = t.elapsed().as_secs_f64();
    let frames: usize = clips.iter().map(|c| c.motion.frames()).sum();
    println!(
        "load: {} clips, {} frames from {} in {:.2} s on {} threads (no cache)",
        clips.len(),
        frames,
        list.display(),
        load,
        threads
    );
    Ok(())
}

fn flate2_read(raw: &[u8], out: &mut Vec<u8>) -> std::io::Result<usize> {
    flate2::read::MultiGzDecoder::new(raw).read_to_end(out)
}
