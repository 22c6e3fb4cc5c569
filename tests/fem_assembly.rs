//! Assembly on multi-element meshes: analytic mass properties of a box,
//! independence of the thread count, pattern and mass-matrix structure.

mod common;

use ffr_reduce::fem::{self, MassProperties, Material, MaterialAssignment};

#[test]
fn box_mass_properties_are_exact() {
    let (l, c0) = ([0.7, 0.3, 0.2], [0.1, -0.4, 2.0]);
    let mesh = common::box_hex8(l, [7, 3, 2], c0);
    let rho = 2700.0;
    let mat = Material {
        density: rho,
        ..Material::STEEL
    };
    let asm = fem::assemble(&mesh, &MaterialAssignment::uniform(mat)).unwrap();
    let p = MassProperties::from_scalar_mass(&asm.scalar_mass, &mesh.nodes);
    let v = l[0] * l[1] * l[2];
    let m = rho * v;
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(rel(asm.volume(), v) < 1e-12);
    assert!(rel(p.mass, m) < 1e-12);
    for k in 0..3 {
        assert!(
            rel(p.center_of_mass[k], c0[k] + l[k] / 2.0) < 1e-12,
            "c[{k}]"
        );
    }
    let j = [
        m / 12.0 * (l[1] * l[1] + l[2] * l[2]),
        m / 12.0 * (l[0] * l[0] + l[2] * l[2]),
        m / 12.0 * (l[0] * l[0] + l[1] * l[1]),
    ];
    for a in 0..3 {
        for b in 0..3 {
            let expected = if a == b { j[a] } else { 0.0 };
            assert!(
                (p.inertia[a][b] - expected).abs() < 1e-12 * j[0],
                "J[{a}][{b}] = {}",
                p.inertia[a][b]
            );
        }
    }
}

#[test]
fn result_does_not_depend_on_thread_count() {
    let mesh = common::box_hex8([1.0, 0.2, 0.1], [10, 3, 2], [0.0; 3]);
    let m = MaterialAssignment::default();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| fem::assemble(&mesh, &m).unwrap())
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.stiffness.val(), b.stiffness.val());
    assert_eq!(a.scalar_mass.val(), b.scalar_mass.val());
}

/// The hex8 box with its elements in a scrambled order (a fixed
/// permutation), as a mesher without locality might write them.
fn scrambled_box() -> ffr_reduce::mesh::Mesh {
    let mut mesh = common::box_hex8([1.0, 0.3, 0.2], [40, 12, 8], [0.0; 3]);
    let b = &mut mesh.blocks[0];
    let ne = b.len();
    // Sorted by a hash of the index: a fixed pseudo-random permutation.
    let hash = |e: usize| (e as u64 ^ 0x9E37_79B9_7F4A_7C15).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    let mut perm: Vec<usize> = (0..ne).collect();
    perm.sort_by_key(|&e| hash(e).rotate_left(29).wrapping_mul(0x94D0_49BB_1331_11EB));
    let nn = b.kind.node_count();
    let conn = b.connectivity.clone();
    let (tags, entities) = (b.tags.clone(), b.entities.clone());
    for (new, &old) in perm.iter().enumerate() {
        b.connectivity[new * nn..(new + 1) * nn].copy_from_slice(&conn[old * nn..(old + 1) * nn]);
        b.tags[new] = tags[old];
        b.entities[new] = entities[old];
    }
    mesh
}

