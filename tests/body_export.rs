//! Exports read back: SID_FEM and MBDyn `.fem` by small parsers, the `.msh`
//! by ffr-reduce's own mesh reader, `.vtu` and JSON structurally.

mod body_common;
mod common;

use ffr_reduce::body::export::{self, ExportFormat, ExportOptions, OutputFrame};
use ffr_reduce::body::{Body, BodySource, Damping, ElementSet};
use ffr_reduce::fem::MaterialAssignment;
use ffr_reduce::mesh::Mesh;
use std::collections::HashMap;
use std::path::PathBuf;

const M: usize = 4;

fn mesh() -> Mesh {
    let mut mesh = common::box_hex8([0.4, 0.1, 0.06], [6, 2, 2], [0.2, 0.0, -0.1]);
    for (tag, name, x) in [(2, "root", 0.2), (3, "tip", 0.6)] {
        common::add_x_face_group(&mut mesh, tag, name, x);
    }
    mesh
}

fn body(frame: body_common::Frame) -> Body {
    let mesh = mesh();
    let (asm, basis) = body_common::free_basis(
        &mesh,
        &MaterialAssignment::default(),
        M,
        frame,
        &["root", "tip"],
    );
    let source = BodySource {
        mesh_name: "box.msh".into(),
        ..Default::default()
    };
    Body::from_basis(
        &basis,
        asm.scalar_mass.as_ref(),
        source,
        &Damping::Uniform(0.02),
        Some(ElementSet::from_mesh(&mesh)),
    )
    .unwrap()
}

fn render(b: &Body, f: ExportFormat, o: &ExportOptions) -> String {
    let mut out = Vec::new();
    export::write(b, f, o, &mut out).unwrap();
    String::from_utf8(out).unwrap()
}

/// SID objects: name → (header fields, m0 entries, m1 entries); frame nodes
/// prefixed `node<k>/`.
type Entries = HashMap<Vec<usize>, f64>;
struct SidObject {
    fields: HashMap<String, usize>,
    m0: Entries,
    m1: Entries,
}

fn parse_sid(text: &str) -> HashMap<String, SidObject> {
    let mut out = HashMap::new();
    let mut node = None;
    let mut current: Option<(String, SidObject)> = None;
    let names = [
        "origin", "phi", "psi", "AP", "mdCM", "J", "Ct", "Cr", "Me", "Gr", "Ge", "Oe", "ksigma",
        "Ke", "De",
    ];
    for line in text.lines() {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("new node") {
            node = Some(
                rest.trim_start_matches([' ', '='])
                    .trim()
                    .parse::<usize>()
                    .unwrap(),
            );
            continue;
        }
        if names.contains(&t) {
            let key = match (node, ["origin", "phi", "psi", "AP"].contains(&t)) {
                (Some(k), true) => format!("node{k}/{t}"),
                _ => t.to_string(),
            };
            current = Some((
                key,
                SidObject {
                    fields: HashMap::new(),
                    m0: HashMap::new(),
                    m1: HashMap::new(),
                },
            ));
            continue;
        }
        if let Some((key, obj)) = current.as_mut() {
            if t == format!("end {}", key.rsplit('/').next().unwrap()) {
                let (k, o) = current.take().unwrap();
                out.insert(k, o);
                continue;
            }
            let (lhs, rhs) = t.split_once('=').unwrap();
            let lhs = lhs.trim();
            if lhs.starts_with("m0(") || lhs.starts_with("m1(") {
                let idx: Vec<usize> = lhs[3..lhs.len() - 1]
                    .split(',')
                    .map(|x| x.trim().parse::<usize>().unwrap() - 1)
                    .collect();
                let v: f64 = rhs.trim().replace('D', "e").parse().unwrap();
                if lhs.starts_with("m0") {
                    &mut obj.m0
                } else {
                    &mut obj.m1
                }
                .insert(idx, v);
            } else {
                obj.fields
                    .insert(lhs.to_string(), rhs.trim().parse().unwrap());
            }
        }
        if t == "end frame" {
            node = None;
        }
    }
    out
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-14 * scale.max(1e-300)
}

