//! Embeds the shipped model when `model/pae.bpk` and `model/pae.json` exist
//! (sets `cfg(pae_embedded)`, and `cfg(pae_card)` when `model/model_card.json`
//! exists too), so the crate builds with or without them.

use std::path::Path;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(pae_embedded)");
    println!("cargo::rustc-check-cfg=cfg(pae_card)");
    println!("cargo::rerun-if-changed=model/model_card.json");
    println!("cargo::rerun-if-changed=model/pae.bpk");
    println!("cargo::rerun-if-changed=model/pae.json");
    println!("cargo::rerun-if-changed=model");
    if Path::new("model/pae.bpk").is_file() && Path::new("model/pae.json").is_file() {
        println!("cargo::rustc-cfg=pae_embedded");
        if Path::new("model/model_card.json").is_file() {
            println!("cargo::rustc-cfg=pae_card");
        }
    }
}
