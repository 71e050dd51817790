//! Embeds the shipped model when `model/completion.bpk`, `model/completion.json`
//! and `model/model_card.json` exist (sets `cfg(completion_shipped)`), so the
//! crate builds with or without it.

use std::path::Path;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(completion_shipped)");
    let files = ["completion.bpk", "completion.json", "model_card.json"];
    for file in files {
        println!("cargo::rerun-if-changed=model/{file}");
    }
    if files.iter().all(|f| Path::new("model").join(f).is_file()) {
        println!("cargo::rustc-cfg=completion_shipped");
    }
    println!("cargo::rerun-if-changed=model");
}
