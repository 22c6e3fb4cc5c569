//! Inertia invariants: analytic rigid-body properties of a box, a dense
//! brute-force evaluation of every invariant, the mean-axis conditions of
//! free modes, frame rotation, damping, and thread-count independence.

mod body_common;
mod common;

use body_common::Frame;
use faer::Mat;
use ffr_reduce::body::{Body, BodySource, Damping, ElementSet, Invariants};
use ffr_reduce::fem::{Material, MaterialAssignment};
use ffr_reduce::mesh::Mesh;

const L: [f64; 3] = [0.6, 0.2, 0.1];
const ORIGIN: [f64; 3] = [0.3, -0.1, 0.7];
const RHO: f64 = 2700.0;

fn material() -> MaterialAssignment {
    MaterialAssignment::uniform(Material {
        youngs_modulus: 70e9,
        poisson_ratio: 0.33,
        density: RHO,
    })
}

/// The box with surface groups `left` (x = x0) and `right` (x = x0 + L).
fn box_mesh(n: [usize; 3]) -> Mesh {
    let mut mesh = common::box_hex8(L, n, ORIGIN);
    for (tag, name, x) in [(2, "left", ORIGIN[0]), (3, "right", ORIGIN[0] + L[0])] {
        common::add_x_face_group(&mut mesh, tag, name, x);
    }
    mesh
}

