//! Builds the Cortex-M4F firmware crates (the parity firmware, the real-time app) with a data
//! folder embedded and runs them under QEMU `mps2-an386` with `-icount` (deterministic
//! instruction counting).

use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The firmware crate folder under the repository root.
pub fn firmware_dir(repo_root: &Path) -> PathBuf {
    repo_root.join("firmware-sim").join("firmware")
}

/// True when `qemu-system-arm` can be started.
pub fn qemu_available() -> bool {
    Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// The real-time app crate folder under the repository root.
pub fn rt_dir(repo_root: &Path) -> PathBuf {
    repo_root.join("firmware-sim").join("rt")
}

/// The target folder the thumb crates share: the parity firmware and the real-time app have
/// the same profile and build svin-core, svin-golden and svin-ffi with the same features, so
/// one folder compiles those once for both.
pub fn thumb_target_dir(repo_root: &Path) -> PathBuf {
    repo_root.join("firmware-sim").join("target")
}

/// Builds the parity firmware (release, thumbv7em-none-eabihf, in the shared thumb target
/// folder) with `data_dir` embedded; returns the ELF path.
pub fn build(repo_root: &Path, data_dir: &Path) -> Result<PathBuf, String> {
    build_crate(
        repo_root,
        &firmware_dir(repo_root),
        "svin-firmware",
        data_dir,
        &[],
    )
}

/// Builds the thumb crate in `dir` of the repository at `repo_root` whose binary is `bin`
/// (release, in [`thumb_target_dir`]) with `data_dir` embedded (`SVIN_FW_DATA`) and the
/// extra build variables `env`; returns the ELF path.
pub fn build_crate(
    repo_root: &Path,
    dir: &Path,
    bin: &str,
    data_dir: &Path,
    env: &[(&str, &str)],
) -> Result<PathBuf, String> {
    let target_dir = thumb_target_dir(repo_root);
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(dir)
        .args(["build", "--release", "--target", "thumbv7em-none-eabihf"])
        .stdout(Stdio::null());
    // The outer cargo's settings (host RUSTFLAGS, target folder, build target,
    // profile overrides, package variables) must not leak into the thumb build.
    for (key, _) in std::env::vars_os() {
        let Some(key) = key.to_str() else { continue };
        let keep =
            matches!(key, "CARGO_HOME" | "CARGO_NET_OFFLINE") || key.starts_with("CARGO_TERM_");
        if (key.starts_with("CARGO_") && !keep)
            || matches!(
                key,
                "RUSTFLAGS" | "RUSTDOCFLAGS" | "RUSTC_WORKSPACE_WRAPPER"
            )
        {
            cmd.env_remove(key);
        }
    }
    cmd.env("CARGO_TARGET_DIR", &target_dir)
        .env("SVIN_FW_DATA", data_dir)
        .envs(env.iter().copied());
    let t = Instant::now();
    let status = cmd
        .status()
        .map_err(|e| format!("running cargo for {}: {e}", dir.display()))?;
    if !status.success() {
        return Err(format!(
            "firmware build in {} failed ({status})",
            dir.display()
        ));
    }
    eprintln!("{bin} built in {:.1} s", t.elapsed().as_secs_f64());
    Ok(target_dir.join("thumbv7em-none-eabihf/release").join(bin))
}

/// Runs QEMU on `elf` with `-icount shift=0` (one instruction per nanosecond of virtual
/// time); returns (exit code, stdout). Killed after `timeout`.
pub fn run_qemu(elf: &Path, timeout: Duration) -> Result<(Option<i32>, String), String> {
    run_qemu_icount(elf, "shift=0", timeout)
}

/// Runs QEMU on `elf` with `-icount <icount>`; returns (exit code, stdout). Killed after
/// `timeout`.
pub fn run_qemu_icount(
    elf: &Path,
    icount: &str,
    timeout: Duration,
) -> Result<(Option<i32>, String), String> {
    let mut child = Command::new("qemu-system-arm")
        .args([
            "-cpu",
            "cortex-m4",
            "-machine",
            "mps2-an386",
            "-nographic",
            "-monitor",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
            "-icount",
            icount,
            "-kernel",
        ])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("starting qemu-system-arm: {e} (apt-get install qemu-system-arm)"))?;
    let mut stdout = child.stdout.take().ok_or("no qemu stdout")?;
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stdout.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break Some(status),
            Ok(None) => {}
            Err(e) => return Err(format!("waiting for qemu: {e}")),
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = reader.join().unwrap_or_default();
    eprintln!("QEMU ran {:.1} s", start.elapsed().as_secs_f64());
    match status {
        Some(s) => Ok((s.code(), out)),
        None => Err(format!(
            "QEMU timed out after {} s; output so far:\n{out}",
            timeout.as_secs()
        )),
    }
}
