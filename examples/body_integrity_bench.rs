//! Cost of the body file's content digests: a body with ≈ 1 GB of full modes,
//! loaded with and without the digest check, and the hash throughput of
//! BLAKE3 (one thread, rayon) and SHA-256 on its data.
//!
//! ```text
//! cargo run --release --example body_integrity_bench -- [--side 128] [--modes 20] [--rounds 4] [--threads N]
//! ```
//!
//! The body is synthetic but valid (it passes every check of `Body::load`):
//! `side³` nodes on a grid filling a 1 × 0.2 × 0.1 m steel box, a uniform
//! lumped `M_s`, `modes` smooth fields, `K_ff = diag((2π f_j)²)`, 1 % modal
//! damping; its invariants come from `Invariants::from_parts`, so they are
//! those of its modes. `modes/full` holds `24 · side³ · modes` bytes (1.007 GB
//! with the defaults). The file is read from the page cache (one load before
//! the timing).
//!
//! Printed: the save time; the hash throughput in GB/s (median of 5, the
//! three hashes alternating; over the file and, in cache, over its first MiB
//! again and again); `Body::load_with` with `verify_digests` true
//! (A) and false (B) in `rounds` ABBA rounds, with `std::fs::read` of the
//! same file in each round as the I/O floor; medians and ranges, and the
//! cost of the check (median A − median B) and its share of a load.

use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;
use ffr_reduce::body::{
    Body, BodyMetadata, Damping, FullModes, HashAlgorithm, Invariants, LoadOptions,
};
use ffr_reduce::reduce::{ModeInfo, ModeKind};
use std::path::Path;
use std::time::Instant;

struct Args {
    side: usize,
    modes: usize,
    rounds: usize,
    threads: usize,
}

fn args() -> Args {
    let mut a = Args {
        side: 128,
        modes: 20,
        rounds: 4,
        threads: 0,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || -> usize {
            it.next()
                .and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{flag} N"))
        };
        match flag.as_str() {
            "--side" => a.side = value(),
            "--modes" => a.modes = value(),
            "--rounds" => a.rounds = value(),
            "--threads" => a.threads = value(),
            other => panic!("unknown option {other}"),
        }
    }
    a
}

/// The synthetic body of the module documentation.
fn synthetic_body(side: usize, m: usize) -> Body {
    let size = [1.0, 0.2, 0.1];
    let n = side * side * side;
    let at = |i: usize, k: usize| {
        let c = [i % side, (i / side) % side, i / (side * side)][k];
        (c as f64 / (side - 1) as f64 - 0.5) * size[k]
    };
    let nodes: Vec<[f64; 3]> = (0..n).map(|i| [at(i, 0), at(i, 1), at(i, 2)]).collect();
    let mass = 7850.0 * size[0] * size[1] * size[2];
    let w = mass / n as f64;
    let triplets: Vec<Triplet<usize, usize, f64>> = (0..n).map(|i| Triplet::new(i, i, w)).collect();
    let ms = SparseColMat::try_new_from_triplets(n, n, &triplets).expect("diagonal M_s");
    let modes = Mat::from_fn(3 * n, m, |r, j| {
        let (i, c) = (r / 3, r % 3);
        let t = nodes[i][0] / size[0] + 2.0 * nodes[i][1] / size[1] + 3.0 * nodes[i][2] / size[2];
        ((j + 1) as f64 * t + 0.3 * c as f64).sin() * if c == j % 3 { 1.0 } else { 0.1 }
    });
    let freq: Vec<f64> = (0..m).map(|j| 50.0 * (j + 1) as f64).collect();
    let omega2 = |j: usize| (2.0 * std::f64::consts::PI * freq[j]).powi(2);
    let k_ff = Mat::from_fn(m, m, |i, j| if i == j { omega2(i) } else { 0.0 });
    let damping = Damping::Uniform(0.01);
    let invariants =
        Invariants::from_parts(&nodes, modes.as_ref(), ms.as_ref(), k_ff.as_ref(), &damping)
            .expect("invariants");
    let metadata = BodyMetadata {
        tool_version: env!("CARGO_PKG_VERSION").into(),
        mesh_name: "synthetic grid".into(),
        mesh_sha256: "00".repeat(32),
        config: serde_json::json!({"benchmark": "body_integrity_bench", "side": side, "modes": m}),
        frame_origin: [0.0; 3],
        frame_axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        modes: freq
            .iter()
            .map(|&f| ModeInfo {
                frequency_hz: f,
                kind: ModeKind::Elastic,
            })
            .collect(),
        damping,
    };
    Body {
        metadata,
        invariants,
        interfaces: vec![],
        full_modes: Some(FullModes {
            node_tags: (1..=n as u64).collect(),
            positions: nodes,
            modes,
            elements: vec![],
            lumped_mass: vec![w; n],
        }),
        stiffening: None,
    }
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let k = s.len();
    if k % 2 == 1 {
        s[k / 2]
    } else {
        0.5 * (s[k / 2 - 1] + s[k / 2])
    }
}

