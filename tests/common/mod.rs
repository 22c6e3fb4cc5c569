//! Meshes built in code for the Rust tests.
#![allow(dead_code)]

use ffr_reduce::mesh::{ElementBlock, ElementKind, Mesh, PhysicalGroup};
use std::path::PathBuf;

/// A structured hex8 mesh of the box `[0, lx] × [0, ly] × [0, lz]` shifted by
/// `origin`, with `n[k]` elements along axis k; gmsh hex8 node order.
pub fn box_hex8(l: [f64; 3], n: [usize; 3], origin: [f64; 3]) -> Mesh {
    let id = |i: usize, j: usize, k: usize| i + (n[0] + 1) * (j + (n[1] + 1) * k);
    let mut nodes = Vec::new();
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                let f = [
                    i as f64 / n[0] as f64,
                    j as f64 / n[1] as f64,
                    k as f64 / n[2] as f64,
                ];
                nodes.push([
                    origin[0] + l[0] * f[0],
                    origin[1] + l[1] * f[1],
                    origin[2] + l[2] * f[2],
                ]);
            }
        }
    }
    let mut conn = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                conn.extend_from_slice(&[
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1),
                ]);
            }
        }
    }
    let ne = n[0] * n[1] * n[2];
    let nn = nodes.len();
    Mesh {
        path: PathBuf::from("box.msh"),
        node_tags: (1..=nn as u64).collect(),
        nodes,
        blocks: vec![ElementBlock {
            kind: ElementKind::Hex8,
            tags: (1..=ne as u64).collect(),
            entities: vec![1; ne],
            connectivity: conn,
        }],
        groups: vec![PhysicalGroup {
            dim: 3,
            tag: 1,
            name: "box".into(),
            entities: vec![1],
            element_count: ne,
            nodes: (0..nn).collect(),
        }],
        dropped_nodes: 0,
        warnings: vec![],
    }
}

/// Adds a surface group (dim 2) `name` with tag `tag` holding the nodes on
/// the plane `x = x`.
pub fn add_x_face_group(mesh: &mut Mesh, tag: i32, name: &str, x: f64) {
    let nodes: Vec<usize> = (0..mesh.nodes.len())
        .filter(|&i| (mesh.nodes[i][0] - x).abs() < 1e-12)
        .collect();
    mesh.groups.push(PhysicalGroup {
        dim: 2,
        tag,
        name: name.into(),
        entities: vec![],
        element_count: 0,
        nodes,
    });
}
