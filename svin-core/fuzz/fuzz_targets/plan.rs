//! Plan + rollout on arbitrary bytes, both backends. Byte layout: [h, w, goal row, goal col,
//! start row, start col, flags, gamma, beta, k, tol] then f32 map values (little-endian).
//! flags bit 0: hard update; bit 1: early stop; bit 2: use the rest as a model file (CRC fixed)
//! instead of the built-in model.
#![no_main]
use libfuzzer_sys::fuzz_target;
use svin_core::model::{Model, UpdateRule, MODEL_CRC};
use svin_core::{Cell, MapInput, PlanOptions, Scalar, Workspace, I16F16};

fn run<S: Scalar>(
    model: &Model<'_>,
    h: usize,
    w: usize,
    map: &[f32],
    goal: Cell,
    start: Cell,
    opts: &PlanOptions,
) {
    let mut ws: Box<Workspace<S, 16, 16, 64>> = Box::new(Workspace::new());
    if ws
        .plan(model, &MapInput::new(h, w, map), goal, opts)
        .is_ok()
    {
        let mut path: heapless::Vec<Cell, 64> = heapless::Vec::new();
        let _ = ws.policy().rollout(start, 64, &mut path);
        let _ = ws.q_values(start);
        let mut out = [S::ZERO; 256];
        let _ = ws.copy_value_map(out.get_mut(..h * w).unwrap_or(&mut []));
    }
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 11 {
        return;
    }
    let (head, rest) = data.split_at(11);
    let h = usize::from(head[0] % 18);
    let w = usize::from(head[1] % 18);
    let goal = Cell::new(u16::from(head[2] % 18), u16::from(head[3] % 18));
    let start = Cell::new(u16::from(head[4] % 18), u16::from(head[5] % 18));
    let flags = head[6];
    let gamma = f32::from(head[7]) / 255.0 + 0.001;
    let beta = f32::from(head[8]) / 16.0 + 0.01;
    let k = u16::from(head[9] % 40) + 1;
    let opts = PlanOptions {
        early_stop_tol: (flags & 2 != 0).then(|| f32::from(head[10]) / 100.0),
    };
    let rule = if flags & 1 != 0 {
        UpdateRule::Hard
    } else {
        UpdateRule::Soft
    };
    let mut buf = [0u8; 1024];
    let mut file = Vec::new();
    let model = if flags & 4 != 0 {
        file.extend_from_slice(rest);
        file.extend_from_slice(&MODEL_CRC.checksum(rest).to_le_bytes());
        match Model::parse(&file) {
            Ok(m) => m,
            Err(_) => return,
        }
    } else {
        match svin_fuzz_model(&mut buf, gamma.min(1.0), k, beta, rule) {
            Some(m) => m,
            None => return,
        }
    };
    let map: Vec<f32> = rest
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    // Use the map as given if it has the right size, else repeat it to size (so planning runs).
    let need = model.map_channels() * h * w;
    let map: Vec<f32> = if map.len() == need || map.is_empty() {
        map
    } else {
        (0..need).map(|i| map[i % map.len()]).collect()
    };
    run::<f32>(&model, h, w, &map, goal, start, &opts);
    run::<I16F16>(&model, h, w, &map, goal, start, &opts);
});

fn svin_fuzz_model(
    buf: &mut [u8],
    gamma: f32,
    k: u16,
    beta: f32,
    rule: UpdateRule,
) -> Option<Model<'_>> {
    let bytes = svin_core_fuzz::builtin_model(buf, gamma, k, beta, rule)?;
    Model::parse(bytes).ok()
}
