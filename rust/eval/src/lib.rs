//! The benchmark protocols of `BENCHMARKS.md`.
//!
//! * [`task`] — what a method is given ([`task::Observation`]) and returns
//!   ([`task::Prediction`]); the [`task::Method`] trait every method implements.
//! * [`camera`] — the pinhole camera of the `video` task.
//! * [`window`] — window normalisation (heading and XZ origin).
//! * [`corruption`] — seeded noise, spikes, masks and 2D projection.
//! * [`metrics`] — MPJPE, L2P, L2Q, NPSS, accel error, jitter, foot skating,
//!   PA-MPJPE, root trajectory error.
//! * [`baselines`] — the classical methods: zerovel, interp, bezier, noisy,
//!   butterworth, savgol, linear.
//! * [`protocol`] — the six tasks, their variants and the runner.
//! * [`report`] — the table, `--json` and `--dump` output.

pub mod baselines;
pub mod camera;
pub mod corruption;
pub mod error;
pub mod metrics;
pub mod protocol;
pub mod report;
pub mod task;
pub mod window;

pub use error::EvalError;
