//! Trains the prior on Bandai `train.txt`, validating on `val.txt`: the same
//! library call as `phasemp train prior` (`phasemp_prior::driver::run`).
//!
//! ```text
//! cargo run --release -p phasemp-prior --example train -- \
//!     --data ../shared/data/bandai --out /tmp/prior-train [--no-phase] [--epochs 30] \
//!     [--sequences 16384] [--batch 256] [--lr 5e-4] [--seed 0] [--resume] [--max-epochs N] [--limit-clips N]
//! ```

use std::path::PathBuf;
use std::time::Instant;

use phasemp_prior::driver::{run, TrainRequest};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let flag = |name: &str| args.iter().any(|a| a == name);
    let parse = |name: &str| get(name).map(|v| v.parse::<f64>().unwrap_or_else(|_| panic!("{name}: not a number: {v}")));
    let mut req = TrainRequest::new(
        PathBuf::from(get("--data").unwrap_or_else(|| "../shared/data/bandai".into())),
        PathBuf::from(get("--out").unwrap_or_else(|| "/tmp/prior-train".into())),
    );
    let c = &mut req.config;
    if let Some(v) = parse("--epochs") {
        c.epochs = v as usize;
    }
    if let Some(v) = parse("--sequences") {
        c.sequences_per_epoch = v as usize;
    }
    if let Some(v) = parse("--batch") {
        c.batch_size = v as usize;
    }
    if let Some(v) = parse("--lr") {
        c.learning_rate = v;
    }
    if let Some(v) = parse("--seed") {
        c.seed = v as u64;
    }
    if let Some(v) = parse("--hidden") {
        c.model.hidden = v as usize;
    }
    req.no_phase = flag("--no-phase");
    req.resume = flag("--resume");
    req.max_epochs = parse("--max-epochs").map(|v| v as usize);
    req.limit_clips = parse("--limit-clips").map(|v| v as usize);
    req.command = format!(
        "phasemp train prior {}",
        args.iter().filter(|a| *a != "--resume").cloned().collect::<Vec<_>>().join(" ")
    );
    let started = Instant::now();
    let mut last = Instant::now();
    let result = run(&req, &mut |line| println!("{line}"), &mut |epoch, step, steps, loss| {
        if step == 0 || last.elapsed().as_secs_f64() > 60.0 {
            println!("  epoch {epoch} step {step}/{steps} loss {loss:.4} ({:.0}s)", started.elapsed().as_secs_f64());
            last = Instant::now();
        }
    });
    match result {
        Ok(r) => println!(
            "best epoch {}: val recon {:.4} (one-step {:.4}), kl {:.2}, contacts {:.3}; weights in {}",
            r.best_epoch,
            r.best_val.recon,
            r.best_val.recon_teacher,
            r.best_val.kl,
            r.best_val.contact_accuracy,
            r.best_dir.display()
        ),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
