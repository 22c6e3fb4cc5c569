"""Deterministic gmsh meshes for the tests (and for tools/make_meshes.py).

Every generator writes one ``.msh`` file with the gmsh Python API and returns
its path. Meshes are small (each generates in well under a second) and
deterministic: one thread, fixed options, no random seeds.

Element kinds (``kind``):

* ``tet4``, ``tet10`` — unstructured tetrahedra (OCC box / solid);
  ``tet10`` midside nodes lie on curved CAD boundaries (isoparametric).
* ``hex8``, ``hex20``, ``hex27`` — structured hexahedra: a transfinite,
  recombined cross-section extruded in layers; ``hex20`` is gmsh's
  incomplete second order (``Mesh.SecondOrderIncomplete = 1``).
* ``wedge6``, ``wedge15`` — an unstructured triangulated cross-section
  extruded in layers with recombination: right prisms.

The module also reads meshes back through gmsh itself (``read_msh``), which
is independent of ffr-reduce's reader.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np

import gmsh

KINDS = ("tet4", "tet10", "hex8", "hex20", "hex27", "wedge6", "wedge15")

# gmsh element type numbers of the volume kinds.
GMSH_TYPE = {"tet4": 4, "tet10": 11, "hex8": 5, "hex20": 17, "hex27": 12,
             "wedge6": 6, "wedge15": 18}
KIND_OF_TYPE = {v: k for k, v in GMSH_TYPE.items()}

# Higher-order nodes of gmsh elements, as the corner nodes they sit between
# (gmsh's reference element documentation; verified geometrically in
# test_skfem_matrices on straight-sided meshes).
GMSH_EDGES = {
    "tet10": [(0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1)],
    "hex20": [(0, 1), (0, 3), (0, 4), (1, 2), (1, 5), (2, 3),
              (2, 6), (3, 7), (4, 5), (4, 7), (5, 6), (6, 7)],
    "wedge15": [(0, 1), (0, 2), (0, 3), (1, 2), (1, 4), (2, 5),
                (3, 4), (3, 5), (4, 5)],
}
GMSH_EDGES["hex27"] = GMSH_EDGES["hex20"]
# hex27 nodes 20..25 sit on faces (by their 4 corners), node 26 at the centre.
GMSH_HEX27_FACES = [(0, 1, 2, 3), (0, 1, 4, 5), (0, 3, 4, 7),
                    (1, 2, 5, 6), (2, 3, 6, 7), (4, 5, 6, 7)]


@contextlib.contextmanager
def session(name: str = "m"):
    """A gmsh session with quiet, single-threaded, deterministic settings."""
    gmsh.initialize([], readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.Verbosity", 1)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.option.setNumber("Mesh.MaxNumThreads1D", 1)
        gmsh.option.setNumber("Mesh.MaxNumThreads2D", 1)
        gmsh.option.setNumber("Mesh.MaxNumThreads3D", 1)
        gmsh.option.setNumber("Mesh.RandomSeed", 1)
        gmsh.model.add(name)
        yield
    finally:
        gmsh.finalize()


def _order_options(kind: str) -> None:
    gmsh.option.setNumber("Mesh.SecondOrderIncomplete",
                          1 if kind in ("hex20", "wedge15") else 0)
    gmsh.option.setNumber("Mesh.ElementOrder", 1)


def _finish(path, kind: str, version: float = 4.1, binary: bool = False) -> Path:
    """Generate the 3D mesh of the current model, raise its order, save it."""
    _order_options(kind)
    gmsh.model.mesh.generate(3)
    if kind in ("tet10", "hex20", "hex27", "wedge15"):
        gmsh.model.mesh.setOrder(2)
    types = {int(t) for t in gmsh.model.mesh.getElementTypes(3)}
    if types != {GMSH_TYPE[kind]}:
        raise RuntimeError(f"expected only {kind} volume elements, gmsh made types {sorted(types)}")
    return save(path, version=version, binary=binary)


def save(path, version: float = 4.1, binary: bool = False) -> Path:
    """Write the current gmsh model to `path` in the given MSH version/encoding."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    gmsh.option.setNumber("Mesh.MshFileVersion", version)
    gmsh.option.setNumber("Mesh.Binary", 1 if binary else 0)
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    gmsh.write(str(path))
    return path


