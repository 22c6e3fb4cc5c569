"""A mesh of two element kinds and two physical volumes with different
materials (`--material GROUP=E,NU,RHO`): hex8 + wedge6 and hex20 + wedge15.

Reference: the gmsh-shape-function assembler (gmsh_fem.py) with an exact
Gauss rule per kind (boxes and right prisms: polynomial integrands), so
K and M must agree to rounding (1e-10).
"""

import numpy as np
import pytest

import ffr
import gmsh_fem
import meshgen

STEEL = (210e9, 0.3, 7850.0)
ALU = (70e9, 0.33, 2700.0)
KINDS = {1: ("hex8", "wedge6"), 2: ("hex20", "wedge15")}


@pytest.mark.parametrize("order", [1, 2])
def test_two_kinds_two_materials(order, meshes, ffr_bin):
    hexk, wedgek = KINDS[order]
    path = meshgen.mixed_beam(meshes / f"mixed_{order}.msh", order=order)
    alu = "right={!r},{!r},{!r}".format(*ALU)
    ours = ffr.assemble(ffr_bin, path, meshes / f"mixed_{order}_out", "--material", alu)
    rules = {k: gmsh_fem.gmsh_rule(k, 6) for k in (hexk, wedgek)}
    K, M = gmsh_fem.matrices(path, ours.tags, *STEEL, kind_rule=rules,
                             kind_material={hexk: STEEL, wedgek: ALU})
    assert ffr.rel_fro(ours.K, K) <= 1e-10, ffr.worst_entries(ours.K, K, ours.tags)
    assert ffr.rel_fro(ours.M, M) <= 1e-10, ffr.worst_entries(ours.M, M, ours.tags)

    info = ffr.info(ffr_bin, path, "--material", alu)
    _, elements = meshgen.read_msh(path)
    assert info["elements"] == {k: len(c) for k, c in elements}
    half = 1.0 * 0.05 * 0.05
    assert info["volume"] == pytest.approx(2 * half, rel=1e-12)
    assert info["mass"] == pytest.approx((STEEL[2] + ALU[2]) * half, rel=1e-12)
    # centre of mass shifts toward the denser (steel, y < 0.05) half
    y = (STEEL[2] * 0.025 + ALU[2] * 0.075) / (STEEL[2] + ALU[2])
    np.testing.assert_allclose(info["center_of_mass"], [0.5, y, 0.025], rtol=0, atol=1e-13)
    groups = {g["name"]: g for g in info["groups"]}
    assert groups["left"]["elements"] == len(dict(elements)[hexk])
    assert groups["right"]["elements"] == len(dict(elements)[wedgek])
