//! The errors of reading, transforming and writing geodata: each names the
//! file it is about, so a command can print it as its one-line message.

use std::path::PathBuf;

/// What went wrong with a geodata file.
#[derive(Debug, thiserror::Error)]
pub enum GeoError {
    /// GDAL could not open or read the file (missing, corrupt, truncated, unknown format).
    #[error("{}: cannot be read as a raster: {msg}", path.display())]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// GDAL's message.
        msg: String,
    },
    /// The raster states no coordinate reference system.
    #[error("{}: has no coordinate reference system (CRS); a terrain model needs one to place the route", path.display())]
    NoCrs {
        /// The file.
        path: PathBuf,
    },
    /// The raster states no geotransform (or a rotated one, which routes do not support).
    #[error("{}: {msg}", path.display())]
    BadGrid {
        /// The file.
        path: PathBuf,
        /// What is wrong with the grid.
        msg: String,
    },
    /// The raster is of another body than the one expected.
    #[error("{}: is a map of a body of radius {radius_m:.0} m, not {expected} (radius {expected_m:.0} m)", path.display())]
    WrongBody {
        /// The file.
        path: PathBuf,
        /// Semi-major axis of the file's CRS.
        radius_m: f64,
        /// Expected body name.
        expected: String,
        /// Expected radius.
        expected_m: f64,
    },
    /// A coordinate transform failed or a point is off the map.
    #[error("{}: {msg}", path.display())]
    Coordinates {
        /// The file.
        path: PathBuf,
        /// What failed.
        msg: String,
    },
    /// A traverse file is not GeoJSON or holds no drive.
    #[error("{}: {msg}", path.display())]
    Traverse {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        msg: String,
    },
    /// Writing an output failed.
    #[error("{}: cannot be written: {msg}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        msg: String,
    },
}

impl GeoError {
    /// [`GeoError::Unreadable`] from a GDAL error.
    pub(crate) fn unreadable(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        GeoError::Unreadable {
            path: path.to_path_buf(),
            msg: one_line(&e.to_string()),
        }
    }

    /// [`GeoError::Write`] from any error.
    pub(crate) fn write(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        GeoError::Write {
            path: path.to_path_buf(),
            msg: one_line(&e.to_string()),
        }
    }
}

/// GDAL messages can span lines; an error message is one line.
pub(crate) fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
