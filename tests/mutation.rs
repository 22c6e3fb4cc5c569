//! Deterministic mutation tests of the four parsers: [`CASES`] mutated valid
//! inputs per parser from the fixed seed [`SEED`] (see `mutation/mutate.rs`),
//! each through the same entry as its fuzz target (`tests/fuzz_support`).
//!
//! Asserted for every case: no panic, a result within [`BOUND`], and a
//! rejection by the parser that names the file. Meshes, configurations and
//! scenarios: some cases are accepted and some rejected (the mutations are
//! neither all harmless nor all fatal). Body files: a mutated file that still
//! loads yields every tensor bit for bit as the original did — a corrupted
//! body file is never accepted with altered data — while some of the mutated
//! files do load with altered data when the content digests are not verified
//! (the mutations reach the data, and the digests are what refuse them).
//!
//! A failing case is reported as `<parser> case <n> [<mutations>]: <message>`
//! and its input is written to `$CARGO_TARGET_TMPDIR/mutation/<parser>-<n>`:
//! replay it with the fuzz target (`cargo fuzz run <target> FILE`) and, once
//! fixed, keep it under `tests/data/fuzz/<target>/`.

mod fuzz_support;
#[path = "mutation/mutate.rs"]
mod mutate;

use ffr_reduce::body::{Body, LoadOptions};
use fuzz_support::Rejected;
use mutate::{mutate, Rng};
use std::cell::{Cell, RefCell};
use std::collections::BTreeMap;
use std::panic::{self, AssertUnwindSafe};
use std::path::Path;
use std::sync::Once;
use std::time::{Duration, Instant};

/// Seed of every case.
const SEED: u64 = 0x2300_f022_ffb0_0001;
/// Cases per parser.
const CASES: usize = 2000;
/// Time a case may take (a valid input takes milliseconds).
const BOUND: Duration = Duration::from_secs(10);

thread_local! {
    /// Inside a case: panics are recorded, not printed.
    static QUIET: Cell<bool> = const { Cell::new(false) };
    static WHERE: RefCell<String> = const { RefCell::new(String::new()) };
}

/// A panic hook that keeps the location of a case's panic for the report
/// and leaves the other panics (the tests' own assertions) to the default.
fn quiet_panics() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let default = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if QUIET.get() {
                let at = info.location().map(|l| l.to_string()).unwrap_or_default();
                WHERE.with_borrow_mut(|w| *w = at);
            } else {
                default(info);
            }
        }));
    });
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    let msg = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into());
    format!("panic at {}: {msg}", WHERE.with_borrow(|w| w.clone()))
}

/// An entry called with the index of the input a case mutates.
type Entry<'a> = dyn Fn(usize, &[u8]) -> Result<(), Rejected> + 'a;

/// How many cases an entry accepted, and rejected per stage.
struct Outcomes {
    accepted: usize,
    rejected: BTreeMap<&'static str, usize>,
}

impl Outcomes {
    /// Some cases were accepted and some rejected: the mutations are neither
    /// all harmless nor all fatal.
    fn assert_mixed(&self, parser: &str) {
        assert!(self.accepted > 0, "{parser}: every mutation was rejected");
        assert!(
            !self.rejected.is_empty(),
            "{parser}: every mutation was accepted"
        );
    }
}

/// Runs [`CASES`] mutations of `inputs` through `entry` (called with the
/// index of the input the case mutates) and checks that no case panics,
/// takes longer than [`BOUND`] or gets a parse error that does not name
/// `file`.
fn run_cases(parser: &str, file: &str, inputs: &[Vec<u8>], entry: &Entry<'_>) -> Outcomes {
    quiet_panics();
    let start = Instant::now();
    let mut failures = Vec::new();
    let (mut accepted, mut slowest) = (0, Duration::ZERO);
    let mut rejected: BTreeMap<&'static str, usize> = BTreeMap::new();
    for case in 0..CASES {
        let mut rng = Rng::for_case(SEED, parser, case);
        let k = case % inputs.len();
        let (bytes, ops) = mutate(&mut rng, &inputs[k]);
        let t = Instant::now();
        QUIET.set(true);
        let r = panic::catch_unwind(AssertUnwindSafe(|| entry(k, &bytes)));
        QUIET.set(false);
        let dt = t.elapsed();
        slowest = slowest.max(dt);
        let fail = match r {
            Ok(Ok(())) => {
                accepted += 1;
                None
            }
            Ok(Err(e)) => {
                *rejected.entry(e.stage).or_default() += 1;
                (e.stage == "parse" && !e.message.contains(file))
                    .then(|| format!("the error does not name {file}: {}", e.message))
            }
            Err(p) => Some(panic_text(&*p)),
        };
        let fail = fail.or_else(|| (dt > BOUND).then(|| format!("took {dt:?}")));
        if let Some(f) = fail {
            let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mutation");
            let _ = std::fs::create_dir_all(&dir);
            let _ = std::fs::write(dir.join(format!("{parser}-{case}")), &bytes);
            failures.push(format!("{parser} case {case} (input {k}) [{ops}]: {f}"));
        }
    }
    eprintln!(
        "{parser}: {CASES} cases (seed {SEED:#x}) in {:.2} s, slowest {:.1} ms: {accepted} accepted, rejected {rejected:?}",
        start.elapsed().as_secs_f64(),
        slowest.as_secs_f64() * 1e3
    );
    assert!(
        failures.is_empty(),
        "{} of {CASES} cases failed (inputs in {}/mutation), the first:\n{}",
        failures.len(),
        env!("CARGO_TARGET_TMPDIR"),
        failures[..failures.len().min(20)].join("\n")
    );
    Outcomes { accepted, rejected }
}

