//! Dataset file format: round trip, compact lossless encodings, corruption
//! and truncation detection with clear errors, validation on read and write.

use svin_worlds::dataset_file::load_dataset;
use svin_worlds::dataset_file::save_dataset;
use svin_worlds::dataset_file::{read_dataset_bytes, write_dataset_bytes, Encoding};
use svin_worlds::gridworld::{self, GridParams};
use svin_worlds::terrain::{self, TerrainDatasetParams};
use svin_worlds::Dataset;

fn grid() -> Dataset {
    let p = GridParams {
        maps: 4,
        demos_per_map: 6,
        ..Default::default()
    };
    gridworld::generate(&p, 3, &|| {})
}

fn terrain_ds() -> Dataset {
    let p = TerrainDatasetParams {
        tiles: 3,
        demos_per_tile: 2,
        size: 32,
        ..Default::default()
    };
    terrain::generate_dataset(&p, 3, &|| {})
}

fn bytes(ds: &Dataset) -> Vec<u8> {
    let mut v = Vec::new();
    write_dataset_bytes(ds, &mut v).unwrap();
    v
}

#[test]
fn round_trip_through_a_file() {
    let dir = tempfile::tempdir().unwrap();
    for (name, ds) in [("g.svds", grid()), ("t.svds", terrain_ds())] {
        let path = dir.path().join(name);
        save_dataset(&ds, &path).unwrap();
        let back = load_dataset(&path).unwrap();
        assert_eq!(back, ds, "{name}");
        // No temporary file is left behind.
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert!(
            left.iter().all(|n| !n.to_string_lossy().contains(".tmp")),
            "{left:?}"
        );
    }
}

#[test]
fn storage_is_compact_and_lossless() {
    let ds = terrain_ds();
    let n = 32 * 32;
    // Image 1 byte, elevation 2 bytes, cost 2 bytes per cell.
    let b = bytes(&ds);
    let maps_bytes = ds.maps.len() * n * 5;
    assert!(b.len() < maps_bytes + 4096, "{} bytes", b.len());
    assert_eq!(
        Encoding::best_for([&[0.0f32, 1.0, 128.0 / 255.0][..]].into_iter()),
        Encoding::U8Unit
    );
    assert_eq!(
        Encoding::best_for([&[1.0f32, f32::INFINITY][..]].into_iter()),
        Encoding::U16Inf256
    );
    // A value off every compact grid falls back to raw f32 and survives.
    let mut odd = grid();
    odd.maps[0].layers[40] = 0.123_456_79;
    let back = read_dataset_bytes(&bytes(&odd)).unwrap();
    assert_eq!(back.maps[0].layers[40], 0.123_456_79);
    assert_eq!(back, odd);
}

#[test]
fn truncation_is_detected_everywhere() {
    let b = bytes(&grid());
    let cuts = [
        0,
        5,
        8,
        15,
        20,
        21,
        100,
        b.len() / 2,
        b.len() - 5,
        b.len() - 1,
    ];
    for &cut in &cuts {
        let err = read_dataset_bytes(&b[..cut]).unwrap_err().to_string();
        assert!(
            err.contains("truncated") || err.contains("magic") || err.contains("corrupted"),
            "cut at {cut}: {err}"
        );
    }
}

#[test]
fn bit_flips_are_detected() {
    let b = bytes(&grid());
    let step = (b.len() / 97).max(1);
    for pos in (8..b.len()).step_by(step) {
        for bit in [0, 3, 7] {
            let mut c = b.clone();
            c[pos] ^= 1 << bit;
            assert!(
                read_dataset_bytes(&c).is_err(),
                "flip at byte {pos} bit {bit} accepted"
            );
        }
    }
    let mut c = b.clone();
    c[0] = b'X';
    assert!(read_dataset_bytes(&c)
        .unwrap_err()
        .to_string()
        .contains("magic"));
    let mut c = b.clone();
    c[8] = 9;
    assert!(read_dataset_bytes(&c)
        .unwrap_err()
        .to_string()
        .contains("version 9"));
    let mut c = b.clone();
    c.push(0);
    assert!(read_dataset_bytes(&c).is_err());
}

#[test]
fn errors_name_the_file_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.svds");
    let b = bytes(&grid());
    std::fs::write(&path, &b[..b.len() - 10]).unwrap();
    let msg = format!("{:#}", load_dataset(&path).unwrap_err());
    assert!(
        msg.contains("broken.svds") && msg.contains("truncated"),
        "{msg}"
    );
    assert!(!msg.contains('\n'));
    let missing = dir.path().join("missing.svds");
    let msg = format!("{:#}", load_dataset(&missing).unwrap_err());
    assert!(msg.contains("missing.svds"), "{msg}");
}

#[test]
fn invalid_datasets_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.svds");
    let mut ds = grid();
    // A path that jumps two cells.
    let d = &mut ds.train[0];
    let last = *d.path.last().unwrap();
    d.path.push((last.0, last.1 + 2));
    d.goal = (last.0, last.1 + 2);
    let msg = format!("{:#}", save_dataset(&ds, &path).unwrap_err());
    assert!(
        msg.contains("bad.svds") && msg.contains("train demo 0"),
        "{msg}"
    );
    assert!(!path.exists());
    // The same dataset written without validation is refused on read.
    let mut raw = Vec::new();
    write_dataset_bytes(&ds, &mut raw).unwrap();
    let msg = read_dataset_bytes(&raw).unwrap_err().to_string();
    assert!(
        msg.contains("not one move apart") || msg.contains("impassable"),
        "{msg}"
    );
    // Non-finite input layers.
    let mut ds = grid();
    ds.maps[1].layers[3] = f32::NAN;
    assert!(ds.validate().unwrap_err().contains("map 1"));
    // A path ending off the goal.
    let mut ds = grid();
    ds.test[0].goal = (0, 0);
    assert!(ds.validate().unwrap_err().contains("not at the goal"));
}

#[test]
fn unwritable_folder_is_a_clear_error() {
    // A missing folder is made; one that cannot be (a file is in the way, even for root)
    // is a one-line error naming the file.
    let ds = grid();
    let file = std::env::temp_dir().join(format!("svin-not-a-folder-{}", std::process::id()));
    std::fs::write(&file, b"x").unwrap();
    let path = file.join("x.svds");
    let msg = format!("{:#}", save_dataset(&ds, &path).unwrap_err());
    std::fs::remove_file(&file).unwrap();
    assert!(msg.contains("x.svds"), "{msg}");
    let dir = std::env::temp_dir().join(format!("svin-new-folder-{}", std::process::id()));
    save_dataset(&ds, &dir.join("y.svds")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn random_corruption_never_panics() {
    use rand::{Rng, SeedableRng};
    let b = bytes(&grid());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for _ in 0..300 {
        let mut c = b.clone();
        let cut = rng.random_range(0..=c.len());
        c.truncate(cut);
        for _ in 0..rng.random_range(0..4) {
            if !c.is_empty() {
                let i = rng.random_range(0..c.len());
                c[i] = rng.random();
            }
        }
        if c != b {
            assert!(read_dataset_bytes(&c).is_err());
        }
    }
    // Random header bytes after a valid prefix.
    for _ in 0..300 {
        let mut c = b[..20].to_vec();
        let n = rng.random_range(0..200);
        c.extend((0..n).map(|_| rng.random::<u8>()));
        assert!(read_dataset_bytes(&c).is_err());
    }
}
