//! One module per subcommand.

pub mod bench;
pub mod convert;
pub mod eval;
pub mod info;
pub mod phase;
pub mod train;
