//! BVH parsing throughput (MB/s of BVH text, single thread).
//!
//! * `bvh_parse/bandai`: the largest clip of `bandai/dataset-1` in the shared
//!   data folder (`../shared/data` beside the project root), decompressed to
//!   memory first; skipped when the data is not there.
//! * `bvh_parse/synthetic`: a generated 22-joint, 6-channel clip of 3,000 frames.
//!
//! Run with `cargo bench -p phasemp-motion --bench bvh_parse`; criterion prints
//! the throughput (`thrpt`, in MiB/s).

use std::hint::black_box;
use std::io::Read;
use std::path::PathBuf;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use phasemp_motion::bvh::{self, ReadOptions, WriteOptions};
use phasemp_motion::skeleton::Channel;
use phasemp_motion::{Joint, Motion, Quat, Skeleton, Vec3};

fn shared_data() -> Option<PathBuf> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    [root.join("../shared/data"), root.join("shared/data")]
        .into_iter()
        .find(|p| p.is_dir())
}

/// The text of the largest Bandai clip, decompressed.
fn bandai_text() -> Option<(String, String)> {
    let dir = shared_data()?.join("bandai/dataset-1");
    let best = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".bvh.gz"))
        .max_by_key(|e| e.metadata().map(|m| m.len()).unwrap_or(0))?;
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(best.path()).ok()?)
        .read_to_string(&mut text)
        .ok()?;
    Some((best.file_name().to_string_lossy().into_owned(), text))
}

/// A 22-joint chain-and-branches skeleton with Bandai's channel layout, moving
/// smoothly for `frames` frames, written as BVH text.
fn synthetic_text(frames: usize) -> String {
    use Channel::*;
    let ch = vec![
        Xposition, Yposition, Zposition, Zrotation, Xrotation, Yrotation,
    ];
    let joints: Vec<Joint> = (0..22)
        .map(|i| Joint {
            name: format!("joint_{i}"),
            parent: match i {
                0 => None,
                1..=5 => Some(i - 1),
                6 | 10 => Some(3),
                14 | 18 => Some(1),
                _ => Some(i - 1),
            },
            offset: Vec3::new(0.1 + 0.01 * i as f32, 0.05, -0.02),
            channels: ch.clone(),
            end_site: matches!(i, 5 | 9 | 13 | 17 | 21).then_some(Vec3::new(0.0, 0.1, 0.0)),
        })
        .collect();
    let skel = Arc::new(Skeleton::new(joints).unwrap());
    let n = skel.len();
    let mut translations = Vec::with_capacity(frames * n);
    let mut rotations = Vec::with_capacity(frames * n);
    for f in 0..frames {
        let t = f as f32 / 30.0;
        for (j, joint) in skel.joints.iter().enumerate() {
            let k = j as f32;
            translations
                .push(joint.offset + Vec3::new((t + k).sin(), 0.1 * (2.0 * t).cos(), t * 0.5));
            rotations.push(Quat::from_euler(
                glam::EulerRot::ZXY,
                (t * 1.3 + k).sin() * 1.5,
                (t * 0.7 - k).cos(),
                t * 0.9 + k,
            ));
        }
    }
    let m = Motion::new(skel, 30.0, translations, rotations).unwrap();
    bvh::write_string(&m, &WriteOptions::default())
}

fn bench(c: &mut Criterion) {
    let opts = ReadOptions::default();
    let mut g = c.benchmark_group("bvh_parse");
    g.sample_size(20)
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(4));

    match bandai_text() {
        Some((name, text)) => {
            eprintln!("bandai clip: {name}, {} bytes", text.len());
            g.throughput(Throughput::Bytes(text.len() as u64));
            g.bench_function("bandai", |b| {
                b.iter(|| bvh::parse(black_box(&text), &opts).unwrap())
            });
        }
        None => eprintln!("bvh_parse/bandai skipped: no ../shared/data/bandai"),
    }

    let text = synthetic_text(3000);
    eprintln!("synthetic clip: {} bytes", text.len());
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.bench_function("synthetic", |b| {
        b.iter(|| bvh::parse(black_box(&text), &opts).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
