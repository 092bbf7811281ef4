//! Puts memory.x and device.x on the linker path and embeds the golden files of the models
//! named in `$SVIN_RT_MODELS` (comma-separated; default `terrain-svin`), with the shared
//! build code of the parity firmware (`../firmware/embed.rs`).

#[path = "../firmware/embed.rs"]
mod embed;

fn main() {
    println!("cargo:rerun-if-env-changed=SVIN_RT_MODELS");
    let models = std::env::var("SVIN_RT_MODELS").unwrap_or_else(|_| "terrain-svin".into());
    embed::run(&["memory.x", "device.x"], |name| {
        models.split(',').any(|m| m.trim() == name)
    });
}
