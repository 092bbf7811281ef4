//! Puts memory.x on the linker path and generates `embedded.rs`, which embeds with
//! `include_bytes!` every golden file of the data folder and its model (`svin-fw-embed`,
//! shared with the real-time app `../rt`).

use svin_fw_embed as embed;

fn main() {
    embed::run(&["memory.x"], |_| true);
}
