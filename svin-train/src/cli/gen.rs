//! `svin-train gen`: seeded dataset generation and VIN `.npz` import.

use super::names;
use super::outputs;
use anyhow::{bail, Context};
use std::path::PathBuf;
use std::time::Instant;
use svin_core::model::MapChannel;
use svin_host::progress::Progress;
use svin_worlds::planner::TieRule;
use svin_worlds::{gridworld, terrain, Dataset};

/// Which generator to run.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// 32x32 random rectangular obstacles with a border (the paper's grid world).
    Gridworld,
    /// 64x64 Mars-like terrain tiles: orbital image + elevation, hidden traversal-time cost.
    Terrain,
    /// One large terrain world (default 256x256) as .npy files in the --out folder:
    /// layers.npy (2 x H x W: image 0..1, elevation in metres, as `plan --map` reads them),
    /// cost.npy (inf = impassable), image.npy, elevation_m.npy, class.npy, rocks.npy,
    /// slope_deg.npy, and world.png.
    World,
    /// One large terrain world (default 512x512) as a single .npy file (--out),
    /// the input of `plan --global`: 2 x H x W float32, orbital image (0..1),
    /// then ABSOLUTE elevation in metres. Same world as `world` with the same
    /// --seed and --size.
    TerrainWorld,
    /// A rover's real drives as demonstrations (--dem, --traverse, optional --image):
    /// one model-sized tile (--tile) per drive on the DTM, the drive its demonstration;
    /// every drive in the test split unless --test-fraction says otherwise.
    Drives,
}

/// Options of `svin-train gen`.
///
/// Every item (map or tile) draws from its own ChaCha8 stream seeded by
/// (seed, item index), so the same seed writes the same bytes whatever the
/// number of threads. The file is written to a temporary file and renamed. An output
/// that already exists is refused unless `--force`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:\n  \
    svin-train gen gridworld --seed 1 --out data/grid.svds            # 1000 maps x 50 demos\n  \
    svin-train gen terrain --seed 1 --tiles 500 --out data/t500.svds  # small terrain set\n  \
    svin-train gen terrain-world --size 4096 --seed 1 --out world.npy # for plan --global\n  \
    svin-train gen terrain-world --size 20000 --height 6000 --out w.tif # DTM + w.image.tif for route\n  \
    svin-train gen drives --dem dtm.tif --image ortho.tif --traverse drives.geojson --out d.svds\n  \
    svin-train gen --import-npz gridworld_8x8.npz --out data/vin8.svds")]
