//! One module per subcommand.

pub mod batch;
pub mod bench;
pub mod bench_completion;
pub mod bench_fit;
pub mod convert;
pub mod data;
pub mod denoise;
pub mod eval;
pub mod fit_io;
pub mod inbetween;
pub mod info;
pub mod observed;
pub mod phase;
pub mod train;
