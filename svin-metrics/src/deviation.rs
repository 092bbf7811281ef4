//! How far a planner's route strays from a demonstration: the mean, over the
//! demonstration's cells, of the ground distance to the nearest route cell.
//! Zero when the route passes through every demonstrated cell; a route that
//! failed counts with the cells it reached.

use svin_worlds::Dataset;

/// Ground size of one cell of `data` (metres), by the units of its layers
/// ([`svin_worlds::units::input_units`]); 1 on an abstract grid (grid world),
/// whose deviations are then in cells.
pub fn cell_size_m(data: &Dataset) -> f64 {
    let c = svin_worlds::units::input_units(&data.meta.map_channels).cell_size_m as f64;
    if c > 0.0 {
        c
    } else {
        1.0
    }
}

/// Mean over `demo` cells of the distance (cells times `cell_m`) to the nearest
/// cell of `route`; NaN for an empty demo or route.
pub fn mean_deviation(demo: &[(u16, u16)], route: &[(usize, usize)], cell_m: f64) -> f64 {
    if demo.is_empty() || route.is_empty() {
        return f64::NAN;
    }
    let sum: f64 = demo
        .iter()
        .map(|&(r, c)| {
            route
                .iter()
                .map(|&(rr, cc)| (r as f64 - rr as f64).hypot(c as f64 - cc as f64))
                .fold(f64::INFINITY, f64::min)
        })
        .sum();
    sum / demo.len() as f64 * cell_m
}

#[cfg(test)]
mod tests {
    use super::mean_deviation;

    #[test]
    fn deviation_is_the_mean_nearest_distance() {
        let demo = [(0u16, 0u16), (0, 1), (0, 2)];
        assert_eq!(mean_deviation(&demo, &[(0, 0), (0, 1), (0, 2)], 1.0), 0.0);
        // A route one row off: every demo cell is 1 cell away; 2 m cells.
        assert_eq!(mean_deviation(&demo, &[(1, 0), (1, 1), (1, 2)], 2.0), 2.0);
        // A route that stopped at the start: 0, 1 and 2 cells.
        assert_eq!(mean_deviation(&demo, &[(0, 0)], 1.0), 1.0);
        assert!(mean_deviation(&demo, &[], 1.0).is_nan());
    }
}