#[test]
fn sid_reproduces_the_invariants() {
    let b = body(body_common::Frame::Rotated(body_common::rotation(
        [1.0, 1.0, 0.0],
        0.4,
    )));
    let text = render(&b, ExportFormat::Sid, &ExportOptions::default());
    assert!(
        text.starts_with("    2   4    :No. nodes, No. modes:"),
        "{}",
        &text[..80]
    );
    assert!(text.trim_end().ends_with("end part"));
    let sid = parse_sid(&text);
    let inv = &b.invariants;
    let get0 = |o: &str, r: usize, c: usize| sid[o].m0.get(&vec![r, c]).copied().unwrap_or(0.0);
    let get1 = |o: &str, r: usize, q: usize, c: usize| {
        sid[o].m1.get(&vec![r, q, c]).copied().unwrap_or(0.0)
    };
    for (name, order, nrow, ncol) in [
        ("mdCM", 1, 3, 1),
        ("J", 1, 6, 1),
        ("Ct", 0, M, 3),
        ("Cr", 1, M, 3),
        ("Me", 0, M, M),
        ("Gr", 1, 3, 3 * M),
        ("Ge", 0, M, 3 * M),
        ("Oe", 1, M, 6),
        ("Ke", 0, M, M),
        ("De", 0, M, M),
        ("node2/AP", 1, 3, 3),
    ] {
        let f = &sid[name].fields;
        assert_eq!(
            (f["order"], f["nrow"], f["ncol"], f["nq"]),
            (order, nrow, ncol, M),
            "{name}"
        );
    }
    let mscale = inv.mass;
    for k in 0..3 {
        assert!(close(get0("mdCM", k, 0), inv.first_moment[k], mscale));
    }
    let j0 = inv.inertia_about_origin();
    let jv = [j0[0][0], j0[1][1], j0[2][2], j0[0][1], j0[0][2], j0[1][2]];
    for (c, v) in jv.into_iter().enumerate() {
        assert!(close(get0("J", c, 0), v, j0[0][0]), "J[{c}]");
    }
    for i in 0..M {
        for j in 0..M {
            assert!(close(get0("Me", i, j), inv.m_ff[(i, j)], 1.0));
            assert!(close(
                get0("Ke", i, j),
                inv.k_ff[(i, j)],
                inv.k_ff[(M - 1, M - 1)]
            ));
            assert!(close(
                get0("De", i, j),
                inv.d_ff[(i, j)],
                inv.d_ff[(M - 1, M - 1)]
            ));
            for k in 0..3 {
                // Cr1 antisymmetric in (i, j); Ge = 2 Cr1 re-laid out
                assert_eq!(get1("Cr", i, j, k), -get1("Cr", j, i, k));
                assert_eq!(get0("Ge", i, 3 * j + k), 2.0 * get1("Cr", i, j, k));
            }
        }
        for k in 0..3 {
            assert!(close(get0("Ct", i, k), inv.s_bar[(k, i)], mscale.sqrt()));
            assert!(close(
                get1("mdCM", k, i, 0),
                inv.s_bar[(k, i)],
                mscale.sqrt()
            ));
        }
        // J first order = symmetric part of the Gr block
        for (c, (a, bb)) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
            .into_iter()
            .enumerate()
        {
            let sym = 0.5 * (get0("Gr", a, 3 * i + bb) + get0("Gr", bb, 3 * i + a));
            assert!(
                (get1("J", c, i, 0) - sym).abs() <= 1e-12 * j0[0][0].sqrt(),
                "J1[{c}] mode {i}"
            );
        }
    }
    for (k, itf) in b.interfaces.iter().enumerate() {
        let node = format!("node{}", k + 1);
        for a in 0..3 {
            assert_eq!(get0(&format!("{node}/origin"), a, 0), itf.position[a]);
            assert_eq!(get0(&format!("{node}/AP"), a, a), 1.0);
            for j in 0..M {
                assert_eq!(get0(&format!("{node}/phi"), a, j), itf.translation[(a, j)]);
                assert_eq!(get0(&format!("{node}/psi"), a, j), itf.rotation[(a, j)]);
                assert_eq!(
                    get1(&format!("{node}/origin"), a, j, 0),
                    itf.translation[(a, j)]
                );
            }
        }
        // AP first order = skew(psi_j)
        for j in 0..M {
            assert_eq!(get1(&format!("{node}/AP"), 1, j, 0), itf.rotation[(2, j)]);
            assert_eq!(get1(&format!("{node}/AP"), 0, j, 2), itf.rotation[(1, j)]);
            assert_eq!(get1(&format!("{node}/AP"), 2, j, 1), itf.rotation[(0, j)]);
        }
    }
    assert_eq!(sid["ksigma"].fields["structure"], 0);
    assert!(sid["ksigma"].m0.is_empty());
}

/// Record groups of an MBDyn FEM file: group number → numbers.
fn parse_mbdyn(text: &str) -> HashMap<usize, Vec<String>> {
    let mut groups: HashMap<usize, Vec<String>> = HashMap::new();
    let mut current = None;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("** RECORD GROUP ") {
            current = Some(
                rest.split(',')
                    .next()
                    .unwrap()
                    .trim()
                    .parse::<usize>()
                    .unwrap(),
            );
        } else if line.starts_with("**") {
            continue;
        } else if let Some(g) = current {
            groups
                .entry(g)
                .or_default()
                .extend(line.split_whitespace().map(str::to_string));
        }
    }
    groups
}

