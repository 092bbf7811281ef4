//! The shipped workspace kinds: the flight configuration's RAM budget and the line rows the
//! golden runner and the shipped models need.
use core::mem::size_of;
use svin_ffi::kinds::*;

#[test]
fn flight_configuration_fits_its_ram_budget() {
    // docs/DESIGN.md section 7: the flight configuration fits 128 KiB with room for the stack.
    assert!(size_of::<TerrainQ16>() <= 128 * 1024);
}

#[test]
fn golden_runner_holds_the_terrain_kind() {
    assert_eq!(svin_golden::SHIPPED_LINES, TERRAIN_LINES);
}

#[test]
fn every_shipped_model_fits_its_kind() {
    let weights = concat!(env!("CARGO_MANIFEST_DIR"), "/../weights");
    for (name, grid_world) in [
        ("gridworld-svin", true),
        ("gridworld-vin", true),
        ("terrain-svin", false),
        ("terrain-vin", false),
    ] {
        let bytes = std::fs::read(format!("{weights}/{name}.svin")).unwrap();
        let model = svin_core::Model::parse(&bytes).unwrap();
        let capacity = if grid_world {
            GridWorldQ16::CAPACITY
        } else {
            TerrainQ16::CAPACITY
        };
        model.check_capacity(capacity).unwrap();
    }
}
