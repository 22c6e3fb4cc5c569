//! Deterministic mutations of valid inputs: bit flips, byte changes,
//! insertions, deletions, truncations, duplicated or swapped chunks, lines and
//! sections, numbers replaced by extreme values and binary fields (4 or 8
//! bytes) overwritten with extreme bit patterns.

/// xorshift-multiply generator (SplitMix64): a fixed seed gives the same cases
/// on every machine.
pub struct Rng(u64);

impl Rng {
    /// The generator of case `case` of the parser `name` under `seed`: each
    /// case can be replayed on its own.
    pub fn for_case(seed: u64, name: &str, case: usize) -> Rng {
        let h = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
        });
        Rng(seed ^ h ^ (case as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15))
    }

    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Numbers a text field may be replaced with: overflow, signed zero,
/// non-finite values, counts beyond every integer type, negative indices,
/// subnormals and near-numbers.
pub const EXTREME_NUMBERS: [&str; 26] = [
    "1e308",
    "-1e308",
    "1e309",
    "-0",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "0",
    "-1",
    "-2",
    "2147483647",
    "2147483648",
    "-2147483649",
    "4294967296",
    "9223372036854775807",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999",
    "1e-320",
    "5e-324",
    "0x10",
    "1_000",
    "+1",
    ".5",
    "1e",
];

/// Bit patterns a binary field may be overwritten with.
const EXTREME_BITS: [u64; 14] = [
    0x7ff8_0000_0000_0000, // NaN
    0x7ff0_0000_0000_0000, // +inf
    0xfff0_0000_0000_0000, // -inf
    0x8000_0000_0000_0000, // -0.0 / i64::MIN
    0x7fe1_ccf3_85eb_c8a0, // 1e308
    1,                     // smallest subnormal
    u64::MAX,              // -1
    0x7fff_ffff,
    0x8000_0000,
    0xffff_ffff,
    1 << 32,
    1 << 53,
    0x7fff_ffff_ffff_ffff,
    0,
];

/// Bytes that matter to the parsers' syntax.
const SYNTAX_BYTES: &[u8] = b"\n \t-+.0159e$\"[]{}=,#\\\x00\xff\x80";

/// Tokens inserted whole.
const TOKENS: [&str; 12] = [
    "\n",
    "$EndNodes\n",
    "$Elements\n",
    "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n",
    "[x]\n",
    "[[body]]\n",
    "a = 1\n",
    "\"",
    "{",
    "}",
    "]",
    "\u{feff}",
];

/// Applies 1 to 3 random mutations to `input`, and more while the result is
/// still `input` (a swap of a piece with itself, a byte set to its value);
/// returns the result and a compact description (`op@offset…` per mutation).
pub fn mutate(rng: &mut Rng, input: &[u8]) -> (Vec<u8>, String) {
    let mut b = input.to_vec();
    let n = 1 + rng.below(3);
    let mut ops: Vec<String> = (0..n).map(|_| mutate_once(rng, &mut b)).collect();
    while b == input && ops.len() < 16 {
        ops.push(mutate_once(rng, &mut b));
    }
    (b, ops.join(" "))
}

fn mutate_once(rng: &mut Rng, b: &mut Vec<u8>) -> String {
    if b.is_empty() {
        b.extend_from_slice(rng.pick(&TOKENS).as_bytes());
        return "token@0".into();
    }
    let len = b.len();
    let p = rng.below(len);
    match rng.below(12) {
        0 => {
            let bit = rng.below(8);
            b[p] ^= 1 << bit;
            format!("flip@{p}.{bit}")
        }
        1 => {
            let v = *rng.pick(SYNTAX_BYTES);
            b[p] = v;
            format!("set@{p}={v:#04x}")
        }
        2 => {
            let k = 1 + rng.below(8);
            let bytes: Vec<u8> = (0..k).map(|_| rng.next() as u8).collect();
            b.splice(p..p, bytes);
            format!("insert@{p}+{k}")
        }
        3 => {
            let t = rng.pick(&TOKENS);
            b.splice(p..p, t.bytes());
            format!("token@{p}={t:?}")
        }
        4 => {
            let k = (1 + rng.below(64)).min(len - p);
            b.drain(p..p + k);
            format!("delete@{p}-{k}")
        }
        5 => {
            b.truncate(p);
            format!("truncate@{p}")
        }
        6 => {
            let k = (1 + rng.below(256)).min(len - p);
            let chunk = b[p..p + k].to_vec();
            let q = rng.below(len + 1);
            b.splice(q..q, chunk);
            format!("copy@{p}+{k}->{q}")
        }
        7 => lines(rng, b, |l| !l.is_empty()),
        8 => lines(rng, b, |l| {
            (l.starts_with(b"$") && !l.starts_with(b"$End")) || l.starts_with(b"[")
        }),
        9 | 10 => number(rng, b),
        _ => {
            let v = *rng.pick(&EXTREME_BITS);
            let (w, big) = (if rng.below(2) == 0 { 8 } else { 4 }, rng.below(4) == 0);
            let p = p.min(len.saturating_sub(w));
            let bytes = if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            let bytes = if big { &bytes[8 - w..] } else { &bytes[..w] };
            for (i, x) in bytes.iter().enumerate().take(len - p) {
                b[p + i] = *x;
            }
            format!("bits{w}{}@{p}={v:#x}", if big { "be" } else { "le" })
        }
    }
}

/// Splits `b` into pieces, each starting at a line for which `start` holds
/// (lines, or sections `$Name` / `[table]`), and duplicates, swaps or drops
/// one.
fn lines(rng: &mut Rng, b: &mut Vec<u8>, start: impl Fn(&[u8]) -> bool) -> String {
    let mut cuts = vec![0];
    let mut at = 0;
    for line in b.split_inclusive(|&c| c == b'\n') {
        if at > 0 && start(line) {
            cuts.push(at);
        }
        at += line.len();
    }
    cuts.push(b.len());
    let pieces: Vec<Vec<u8>> = cuts.windows(2).map(|w| b[w[0]..w[1]].to_vec()).collect();
    let (i, j) = (rng.below(pieces.len()), rng.below(pieces.len()));
    let mut out = pieces.clone();
    let what = match rng.below(3) {
        0 => {
            out.insert(j, pieces[i].clone());
            "dup"
        }
        1 => {
            out.swap(i, j);
            "swap"
        }
        _ => {
            out.remove(i);
            "drop"
        }
    };
    *b = out.concat();
    format!("{what}-piece{i}/{}@{j}", pieces.len())
}

/// Replaces one number of the text (a run of digits with its sign, point and
/// exponent) by an extreme value.
fn number(rng: &mut Rng, b: &mut Vec<u8>) -> String {
    let is_num = |c: u8| c.is_ascii_digit() || matches!(c, b'.' | b'e' | b'E' | b'+' | b'-');
    let mut spans = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() || (matches!(b[i], b'-' | b'+' | b'.') && i + 1 < b.len()) {
            let s = i;
            while i < b.len() && is_num(b[i]) {
                i += 1;
            }
            if b[s..i].iter().any(u8::is_ascii_digit) {
                spans.push(s..i);
            }
        }
        i += 1;
    }
    if spans.is_empty() {
        return "no-number".into();
    }
    let r = rng.pick(&spans).clone();
    let v = rng.pick(&EXTREME_NUMBERS);
    let at = r.start;
    b.splice(r, v.bytes());
    format!("number@{at}={v}")
}