fn body(mesh: &Mesh, modes: usize, frame: Frame, damping: &Damping) -> Body {
    let (asm, basis) = body_common::free_basis(mesh, &material(), modes, frame, &["left", "right"]);
    Body::from_basis(
        &basis,
        asm.scalar_mass.as_ref(),
        BodySource::default(),
        damping,
        Some(ElementSet::from_mesh(mesh)),
    )
    .unwrap()
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

fn analytic_inertia(m: f64) -> [f64; 3] {
    [
        m / 12.0 * (L[1] * L[1] + L[2] * L[2]),
        m / 12.0 * (L[0] * L[0] + L[2] * L[2]),
        m / 12.0 * (L[0] * L[0] + L[1] * L[1]),
    ]
}

#[test]
#[allow(clippy::needless_range_loop)]
fn box_mass_properties_are_analytic_in_every_frame() {
    let mesh = box_mesh([6, 2, 2]);
    let m = RHO * L[0] * L[1] * L[2];
    let j = analytic_inertia(m);
    let rot = body_common::rotation([1.0, 2.0, 3.0], 0.7);
    for frame in [Frame::Mesh, Frame::CenterOfMass, Frame::Rotated(rot)] {
        let b = body(&mesh, 4, frame, &Damping::None);
        let mp = b.invariants.mass_properties();
        assert!(rel(mp.mass, m, m) < 1e-12, "{frame:?}: mass {}", mp.mass);
        let c_mesh: [f64; 3] = std::array::from_fn(|k| ORIGIN[k] + L[k] / 2.0);
        let c_expected = match frame {
            Frame::Mesh => c_mesh,
            _ => [0.0; 3],
        };
        for k in 0..3 {
            assert!(
                (mp.center_of_mass[k] - c_expected[k]).abs() < 1e-12 * L[0],
                "{frame:?}: c = {:?}",
                mp.center_of_mass
            );
        }
        let a = match frame {
            Frame::Rotated(r) => r,
            _ => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        };
        // J_body = A J Aᵀ
        for p in 0..3 {
            for q in 0..3 {
                let expected: f64 = (0..3).map(|k| a[p][k] * j[k] * a[q][k]).sum();
                assert!(
                    rel(mp.inertia[p][q], expected, j[0]) < 1e-12,
                    "{frame:?}: J[{p}][{q}]"
                );
                assert_eq!(mp.inertia[p][q], mp.inertia[q][p]);
            }
        }
    }
}

/// Every invariant against a dense evaluation of its defining quadratic form.
#[test]
fn invariants_match_dense_quadratic_forms() {
    let mesh = box_mesh([5, 2, 2]);
    let (asm, basis) = body_common::free_basis(
        &mesh,
        &material(),
        5,
        Frame::Rotated(body_common::rotation([0.0, 1.0, 1.0], 0.3)),
        &[],
    );
    let inv = Invariants::compute(&basis, asm.scalar_mass.as_ref(), &Damping::None).unwrap();
    let ms = asm.scalar_mass.as_ref().to_dense();
    let n = basis.nodes.len();
    let m = basis.modes.ncols();
    let one = Mat::from_fn(n, 1, |_, _| 1.0);
    let x = |k: usize| Mat::from_fn(n, 1, |i, _| basis.nodes[i][k]);
    let phi = |k: usize| Mat::from_fn(n, m, |i, j| basis.modes[(3 * i + k, j)]);
    let form = |a: &Mat<f64>, b: &Mat<f64>| a.transpose() * &ms * b;
    let scale = inv.mass;
    assert!(rel(inv.mass, form(&one, &one)[(0, 0)], scale) < 1e-13);
    for k in 0..3 {
        assert!(rel(inv.first_moment[k], form(&x(k), &one)[(0, 0)], scale) < 1e-13);
        let sb = form(&one, &phi(k));
        for j in 0..m {
            assert!(
                (inv.s_bar[(k, j)] - sb[(0, j)]).abs() < 1e-12 * scale.sqrt(),
                "S̄[{k}][{j}]"
            );
        }
        for l in 0..3 {
            assert!(rel(inv.second_moment[k][l], form(&x(k), &x(l))[(0, 0)], scale) < 1e-13);
            let ikl = form(&x(k), &phi(l));
            let skl = form(&phi(k), &phi(l));
            for i in 0..m {
                assert!(
                    (inv.i_kl(k, l)[i] - ikl[(0, i)]).abs() < 1e-12 * scale.sqrt(),
                    "Ī_{k}{l}"
                );
                for j in 0..m {
                    assert!(
                        (inv.s_kl(k, l)[(i, j)] - skl[(i, j)]).abs() < 1e-12,
                        "S̄_{k}{l}[{i},{j}]"
                    );
                    assert_eq!(
                        inv.s_kl(k, l)[(i, j)],
                        inv.s_kl(l, k)[(j, i)],
                        "S̄_lk = S̄_klᵀ exactly"
                    );
                }
            }
        }
    }
    for i in 0..m {
        for j in 0..m {
            let mff = inv.s_kl(0, 0)[(i, j)] + inv.s_kl(1, 1)[(i, j)] + inv.s_kl(2, 2)[(i, j)];
            assert_eq!(inv.m_ff[(i, j)], mff);
            // M-orthonormal modes: m_ff = I
            assert!((inv.m_ff[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-9);
        }
    }
}

/// Free modes are M-orthogonal to the rigid modes: in a frame at the centre
/// of mass `S̄ = 0` and `∫ x × φ = 0`, i.e. `Ī_kl = Ī_lk` (TR05 §3.3, mean axes).
#[test]
fn free_modes_satisfy_the_mean_axis_conditions() {
    let mesh = box_mesh([6, 2, 2]);
    let b = body(
        &mesh,
        6,
        Frame::Rotated(body_common::rotation([3.0, -1.0, 2.0], 1.1)),
        &Damping::None,
    );
    let inv = &b.invariants;
    let scale = (inv.mass * inv.second_moment[0][0]).sqrt();
    for j in 0..6 {
        for k in 0..3 {
            assert!(
                inv.s_bar[(k, j)].abs() < 1e-8 * inv.mass.sqrt(),
                "S̄[{k}][{j}] = {}",
                inv.s_bar[(k, j)]
            );
            for l in 0..3 {
                assert!(
                    (inv.i_kl(k, l)[j] - inv.i_kl(l, k)[j]).abs() < 1e-8 * scale,
                    "Ī antisymmetric part"
                );
            }
        }
    }
}

#[test]
fn damping_models() {
    let mesh = box_mesh([4, 2, 1]);
    let (asm, basis) = body_common::free_basis(&mesh, &material(), 4, Frame::CenterOfMass, &[]);
    let ms = asm.scalar_mass.as_ref();
    let ray = Invariants::compute(
        &basis,
        ms,
        &Damping::Rayleigh {
            alpha: 2.0,
            beta: 1e-4,
        },
    )
    .unwrap();
    let zeta = Invariants::compute(&basis, ms, &Damping::Uniform(0.05)).unwrap();
    let ratios =
        Invariants::compute(&basis, ms, &Damping::Ratios(vec![0.01, 0.02, 0.03, 0.04])).unwrap();
    for i in 0..4 {
        for j in 0..4 {
            let expected = 2.0 * ray.m_ff[(i, j)] + 1e-4 * ray.k_ff[(i, j)];
            assert_eq!(
                ray.d_ff[(i, j)],
                0.5 * (expected + 2.0 * ray.m_ff[(j, i)] + 1e-4 * ray.k_ff[(j, i)])
            );
        }
        let w = basis.stiffness[(i, i)].sqrt();
        // modal basis: D_ii = 2 ζ ω (either branch of Damping::matrix)
        assert!((zeta.d_ff[(i, i)] - 2.0 * 0.05 * w).abs() < 1e-8 * w);
        assert!((ratios.d_ff[(i, i)] - 2.0 * 0.01 * (i + 1) as f64 * w).abs() < 1e-8 * w);
    }
    let err = Invariants::compute(&basis, ms, &Damping::Ratios(vec![0.01])).unwrap_err();
    assert!(err.to_string().contains("1 ratios given for 4"), "{err}");
}

#[test]
fn invariants_and_file_do_not_depend_on_thread_count() {
    // 31·7·7 = 1519 nodes: two Gram stretches of 1024 nodes.
    let fine = common::box_hex8(L, [30, 6, 6], ORIGIN);
    let (asm, basis) = body_common::synthetic_basis(&fine, &material(), 7);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            Body::from_basis(
                &basis,
                asm.scalar_mass.as_ref(),
                BodySource::default(),
                &Damping::Uniform(0.02),
                None,
            )
            .unwrap()
            .to_bytes()
            .unwrap()
        })
    };
    let one = run(1);
    assert_eq!(one, run(3), "body bytes differ between 1 and 3 threads");
    assert_eq!(one, run(2), "body bytes differ between 1 and 2 threads");
}

#[test]
fn dimension_errors_are_reported() {
    let mesh = box_mesh([2, 1, 1]);
    let (asm, mut basis) = body_common::free_basis(&mesh, &material(), 2, Frame::Mesh, &[]);
    basis.nodes.pop();
    let err = Invariants::compute(&basis, asm.scalar_mass.as_ref(), &Damping::None).unwrap_err();
    assert!(err.to_string().contains("scalar mass"), "{err}");
}
