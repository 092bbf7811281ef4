//! `svin-lab stats`: the input statistics of datasets' maps side by side, to
//! see whether a model trained on one (synthetic terrain) meets inputs like
//! those of another (real drives' tiles, `svin-train gen drives`): the image
//! layer's histogram, mean and in-tile spread; the slope (Horn's method on the
//! elevation layer in metres, the models' cell size); the roughness (RMS of
//! the elevation minus its 3x3 mean, metres); the relief of a tile; and the
//! slope under the demonstrations' cells.

use anyhow::{ensure, Result};
use serde::Serialize;
use std::path::PathBuf;
use svin_core::model::MapChannel;
use svin_metrics::baselines::map_dtm;
use svin_worlds::dataset_file::load_dataset;
use svin_worlds::Dataset;

/// Options of `svin-lab stats`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A dataset (`.svds`); repeat to compare several.
    #[arg(long = "dataset", required = true)]
    pub datasets: Vec<PathBuf>,
    /// Maps per dataset, evenly spaced (0 = all).
    #[arg(long, default_value_t = 500)]
    pub maps: usize,
    /// One JSON line per dataset instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Image histogram bins over 0..1.
const BINS: usize = 10;

/// The statistics of one dataset's maps.
#[derive(Serialize, Debug, Clone, PartialEq)]
pub struct MapStats {
    /// The dataset.
    pub dataset: String,
    /// Maps measured.
    pub maps: usize,
    /// Share of image cells per tenth of 0..1 (empty without an image layer).
    pub image_histogram: Vec<f64>,
    /// Mean image value.
    pub image_mean: f64,
    /// Mean over maps of the image's standard deviation within the map.
    pub image_std_in_map: f64,
    /// Mean slope (degrees).
    pub slope_mean_deg: f64,
    /// Median slope.
    pub slope_median_deg: f64,
    /// 95th percentile of the slope.
    pub slope_p95_deg: f64,
    /// RMS of elevation minus its 3x3 mean (m).
    pub roughness_rms_m: f64,
    /// Median over maps of max - min elevation (m).
    pub relief_median_m: f64,
    /// Mean slope of the demonstrations' cells (degrees), both splits.
    pub demo_slope_mean_deg: f64,
}

fn quantile(sorted: &[f32], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((q * (sorted.len() - 1) as f64).round() as usize).min(sorted.len() - 1)] as f64
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

/// The statistics of `data`'s maps `picked`.
pub fn map_stats(data: &Dataset, name: String, picked: &[usize]) -> Result<MapStats> {
    let chans = &data.meta.map_channels;
    let (h, w) = (data.meta.height, data.meta.width);
    let n = h * w;
    let img = chans.iter().position(|&c| c == MapChannel::OrbitalImage);
    let elev = chans.iter().position(|&c| c == MapChannel::Elevation);
    let units = svin_worlds::units::input_units(chans);
    ensure!(
        elev.is_none() || units.cell_size_m > 0.0,
        "{name}: an elevation layer without a cell size"
    );
    let (mut hist, mut img_sum, mut img_n, mut img_std) = (vec![0usize; BINS], 0.0, 0usize, vec![]);
    let (mut slopes, mut rough2, mut relief, mut demo_slope) = (vec![], vec![], vec![], vec![]);
    let mut slope_of = vec![None; data.maps.len()];
    for &m in picked {
        let map = &data.maps[m];
        if let Some(i) = img {
            let v = map.layer(i, h, w);
            for &x in v {
                hist[((x.clamp(0.0, 1.0) * BINS as f32) as usize).min(BINS - 1)] += 1;
            }
            let mu = mean(v.iter().map(|&x| x as f64));
            img_sum += mu * n as f64;
            img_n += n;
            img_std.push(mean(v.iter().map(|&x| (x as f64 - mu).powi(2))).sqrt());
        }
        if let Some(dtm) = map_dtm(data, map) {
            let z = &dtm.elevation;
            let (lo, hi) = z
                .iter()
                .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
            relief.push(hi - lo);
            for r in 1..h - 1 {
                for c in 1..w - 1 {
                    let m3 = (0..9)
                        .map(|k| z[(r + k / 3 - 1) * w + c + k % 3 - 1] as f64)
                        .sum::<f64>()
                        / 9.0;
                    rough2.push((z[r * w + c] as f64 - m3).powi(2));
                }
            }
            let s = dtm.slope_deg();
            slopes.extend_from_slice(&s);
            slope_of[m] = Some(s);
        }
    }
    for d in data.train.iter().chain(&data.test) {
        if let Some(s) = &slope_of[d.map] {
            demo_slope.extend(
                d.path
                    .iter()
                    .map(|&(r, c)| s[r as usize * w + c as usize] as f64),
            );
        }
    }
    slopes.sort_by(f32::total_cmp);
    relief.sort_by(f32::total_cmp);
    let total: usize = hist.iter().sum();
    Ok(MapStats {
        dataset: name,
        maps: picked.len(),
        image_histogram: hist
            .iter()
            .filter(|_| total > 0)
            .map(|&k| k as f64 / total as f64)
            .collect(),
        image_mean: img_sum / img_n.max(1) as f64,
        image_std_in_map: mean(img_std.into_iter()),
        slope_mean_deg: mean(slopes.iter().map(|&s| s as f64)),
        slope_median_deg: quantile(&slopes, 0.5),
        slope_p95_deg: quantile(&slopes, 0.95),
        roughness_rms_m: mean(rough2.into_iter()).sqrt(),
        relief_median_m: quantile(&relief, 0.5),
        demo_slope_mean_deg: mean(demo_slope.into_iter()),
    })
}