#[test]
fn colouring_is_a_valid_parallel_schedule_whatever_the_element_order() {
    use ffr_reduce::fem::pattern::colour_elements;
    let mesh = scrambled_box();
    let ne = mesh.blocks[0].len();
    let run = 64;
    let c = colour_elements(&mesh, run);
    // Every element exactly once.
    let mut seen = vec![0u32; ne];
    for &e in &c.order[0] {
        seen[e as usize] += 1;
    }
    assert!(seen.iter().all(|&k| k == 1));
    let runs: usize = c.colours.iter().map(Vec::len).sum();
    assert_eq!(runs, ne.div_ceil(run));
    // No node in two runs of one colour.
    let mut owner = vec![usize::MAX; mesh.nodes.len()];
    for (ci, colour) in c.colours.iter().enumerate() {
        owner.fill(usize::MAX);
        for (ri, &(bi, first, end)) in colour.iter().enumerate() {
            assert!(first < end && end as usize <= ne);
            for &e in &c.order[bi as usize][first as usize..end as usize] {
                for &a in mesh.blocks[bi as usize].element(e as usize) {
                    assert!(
                        owner[a] == usize::MAX || owner[a] == ri,
                        "node {a} in runs {} and {ri} of colour {ci}",
                        owner[a]
                    );
                    owner[a] = ri;
                }
            }
        }
    }
    // Parallel work: in mesh order every run of this scrambled mesh meets
    // every other (one run per colour); in spatial order a run meets only
    // its neighbours, and most runs share a colour with several others.
    let colours = c.colours.len();
    let in_big: usize = c
        .colours
        .iter()
        .filter(|r| r.len() >= 4)
        .map(Vec::len)
        .sum();
    assert!(colours <= 40, "{colours} colours for {runs} runs");
    assert!(
        4 * in_big >= 3 * runs,
        "{in_big} of {runs} runs in colours of ≥ 4 runs"
    );
    // Deterministic.
    assert_eq!(colour_elements(&mesh, run), c);
}

#[test]
fn scrambled_element_order_gives_the_same_matrices_to_rounding() {
    let m = MaterialAssignment::default();
    let a = fem::assemble(
        &common::box_hex8([1.0, 0.3, 0.2], [40, 12, 8], [0.0; 3]),
        &m,
    )
    .unwrap();
    let b = fem::assemble(&scrambled_box(), &m).unwrap();
    assert_eq!(a.stiffness.col_ptr(), b.stiffness.col_ptr());
    assert_eq!(a.stiffness.row_idx(), b.stiffness.row_idx());
    let scale = a.stiffness.val().iter().fold(0.0f64, |s, v| s.max(v.abs()));
    for (x, y) in a.stiffness.val().iter().zip(b.stiffness.val()) {
        assert!((x - y).abs() <= 1e-14 * scale, "{x} vs {y}");
    }
    let mscale = a
        .scalar_mass
        .val()
        .iter()
        .fold(0.0f64, |s, v| s.max(v.abs()));
    for (x, y) in a.scalar_mass.val().iter().zip(b.scalar_mass.val()) {
        assert!((x - y).abs() <= 1e-14 * mscale, "{x} vs {y}");
    }
    assert!((a.volume() - b.volume()).abs() <= 1e-14);
}

#[test]
fn vector_mass_is_scalar_mass_kron_identity() {
    let mesh = common::box_hex8([1.0, 0.5, 0.25], [2, 2, 1], [0.0; 3]);
    let asm = fem::assemble(&mesh, &MaterialAssignment::default()).unwrap();
    let ms = asm.scalar_mass.as_ref().to_dense();
    let m = asm.mass().as_ref().to_dense();
    let n = ms.nrows();
    for i in 0..3 * n {
        for j in 0..3 * n {
            let expected = if i % 3 == j % 3 {
                ms[(i / 3, j / 3)]
            } else {
                0.0
            };
            assert_eq!(m[(i, j)], expected);
        }
    }
    // The pattern of K holds exactly the node pairs that share an element:
    // in a 2×2×1 brick mesh a corner node touches 8 nodes, the two centre
    // nodes all 18.
    let p = &asm.pattern;
    let counts: Vec<usize> = (0..n).map(|j| p.col_ptr[j + 1] - p.col_ptr[j]).collect();
    assert_eq!(*counts.iter().min().unwrap(), 8);
    assert_eq!(*counts.iter().max().unwrap(), 18);
}

