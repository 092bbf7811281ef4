//! Golden-vector parity: svin-core (both backends) against every golden case,
//! bit for bit (`docs/DESIGN.md` section 5).
//!
//! Sources: every `weights/golden/*.golden` (with `weights/<model>.svin`),
//! plus the folders in `SVIN_GOLDEN_DIRS` (`:`-separated; `scripts/test-all.sh`
//! uses it to check on big-endian PowerPC the fixture that x86-64 wrote).
//! Runs on every target, so it depends only on svin-core and small crates.

use std::path::{Path, PathBuf};

use svin_golden::{
    compare, digest, host, Backend, CaseMismatch, GoldenCase, GoldenError, GoldenFile,
    GoldenRunner, OutputName,
};
use svin_testkit::fixture;

fn weights_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("weights")
}

fn check(entries: &[host::Entry]) {
    let (results, errors) = host::check_all(entries);
    let (ok, text) = host::report(&results, &errors);
    eprint!("{text}");
    assert!(ok, "golden parity failed:\n{text}");
}

#[test]
fn shipped_golden_files_match_bit_for_bit() {
    let entries = host::discover(&weights_dir()).expect("reading weights/");
    if entries.is_empty() {
        eprintln!(
            "no weights/golden/*.golden yet: nothing shipped to check (the fixture tests below \
             exercise the same code)"
        );
        return;
    }
    check(&entries);
}

/// svin-golden's writer writes every shipped and fixture golden file back byte for byte:
/// parse, re-encode into a Vec and into a slice, compare.
#[test]
fn parse_then_encode_is_byte_identical() {
    let mut entries = host::discover(&weights_dir()).expect("reading weights/");
    entries.extend(fixture::entries());
    for e in &entries {
        let file = GoldenFile::parse(&e.golden).unwrap_or_else(|err| panic!("{}: {err}", e.origin));
        assert_eq!(file.encoded_len(), e.golden.len(), "{}", e.origin);
        assert_eq!(file.to_vec(), e.golden, "{}", e.origin);
        let mut buf = vec![0u8; e.golden.len()];
        assert_eq!(
            file.encode_to_slice(&mut buf),
            Ok(e.golden.len()),
            "{}",
            e.origin
        );
        assert_eq!(buf, e.golden, "{}", e.origin);
    }
}

#[test]
fn golden_dirs_from_env_match_bit_for_bit() {
    let Some(dirs) = std::env::var_os("SVIN_GOLDEN_DIRS") else {
        eprintln!("SVIN_GOLDEN_DIRS not set: no extra golden folders");
        return;
    };
    let mut entries = Vec::new();
    for dir in std::env::split_paths(&dirs) {
        let e = host::discover(&dir).expect("reading SVIN_GOLDEN_DIRS folder");
        assert!(!e.is_empty(), "{}: no golden/*.golden files", dir.display());
        entries.extend(e);
    }
    check(&entries);
}

#[test]
fn fixture_runs_and_is_deterministic() {
    let a = fixture::entries();
    let models = fixture::models();
    assert_eq!(a.len(), 2);
    for (x, m) in a.iter().zip(&models) {
        assert_eq!(x.model, m.file, "fixture model bytes must not vary");
        let again = fixture::golden_for(m);
        assert_eq!(x.golden, again, "host runs must be deterministic");
        let file = GoldenFile::parse(&x.golden).expect("fixture golden parses");
        assert_eq!(file.cases.len(), 10);
        // Both backends, and the saturation case really saturates Q16.16.
        let sat = file
            .cases
            .iter()
            .find(|c| c.name == "q16-saturation" && c.backend == Backend::Q16)
            .expect("saturation case");
        assert!(
            sat.saturations > 0,
            "{}: saturation case did not saturate",
            x.name
        );
        assert!(file.cases.iter().any(|c| c.backend == Backend::F32));
    }
    check(&a);
}

/// A copy of `case` with one output byte changed at `(output, byte)`.
fn mutated<'a>(case: &GoldenCase<'a>, buf: &'a mut Vec<u8>, output: OutputName) -> GoldenCase<'a> {
    let mut c = case.clone();
    let src = match output {
        OutputName::Reward => case.reward,
        OutputName::Value => case.value,
        OutputName::Policy => case.policy,
        OutputName::Path => case.path,
        _ => unreachable!(),
    };
    buf.extend_from_slice(src);
    match output {
        OutputName::Policy => buf[7] = (buf[7] + 1) % 9,
        OutputName::Path => buf[4 + 2] ^= 1, // step 1, column low bit
        _ => buf[4 * 7] ^= 1,                // cell 7, lowest mantissa bit
    }
    let b: &'a [u8] = buf;
    match output {
        OutputName::Reward => c.reward = b,
        OutputName::Value => c.value = b,
        OutputName::Policy => c.policy = b,
        OutputName::Path => c.path = b,
        _ => unreachable!(),
    }
    c
}