/// Runs `svin-lab stats`.
pub fn run(args: Args) -> Result<()> {
    let mut rows = Vec::new();
    for p in &args.datasets {
        let data = load_dataset(p)?;
        let m = data.maps.len();
        let k = if args.maps == 0 { m } else { args.maps.min(m) };
        let picked: Vec<usize> = (0..k).map(|i| i * m / k.max(1)).collect();
        rows.push(map_stats(&data, p.display().to_string(), &picked)?);
    }
    if args.json {
        for r in &rows {
            println!("{}", serde_json::to_string(r)?);
        }
        return Ok(());
    }
    println!(
        "{:<28} {:>5} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}",
        "dataset", "maps", "img", "img sd", "slope", "median", "p95", "rough", "relief", "demo sl"
    );
    for r in &rows {
        let name = std::path::Path::new(&r.dataset)
            .file_name()
            .map_or(r.dataset.clone(), |f| f.to_string_lossy().into());
        println!(
            "{name:<28} {:>5} {:>6.3} {:>7.3} {:>7.2} {:>7.2} {:>7.2} {:>7.3} {:>7.2} {:>7.2}",
            r.maps,
            r.image_mean,
            r.image_std_in_map,
            r.slope_mean_deg,
            r.slope_median_deg,
            r.slope_p95_deg,
            r.roughness_rms_m,
            r.relief_median_m,
            r.demo_slope_mean_deg
        );
        let hist: Vec<String> = r
            .image_histogram
            .iter()
            .map(|v| format!("{:.3}", v))
            .collect();
        println!("  image histogram (tenths of 0..1): {}", hist.join(" "));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use svin_worlds::Demo;

    #[test]
    fn a_plane_has_its_slope_and_no_roughness() {
        let n = 8;
        let tan = 10f32.to_radians().tan();
        // Elevation layer in units of 10 m: a plane rising `tan` m per 1 m cell eastward.
        let mut layers = vec![0.25f32; n * n];
        layers.extend((0..n * n).map(|i| (i % n) as f32 * tan / 10.0));
        let demo = Demo::from_cells(0, (3, 4), &[(3, 2), (3, 3), (3, 4)]);
        let ds = Dataset::one_terrain_map(n, n, layers, vec![demo]);
        let s = map_stats(&ds, "t".into(), &[0]).unwrap();
        assert!((s.slope_median_deg - 10.0).abs() < 0.01, "{s:?}");
        assert!(s.roughness_rms_m < 1e-4 && (s.demo_slope_mean_deg - 10.0).abs() < 0.01);
        assert_eq!(s.image_histogram[2], 1.0);
        assert!((s.relief_median_m - 7.0 * tan as f64).abs() < 1e-4);
    }
}
