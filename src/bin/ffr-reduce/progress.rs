//! Progress on stderr: a spinner when stderr is a terminal; with `-v` and
//! stderr not a terminal (a log file, CI), one timestamped line per
//! progress message instead, so that long runs show where they are.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::{IsTerminal, Write as _};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// The process's start, for the timestamps of the log lines.
static START: OnceLock<Instant> = OnceLock::new();

/// Starts the clock of the log lines (call first thing in `main`).
pub fn start_clock() {
    START.get_or_init(Instant::now);
}

/// A spinner with a message, a log of the messages, or nothing.
pub struct Spinner(Display);

enum Display {
    Off,
    Bar(ProgressBar),
    /// The phase shown before each logged message.
    Log(Mutex<String>),
}

impl Spinner {
    /// Progress prefixed by `phase` if `enabled`: a spinner when stderr is a
    /// terminal; otherwise, if `log`, each message as a line
    /// `[   2.62 s] phase: message` (seconds since the start of the
    /// process); else nothing.
    pub fn new(enabled: bool, log: bool, phase: &str) -> Self {
        if !enabled {
            return Spinner(Display::Off);
        }
        if !std::io::stderr().is_terminal() {
            return Spinner(if log {
                Display::Log(Mutex::new(phase.to_string()))
            } else {
                Display::Off
            });
        }
        let bar = ProgressBar::new_spinner();
        bar.set_style(
            ProgressStyle::with_template("{spinner} {prefix}: {msg} [{elapsed}]")
                .expect("valid template"),
        );
        bar.set_prefix(phase.to_string());
        bar.enable_steady_tick(Duration::from_millis(120));
        Spinner(Display::Bar(bar))
    }

    /// Replaces the message (logs it; an empty one is not logged).
    pub fn message(&self, m: &str) {
        match &self.0 {
            Display::Bar(b) => b.set_message(m.to_string()),
            Display::Log(phase) if !m.is_empty() => {
                let t = START.get_or_init(Instant::now).elapsed().as_secs_f64();
                let phase = phase.lock().unwrap_or_else(|e| e.into_inner());
                let _ = writeln!(std::io::stderr(), "[{t:8.2} s] {phase}: {m}");
            }
            _ => {}
        }
    }

    /// Replaces the phase shown before the message.
    pub fn prefix(&self, phase: &str) {
        match &self.0 {
            Display::Off => {}
            Display::Bar(b) => b.set_prefix(phase.to_string()),
            Display::Log(p) => *p.lock().unwrap_or_else(|e| e.into_inner()) = phase.to_string(),
        }
    }

    /// Prints a line on stderr above the spinner (or plainly without one).
    pub fn println(&self, line: &str) {
        match &self.0 {
            Display::Bar(b) => b.println(line),
            _ => {
                let _ = writeln!(std::io::stderr(), "{line}");
            }
        }
    }

    /// Removes the spinner.
    pub fn finish(&self) {
        if let Display::Bar(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}

impl Drop for Spinner {
    /// Clears the spinner also when a phase fails.
    fn drop(&mut self) {
        self.finish();
    }
}