def _surfaces_at(axis: int, value: float, eps: float):
    """Tags of surfaces lying in the plane x_axis = value."""
    lo = [-1e30] * 3
    hi = [1e30] * 3
    lo[axis] = value - eps
    hi[axis] = value + eps
    return [t for _, t in gmsh.model.getEntitiesInBoundingBox(*lo, *hi, dim=2)]


def _section_yz(x0: float, y0: float, z0: float, w: float, h: float):
    """A w × h rectangle in the plane x = x0 (OCC), as a surface tag."""
    occ = gmsh.model.occ
    p = [occ.addPoint(x0, y0, z0), occ.addPoint(x0, y0 + w, z0),
         occ.addPoint(x0, y0 + w, z0 + h), occ.addPoint(x0, y0, z0 + h)]
    lines = [occ.addLine(p[i], p[(i + 1) % 4]) for i in range(4)]
    return occ.addPlaneSurface([occ.addCurveLoop(lines)]), lines


def block(path, kind: str, dims=(1.0, 0.1, 0.05), origin=(0.0, 0.0, 0.0), *,
          size: float = 0.025, divisions=None, groups=("beam", "fixed", "tip"),
          rotation=None, scale: float = 1.0, version: float = 4.1,
          binary: bool = False) -> Path:
    """An axis-parallel box (the beam, or the box of the mass-property tests).

    ``dims = (L, W, H)`` along x, y, z from ``origin``; the whole geometry is
    multiplied by ``scale`` (e.g. 1000 for a mesh in mm). Physical groups:
    volume ``groups[0]``, surface ``groups[1]`` at x = x0 and ``groups[2]``
    at x = x0 + L (either may be None).

    tets: unstructured with mesh size ``size``. hexes: structured with
    ``divisions = (nx, ny, nz)`` (default from ``size``). wedges: unstructured
    triangles of size ``size`` in the y-z section, ``nx`` layers along x.
    ``rotation = (axis, angle)`` rotates the geometry about ``origin``
    (tets only; structured extrusions are kept axis-parallel).
    """
    L, W, H = (d * scale for d in dims)
    x0, y0, z0 = (o * scale for o in origin)
    size = size * scale
    if divisions is None:
        divisions = tuple(max(1, int(round(d / size))) for d in (L, W, H))
    nx, ny, nz = divisions
    occ = gmsh.model.occ
    with session("block"):
        if kind in ("tet4", "tet10"):
            vol = occ.addBox(x0, y0, z0, L, W, H)
            if rotation is not None:
                axis, angle = rotation
                occ.rotate([(3, vol)], x0, y0, z0, *axis, angle)
            occ.synchronize()
            gmsh.option.setNumber("Mesh.MeshSizeMin", size)
            gmsh.option.setNumber("Mesh.MeshSizeMax", size)
            if rotation is None:
                eps = 1e-5 * max(L, W, H)  # OCC boxes are padded by its tolerance
                fixed, tip = _surfaces_at(0, x0, eps), _surfaces_at(0, x0 + L, eps)
            else:
                fixed = tip = []
        else:
            if rotation is not None:
                raise ValueError("rotation is only supported for tets")
            sec, lines = _section_yz(x0, y0, z0, W, H)
            out = occ.extrude([(2, sec)], L, 0, 0, numElements=[nx], recombine=True)
            occ.synchronize()
            top = [t for d, t in out if d == 2][0]
            vol = [t for d, t in out if d == 3][0]
            if kind.startswith("hex"):
                for i, c in enumerate(lines):
                    gmsh.model.mesh.setTransfiniteCurve(c, (ny if i % 2 == 0 else nz) + 1)
                gmsh.model.mesh.setTransfiniteSurface(sec)
                gmsh.model.mesh.setRecombine(2, sec)
            else:
                gmsh.option.setNumber("Mesh.MeshSizeMin", size)
                gmsh.option.setNumber("Mesh.MeshSizeMax", size)
            fixed, tip = [sec], [top]
        if groups[0]:
            gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [vol]), groups[0])
        if groups[1] and fixed:
            gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, fixed), groups[1])
        if groups[2] and tip:
            gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, tip), groups[2])
        return _finish(path, kind, version, binary)


def beam(path, kind: str, **kw) -> Path:
    """The 1 × 0.1 × 0.05 m beam: groups 'beam' (volume), 'fixed' (x=0), 'tip' (x=1)."""
    kw.setdefault("dims", (1.0, 0.1, 0.05))
    return block(path, kind, **kw)


