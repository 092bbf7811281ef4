//! The plan figure API other modules call with plain slices.

use svin_core::model::MapChannel;
use svin_figures::{render_plan_figure, PathKind, PlanFigure};

#[test]
fn plan_figure_with_every_panel() {
    let (h, w) = (20, 30);
    let n = h * w;
    let layers: Vec<f32> = (0..2 * n).map(|i| (i % 17) as f32 / 16.0).collect();
    let reward: Vec<f32> = (0..n).map(|i| -((i % w) as f32)).collect();
    let value: Vec<f32> = (0..n).map(|i| (i / w) as f32).collect();
    let mut cost = vec![1.0f32; n];
    cost[45] = f32::INFINITY;
    let policy: Vec<u8> = (0..n).map(|i| (i % 9) as u8).collect();
    let demo = [(1u16, 1u16), (2, 2), (3, 3)];
    let roll = [(1u16, 1u16), (1, 2), (2, 3), (3, 3)];
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan.png");
    let f = PlanFigure {
        title: "test".into(),
        height: h,
        width: w,
        layers: &layers,
        channels: &[MapChannel::OrbitalImage, MapChannel::Elevation],
        cost: Some(&cost),
        reward: Some(&reward),
        value: Some(&value),
        policy: Some(&policy),
        paths: vec![
            (PathKind::Demonstrated, &demo[..]),
            (PathKind::RolledOut, &roll[..]),
        ],
        goal: Some((3, 3)),
    };
    render_plan_figure(&out, &f).unwrap();
    let img = svin_figures::read_png(&out).unwrap();
    assert!(img.width > 1000);
    // Path colours appear in the picture.
    let has = |c: [u8; 3]| img.pixels().any(|p| p == c);
    for k in [PathKind::Demonstrated, PathKind::RolledOut] {
        let c = k.color();
        assert!(has([c.0, c.1, c.2]), "{k:?} path not drawn");
    }
    // Wrong sizes are an error, not a panic.
    let bad = PlanFigure {
        layers: &layers[..10],
        ..f.clone()
    };
    assert!(render_plan_figure(&out, &bad).is_err());
}
