//! `svin-train gen` and `render`: same seed -> identical bytes whatever the
//! thread count; clear one-line errors; figures are written as PNG.

use std::path::Path;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_svin-train"))
}

fn gen(args: &[&str], out: &Path, threads: &str) {
    let st = bin()
        .arg("gen")
        .args(args)
        .arg("--out")
        .arg(out)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
}

#[test]
fn same_seed_same_bytes_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let terrain = vec![
        "terrain",
        "--seed",
        "9",
        "--tiles",
        "5",
        "--size",
        "32",
        "--demos-per-map",
        "2",
    ];
    let noisy_expert = [&terrain[..], &["--expert-noise", "0.5"]].concat();
    for (name, args) in [
        (
            "grid",
            vec![
                "gridworld",
                "--seed",
                "9",
                "--maps",
                "12",
                "--demos-per-map",
                "7",
            ],
        ),
        (
            "grid-random-ties",
            vec![
                "gridworld",
                "--seed",
                "9",
                "--maps",
                "12",
                "--demos-per-map",
                "7",
                "--ties",
                "random",
            ],
        ),
        ("terrain", terrain),
        ("terrain-noisy-expert", noisy_expert),
    ] {
        let a = dir.path().join(format!("{name}1.svds"));
        let b = dir.path().join(format!("{name}2.svds"));
        let c = dir.path().join(format!("{name}3.svds"));
        gen(&args, &a, "1");
        gen(&args, &b, "2");
        let mut other = args.clone();
        other[2] = "10";
        gen(&other, &c, "2");
        let (ba, bb, bc) = (
            std::fs::read(&a).unwrap(),
            std::fs::read(&b).unwrap(),
            std::fs::read(&c).unwrap(),
        );
        assert_eq!(ba, bb, "{name}: bytes differ between 1 and 2 threads");
        assert_ne!(ba, bc, "{name}: seed has no effect");
        svin_worlds::dataset_file::load_dataset(&a).unwrap();
    }
    let exact = svin_worlds::dataset_file::load_dataset(&dir.path().join("terrain1.svds")).unwrap();
    let noisy =
        svin_worlds::dataset_file::load_dataset(&dir.path().join("terrain-noisy-expert1.svds"))
            .unwrap();
    assert_eq!(
        exact.maps, noisy.maps,
        "the expert's noise must not change the tiles"
    );
    assert_ne!(exact.train, noisy.train, "--expert-noise has no effect");
}

#[test]
fn cli_errors_are_one_line_and_nonzero() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.svds");
    std::fs::write(&bad, b"SVINDSET\x01\0\0\0garbage").unwrap();
    let out = bin()
        .args(["render", "dataset", "--dataset"])
        .arg(&bad)
        .arg("--out")
        .arg(dir.path().join("o"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("bad.svds"), "{err}");

    for bad in [
        &["terrain", "--expert-noise=5"][..],
        &[
            "terrain",
            "--expert-noise",
            "0.5",
            "--expert-noise-scale",
            "0",
        ],
        &["gridworld", "--expert-noise", "0.5"],
    ] {
        let out = bin()
            .arg("gen")
            .args(bad)
            .arg("--out")
            .arg(dir.path().join("never.svds"))
            .output()
            .unwrap();
        assert!(!out.status.success(), "{bad:?} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("expert-noise") && err.trim_end().lines().count() == 1,
            "{bad:?}: {err}"
        );
        assert!(!dir.path().join("never.svds").exists());
    }

    // An output folder that cannot be made (a file is in the way, even for root).
    let blocker = dir.path().join("a-file");
    std::fs::write(&blocker, b"x").unwrap();
    let out = bin()
        .args(["gen", "gridworld", "--maps", "2", "--out"])
        .arg(blocker.join("x.svds"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("x.svds") && err.trim_end().lines().count() == 1,
        "{err}"
    );
}

#[test]
fn render_dataset_and_curves_write_pngs() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("g.svds");
    gen(
        &["gridworld", "--maps", "3", "--demos-per-map", "4"],
        &ds,
        "2",
    );
    let out = dir.path().join("fig");
    let st = bin()
        .args(["render", "dataset", "--index", "2", "--dataset"])
        .arg(&ds)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let img = svin_figures::read_png(&out.join("map2.png")).unwrap();
    assert!(img.width > 600 && img.height > 300);

    let log_a = dir.path().join("a.jsonl");
    let log_b = dir.path().join("b.jsonl");
    let rec = |step: u64, acc: f64| {
        format!("{{\"step\":{step},\"epoch\":{},\"split\":\"test\",\"loss\":1.0,\"accuracy\":{acc},\"tie_aware_accuracy\":{acc},\"rollout_success\":0.5,\"cost_ratio\":1.1,\"wall_s\":1.0}}\n", step as f64 / 10.0)
    };
    std::fs::write(
        &log_a,
        (0..10)
            .map(|i| rec(i * 100, 0.3 + 0.05 * i as f64))
            .collect::<String>(),
    )
    .unwrap();
    std::fs::write(
        &log_b,
        (0..10)
            .map(|i| rec(i * 100, 0.3 + 0.03 * i as f64))
            .collect::<String>(),
    )
    .unwrap();
    let png = dir.path().join("fig8.png");
    let st = bin()
        .args([
            "render", "curves", "--metric", "accuracy", "--label", "SVIN", "--label", "VIN",
            "--log",
        ])
        .arg(&log_a)
        .arg("--log")
        .arg(&log_b)
        .arg("--out")
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    assert_eq!(svin_figures::read_png(&png).unwrap().width, 900);

    // A malformed log line is named.
    std::fs::write(&log_b, "{\"step\":1}\nnot json\n").unwrap();
    let st = bin()
        .args(["render", "curves", "--log"])
        .arg(&log_b)
        .arg("--out")
        .arg(&png)
        .output()
        .unwrap();
    assert!(!st.status.success());
    assert!(String::from_utf8_lossy(&st.stderr).contains("b.jsonl line 2"));
}

