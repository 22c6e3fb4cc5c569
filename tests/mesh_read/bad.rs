//! The malformed corpus of `tests/data/bad/` and fuzz-style robustness
//! tests: truncations and corrupted bytes must give errors, never panics.

use super::{bytes, data};
use ffr_reduce::mesh::{Location, Mesh, MeshError};

// --- malformed corpus -------------------------------------------------------------

#[test]
fn malformed_files_give_clear_errors() {
    use Location::{Byte, Line};
    #[rustfmt::skip]
    let cases: &[(&str, Option<Location>, &[&str])] = &[
        ("empty.msh", Some(Location::None), &["empty", "$MeshFormat"]),
        ("not_a_mesh.msh", Some(Line(1)), &["not a gmsh mesh file", "expected '$MeshFormat'", "This is a text file"]),
        ("version_30.msh", Some(Line(2)), &["version '3.0' is not supported", "2.2 and 4.1"]),
        ("version_40.msh", Some(Line(2)), &["version '4' is not supported", "2.2 and 4.1"]),
        ("data_size_4.msh", Some(Line(2)), &["data size 4", "expected 8"]),
        ("few_nodes_22.msh", Some(Line(10)), &["announced 5 nodes", "only 4", "'$EndNodes'"]),
        ("many_nodes_22.msh", Some(Line(9)), &["expected '$EndNodes' after the 3 nodes announced", "found '4'"]),
        ("few_elements_41.msh", Some(Line(20)), &["announced 2 elements", "only 1", "'$EndElements'"]),
        ("wrong_total_41.msh", Some(Line(14)), &["announced 5 nodes", "hold 4"]),
        ("unknown_type_22.msh", Some(Line(13)), &["element 1", "unknown gmsh element type 99"]),
        ("unknown_type_41.msh", Some(Line(18)), &["unknown gmsh element type 99"]),
        ("pyramid_22.msh", Some(Line(14)), &["element 7", "type 7 (5-node pyramid) is not supported", "tet4 (4)"]),
        ("pyramid_41.msh", Some(Line(18)), &["element 8", "type 7 (5-node pyramid) is not supported"]),
        ("pyramid_22b.msh", None, &["element 1", "type 7 (5-node pyramid) is not supported"]),
        ("missing_endnodes_22.msh", Some(Line(10)), &["expected '$EndNodes'", "found '$Elements'"]),
        ("missing_endnodes_41.msh", Some(Line(15)), &["expected '$EndNodes'", "found '$Elements'"]),
        ("missing_node_22.msh", Some(Line(13)), &["element 1 references node 99", "not defined in $Nodes"]),
        ("missing_node_41.msh", Some(Line(19)), &["element 1 references node 77", "not defined in $Nodes"]),
        ("duplicate_node_22.msh", Some(Line(8)), &["duplicate node tag 2"]),
        ("non_numeric_22.msh", Some(Line(7)), &["expected a node y coordinate", "found 'zero'"]),
        ("huge_count_22.msh", Some(Line(12)), &["1000000000000000 elements", "truncated"]),
        ("huge_count_41.msh", Some(Line(5)), &["1000000000000000 nodes", "truncated"]),
        ("huge_count_41b.msh", None, &["1000000000000000 nodes", "truncated"]),
        ("negative_count_41.msh", Some(Line(5)), &["expected the number of nodes", "found '-4'"]),
        ("no_volume_22.msh", Some(Location::None), &["no volume elements (tetrahedra, hexahedra, prisms) in the mesh; found:", "1 surface"]),
        ("no_elements_41.msh", Some(Location::None), &["no $Elements section"]),
        ("unclosed_section.msh", Some(Line(4)), &["$Periodic", "not closed", "'$EndPeriodic'"]),
        ("truncated_41a.msh", Some(Line(36)), &["unexpected end of file", "expected"]),
        ("truncated_41b.msh", None, &["truncated"]),
        ("truncated_22b.msh", None, &["truncated"]),
        ("bad_endianness_41b.msh", Some(Byte(20)), &["binary int 1", "byte order"]),
    ];
    let dir = data("bad");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = cases.iter().map(|c| c.0.to_string()).collect();
    listed.sort();
    assert_eq!(on_disk, listed, "every file of tests/data/bad is tested");
    for (file, loc, subs) in cases {
        let path = dir.join(file);
        let e = Mesh::read(&path).expect_err(file);
        let s = e.to_string();
        assert!(s.starts_with(&path.display().to_string()), "{s}");
        match loc {
            Some(l) => assert_eq!(e.location, *l, "{s}"),
            None => assert!(matches!(e.location, Byte(_)), "{s}"),
        }
        match e.location {
            Line(l) => assert!(s.contains(&format!(":{l}: ")), "{s}"),
            Byte(b) => assert!(s.contains(&format!("(byte offset {b})")), "{s}"),
            Location::None => {}
        }
        for sub in *subs {
            assert!(s.contains(sub), "{s}\n  should contain: {sub}");
        }
    }
}

// --- fuzz-style robustness ----------------------------------------------------------

/// Checks an error's location lies inside the input.
fn check_error(e: &MeshError, input: &[u8]) {
    match e.location {
        Location::Byte(b) => assert!(b <= input.len(), "{e}"),
        Location::Line(l) => {
            assert!(
                l <= input.iter().filter(|&&c| c == b'\n').count() + 1,
                "{e}"
            )
        }
        Location::None => {}
    }
    assert!(!e.message.is_empty());
}

#[test]
fn every_truncation_is_an_error() {
    for f in [
        "tet4_22a.msh",
        "tet4_22b.msh",
        "tet4_41a.msh",
        "tet4_41b.msh",
        "mixed_41b.msh",
        "hex20_22b.msh",
    ] {
        let b = bytes(f);
        let end = b.windows(12).rposition(|w| w == b"$EndElements").unwrap() + 12;
        for cut in 0..b.len() {
            let r = Mesh::from_bytes(f, &b[..cut]);
            match r {
                Err(e) => check_error(&e, &b[..cut]),
                Ok(_) => assert!(cut >= end, "{f} cut at {cut} was accepted"),
            }
        }
    }
}

/// Deterministic xorshift generator.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

#[test]
fn corrupted_bytes_never_panic() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let specials = [0u8, 0xff, b'$', b'\n', b' ', b'9', b'-', b'"', 0x7f, 0x80];
    for f in [
        "tet4_22a.msh",
        "tet4_22b.msh",
        "tet4_41a.msh",
        "tet4_41b.msh",
        "tet10_41b.msh",
        "sparse_22b.msh",
    ] {
        let orig = bytes(f);
        for _ in 0..3000 {
            let mut b = orig.clone();
            let flips = 1 + rng.next() % 3;
            for _ in 0..flips {
                let at = (rng.next() % b.len() as u64) as usize;
                let r = rng.next();
                b[at] = if r & 1 == 0 {
                    specials[(r / 2 % specials.len() as u64) as usize]
                } else {
                    (r >> 8) as u8
                };
            }
            if let Err(e) = Mesh::from_bytes(f, &b) {
                check_error(&e, &b);
            }
        }
        // Every single byte set to 0xff (hits every count field of binary files).
        for at in 0..orig.len() {
            let mut b = orig.clone();
            b[at] = 0xff;
            if let Err(e) = Mesh::from_bytes(f, &b) {
                check_error(&e, &b);
            }
        }
    }
}
