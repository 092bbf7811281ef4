//! Writes the small seed corpus into corpus/parse and corpus/plan.
use svin_core::model::UpdateRule;

fn main() {
    let mut buf = [0u8; 1024];
    let model = svin_core_fuzz::builtin_model(&mut buf, 0.95, 20, 1.0, UpdateRule::Soft)
        .unwrap()
        .to_vec();
    std::fs::create_dir_all("corpus/parse").unwrap();
    std::fs::create_dir_all("corpus/plan").unwrap();
    // parse: the full model (with CRC), and the body alone (the target appends a CRC).
    std::fs::write("corpus/parse/model", &model).unwrap();
    std::fs::write("corpus/parse/body", &model[..model.len() - 4]).unwrap();
    std::fs::write("corpus/parse/short", b"SVIN\x02").unwrap();
    // plan: an 8x8 soft plan on a gradient map, a hard one with early stop, and the
    // model-file mode with the body of the built-in model.
    let mut soft = vec![8u8, 8, 7, 7, 0, 0, 0, 240, 16, 20, 5];
    for i in 0..64 {
        soft.extend_from_slice(&(-(i as f32) / 64.0).to_le_bytes());
    }
    std::fs::write("corpus/plan/soft8x8", &soft).unwrap();
    let mut hard = soft.clone();
    hard[6] = 3;
    std::fs::write("corpus/plan/hard8x8_early", &hard).unwrap();
    let mut file_mode = vec![6u8, 6, 5, 5, 0, 0, 4, 240, 16, 20, 5];
    file_mode.extend_from_slice(&model[..model.len() - 4]);
    std::fs::write("corpus/plan/model_file", &file_mode).unwrap();
}
