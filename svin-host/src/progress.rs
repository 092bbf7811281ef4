//! Progress of the long host commands (svin-train's train, gen, export's card metrics and
//! plan --global, svin-lab's augment and ceiling regression, firmware-sim's traverses), on
//! stderr.
//!
//! On a terminal it is an indicatif bar. Otherwise (a log file, a pipe, CI) it is plain
//! lines, one each time another tenth of the work is done or at least every
//! [`LINE_EVERY`], each like `train: step 1200/5000 (24%), 0:01:10 elapsed, ETA
//! 0:03:40, loss 0.1234`, and one at the end. `--quiet` hides both.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Longest silence between two plain progress lines while the work advances.
pub const LINE_EVERY: Duration = Duration::from_secs(30);
/// Shortest time between two plain lines of the same work (except the last).
const LINE_GAP: Duration = Duration::from_secs(1);

/// Where progress goes.
enum Mode {
    /// `--quiet`.
    Hidden,
    /// stderr is a terminal.
    Bar(ProgressBar),
    /// stderr is not a terminal: plain lines.
    Lines(Mutex<Lines>),
}

/// The state of plain progress lines.
struct Lines {
    label: String,
    pos: u64,
    len: u64,
    start_pos: u64,
    t0: Instant,
    last_line: Option<(Instant, u64)>,
    msg: String,
}

/// Progress over `len` items of one job (see the module doc).
pub struct Progress {
    mode: Mode,
}

/// `H:MM:SS`.
pub fn clock(d: Duration) -> String {
    let s = d.as_secs();
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

impl Lines {
    fn line(&self) -> String {
        let elapsed = self.t0.elapsed();
        let pct = (100 * self.pos).checked_div(self.len).unwrap_or(100);
        let done = self.pos.saturating_sub(self.start_pos);
        let eta = if done == 0 {
            "?".to_string()
        } else {
            let left = self.len.saturating_sub(self.pos) as f64;
            clock(Duration::from_secs_f64(
                elapsed.as_secs_f64() * left / done as f64,
            ))
        };
        let mut s = format!(
            "{} {}/{} ({pct}%), {} elapsed, ETA {eta}",
            self.label,
            self.pos,
            self.len,
            clock(elapsed)
        );
        if !self.msg.is_empty() {
            s += ", ";
            s += &self.msg;
        }
        s
    }

    /// Whether a line is due at the current position.
    fn due(&self) -> bool {
        let (at, pos) = self.last_line.unwrap_or((self.t0, self.start_pos));
        if self.pos == pos || at.elapsed() < LINE_GAP {
            return false;
        }
        let tenth = |p: u64| (10 * p).checked_div(self.len).unwrap_or(0);
        tenth(self.pos) > tenth(pos) || at.elapsed() >= LINE_EVERY
    }

    fn print(&mut self) {
        eprintln!("{}", self.line());
        self.last_line = Some((Instant::now(), self.pos));
    }
}

impl Progress {
    /// Progress over `len` items, each named `label` in its lines (e.g. `train: step`);
    /// hidden when `quiet`.
    pub fn new(label: &str, len: u64, quiet: bool) -> Progress {
        Progress::starting_at(label, 0, len, quiet)
    }

    /// As [`Progress::new`], with the first `pos` items already done (a resumed run).
    pub fn starting_at(label: &str, pos: u64, len: u64, quiet: bool) -> Progress {
        let mode = if quiet {
            Mode::Hidden
        } else if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(len);
            bar.set_style(
                ProgressStyle::with_template(
                    "{spinner} {prefix} {wide_bar} {pos}/{len} [{elapsed_precise}, ETA {eta}] {msg}",
                )
                .expect("valid template"),
            );
            bar.set_prefix(label.to_string());
            bar.set_position(pos);
            bar.reset_eta();
            Mode::Bar(bar)
        } else {
            Mode::Lines(Mutex::new(Lines {
                label: label.to_string(),
                pos,
                len,
                start_pos: pos,
                t0: Instant::now(),
                last_line: None,
                msg: String::new(),
            }))
        };
        Progress { mode }
    }

    /// Whether nothing is shown (`--quiet`).
    pub fn is_hidden(&self) -> bool {
        matches!(self.mode, Mode::Hidden)
    }

    fn lines(m: &Mutex<Lines>) -> std::sync::MutexGuard<'_, Lines> {
        m.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// `n` more items done.
    pub fn inc(&self, n: u64) {
        match &self.mode {
            Mode::Hidden => {}
            Mode::Bar(b) => b.inc(n),
            Mode::Lines(m) => {
                let mut l = Self::lines(m);
                l.pos += n;
                if l.due() {
                    l.print();
                }
            }
        }
    }

    /// The note after the count (e.g. the running loss).
    pub fn set_message(&self, msg: impl Into<String>) {
        match &self.mode {
            Mode::Hidden => {}
            Mode::Bar(b) => b.set_message(msg.into()),
            Mode::Lines(m) => Self::lines(m).msg = msg.into(),
        }
    }

    /// A line of its own: above the bar on a terminal, else on stderr; nothing when
    /// hidden.
    pub fn println(&self, line: impl AsRef<str>) {
        match &self.mode {
            Mode::Hidden => {}
            Mode::Bar(b) => b.println(line.as_ref()),
            Mode::Lines(_) => eprintln!("{}", line.as_ref()),
        }
    }

    /// Runs `f`, a stretch of work outside the counted items (an evaluation), saying
    /// `what` meanwhile: as the bar's message (the bar keeps ticking) on a terminal, as a
    /// line otherwise.
    pub fn during<R>(&self, what: &str, f: impl FnOnce() -> R) -> R {
        match &self.mode {
            Mode::Hidden => f(),
            Mode::Bar(b) => {
                let before = b.message();
                b.set_message(what.to_string());
                b.enable_steady_tick(Duration::from_millis(200));
                let r = f();
                b.disable_steady_tick();
                b.set_message(before);
                r
            }
            Mode::Lines(_) => {
                eprintln!("{what}");
                f()
            }
        }
    }

    /// The end: clears the bar, or prints the last line (unless it was just printed).
    pub fn finish(&self) {
        match &self.mode {
            Mode::Hidden => {}
            Mode::Bar(b) => b.finish_and_clear(),
            Mode::Lines(m) => {
                let mut l = Self::lines(m);
                if l.last_line.map(|x| x.1) != Some(l.pos) && l.pos > l.start_pos {
                    l.print();
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_line_reads_count_share_and_times() {
        let l = Lines {
            label: "train: step".into(),
            pos: 1200,
            len: 5000,
            start_pos: 0,
            t0: Instant::now(),
            last_line: None,
            msg: "loss 0.5".into(),
        };
        let s = l.line();
        assert!(
            s.starts_with("train: step 1200/5000 (24%), 0:00:00 elapsed, ETA 0:00:00"),
            "{s}"
        );
        assert!(s.ends_with(", loss 0.5"), "{s}");
        assert_eq!(clock(Duration::from_secs(3 * 3600 + 61)), "3:01:01");
    }
}