#[test]
fn mbdyn_record_groups() {
    let b = body(body_common::Frame::CenterOfMass);
    let nodes = mesh().nodes.len();
    for (only, count) in [(true, 2), (false, 2 + nodes)] {
        let text = render(
            &b,
            ExportFormat::Mbdyn,
            &ExportOptions {
                interface_nodes_only: only,
                ..Default::default()
            },
        );
        let g = parse_mbdyn(&text);
        let f = |v: &String| v.parse::<f64>().unwrap();
        assert_eq!(
            g[&1],
            vec![
                "REV0".to_string(),
                count.to_string(),
                M.to_string(),
                "0".into(),
                "0".into(),
                "0".into()
            ]
        );
        assert_eq!(g[&2].len(), count);
        for grp in 5..=7 {
            assert_eq!(g[&grp].len(), count);
        }
        assert_eq!(g[&8].len(), M * count * 6);
        assert_eq!(g[&9].len(), M * M);
        assert_eq!(g[&11].len(), 6 * count);
        assert_eq!(g[&12].len(), 1 + 3 + 9);
        assert_eq!(g[&13].len(), M * M);
        assert_eq!(f(&g[&12][0]), b.mass());
        for i in 0..M {
            for j in 0..M {
                assert_eq!(f(&g[&10][i * M + j]), b.invariants.k_ff[(i, j)]);
            }
        }
        // master node 2 ("tip"), mode 3: translation and rotation
        let t = &b.interfaces[1];
        let row = &g[&8][(2 * count + 1) * 6..(2 * count + 2) * 6];
        for a in 0..3 {
            assert_eq!(f(&row[a]), t.translation[(a, 2)]);
            assert_eq!(f(&row[3 + a]), t.rotation[(a, 2)]);
        }
        let lumped: f64 = (0..count).map(|n| f(&g[&11][6 * n])).sum();
        if !only {
            assert!(
                (lumped - b.mass()).abs() < 1e-12 * b.mass(),
                "lumped masses sum to the mass"
            );
        }
    }
}

#[test]
fn msh_export_reads_back_with_the_mesh_reader() {
    let b = body(body_common::Frame::Rotated(body_common::rotation(
        [0.0, 0.0, 1.0],
        0.5,
    )));
    let src = mesh();
    let dir = std::env::temp_dir().join(format!("ffr-body-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path: PathBuf = dir.join("modes.msh");
    export::export(&b, ExportFormat::Msh, &path, &ExportOptions::default()).unwrap();
    let back = Mesh::read(&path).unwrap();
    assert_eq!(back.node_tags, src.node_tags);
    assert_eq!(back.blocks[0].connectivity, src.blocks[0].connectivity);
    for (p, q) in back.nodes.iter().zip(&src.nodes) {
        for k in 0..3 {
            assert!(
                (p[k] - q[k]).abs() < 1e-14,
                "mesh-frame coordinates overlay the source mesh"
            );
        }
    }
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.matches("$NodeData").count(), M);
    assert!(text.contains("\"mode 1 ("));
    // body-frame export: the positions are the stored body-frame nodes
    let body_text = render(
        &b,
        ExportFormat::Msh,
        &ExportOptions {
            frame: OutputFrame::Body,
            ..Default::default()
        },
    );
    let f = b.full_modes.as_ref().unwrap();
    let first = body_text
        .lines()
        .skip_while(|l| *l != "$Nodes")
        .nth(2)
        .unwrap();
    let v: Vec<f64> = first
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(v, f.positions[0].to_vec());
    let err = export::export(
        &Body {
            full_modes: None,
            ..b.clone()
        },
        ExportFormat::Vtu,
        &dir.join("x.vtu"),
        &ExportOptions::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("--store-full-modes"), "{err}");
    assert!(!dir.join("x.vtu").exists());
}

#[test]
fn vtu_and_json_exports() {
    let b = body(body_common::Frame::CenterOfMass);
    let vtu = render(&b, ExportFormat::Vtu, &ExportOptions::default());
    let cells = mesh().element_count();
    assert!(vtu.contains(&format!(
        "NumberOfPoints=\"{}\" NumberOfCells=\"{cells}\"",
        mesh().nodes.len()
    )));
    for j in 1..=M {
        assert!(vtu.contains(&format!("Name=\"mode_{j}\" NumberOfComponents=\"3\"")));
    }
    assert_eq!(
        vtu.matches("<DataArray").count(),
        vtu.matches("</DataArray>").count()
    );
    let json: serde_json::Value =
        serde_json::from_str(&render(&b, ExportFormat::Json, &ExportOptions::default())).unwrap();
    assert_eq!(json["invariants"]["mass"].as_f64().unwrap(), b.mass());
    assert_eq!(
        json["invariants"]["S_kl"][1][2][0][3].as_f64().unwrap(),
        b.invariants.s_kl(1, 2)[(0, 3)]
    );
    assert_eq!(
        json["invariants"]["I_kl"][2][0][1].as_f64().unwrap(),
        b.invariants.i_kl(2, 0)[1]
    );
    assert_eq!(
        json["interfaces"][0]["rotation"][2][3].as_f64().unwrap(),
        b.interfaces[0].rotation[(2, 3)]
    );
    assert_eq!(json["modes"].as_array().unwrap().len(), M);
    assert_eq!(json["damping"]["kind"], "uniform");
}
