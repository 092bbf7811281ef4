//! Figure style: the embedded font, colour maps, path colours and map-channel titles.

use plotters::prelude::*;
use std::sync::Once;
use svin_core::model::MapChannel;

/// Font family name registered for all figure text.
pub const FONT: &str = "sans-serif";

static FONT_INIT: Once = Once::new();

/// Registers the embedded font (idempotent; every renderer calls it).
pub fn init_font() {
    FONT_INIT.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans is a valid font"));
        plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
            .unwrap_or_else(|_| panic!("embedded DejaVu Sans Bold is a valid font"));
    });
}

/// Colour maps for fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colormap {
    /// Perceptually uniform blue-green-yellow (rewards, values).
    Viridis,
    /// Black to white (orbital images).
    Gray,
    /// White to black (obstacle masks: obstacles black).
    GrayInverted,
    /// Black-purple-orange-yellow (costs).
    Inferno,
    /// Dark to light earth tones (elevation).
    Earth,
}

const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];
const INFERNO: [(u8, u8, u8); 5] = [
    (0, 0, 4),
    (87, 16, 110),
    (188, 55, 84),
    (249, 142, 9),
    (252, 255, 164),
];
const EARTH: [(u8, u8, u8); 4] = [(35, 30, 60), (100, 75, 55), (180, 140, 90), (245, 235, 210)];

fn lerp_stops(stops: &[(u8, u8, u8)], t: f32) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (stops.len() - 1) as f32;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f32;
    let (a, b) = (stops[i], stops[i + 1]);
    let m = |p: u8, q: u8| (p as f32 + (q as f32 - p as f32) * f).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

impl Colormap {
    /// Colour of `t` in 0..=1 (clamped).
    pub fn color(self, t: f32) -> RGBColor {
        match self {
            Colormap::Viridis => lerp_stops(&VIRIDIS, t),
            Colormap::Inferno => lerp_stops(&INFERNO, t),
            Colormap::Earth => lerp_stops(&EARTH, t),
            Colormap::Gray => lerp_stops(&[(0, 0, 0), (255, 255, 255)], t),
            Colormap::GrayInverted => lerp_stops(&[(255, 255, 255), (0, 0, 0)], t),
        }
    }

    /// The usual colour map and fixed range of a map channel.
    pub fn for_channel(ch: MapChannel) -> (Colormap, Option<(f32, f32)>) {
        match ch {
            MapChannel::Obstacle => (Colormap::GrayInverted, Some((0.0, 1.0))),
            MapChannel::OrbitalImage => (Colormap::Gray, Some((0.0, 1.0))),
            MapChannel::Elevation => (Colormap::Earth, None),
        }
    }
}

/// Panel title of a map channel.
pub fn channel_title(ch: MapChannel) -> &'static str {
    match ch {
        MapChannel::Obstacle => "obstacles",
        MapChannel::OrbitalImage => "orbital image",
        MapChannel::Elevation => "elevation (10 m, rel. mean)",
    }
}

/// Colour of cells that are not finite (impassable costs, masked values).
pub const NON_FINITE: RGBColor = RGBColor(0, 150, 170);

/// What a drawn path is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathKind {
    /// The demonstration (the expert path in the dataset).
    Demonstrated,
    /// The learned policy's greedy rollout.
    RolledOut,
    /// An expert path computed for comparison (e.g. from the true cost).
    Expert,
}

impl PathKind {
    /// Line colour.
    pub fn color(self) -> RGBColor {
        match self {
            PathKind::Demonstrated => RGBColor(230, 30, 30),
            PathKind::RolledOut => RGBColor(20, 200, 255),
            PathKind::Expert => RGBColor(255, 60, 255),
        }
    }
    /// Legend label.
    pub fn label(self) -> &'static str {
        match self {
            PathKind::Demonstrated => "demonstrated",
            PathKind::RolledOut => "rolled out",
            PathKind::Expert => "expert",
        }
    }
}