pub struct Args {
    /// Generator: `gridworld`, `terrain`, `world`, `terrain-world` or `drives` (omit with
    /// --import-npz).
    #[arg(value_enum, required_unless_present = "import_npz")]
    pub kind: Option<Kind>,
    /// Seed of the whole dataset.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output dataset file (`.svds`), folder for `world`, `.npy` file for `terrain-world`.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace an existing --out (and --export-npz) file, or the files of an earlier
    /// `world` in the --out folder.
    #[arg(long)]
    pub force: bool,
    /// No progress.
    #[arg(long)]
    pub quiet: bool,
    /// Grid world: number of maps [default: 1000].
    #[arg(long)]
    pub maps: Option<usize>,
    /// Terrain: number of tiles [default: 9000].
    #[arg(long)]
    pub tiles: Option<usize>,
    /// Demonstrations (start, goal pairs) per map or tile [default: 50 grid world, 6 terrain].
    #[arg(long, alias = "demos-per-tile")]
    pub demos_per_map: Option<usize>,
    /// Grid side in cells [default: 32 grid world, 64 terrain, 256 world].
    #[arg(long)]
    pub size: Option<usize>,
    /// terrain-world with a GeoTIFF --out: rows (--size is then the columns) [default: --size].
    #[arg(long)]
    pub height: Option<usize>,
    /// Share of maps/tiles held out for the test split [default: 0.1; drives: 1, all].
    #[arg(long)]
    pub test_fraction: Option<f64>,
    /// Terrain, drives: omit the elevation layer (the learner then sees only the image).
    #[arg(long)]
    pub no_elevation: bool,
    /// Terrain, drives: omit the image layer (the learner then sees only the elevation).
    #[arg(long, conflicts_with = "no_elevation")]
    pub no_image: bool,
    /// Drives: the DTM (GeoTIFF, PDS3 .IMG or any raster GDAL reads, with a CRS),
    /// resampled to the terrain models' 1 m cells when it has others.
    #[arg(long, value_name = "DTM")]
    pub dem: Option<PathBuf>,
    /// Drives: the orthoimage covering the DTM (a hillshade stands in without it).
    #[arg(long, value_name = "ORTHO")]
    pub image: Option<PathBuf>,
    /// Drives: the traverse file (GeoJSON; each LineString or MultiLineString one drive).
    #[arg(long, value_name = "T.geojson")]
    pub traverse: Option<PathBuf>,
    /// Drives: the traverse's coordinates, `lonlat` (degrees on the map's body, as
    /// MMGIS traverse files) or `map` (the DTM CRS's easting, northing).
    #[arg(long, value_enum, default_value = "lonlat")]
    pub coords: super::route_input::Coords,
    /// Drives: cross-validation, fold K/N (e.g. 0/4) in the test split and the other
    /// folds in train (drives dealt to folds round a shuffle seeded by --seed).
    #[arg(long, value_name = "K/N")]
    pub fold: Option<String>,
    /// Drives: tile side in cells [default: 64, the terrain models' grid].
    #[arg(long)]
    pub tile: Option<usize>,
    /// Terrain: an imperfect expert. Each demonstration is planned on the cost
    /// times exp(SIGMA * n), n a smooth noise field of its own (about -1..1), so
    /// demonstrations are near-optimal, not exact minima; metrics still score
    /// rollouts on the true cost [default: 0, the exact expert].
    #[arg(long, value_name = "SIGMA")]
    pub expert_noise: Option<f32>,
    /// Terrain: wavelength in cells of the expert's misjudgement (--expert-noise).
    #[arg(long, value_name = "CELLS", default_value_t = 8.0)]
    pub expert_noise_scale: f32,
    /// Use the paper's plain kernel l_a = 1 for every action instead of sqrt(2) diagonals.
    #[arg(long)]
    pub unit_steps: bool,
    /// Grid world: how the expert chooses among several optimal actions: `lowest`
    /// index, `random` (uniform, seeded by --seed), or `dijkstra` (the successor the
    /// reverse Dijkstra search settled first, like the public VIN generator's expert)
    /// [default: dijkstra; why: svin-worlds/README.md].
    #[arg(long, value_parser = names::parser::<TieRule>(TieRule::NAMES))]
    pub ties: Option<TieRule>,
    /// Import a VIN grid-world `.npz` (arr_0..arr_7) instead of generating.
    #[arg(long, conflicts_with = "kind")]
    pub import_npz: Option<PathBuf>,
    /// Also write the grid-world dataset in VIN's .npz layout (for VIN reference code).
    #[arg(long)]
    pub export_npz: Option<PathBuf>,
}

/// The files `gen world` writes into its --out folder.
const WORLD_FILES: [&str; 8] = [
    "layers.npy",
    "cost.npy",
    "image.npy",
    "elevation_m.npy",
    "rocks.npy",
    "slope_deg.npy",
    "class.npy",
    "world.png",
];

/// Refuses (unless --force) the outputs of this call that exist.
fn check_outputs(args: &Args) -> anyhow::Result<()> {
    if args.kind == Some(Kind::World) {
        return outputs::check_new_in_dir(&args.out, &WORLD_FILES, "--out", args.force);
    }
    outputs::check_new_file(&args.out, "--out", args.force)?;
    if args.kind == Some(Kind::TerrainWorld) && super::gen_world_tif::is_geotiff(&args.out) {
        let img = super::gen_world_tif::image_path(&args.out);
        outputs::check_new_file(&img, "--out", args.force)?;
    }
    if let Some(npz) = &args.export_npz {
        outputs::check_new_file(npz, "--export-npz", args.force)?;
    }
    Ok(())
}

fn summary(ds: &Dataset) -> String {
    format!(
        "{} maps {}x{}, {} train demos ({} labels), {} test demos ({} labels)",
        ds.maps.len(),
        ds.meta.height,
        ds.meta.width,
        ds.train.len(),
        Dataset::label_count(&ds.train),
        ds.test.len(),
        Dataset::label_count(&ds.test)
    )
}