#[test]
fn a_changed_bit_is_reported_with_model_case_output_and_cell() {
    let entries = fixture::entries();
    let e = &entries[0];
    let file = GoldenFile::parse(&e.golden).unwrap();
    let model = svin_core::Model::parse(&e.model).unwrap();
    let mut runner = Box::new(GoldenRunner::new());
    let idx = 1;
    let case = &file.cases[idx];
    assert!(
        case.path_len() >= 2,
        "fixture case 1 needs a path of 2+ cells"
    );
    let out = runner.run(&model, case).unwrap();
    assert_eq!(compare(case, &out), Ok(()));
    assert_eq!(digest(&out), case.digest);
    for output in [
        OutputName::Reward,
        OutputName::Value,
        OutputName::Policy,
        OutputName::Path,
    ] {
        let mut buf = Vec::new();
        let bad = mutated(case, &mut buf, output);
        let m = compare(&bad, &out).expect_err("a flipped bit must be found");
        assert_eq!(m.output, output);
        let text = CaseMismatch {
            model: &e.name,
            case: idx,
            case_name: case.name,
            mismatch: m,
        }
        .to_string();
        eprintln!("{text}");
        assert!(text.starts_with(&format!("model {} case 1 ({})", e.name, case.name)));
        match output {
            OutputName::Path => {
                assert_eq!(m.index, 1);
                assert!(text.contains("path first differs at step 1"), "{text}");
            }
            _ => {
                assert_eq!(m.index, 7);
                let w = usize::from(case.width);
                let cell = format!("cell 7 (row {}, col {})", 7 / w, 7 % w);
                assert!(text.contains(&cell), "{text}");
            }
        }
        assert_ne!(digest(&bad), case.digest);
    }
}

#[test]
fn corrupt_golden_files_are_refused_with_their_error() {
    let entries = fixture::entries();
    let bytes = &entries[0].golden;
    assert!(GoldenFile::parse(bytes).is_ok());
    assert_eq!(GoldenFile::parse(&bytes[..8]), Err(GoldenError::TooShort));
    for cut in [9, bytes.len() / 2, bytes.len() - 1] {
        assert_eq!(
            GoldenFile::parse(&bytes[..cut]),
            Err(GoldenError::Corrupt),
            "cut {cut}"
        );
    }
    let mut b = bytes.clone();
    b[0] = b'X';
    assert_eq!(GoldenFile::parse(&b), Err(GoldenError::BadMagic));
    let mut b = bytes.clone();
    b[4] = 9;
    assert_eq!(
        GoldenFile::parse(&b),
        Err(GoldenError::UnsupportedVersion(9))
    );
    let mut b = bytes.clone();
    let mid = b.len() / 2;
    b[mid] ^= 0x10;
    assert_eq!(GoldenFile::parse(&b), Err(GoldenError::Corrupt));

    // Well-formed but inconsistent: a wrong stored digest, a short value map.
    let file = GoldenFile::parse(bytes).unwrap();
    let mut f = file.clone();
    f.cases[2].digest ^= 1;
    let enc = f.to_vec();
    assert_eq!(GoldenFile::parse(&enc), Err(GoldenError::BadDigest(2)));
    let mut f = file.clone();
    f.cases[3].value = &f.cases[3].value[4..];
    let enc = f.to_vec();
    assert_eq!(GoldenFile::parse(&enc), Err(GoldenError::BadLength(3)));
    let mut f = file;
    f.cases[0].goal = Some((f.cases[0].height, 0));
    let enc = f.to_vec();
    assert_eq!(GoldenFile::parse(&enc), Err(GoldenError::OutOfGrid(0)));
}

#[test]
fn golden_for_another_model_is_refused() {
    let mut entries = fixture::entries();
    let other = entries[1].model.clone();
    entries[0].model = other;
    let err = host::check_entry(&entries[0])
        .err()
        .expect("wrong model must fail");
    assert!(err.contains("model CRC"), "{err}");
}

#[test]
fn encoding_is_little_endian_on_every_target() {
    // The first map value of the first fixture case, decoded by hand from the
    // stored bytes, equals the value the fixture generated: golden slices are
    // little-endian whatever this target's byte order.
    let m = &fixture::models()[0];
    let entries = fixture::entries();
    let file = GoldenFile::parse(&entries[0].golden).unwrap();
    let case = &file.cases[0];
    let raw = &case.maps[4..8];
    let expect = m.inputs[0].maps[1];
    assert_eq!(raw, expect.to_bits().to_le_bytes());
    assert_eq!(case.map_value(1), expect);
}