#[test]
fn components_count_disconnected_parts() {
    let mut mesh = common::box_hex8([1.0, 0.5, 0.25], [2, 1, 1], [0.0; 3]);
    let asm = fem::assemble(&mesh, &MaterialAssignment::default()).unwrap();
    assert_eq!(asm.pattern.components().1, 1);
    // A second, disjoint copy of the box: two parts.
    let other = common::box_hex8([1.0, 0.5, 0.25], [2, 1, 1], [3.0, 0.0, 0.0]);
    let offset = mesh.nodes.len();
    mesh.nodes.extend_from_slice(&other.nodes);
    mesh.node_tags
        .extend(other.node_tags.iter().map(|t| t + 1000));
    let b = &other.blocks[0];
    mesh.blocks[0]
        .connectivity
        .extend(b.connectivity.iter().map(|&a| a + offset));
    mesh.blocks[0].tags.extend(b.tags.iter().map(|t| t + 1000));
    mesh.blocks[0].entities.extend_from_slice(&b.entities);
    let asm = fem::assemble(&mesh, &MaterialAssignment::default()).unwrap();
    let (component, count) = asm.pattern.components();
    assert_eq!(count, 2);
    assert!(
        component[..offset].iter().all(|&c| c == 0) && component[offset..].iter().all(|&c| c == 1)
    );
}

#[test]
fn vector_patterns_match_their_definition_with_a_node_of_no_element() {
    use faer::sparse::SymbolicSparseColMatRef;
    let mut mesh = common::box_hex8([1.0, 0.5, 0.25], [30, 4, 3], [0.0; 3]);
    // A node no element uses: an empty column in every pattern.
    mesh.nodes.insert(7, [5.0, 5.0, 5.0]);
    mesh.node_tags.push(mesh.node_tags.len() as u64 + 1);
    for a in &mut mesh.blocks[0].connectivity {
        if *a >= 7 {
            *a += 1;
        }
    }
    let asm = fem::assemble(&mesh, &MaterialAssignment::default()).unwrap();
    let p = &asm.pattern;
    assert!(p.rows(7).is_empty());
    // The definitions, built column by column.
    let (mut vec_ptr, mut vec_rows) = (vec![0usize], Vec::new());
    let (mut kron_ptr, mut kron_rows) = (vec![0usize], Vec::new());
    for j in 0..p.n {
        for c in 0..3 {
            for &i in p.rows(j) {
                vec_rows.extend([3 * i, 3 * i + 1, 3 * i + 2]);
                kron_rows.push(3 * i + c);
            }
            vec_ptr.push(vec_rows.len());
            kron_ptr.push(kron_rows.len());
        }
    }
    let k = asm.stiffness.symbolic();
    assert_eq!(k.col_ptr(), &vec_ptr[..]);
    assert_eq!(k.row_idx(), &vec_rows[..]);
    let m = asm.mass();
    assert_eq!(m.symbolic().col_ptr(), &kron_ptr[..]);
    assert_eq!(m.symbolic().row_idx(), &kron_rows[..]);
    // faer's own checks of a valid pattern (sorted, unique, in range).
    let n3 = 3 * p.n;
    SymbolicSparseColMatRef::new_checked(n3, n3, k.col_ptr(), None, k.row_idx());
    SymbolicSparseColMatRef::new_checked(n3, n3, &kron_ptr, None, &kron_rows);
    // Values: M = M_s ⊗ I₃ entry by entry, K symmetric.
    let ms = asm.scalar_mass.as_ref();
    for j in 0..p.n {
        for c in 0..3 {
            let col = 3 * j + c;
            let range = m.symbolic().col_range(col);
            for (&r, &v) in m.symbolic().row_idx()[range.clone()]
                .iter()
                .zip(&m.val()[range])
            {
                assert_eq!(v, ms.get(r / 3, j).copied().unwrap());
            }
        }
    }
    let kd = asm.stiffness.as_ref().to_dense();
    for d in 21..24 {
        assert_eq!(kd.col(d).norm_l2(), 0.0);
    }
    for i in 0..n3 {
        for j in 0..i {
            // Symmetric to rounding (a node's own 3 × 3 block is summed
            // in two orders).
            let scale = (kd[(i, i)] * kd[(j, j)]).abs().sqrt();
            assert!(
                (kd[(i, j)] - kd[(j, i)]).abs() <= 1e-14 * scale,
                "K[{i}, {j}]"
            );
        }
    }
}