/// Runs `svin-train gen`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let drives = args.kind == Some(Kind::Drives);
    let test_fraction = args.test_fraction.unwrap_or(if drives { 1.0 } else { 0.1 });
    let ok = (0.0..1.0).contains(&test_fraction) || (drives && test_fraction == 1.0);
    if !ok {
        bail!("--test-fraction must be in [0, 1) (drives: [0, 1]), got {test_fraction}");
    }
    let drive_opts = args.dem.is_some() || args.traverse.is_some() || args.image.is_some();
    if drive_opts != drives || ((args.tile.is_some() || args.fold.is_some()) && !drives) {
        bail!("--dem, --image, --traverse, --tile and --fold are the options of gen drives (and it needs --dem and --traverse)");
    }
    let steps = if args.unit_steps {
        [1.0f32; 9]
    } else {
        svin_worlds::DEFAULT_STEP_WEIGHTS
    };
    if args.ties.is_some() && args.kind != Some(Kind::Gridworld) {
        bail!("--ties is a grid-world option");
    }
    check_outputs(&args)?;
    if args.kind == Some(Kind::World) {
        return gen_world(&args);
    }
    if args.kind == Some(Kind::TerrainWorld) {
        return gen_terrain_world(&args);
    }
    let mut drives_line = None;
    let ds = if drives {
        let mut channels = vec![MapChannel::OrbitalImage, MapChannel::Elevation];
        channels.retain(|&c| {
            !(args.no_image && c == MapChannel::OrbitalImage
                || args.no_elevation && c == MapChannel::Elevation)
        });
        let d = super::gen_drives::build(&super::gen_drives::input_of(
            &args,
            channels,
            test_fraction,
        )?)?;
        drives_line = Some(d.summary());
        d.dataset
    } else if let Some(npz) = &args.import_npz {
        svin_worlds::vin::import_npz(npz)?
    } else {
        let kind = args.kind.context("give a generator kind or --import-npz")?;
        generate(&args, kind, steps, test_fraction)?
    };
    if let Some(line) = drives_line {
        eprintln!("gen drives: {line}");
    }
    svin_worlds::dataset_file::save_dataset(&ds, &args.out)?;
    if let Some(npz) = &args.export_npz {
        svin_worlds::vin::export_npz(&ds, npz)?;
        eprintln!("wrote {}", npz.display());
    }
    let bytes = std::fs::metadata(&args.out).map(|m| m.len()).unwrap_or(0);
    eprintln!(
        "wrote {}: {}; {:.1} MB in {:.1} s",
        args.out.display(),
        summary(&ds),
        bytes as f64 / 1e6,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The dataset of a grid-world or terrain `gen` (`World` is [`gen_world`]'s).
fn generate(
    args: &Args,
    kind: Kind,
    steps: [f32; 9],
    test_fraction: f64,
) -> anyhow::Result<svin_worlds::Dataset> {
    Ok(match kind {
        Kind::Gridworld => {
            if args.tiles.is_some()
                || args.no_elevation
                || args.no_image
                || args.expert_noise.is_some()
            {
                bail!(
                    "--tiles, --no-elevation, --no-image and --expert-noise are terrain options; use --maps for the grid world"
                );
            }
            let p = gridworld::GridParams {
                maps: args.maps.unwrap_or(1000),
                demos_per_map: args.demos_per_map.unwrap_or(50),
                size: args.size.unwrap_or(32),
                test_fraction,
                step_weights: steps,
                ties: args.ties.unwrap_or(gridworld::DEFAULT_TIE_RULE),
                ..Default::default()
            };
            if p.size < 8 || p.maps == 0 || p.demos_per_map == 0 {
                bail!("need --size >= 8, --maps >= 1 and --demos-per-map >= 1");
            }
            let pb = Progress::new("gen: grid-world map", p.maps as u64, args.quiet);
            let ds = gridworld::generate(&p, args.seed, &|| pb.inc(1));
            pb.finish();
            ds
        }
        Kind::World | Kind::TerrainWorld | Kind::Drives => {
            bail!("a world is map layers, not a dataset: see gen world --help")
        }
        Kind::Terrain => {
            if args.maps.is_some() {
                bail!("--maps is a grid-world option; use --tiles for terrain");
            }
            let p = terrain::TerrainDatasetParams {
                tiles: args.tiles.unwrap_or(9000),
                demos_per_tile: args.demos_per_map.unwrap_or(6),
                size: args.size.unwrap_or(64),
                test_fraction,
                image_layer: !args.no_image,
                elevation_layer: !args.no_elevation,
                step_weights: steps,
                expert_noise: terrain::ExpertNoise {
                    sigma: args.expert_noise.unwrap_or(0.0),
                    scale: args.expert_noise_scale,
                },
                ..Default::default()
            };
            let noise = p.expert_noise;
            let noise_ok =
                (0.0..=4.0).contains(&noise.sigma) && noise.scale.is_finite() && noise.scale >= 1.0;
            if !noise_ok {
                bail!(
                    "need --expert-noise in [0, 4] and --expert-noise-scale >= 1 (got {} and {})",
                    noise.sigma,
                    noise.scale
                );
            }
            if p.size < 16 || p.tiles == 0 || p.demos_per_tile == 0 {
                bail!("need --size >= 16, --tiles >= 1 and --demos-per-map >= 1");
            }
            let pb = Progress::new("gen: terrain tile", p.tiles as u64, args.quiet);
            let ds = terrain::generate_dataset(&p, args.seed, &|| pb.inc(1));
            pb.finish();
            ds
        }
    })
}

fn gen_world(args: &Args) -> anyhow::Result<()> {
    use svin_worlds::npy::{write_layers_f32, write_map_f32, write_map_u8};
    let size = args.size.unwrap_or(256);
    if !(16..=8192).contains(&size) {
        bail!("--size must be in 16..=8192 for a world, got {size}");
    }
    let dir = &args.out;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut rng = gridworld::item_rng(args.seed, 0);
    let w = terrain::generate_world(size, size, &terrain::TerrainParams::default(), &mut rng);
    let chans = [MapChannel::OrbitalImage, MapChannel::Elevation];
    // Physical units (image 0..1, absolute elevation in metres), as `plan --map` reads them.
    let layers = svin_host::global::WorldLayers::from_terrain(&w, &chans).data;
    write_layers_f32(&dir.join("layers.npy"), 2, size, size, &layers)?;
    write_map_f32(&dir.join("cost.npy"), size, size, &w.cost)?;
    write_map_f32(&dir.join("image.npy"), size, size, &w.image)?;
    write_map_f32(&dir.join("elevation_m.npy"), size, size, &w.elevation)?;
    write_map_f32(&dir.join("rocks.npy"), size, size, &w.rocks)?;
    write_map_f32(&dir.join("slope_deg.npy"), size, size, &w.slope_deg)?;
    let class: Vec<u8> = w.class.iter().map(|&c| c as u8).collect();
    write_map_u8(&dir.join("class.npy"), size, size, &class)?;
    svin_figures::render_world(
        &dir.join("world.png"),
        &w,
        &format!("terrain world, seed {}, {size}x{size}", args.seed),
    )?;
    eprintln!("wrote {}: layers.npy, cost.npy, image.npy, elevation_m.npy, rocks.npy, slope_deg.npy, class.npy, world.png", dir.display());
    Ok(())
}

/// `gen terrain-world`: the world of `gen world` (same seed, same size, same
/// stream) as one C x H x W file of the terrain models' layers with absolute
/// elevation, for `plan --global`, or with `--out X.tif` as a georeferenced
/// DTM and orthoimage for `route` ([`super::gen_world_tif`]). Same seed, same bytes.
fn gen_terrain_world(args: &Args) -> anyhow::Result<()> {
    use super::gen_world_tif::{image_path, is_geotiff, write_world_geotiff};
    use svin_host::global::WorldLayers;
    let t0 = Instant::now();
    let tif = is_geotiff(&args.out);
    let width = args.size.unwrap_or(512);
    let height = args.height.unwrap_or(width);
    let max = if tif { 32768 } else { 8192 };
    for (name, v) in [("--size", width), ("--height", height)] {
        if !(16..=max).contains(&v) {
            bail!("{name} must be in 16..={max} for a world, got {v}");
        }
    }
    if !tif && height != width {
        bail!("--height needs a GeoTIFF --out (X.tif); the .npy world is square");
    }
    let mut rng = gridworld::item_rng(args.seed, 0);
    let w = terrain::generate_world(height, width, &terrain::TerrainParams::default(), &mut rng);
    if tif {
        write_world_geotiff(&args.out, &w)?;
        eprintln!(
            "wrote {} (DTM, m) and {} (image 0..1): {height}x{width} terrain world, seed {}, {:.1} s",
            args.out.display(),
            image_path(&args.out).display(),
            args.seed,
            t0.elapsed().as_secs_f64()
        );
        return Ok(());
    }
    let chans = [MapChannel::OrbitalImage, MapChannel::Elevation];
    let layers = WorldLayers::from_terrain(&w, &chans);
    drop(w);
    svin_worlds::npy::write_layers_f32(&args.out, 2, width, width, &layers.data)?;
    eprintln!(
        "wrote {}: {width}x{width} terrain world (image, elevation in m), seed {}, {:.1} s",
        args.out.display(),
        args.seed,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
