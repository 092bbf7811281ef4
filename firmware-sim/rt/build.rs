//! Puts memory.x and device.x on the linker path and embeds the golden files of the data
//! folder (`$SVIN_FW_DATA`, default `weights/`) and their models, with the parity firmware's
//! build code (`../firmware/embed.rs`): all of them, or those named in `$SVIN_RT_MODELS`
//! (comma-separated).

#[path = "../firmware/embed.rs"]
mod embed;

fn main() {
    println!("cargo:rerun-if-env-changed=SVIN_RT_MODELS");
    let models = std::env::var("SVIN_RT_MODELS").ok();
    embed::run(&["memory.x", "device.x"], |name| {
        models
            .as_deref()
            .is_none_or(|m| m.split(',').any(|m| m.trim() == name))
    });
}