fn read(path: &str) -> Vec<u8> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(path);
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn mutated_meshes_never_panic() {
    let mut inputs = Vec::new();
    for m in [
        "tet4",
        "hex8",
        "wedge6",
        "mixed",
        "multigroup",
        "sparse",
        "unused",
    ] {
        for enc in ["22a", "22b", "41a", "41b"] {
            inputs.push(read(&format!("tests/data/{m}_{enc}.msh")));
        }
    }
    for m in [
        "tet4_22b_be",
        "tet4_41b_be",
        "tet4_22a_param",
        "tet4_41b_param",
    ] {
        inputs.push(read(&format!("tests/data/{m}.msh")));
    }
    run_cases("mesh", fuzz_support::MESH_FILE, &inputs, &|_, b| {
        fuzz_support::mesh(b).map(|_| ())
    })
    .assert_mixed("mesh");
}

#[test]
fn mutated_configs_never_panic() {
    let inputs = [
        "meshes/beam_tet10.toml",
        "meshes/bracket_tet10.toml",
        "src/config/example.toml",
        "examples/pendulum/beam.toml",
        "tests/data/config/three_point.toml",
        "tests/data/config/free.toml",
        "tests/data/config/body.toml",
    ]
    .map(read);
    run_cases("config", fuzz_support::CONFIG_FILE, &inputs, &|_, b| {
        fuzz_support::config(b).map(|_| ())
    })
    .assert_mixed("config");
}

#[test]
fn mutated_scenarios_never_panic() {
    let inputs = [
        "examples/pendulum/pendulum.toml",
        "tests/data/scenario/rigid.toml",
        "tests/data/scenario/flexible.toml",
    ]
    .map(read);
    run_cases("scenario", fuzz_support::SCENARIO_FILE, &inputs, &|_, b| {
        fuzz_support::scenario(b)
    })
    .assert_mixed("scenario");
}

/// Name → (dtype, shape, bytes) of every tensor of `body`'s file.
fn tensors(body: &Body) -> BTreeMap<String, (String, Vec<usize>, Vec<u8>)> {
    let bytes = body.to_bytes().expect("bytes");
    let st = safetensors::SafeTensors::deserialize(&bytes).expect("container");
    st.tensors()
        .into_iter()
        .map(|(n, v)| {
            (
                n,
                (
                    format!("{:?}", v.dtype()),
                    v.shape().to_vec(),
                    v.data().to_vec(),
                ),
            )
        })
        .collect()
}

/// The first difference of `got` from `want`, if any.
fn altered(
    got: &BTreeMap<String, (String, Vec<usize>, Vec<u8>)>,
    want: &BTreeMap<String, (String, Vec<usize>, Vec<u8>)>,
) -> Option<String> {
    if !got.keys().eq(want.keys()) {
        let names = |t: &BTreeMap<String, _>| t.keys().cloned().collect::<Vec<_>>().join(", ");
        return Some(format!(
            "other tensors: {} instead of {}",
            names(got),
            names(want)
        ));
    }
    got.iter()
        .find(|(name, t)| *t != &want[*name])
        .map(|(name, _)| format!("altered data in tensor '{name}'"))
}

#[test]
fn mutated_body_files_never_panic_and_never_load_altered_data() {
    let full = fuzz_support::small_body().clone();
    let mut reduced = full.clone();
    reduced.full_modes = None;
    let bodies = [full, reduced];
    let inputs: Vec<Vec<u8>> = bodies.iter().map(|b| b.to_bytes().unwrap()).collect();
    let originals: Vec<_> = bodies.iter().map(tensors).collect();
    // Cases that load with altered data when the digests are not verified:
    // the mutations reach the data, and the digests are what refuse them.
    let unverified = Cell::new(0);
    let outcomes = run_cases("body", fuzz_support::BODY_INPUT, &inputs, &|k, b| {
        let trusting = LoadOptions {
            verify_digests: false,
        };
        if let Ok((body, _)) = Body::from_bytes_with(b, Path::new("b.ffrb"), trusting) {
            if altered(&tensors(&body), &originals[k]).is_some() {
                unverified.set(unverified.get() + 1);
            }
        }
        let body = fuzz_support::body(b)?;
        if let Some(what) = altered(&tensors(&body), &originals[k]) {
            panic!("a corrupted body file was accepted: {what}");
        }
        Ok(())
    });
    eprintln!(
        "body: {} mutated files load with altered data when the digests are not verified",
        unverified.get()
    );
    assert!(
        unverified.get() > CASES / 50,
        "only {} mutations reach the data",
        unverified.get()
    );
    assert!(
        outcomes.rejected.contains_key("parse"),
        "no corrupted body file was refused"
    );
}
