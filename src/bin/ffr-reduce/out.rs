//! Printing to standard output without panicking.
//!
//! Every command writes through [`stdout`](crate::out::stdout) (the locked standard output) with
//! `writeln!(..)?`, so a failed write is an error like any other instead of
//! the panic of `println!`. A closed pipe (`ffr-reduce info --json M | head
//! -1`) is not a failure of the command: [`is_broken_pipe`](crate::out::is_broken_pipe) lets `main` end
//! quietly with success.

use std::io;

/// The locked standard output (line-buffered; write errors are returned).
pub fn stdout() -> io::StdoutLock<'static> {
    io::stdout().lock()
}

/// Whether `e` (or one of its causes) is an `EPIPE` write error: the reader
/// of our standard output has gone away.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<io::Error>()
            .is_some_and(|e| e.kind() == io::ErrorKind::BrokenPipe)
    })
}

/// `e` and its causes joined by `": "` (like `{e:#}`), skipping a cause whose
/// text the message already holds: errors that print their source
/// themselves would otherwise show it twice.
pub fn error_message(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if msg.contains(&text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&text);
    }
    msg
}

/// `eprintln!` that ignores write errors: a closed standard error (`2>&1 |
/// head`) must not panic. Shadows the standard macro in the modules declared
/// after `#[macro_use] mod out;`.
macro_rules! eprintln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
