//! Cortex-M4F parity: the firmware under QEMU `mps2-an386` runs every golden
//! case (shipped ones when `weights/golden/` has them, else the self-made
//! fixture) on both backends, compares on the target, and every digest it
//! prints must equal this host's own run. Skipped, with a message, only when
//! `qemu-system-arm` is missing (`scripts/test-all.sh` installs it). Writes
//! the case table and measurements to
//! `firmware-sim/target/qemu-report.txt` (the thumb crates' target folder).

use std::path::Path;
use std::time::Duration;

use firmware_sim::parity::{doc_figures, measure, qemu, report, slices};
use svin_golden::host;
use svin_testkit::fixture;

#[test]
fn firmware_under_qemu_matches_host_digests() {
    if !qemu::qemu_available() {
        eprintln!("SKIPPED: qemu-system-arm not installed (scripts/test-all.sh installs it)");
        return;
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("firmware-sim lies in the repository root");
    let weights = root.join("weights");
    let shipped = host::discover(&weights).expect("reading weights/");
    let is_shipped = !shipped.is_empty();
    let data_dir = if shipped.is_empty() {
        let dir = qemu::thumb_target_dir(root).join("fixture");
        fixture::write_dir(&dir).expect("writing fixture");
        dir
    } else {
        weights
    };
    let entries = host::discover(&data_dir).expect("reading data folder");
    let elf = qemu::build(root, &data_dir).expect("firmware build");
    let (code, output) = qemu::run_qemu(&elf, Duration::from_secs(1800)).expect("qemu run");
    let fw = report::parse_output(&output).expect("firmware output");
    let cmp = report::compare(&entries, &fw, code);
    let sizes = measure::elf_sizes(&elf).expect("firmware ELF");
    let mut report = cmp.lines.join("\n");
    report.push('\n');
    report.push_str(&measure::measurements(&fw, &sizes));
    // The sliced plans and the worst-case bound, fitted and the table's (checked on the
    // shipped models, whose figures the docs state).
    let records = slices::parse(&output).expect("slice records");
    let f = fw.instructions_per_tick.expect("calibration line");
    let sliced = slices::report(&records, &data_dir, f);
    report.push_str(&sliced.text);
    report.push_str(&format!(
        "{}/{} golden cases match\n",
        cmp.matched, cmp.total
    ));
    eprint!("{report}");
    // Kept for scripts/test-all.sh, which prints it instead of running QEMU twice.
    let path = qemu::thumb_target_dir(root).join("qemu-report.txt");
    std::fs::write(&path, &report).expect("writing qemu-report.txt");
    assert!(cmp.ok, "firmware output:\n{output}");
    assert!(
        !is_shipped || (sliced.ok && sliced.missing == 0),
        "a plan measured above its bound, or the worst-case table (svin_host::m4f) lacks a \
         shipped model or is stale:\n{}",
        sliced.text
    );
    // The shipped models' flight figures in weights/RESULTS.md are this run's.
    if !shipped.is_empty() {
        let doc = std::fs::read_to_string(root.join("weights/RESULTS.md")).expect("RESULTS.md");
        let mut problems = doc_figures::check(&report, &doc);
        problems.extend(doc_figures::check_worst_shares(&report, &doc));
        let core = std::fs::read_to_string(root.join("svin-core/README.md")).expect("README");
        problems.extend(
            doc_figures::check_worst_shares(&report, &core)
                .into_iter()
                .map(|p| format!("svin-core/README.md: {p}")),
        );
        assert!(
            problems.is_empty(),
            "weights/RESULTS.md, \"Cortex-M4F\": {}",
            problems.join("; ")
        );
    }
}
