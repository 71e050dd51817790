//! Motion core of PhaseMP: no machine learning here.
//!
//! * [`skeleton`] — joints, parents and rest offsets.
//! * [`motion`] — a clip: per-frame local translations and rotations.
//! * [`rotation`] — quaternion ⇄ 6D / axis-angle / Euler (any channel order),
//!   sign continuity, interpolation.
//! * [`fk`] — forward kinematics to global positions and rotations.
//! * [`heading`] — the facing direction (yaw) of a body from joint positions.
//! * [`mirror`] — left–right mirroring (training augmentation).
//! * [`blend`] — a blend of two motions, by global rotations.
//! * [`resample`] — change of frame rate.
//! * [`bvh`] — BVH reader and writer (any channel order and count, `.bvh.gz`).
//! * [`asf`] — ASF/AMC reader (CMU's own format, `.amc.gz`).
//! * [`formats`] — which files hold motion, and reading any of them.
//! * [`retarget`] — bone maps, presets, the canonical skeleton, retargeting.
//! * [`contacts`] — foot contact labels.
//! * [`dataset`] — split lists, clip loading with a binary cache, windows,
//!   normalisation statistics.
//!
//! Units: metres, seconds, radians. Y is up. Internally every length is in
//! metres; the BVH reader and writer convert from and to the file's unit.

pub mod asf;
pub mod blend;
pub mod bvh;
pub mod contacts;
pub mod dataset;
pub mod error;
pub mod fk;
pub mod formats;
pub mod heading;
pub mod keyed;
pub mod mirror;
pub mod motion;
pub mod resample;
pub mod retarget;
pub mod rotation;
pub mod skeleton;

pub use error::MotionError;
pub use motion::Motion;
pub use skeleton::{Joint, Skeleton};

pub use glam::{Quat, Vec3};
