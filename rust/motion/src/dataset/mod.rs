//! Motion data sets: split lists, clip loading with a binary cache, windows
//! and normalisation statistics.
//!
//! A data set is a folder of motion files (`.bvh`, `.bvh.gz`, or ASF/AMC
//! takes `.amc`, `.amc.gz` with their `.asf`) and a list file naming clips
//! relative to it, one per line (BENCHMARKS.md).

mod cache;
mod clip;
mod conform;
mod loader;
mod prepare;
mod split;
mod stats;
mod windows;

pub use cache::{default_cache_dir, CACHE_VERSION};
pub use clip::{fold_root_into_child, Clip, Labels};
pub use conform::{Conform, DataManifest, MANIFEST_FILE, MODEL_FPS};
pub use loader::{load_clips, LoadOptions};
pub use prepare::{
    find_bvh_files, find_motion_files, group_of, is_bvh_name, prepare_folder, write_lists,
    PrepareOptions, Prepared, PreparedClip, Split,
};
pub use split::read_split;
pub use stats::FeatureStats;
pub use windows::{cut_windows, WindowRef};
