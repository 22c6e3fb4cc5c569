//! Replays every input the fuzzers found a crash or a hang with
//! (`tests/data/fuzz/<target>/`, see `fuzz/README.md`) through the same entry
//! point as the fuzz target: each must be accepted or rejected, never panic,
//! and return within [`BOUND`] (a valid small input takes milliseconds).

mod fuzz_support;

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Time an input may take before it counts as a hang.
const BOUND: Duration = Duration::from_secs(10);

fn inputs(target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fuzz")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| Some(e.ok()?.path())).collect())
        .unwrap_or_default();
    files.retain(|p| p.is_file() && p.extension().is_none_or(|e| e != "md"));
    files.sort();
    files
}

/// Runs `f` on `bytes` in a thread: `Ok(accepted)`, or what went wrong.
fn run_bounded(f: fuzz_support::Accepts, bytes: Vec<u8>) -> Result<bool, String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| f(&bytes));
        let _ = tx.send(r);
    });
    let start = Instant::now();
    match rx.recv_timeout(BOUND) {
        Ok(Ok(accepted)) => Ok(accepted),
        Ok(Err(p)) => Err(format!("panic: {}", panic_message(&p))),
        Err(_) => Err(format!("no result after {:?}", start.elapsed())),
    }
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

#[test]
fn fuzz_findings_are_rejected_or_accepted_without_panic_or_hang() {
    let mut failures = Vec::new();
    let mut count = 0;
    for (target, f) in fuzz_support::TARGETS {
        for path in inputs(target) {
            count += 1;
            let bytes = std::fs::read(&path).unwrap();
            if let Err(e) = run_bounded(f, bytes) {
                failures.push(format!("{}: {e}", path.display()));
            }
        }
    }
    assert!(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/data/fuzz/README.md")
            .is_file(),
        "tests/data/fuzz/ is missing"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    eprintln!("{count} fuzz findings replayed");
}

#[test]
fn the_entries_accept_the_small_body_and_the_shipped_inputs() {
    // Otherwise the replay above and the mutation tests would prove little.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let read = |p: &str| std::fs::read(root.join(p)).unwrap();
    let body = fuzz_support::body(fuzz_support::small_body_bytes()).unwrap();
    assert_eq!(&body, fuzz_support::small_body());
    assert_eq!(body.mode_count(), 3);
    assert!(body.full_modes.is_some() && body.interface("tip").is_some());
    assert_eq!(fuzz_support::fly(&body), Ok(()));
    fuzz_support::mesh(fuzz_support::BASE_MESH).unwrap();
    for c in ["meshes/beam_tet10.toml", "src/config/example.toml"] {
        fuzz_support::config(&read(c)).unwrap_or_else(|e| panic!("{c}: {e:?}"));
    }
    for s in [
        "examples/pendulum/pendulum.toml",
        "tests/data/scenario/rigid.toml",
        "tests/data/scenario/flexible.toml",
    ] {
        fuzz_support::scenario(&read(s)).unwrap_or_else(|e| panic!("{s}: {e:?}"));
    }
}
