//! Motion data sets: split lists, clip loading with a binary cache, windows
//! and normalisation statistics.
//!
//! A data set is a folder of BVH files (`.bvh` or `.bvh.gz`) and a list file
//! naming clips relative to it, one per line (BENCHMARKS.md).

mod cache;
mod clip;
mod loader;
mod split;
mod stats;
mod windows;

pub use cache::{default_cache_dir, CACHE_VERSION};
pub use clip::{fold_root_into_child, Clip, Labels};
pub use loader::{load_clips, LoadOptions};
pub use split::read_split;
pub use stats::FeatureStats;
pub use windows::{cut_windows, WindowRef};
