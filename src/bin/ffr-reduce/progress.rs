//! Progress display on stderr, only when stderr is a terminal.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::Duration;

/// A spinner with a message, or nothing when disabled or not on a terminal.
pub struct Spinner(Option<ProgressBar>);

impl Spinner {
    /// A spinner prefixed by `phase`, shown if `enabled` and stderr is a terminal.
    pub fn new(enabled: bool, phase: &str) -> Self {
        if !enabled || !std::io::stderr().is_terminal() {
            return Spinner(None);
        }
        let bar = ProgressBar::new_spinner();
        bar.set_style(
            ProgressStyle::with_template("{spinner} {prefix}: {msg} [{elapsed}]")
                .expect("valid template"),
        );
        bar.set_prefix(phase.to_string());
        bar.enable_steady_tick(Duration::from_millis(120));
        Spinner(Some(bar))
    }

    /// Replaces the message.
    pub fn message(&self, m: &str) {
        if let Some(b) = &self.0 {
            b.set_message(m.to_string());
        }
    }

    /// Replaces the phase shown before the message.
    pub fn prefix(&self, phase: &str) {
        if let Some(b) = &self.0 {
            b.set_prefix(phase.to_string());
        }
    }

    /// Prints a line on stderr above the spinner (or plainly without one).
    pub fn println(&self, line: &str) {
        match &self.0 {
            Some(b) => b.println(line),
            None => {
                use std::io::Write as _;
                let _ = writeln!(std::io::stderr(), "{line}");
            }
        }
    }

    /// Removes the spinner.
    pub fn finish(&self) {
        if let Some(b) = &self.0 {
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