def skewed_hex(path, kind: str, n=(4, 2, 2), version: float = 4.1) -> Path:
    """Structured hexes whose cross-section is a trapezoid (non-affine elements).

    Straight-edged, but the map of each hex is trilinear with non-constant
    Jacobian, so the integrands are rational: matrices agree with another
    code only when both use the same quadrature rule.
    """
    nx, ny, nz = n
    occ = gmsh.model.occ
    with session("skewed"):
        pts = [(0, 0.0, 0.0), (0, 0.1, 0.0), (0, 0.08, 0.05), (0, 0.01, 0.04)]
        p = [occ.addPoint(*q) for q in pts]
        lines = [occ.addLine(p[i], p[(i + 1) % 4]) for i in range(4)]
        sec = occ.addPlaneSurface([occ.addCurveLoop(lines)])
        out = occ.extrude([(2, sec)], 0.4, 0.0, 0.02, numElements=[nx], recombine=True)
        occ.synchronize()
        for i, c in enumerate(lines):
            gmsh.model.mesh.setTransfiniteCurve(c, (ny if i % 2 == 0 else nz) + 1)
        gmsh.model.mesh.setTransfiniteSurface(sec)
        gmsh.model.mesh.setRecombine(2, sec)
        vol = [t for d, t in out if d == 3][0]
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [vol]), "skewed")
        return _finish(path, kind, version)


def bracket(path, kind: str = "tet10", size: float = 0.01, *, scale: float = 1.0,
            version: float = 4.1, binary: bool = False) -> Path:
    """An L-bracket with a fillet and two holes (OCC), in metres × scale.

    Base plate 0.10 × 0.06 × 0.01 (z from 0 to 0.01), upright plate
    0.01 × 0.06 × 0.06 at x ∈ [0, 0.01], fillet of radius 0.008 along the
    inner corner, a Ø0.016 hole through the upright (axis x, the 'hole'
    group) and a Ø0.012 hole through the base (axis z, the 'bolt' group).
    Physical groups: volume 'bracket', surfaces 'hole', 'bolt' and 'mount'
    (the bottom face z = 0).
    """
    s = scale
    occ = gmsh.model.occ
    with session("bracket"):
        base = occ.addBox(0, 0, 0, 0.10 * s, 0.06 * s, 0.01 * s)
        up = occ.addBox(0, 0, 0, 0.01 * s, 0.06 * s, 0.07 * s)
        fused, _ = occ.fuse([(3, base)], [(3, up)])
        occ.synchronize()
        vol = fused[0][1]
        # the inner corner edge: along y at x = z = 0.01
        eps = 1e-6 * s
        corner = [t for _, t in gmsh.model.getEntitiesInBoundingBox(
            0.01 * s - eps, -eps, 0.01 * s - eps, 0.01 * s + eps, 0.06 * s + eps,
            0.01 * s + eps, dim=1)]
        filleted = occ.fillet([vol], corner, [0.008 * s])
        vol = filleted[0][1]
        hole = occ.addCylinder(-0.01 * s, 0.03 * s, 0.045 * s, 0.03 * s, 0, 0, 0.008 * s)
        bolt = occ.addCylinder(0.07 * s, 0.03 * s, -0.01 * s, 0, 0, 0.03 * s, 0.006 * s)
        cut, _ = occ.cut([(3, vol)], [(3, hole), (3, bolt)])
        occ.synchronize()
        vol = cut[0][1]

        def surfaces_in(lo, hi):
            return [t for _, t in gmsh.model.getEntitiesInBoundingBox(
                *(v * s - eps for v in lo), *(v * s + eps for v in hi), dim=2)]

        hole_s = [t for t in surfaces_in((0, 0.022, 0.037), (0.01, 0.038, 0.053))
                  if gmsh.model.getType(2, t) == "Cylinder"]
        bolt_s = [t for t in surfaces_in((0.064, 0.024, 0), (0.076, 0.036, 0.01))
                  if gmsh.model.getType(2, t) == "Cylinder"]
        mount = surfaces_in((0, 0, 0), (0.10, 0.06, 0))
        if not (hole_s and bolt_s and mount):
            raise RuntimeError(f"bracket faces not found: {hole_s} {bolt_s} {mount}")
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [vol]), "bracket")
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, hole_s), "hole")
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, bolt_s), "bolt")
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, mount), "mount")
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.4 * size * s)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size * s)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 8)
        return _finish(path, kind, version, binary)


