//! Helpers shared by the CLI's integration tests: run the built `phasemp`
//! binary and read what it printed.

use std::path::Path;
use std::process::{Command, Output};

/// Runs `phasemp args…`; `cache`, when given, is its clip cache (`PHASEMP_CACHE`).
pub fn phasemp(args: &[&str], cache: Option<&Path>) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_phasemp"));
    cmd.args(args);
    if let Some(dir) = cache {
        cmd.env("PHASEMP_CACHE", dir);
    }
    cmd.output().expect("phasemp runs")
}

/// stdout followed by stderr, as text.
pub fn text(out: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}
