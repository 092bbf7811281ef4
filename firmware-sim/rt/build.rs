//! Puts memory.x and device.x on the linker path and embeds the golden files of the data
//! folder (`$SVIN_FW_DATA`, default `weights/`) and their models, with the parity firmware's
//! build code (`svin-fw-embed`): all of them, or those named in `$SVIN_RT_MODELS`
//! (comma-separated).

use svin_fw_embed as embed;

fn main() {
    println!("cargo:rerun-if-env-changed=SVIN_RT_MODELS");
    let models = std::env::var("SVIN_RT_MODELS").ok();
    embed::run(&["memory.x", "device.x"], |name| {
        models
            .as_deref()
            .is_none_or(|m| m.split(',').any(|m| m.trim() == name))
    });
}