def cylinder(path, kind: str = "tet10", radius: float = 0.05, length: float = 0.2,
             size: float = 0.025, *, scale: float = 1.0, version: float = 4.1) -> Path:
    """A solid circular cylinder, axis z from the origin; group 'cylinder'."""
    occ = gmsh.model.occ
    with session("cylinder"):
        vol = occ.addCylinder(0, 0, 0, 0, 0, length * scale, radius * scale)
        occ.synchronize()
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [vol]), "cylinder")
        gmsh.option.setNumber("Mesh.MeshSizeMin", size * scale)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size * scale)
        return _finish(path, kind, version)


def convert(src, dst, version: float, binary: bool) -> Path:
    """Re-save an existing .msh file in another MSH version / encoding."""
    with session("convert"):
        gmsh.open(str(src))
        return save(dst, version=version, binary=binary)


def read_msh(path):
    """Read a mesh through gmsh itself.

    Returns ``(coords, elements)``: ``coords`` maps node tag → (3,) array;
    ``elements`` is a list of ``(kind, conn)`` with ``conn`` an
    (n_elements, n_nodes) array of node tags in gmsh order.
    """
    with session("read"):
        gmsh.open(str(path))
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        xyz = np.asarray(xyz).reshape(-1, 3)
        coords = {int(t): xyz[i] for i, t in enumerate(tags)}
        elements = []
        types, _, node_tags = gmsh.model.mesh.getElements(3)
        for t, nt in zip(types, node_tags):
            kind = KIND_OF_TYPE.get(int(t))
            if kind is None:
                raise ValueError(f"unsupported volume element type {t} in {path}")
            nn = gmsh.model.mesh.getElementProperties(int(t))[3]
            elements.append((kind, np.asarray(nt, dtype=np.int64).reshape(-1, nn)))
        return coords, elements


def group_nodes(path, name: str) -> set[int]:
    """Node tags of the physical group called `name` (any dimension), via gmsh."""
    with session("groups"):
        gmsh.open(str(path))
        for dim, tag in gmsh.model.getPhysicalGroups():
            if gmsh.model.getPhysicalName(dim, tag) == name:
                return {int(t) for t in gmsh.model.mesh.getNodesForPhysicalGroup(dim, tag)[0]}
    raise KeyError(f"no physical group {name!r} in {path}")


def mixed_beam(path, order: int = 1, nx: int = 10, version: float = 4.1) -> Path:
    """A 1 × 0.1 × 0.05 beam of two physical volumes in one conformal mesh:
    'left' (y < 0.05: structured hexes) and 'right' (y > 0.05: right prisms
    from a triangulated section). order 1: hex8 + wedge6; order 2 (incomplete):
    hex20 + wedge15. Surface groups 'fixed' (x = 0) and 'tip' (x = 1)."""
    geo = gmsh.model.geo
    with session("mixed"):
        p = [geo.addPoint(0, y, z) for y, z in
             ((0, 0), (0.05, 0), (0.1, 0), (0.1, 0.05), (0.05, 0.05), (0, 0.05))]
        l = [geo.addLine(p[a], p[b]) for a, b in
             ((0, 1), (1, 4), (4, 5), (5, 0), (1, 2), (2, 3), (3, 4))]
        left = geo.addPlaneSurface([geo.addCurveLoop([l[0], l[1], l[2], l[3]])])
        right = geo.addPlaneSurface([geo.addCurveLoop([l[4], l[5], l[6], -l[1]])])
        for c in l:
            geo.mesh.setTransfiniteCurve(c, 3)
        geo.mesh.setTransfiniteSurface(left)
        geo.mesh.setRecombine(2, left)
        out = geo.extrude([(2, left), (2, right)], 1.0, 0, 0, numElements=[nx], recombine=True)
        geo.synchronize()
        vols = [t for d, t in out if d == 3]
        tops = [out[i - 1][1] for i, (d, _) in enumerate(out) if d == 3]
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.03)
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [vols[0]]), "left")
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [vols[1]]), "right")
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, [left, right]), "fixed")
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, tops), "tip")
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)
        gmsh.model.mesh.generate(3)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
        return save(path, version=version)