#[test]
fn gen_world_writes_npy_inputs_and_cost() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("w");
    let st = bin()
        .args(["gen", "world", "--seed", "2", "--size", "40", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let (c, h, w, layers) = svin_worlds::npy::read_layers(&out.join("layers.npy")).unwrap();
    assert_eq!((c, h, w), (2, 40, 40));
    assert!(layers[..1600].iter().all(|v| (0.0..=1.0).contains(v)));
    let (_, _, cost) = svin_worlds::npy::read_map_allow_nonfinite(&out.join("cost.npy")).unwrap();
    assert!(cost.iter().all(|&c| c >= 1.0));
    assert!(out.join("world.png").exists());
}

#[test]
fn existing_outputs_need_force() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("g.svds");
    let args = [
        "gridworld",
        "--maps",
        "2",
        "--demos-per-map",
        "2",
        "--quiet",
    ];
    gen(&args, &ds, "1");
    let before = std::fs::read(&ds).unwrap();
    let again = |extra: &[&str], out: &Path| {
        bin()
            .arg("gen")
            .args(args)
            .args(["--seed", "4"])
            .args(extra)
            .arg("--out")
            .arg(out)
            .output()
            .unwrap()
    };
    let o = again(&[], &ds);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("g.svds: already exists; pass --force to replace it"),
        "{err}"
    );
    assert_eq!(std::fs::read(&ds).unwrap(), before);
    assert!(again(&["--force"], &ds).status.success());
    assert_ne!(std::fs::read(&ds).unwrap(), before);
    // A world folder: its files are refused, other files in the folder are not.
    let w = dir.path().join("w");
    std::fs::create_dir(&w).unwrap();
    std::fs::write(w.join("notes.txt"), b"mine").unwrap();
    let world = |extra: &[&str]| {
        bin()
            .args(["gen", "world", "--size", "16", "--out"])
            .arg(&w)
            .args(extra)
            .output()
            .unwrap()
    };
    assert!(world(&[]).status.success());
    let o = world(&[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("layers.npy already exists"));
    assert!(world(&["--force"]).status.success());
    // render: an existing PNG needs --force too.
    let png = dir.path().join("world.png");
    let render = |extra: &[&str]| {
        bin()
            .args(["render", "world", "--size", "16", "--out"])
            .arg(&png)
            .args(extra)
            .output()
            .unwrap()
    };
    assert!(render(&[]).status.success());
    let o = render(&[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("world.png: already exists"));
    assert!(render(&["--force"]).status.success());
}