fn range(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

fn timed<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let t = Instant::now();
    let out = f();
    (t.elapsed().as_secs_f64(), out)
}

/// GB/s of BLAKE3 on one thread, BLAKE3 on the rayon pool and SHA-256 over
/// `data` (median of 5, alternating), and over its first MiB hashed `data /
/// 1 MiB` times (in cache: the hashes' own speed, without the memory).
fn hash_throughput(data: &[u8]) {
    let gb = data.len() as f64 / 1e9;
    let chunk = &data[..data.len().min(1 << 20)];
    let repeat = data.len() / chunk.len();
    let hashes: [(&str, &dyn Fn(&[u8]) -> [u8; 32]); 3] = [
        ("blake3, 1 thread", &|d| {
            *blake3::Hasher::new().update(d).finalize().as_bytes()
        }),
        ("blake3, rayon pool", &|d| {
            *blake3::Hasher::new().update_rayon(d).finalize().as_bytes()
        }),
        ("sha256 (sha2 crate)", &|d| HashAlgorithm::Sha256.digest(d)),
    ];
    let (mut whole, mut cached) = ([vec![], vec![], vec![]], [vec![], vec![], vec![]]);
    for _ in 0..5 {
        for (k, (_, h)) in hashes.iter().enumerate() {
            whole[k].push(timed(|| h(data)).0);
            cached[k].push(timed(|| (0..repeat).map(|_| h(chunk)[0]).sum::<u8>()).0);
        }
    }
    for (k, (name, _)) in hashes.iter().enumerate() {
        let (lo, hi) = range(&whole[k]);
        println!(
            "hash {name:<22} {:6.2} GB/s  ({:.3} s for {gb:.3} GB; range {lo:.3}–{hi:.3} s); in cache {:6.2} GB/s",
            gb / median(&whole[k]),
            median(&whole[k]),
            (repeat * chunk.len()) as f64 / 1e9 / median(&cached[k])
        );
    }
}

fn load(path: &Path, verify_digests: bool) -> f64 {
    let opts = LoadOptions { verify_digests };
    let (dt, r) = timed(|| Body::load_with(path, opts));
    std::hint::black_box(r.expect("load"));
    dt
}

fn main() {
    let a = args();
    if a.threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(a.threads)
            .build_global()
            .expect("thread pool");
    }
    let (t_build, body) = timed(|| synthetic_body(a.side, a.modes));
    let dir = std::env::temp_dir().join(format!("ffr-integrity-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary directory");
    let path = dir.join("large.ffrb");
    let (t_save, r) = timed(|| body.save(&path));
    r.expect("save");
    let size = std::fs::metadata(&path).expect("file").len();
    println!(
        "body: {} nodes, {} modes, modes/full {:.3} GB, file {:.3} GB; built in {t_build:.1} s, saved in {t_save:.2} s; {} threads",
        a.side.pow(3),
        a.modes,
        (24 * a.side.pow(3) * a.modes) as f64 / 1e9,
        size as f64 / 1e9,
        rayon::current_num_threads()
    );
    let (loaded, info) = Body::load_with(&path, LoadOptions::default()).expect("load");
    assert_eq!(loaded, body, "the loaded body differs");
    println!("file check: {info:?}");
    drop((loaded, body));
    hash_throughput(&std::fs::read(&path).expect("read"));
    let (mut with, mut without, mut read) = (vec![], vec![], vec![]);
    for _ in 0..a.rounds {
        with.push(load(&path, true));
        without.push(load(&path, false));
        without.push(load(&path, false));
        with.push(load(&path, true));
        read.push(timed(|| std::hint::black_box(std::fs::read(&path).expect("read"))).0);
    }
    for (name, v) in [
        ("load, digests verified (A)", &with),
        ("load, no digest check (B)", &without),
        ("std::fs::read (I/O floor)", &read),
    ] {
        let (lo, hi) = range(v);
        println!(
            "{name:<30} median {:.3} s  range {lo:.3}–{hi:.3} s  ({} runs)",
            median(v),
            v.len()
        );
    }
    let cost = median(&with) - median(&without);
    println!(
        "cost of the check: {cost:.3} s per load = {:.1} % of a checked load, {:.3} s per GB of file",
        100.0 * cost / median(&with),
        cost / (size as f64 / 1e9)
    );
    std::fs::remove_dir_all(&dir).ok();
}
