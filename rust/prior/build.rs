//! Embeds the shipped models when `model/<name>/prior.bpk` and
//! `model/<name>/prior.json` exist (sets `cfg(prior_phase)` and
//! `cfg(prior_nophase)`), so the crate builds with or without them.

use std::path::Path;

fn main() {
    for name in ["phase", "nophase"] {
        println!("cargo::rustc-check-cfg=cfg(prior_{name})");
        for file in ["prior.bpk", "prior.json", "model_card.json"] {
            println!("cargo::rerun-if-changed=model/{name}/{file}");
        }
        let dir = Path::new("model").join(name);
        if dir.join("prior.bpk").is_file()
            && dir.join("prior.json").is_file()
            && dir.join("model_card.json").is_file()
        {
            println!("cargo::rustc-cfg=prior_{name}");
        }
    }
    println!("cargo::rerun-if-changed=model");
}
