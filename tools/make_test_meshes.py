#!/usr/bin/env python3
"""Generate the gmsh fixtures of tests/mesh_read.rs into tests/data/.

Run with a Python that has the gmsh module (pip install gmsh==4.15.2):

    python tools/make_test_meshes.py [OUTDIR]

Every mesh is written in the four encodings MSH 2.2 / 4.1 x ASCII / binary
(`<name>_22a.msh`, `_22b`, `_41a`, `_41b`) with a JSON sidecar
`<name>.json` holding what the gmsh API reports (node and element counts,
a few node coordinates, physical groups with their element and node
counts), so that the Rust tests need no gmsh. Extra files:

- `tet4_*_param.msh`: Mesh.SaveParametric = 1 ($ParametricNodes in 2.2,
  parametric node blocks in 4.1);
- `sparse_*`: node and element tags renumbered to sparse values (the 2.2
  files are written by this script: gmsh's 2.2 writer renumbers tags);
- `unused_*`: a disjoint meshed surface whose nodes no volume element uses;
- `multigroup_*`: a volume and a surface in two physical groups each
  (MSH 2.2 writes such elements once per group);
- `tet4_41b_be.msh`, `tet4_22b_be.msh`: big-endian binary files written by
  this script (gmsh writes native byte order only);
- `bad/`: malformed files (hand-written or derived from the fixtures).

The output is deterministic (single thread, fixed mesh sizes).
"""

import json
import os
import struct
import sys

import gmsh

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "tests", "data")
TOL = 1e-6


def bbox_pick(dim, pred):
    """Entities of dimension `dim` whose bounding box satisfies `pred`."""
    out = []
    for _, tag in gmsh.model.getEntities(dim):
        b = gmsh.model.getBoundingBox(dim, tag)
        if pred(b):
            out.append(tag)
    return out


def at_x(x):
    return lambda b: abs(b[0] - x) < TOL and abs(b[3] - x) < TOL


def standard_groups(length=2.0):
    """Physical groups of a box [0,L]x[0,1]x[0,1]: volume 'solid', surfaces
    'fixed' (x=0) and 'tip' (x=L), curve 'edge' (y=z=0), point 'corner'."""
    vols = [t for _, t in gmsh.model.getEntities(3)]
    gmsh.model.addPhysicalGroup(3, vols, 1, "solid")
    gmsh.model.addPhysicalGroup(2, bbox_pick(2, at_x(0.0)), 2, "fixed")
    gmsh.model.addPhysicalGroup(2, bbox_pick(2, at_x(length)), 3, "tip")
    edge = bbox_pick(
        1, lambda b: max(abs(b[1]), abs(b[4]), abs(b[2]), abs(b[5])) < TOL
    )
    gmsh.model.addPhysicalGroup(1, edge, 4, "edge")
    corner = bbox_pick(0, lambda b: max(abs(v) for v in b) < TOL)
    gmsh.model.addPhysicalGroup(0, corner, 5, "corner")


def new_model(name):
    gmsh.clear()
    gmsh.model.add(name)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    gmsh.option.setNumber("Mesh.SaveParametric", 0)
    gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 0)


def tet_box(order):
    gmsh.model.occ.addBox(0, 0, 0, 2, 1, 1)
    gmsh.model.occ.synchronize()
    standard_groups()
    gmsh.model.mesh.setSize(gmsh.model.getEntities(0), 0.6)
    gmsh.model.mesh.generate(3)
    if order == 2:
        gmsh.model.mesh.setOrder(2)


def hex_box(order, incomplete):
    gmsh.model.occ.addBox(0, 0, 0, 2, 1, 1)
    gmsh.model.occ.synchronize()
    for _, c in gmsh.model.getEntities(1):
        b = gmsh.model.getBoundingBox(1, c)
        n = 4 if b[3] - b[0] > 1.5 else 3  # 3 elements along x, 2 across
        gmsh.model.mesh.setTransfiniteCurve(c, n)
    for _, s in gmsh.model.getEntities(2):
        gmsh.model.mesh.setTransfiniteSurface(s)
        gmsh.model.mesh.setRecombine(2, s)
    for _, v in gmsh.model.getEntities(3):
        gmsh.model.mesh.setTransfiniteVolume(v)
    standard_groups()
    gmsh.model.mesh.generate(3)
    if order == 2:
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1 if incomplete else 0)
        gmsh.model.mesh.setOrder(2)


def wedge_box(order, incomplete, quads_too=False):
    """A [0,2]x[0,1] triangle mesh extruded along z in 2 layers (prisms).
    With quads_too, the half x in [0,1] is recombined into quads first, so
    the extrusion gives hexahedra there (a mixed hex8 + wedge6 mesh)."""
    geo = gmsh.model.geo
    p = [geo.addPoint(x, y, 0, 0.5) for x, y in [(0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1)]]
    lines = [geo.addLine(p[i], p[(i + 1) % 6]) for i in range(6)]
    mid = geo.addLine(p[1], p[4])
    left = geo.addPlaneSurface([geo.addCurveLoop([lines[0], mid, lines[4], lines[5]])])
    right = geo.addPlaneSurface([geo.addCurveLoop([lines[1], lines[2], lines[3], -mid])])
    if quads_too:
        for c in (lines[0], mid, lines[4], lines[5]):
            geo.mesh.setTransfiniteCurve(c, 3)
        geo.mesh.setTransfiniteSurface(left)
        geo.mesh.setRecombine(2, left)
    geo.extrude([(2, left), (2, right)], 0, 0, 1, numElements=[2], recombine=True)
    geo.synchronize()
    standard_groups()
    gmsh.model.mesh.generate(3)
    if order == 2:
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1 if incomplete else 0)
        gmsh.model.mesh.setOrder(2)


def expected():
    """What the gmsh API reports about the current mesh (the sidecar)."""
    all_nodes = gmsh.model.mesh.getNodes()[0]
    vol_types, _, vol_nodes = gmsh.model.mesh.getElements(3)
    used = set()
    counts = {}
    for t, nodes in zip(vol_types, vol_nodes):
        nn = gmsh.model.mesh.getElementProperties(t)[3]
        counts[str(int(t))] = len(nodes) // nn
        used.update(int(n) for n in nodes)
    tags = sorted(used)
    picks = sorted({tags[0], tags[len(tags) // 3], tags[len(tags) // 2], tags[-1]})
    coords = []
    for t in picks:
        xyz = gmsh.model.mesh.getNode(t)[0]
        coords.append([t] + [float(c) for c in xyz])
    groups = []
    for dim, ptag in gmsh.model.getPhysicalGroups():
        ents = sorted(int(e) for e in gmsh.model.getEntitiesForPhysicalGroup(dim, ptag))
        nelem = 0
        gnodes = set()
        for e in ents:
            _, etags, enodes = gmsh.model.mesh.getElements(dim, e)
            nelem += sum(len(x) for x in etags)
            for x in enodes:
                gnodes.update(int(n) for n in x)
        groups.append(
            {
                "dim": dim,
                "tag": ptag,
                "name": gmsh.model.getPhysicalName(dim, ptag),
                "entities": ents,
                "elements": nelem,
                "nodes": len(gnodes),
                "nodes_kept": len(gnodes & used),
            }
        )
    return {
        "nodes_total": len(all_nodes),
        "nodes_used": len(used),
        "volume_elements": counts,
        "coords": coords,
        "groups": groups,
    }


def write_all(name, extra=None):
    for ver, v in (("22", 2.2), ("41", 4.1)):
        for enc, b in (("a", 0), ("b", 1)):
            gmsh.option.setNumber("Mesh.MshFileVersion", v)
            gmsh.option.setNumber("Mesh.Binary", b)
            gmsh.write(os.path.join(OUT, f"{name}_{ver}{enc}.msh"))
    exp = expected()
    if extra:
        exp.update(extra)
    with open(os.path.join(OUT, f"{name}.json"), "w") as f:
        json.dump(exp, f, indent=1, sort_keys=True)
        f.write("\n")


# --- big-endian writers (from the gmsh API, mirroring gmsh's own layout) ---


def saved_entities():
    """Entities in a physical group (what gmsh saves with Mesh.SaveAll=0)."""
    out = []
    for dim, tag in gmsh.model.getEntities():
        phys = gmsh.model.getPhysicalGroupsForEntity(dim, tag)
        if len(phys) > 0:
            out.append((dim, tag, [int(p) for p in phys]))
    return out


def physical_names_section():
    s = "$PhysicalNames\n"
    groups = gmsh.model.getPhysicalGroups()
    s += f"{len(groups)}\n"
    for dim, tag in groups:
        s += f'{dim} {tag} "{gmsh.model.getPhysicalName(dim, tag)}"\n'
    return (s + "$EndPhysicalNames\n").encode()


def write_41_big_endian(path):
    I, Z, D = ">i", ">Q", ">d"
    out = bytearray(b"$MeshFormat\n4.1 1 8\n" + struct.pack(I, 1) + b"\n$EndMeshFormat\n")
    out += physical_names_section()
    ents = {d: [] for d in range(4)}
    for dim, tag in gmsh.model.getEntities():
        ents[dim].append(tag)
    out += b"$Entities\n" + struct.pack(">4Q", *(len(ents[d]) for d in range(4)))
    for dim in range(4):
        for tag in ents[dim]:
            phys = gmsh.model.getPhysicalGroupsForEntity(dim, tag)
            bb = gmsh.model.getBoundingBox(dim, tag)
            out += struct.pack(I, tag)
            out += struct.pack(">3d", *bb[:3]) if dim == 0 else struct.pack(">6d", *bb)
            out += struct.pack(Z, len(phys)) + b"".join(struct.pack(I, int(p)) for p in phys)
            if dim > 0:
                bnd = gmsh.model.getBoundary([(dim, tag)], oriented=True, combined=False)
                out += struct.pack(Z, len(bnd)) + b"".join(struct.pack(I, t) for _, t in bnd)
    out += b"\n$EndEntities\n"
    blocks = []
    for dim, tag in gmsh.model.getEntities():
        nt, xyz, _ = gmsh.model.mesh.getNodes(dim, tag)
        if len(nt):
            blocks.append((dim, tag, nt, xyz))
    all_tags = [int(t) for b in blocks for t in b[2]]
    out += b"$Nodes\n" + struct.pack(">4Q", len(blocks), len(all_tags), min(all_tags), max(all_tags))
    for dim, tag, nt, xyz in blocks:
        out += struct.pack(">3i", dim, tag, 0) + struct.pack(Z, len(nt))
        out += b"".join(struct.pack(Z, int(t)) for t in nt)
        out += b"".join(struct.pack(D, float(c)) for c in xyz)
    out += b"\n$EndNodes\n"
    eblocks = []
    for dim, tag, _ in saved_entities():
        types, etags, enodes = gmsh.model.mesh.getElements(dim, tag)
        for t, et, en in zip(types, etags, enodes):
            eblocks.append((dim, tag, int(t), et, en))
    all_e = [int(t) for b in eblocks for t in b[3]]
    out += b"$Elements\n" + struct.pack(">4Q", len(eblocks), len(all_e), min(all_e), max(all_e))
    for dim, tag, t, et, en in eblocks:
        nn = len(en) // len(et)
        out += struct.pack(">3i", dim, tag, t) + struct.pack(Z, len(et))
        for i, e in enumerate(et):
            out += struct.pack(">%dQ" % (nn + 1), int(e), *(int(n) for n in en[i * nn:(i + 1) * nn]))
    out += b"\n$EndElements\n"
    with open(path, "wb") as f:
        f.write(out)


def write_22(path, binary=True, big_endian=False):
    """MSH 2.2 with the model's own node and element tags (gmsh's 2.2 writer
    renumbers both continuously, so this is how sparse 2.2 files are made)."""
    e = ">" if big_endian else "<"
    out = bytearray(b"$MeshFormat\n2.2 %d 8\n" % (1 if binary else 0))
    if binary:
        out += struct.pack(e + "i", 1) + b"\n"
    out += b"$EndMeshFormat\n" + physical_names_section()
    nt, xyz, _ = gmsh.model.mesh.getNodes()
    out += f"$Nodes\n{len(nt)}\n".encode()
    for i, t in enumerate(nt):
        x = [float(c) for c in xyz[3 * i:3 * i + 3]]
        if binary:
            out += struct.pack(e + "i3d", int(t), *x)
        else:
            out += ("%d %r %r %r\n" % (int(t), *x)).encode()
    out += b"\n$EndNodes\n" if binary else b"$EndNodes\n"
    recs = []
    for dim, tag, phys in saved_entities():
        types, etags, enodes = gmsh.model.mesh.getElements(dim, tag)
        for t, et, en in zip(types, etags, enodes):
            nn = len(en) // len(et)
            for i, el in enumerate(et):
                for p in phys:
                    recs.append((int(t), int(el), p, tag, [int(n) for n in en[i * nn:(i + 1) * nn]]))
    out += f"$Elements\n{len(recs)}\n".encode()
    for t, el, p, tag, nodes in recs:
        if binary:  # one block header per element: legal, and a harder test
            out += struct.pack(e + "3i", t, 1, 2)
            out += struct.pack(e + "%di" % (3 + len(nodes)), el, p, tag, *nodes)
        else:
            out += (" ".join(str(v) for v in [el, t, 2, p, tag] + nodes) + "\n").encode()
    out += b"\n$EndElements\n" if binary else b"$EndElements\n"
    with open(path, "wb") as f:
        f.write(out)


# --- malformed files ---------------------------------------------------------

TET_22 = """$MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
4
1 0 0 0
2 1 0 0
3 0 1 0
4 0 0 1
$EndNodes
$Elements
1
1 4 2 1 1 1 2 3 4
$EndElements
"""

TET_41 = """$MeshFormat
4.1 0 8
$EndMeshFormat
$Nodes
1 4 1 4
3 1 0 4
1
2
3
4
0 0 0
1 0 0
0 1 0
0 0 1
$EndNodes
$Elements
1 1 1 1
3 1 4 1
1 1 2 3 4
$EndElements
"""


def write_bad():
    bad = os.path.join(OUT, "bad")
    os.makedirs(bad, exist_ok=True)

    def put(name, data):
        with open(os.path.join(bad, name), "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)

    put("empty.msh", b"")
    put("not_a_mesh.msh", "This is a text file,\nnot a mesh.\n")
    put("version_30.msh", TET_22.replace("2.2 0 8", "3.0 0 8"))
    put("version_40.msh", TET_41.replace("4.1 0 8", "4 0 8"))
    put("data_size_4.msh", TET_22.replace("2.2 0 8", "2.2 0 4"))
    put("few_nodes_22.msh", TET_22.replace("$Nodes\n4\n", "$Nodes\n5\n"))
    put("many_nodes_22.msh", TET_22.replace("$Nodes\n4\n", "$Nodes\n3\n"))
    put("few_elements_41.msh", TET_41.replace("1 1 1 1\n3 1 4 1", "1 2 1 2\n3 1 4 2"))
    put("wrong_total_41.msh", TET_41.replace("$Nodes\n1 4 1 4", "$Nodes\n1 5 1 5"))
    put("unknown_type_22.msh", TET_22.replace("1 4 2 1 1 1 2 3 4", "1 99 2 1 1 1 2 3 4"))
    put("unknown_type_41.msh", TET_41.replace("3 1 4 1\n", "3 1 99 1\n"))
    put(
        "pyramid_22.msh",
        TET_22.replace("$Nodes\n4\n", "$Nodes\n5\n5 1 1 1\n").replace(
            "1 4 2 1 1 1 2 3 4", "7 7 2 1 1 1 2 3 4 5"
        ),
    )
    put("pyramid_41.msh", TET_41.replace("3 1 4 1\n1 1 2 3 4", "3 1 7 1\n8 1 2 3 4 4"))
    put("missing_endnodes_22.msh", TET_22.replace("$EndNodes\n", ""))
    put("missing_endnodes_41.msh", TET_41.replace("$EndNodes\n", ""))
    put("missing_node_22.msh", TET_22.replace("1 4 2 1 1 1 2 3 4", "1 4 2 1 1 1 2 3 99"))
    put("missing_node_41.msh", TET_41.replace("1 1 2 3 4\n", "1 1 2 3 77\n"))
    put("duplicate_node_22.msh", TET_22.replace("3 0 1 0", "2 0 1 0"))
    put("non_numeric_22.msh", TET_22.replace("2 1 0 0", "2 1 zero 0"))
    put("huge_count_22.msh", TET_22.replace("$Elements\n1\n", "$Elements\n1000000000000000\n"))
    put("huge_count_41.msh", TET_41.replace("$Nodes\n1 4 1 4", "$Nodes\n1 1000000000000000 1 4"))
    put("no_volume_22.msh", TET_22.replace("1 4 2 1 1 1 2 3 4", "1 2 2 1 1 1 2 3"))
    put("unclosed_section.msh", TET_22.replace("$Nodes", "$Periodic\n1\n$Nodes"))
    put("no_elements_41.msh", TET_41.split("$Elements")[0])
    put("negative_count_41.msh", TET_41.replace("$Nodes\n1 4 1 4", "$Nodes\n1 -4 1 4"))

    # Binary, derived from the fixtures.
    def fixture(name):
        with open(os.path.join(OUT, name), "rb") as f:
            return f.read()

    b41 = fixture("tet4_41b.msh")
    put("truncated_41b.msh", b41[: b41.index(b"$Elements") + 200])
    b22 = fixture("tet4_22b.msh")
    put("truncated_22b.msh", b22[: b22.index(b"$Nodes") + 100])
    put("truncated_41a.msh", fixture("tet4_41a.msh")[:1500])
    # Endianness int garbled.
    i = b41.index(b"4.1 1 8\n") + 8
    put("bad_endianness_41b.msh", b41[:i] + b"\x07\x00\x00\x00" + b41[i + 4:])
    # numNodes (second size_t of $Nodes) set to 10^15.
    i = b41.index(b"$Nodes\n") + 7 + 8
    put("huge_count_41b.msh", b41[:i] + struct.pack("<Q", 10**15) + b41[i + 8:])
    # An element type 7 (pyramid) header in binary 2.2.
    i = b22.index(b"$Elements\n")
    hdr = struct.pack("<3i", 7, 1, 2) + struct.pack("<8i", 1, 1, 1, 1, 2, 3, 4, 5)
    put("pyramid_22b.msh", b22[:i] + b"$Elements\n1\n" + hdr + b"\n$EndElements\n")


def main():
    os.makedirs(OUT, exist_ok=True)
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)

    for name, build in [
        ("tet4", lambda: tet_box(1)),
        ("tet10", lambda: tet_box(2)),
        ("hex8", lambda: hex_box(1, False)),
        ("hex20", lambda: hex_box(2, True)),
        ("hex27", lambda: hex_box(2, False)),
        ("wedge6", lambda: wedge_box(1, False)),
        ("wedge15", lambda: wedge_box(2, True)),
        ("mixed", lambda: wedge_box(1, False, quads_too=True)),
    ]:
        new_model(name)
        build()
        write_all(name)
        if name == "tet4":
            write_41_big_endian(os.path.join(OUT, "tet4_41b_be.msh"))
            write_22(os.path.join(OUT, "tet4_22b_be.msh"), big_endian=True)
            gmsh.option.setNumber("Mesh.SaveParametric", 1)
            for ver, v in (("22", 2.2), ("41", 4.1)):
                for enc, b in (("a", 0), ("b", 1)):
                    gmsh.option.setNumber("Mesh.MshFileVersion", v)
                    gmsh.option.setNumber("Mesh.Binary", b)
                    gmsh.write(os.path.join(OUT, f"tet4_{ver}{enc}_param.msh"))
            gmsh.option.setNumber("Mesh.SaveParametric", 0)

    # Sparse tags: nodes 1000 + 7 t, elements 500 + 3 t (reversed order).
    new_model("sparse")
    tet_box(1)
    nt = [int(t) for t in gmsh.model.mesh.getNodes()[0]]
    gmsh.model.mesh.renumberNodes(nt, [1000 + 7 * t for t in nt])
    _, et, _ = gmsh.model.mesh.getElements()
    et = sorted(int(t) for x in et for t in x)
    gmsh.model.mesh.renumberElements(et, [500 + 3 * (len(et) - i) for i in range(len(et))])
    write_all("sparse")
    # gmsh's 2.2 writer renumbers nodes and elements continuously: write the
    # sparse 2.2 files here instead.
    write_22(os.path.join(OUT, "sparse_22a.msh"), binary=False)
    write_22(os.path.join(OUT, "sparse_22b.msh"), binary=True)

    # A disjoint meshed surface (in group 'loose') that no volume element uses.
    new_model("unused")
    gmsh.model.occ.addBox(0, 0, 0, 2, 1, 1)
    gmsh.model.occ.addRectangle(3, 0, 0, 1, 1)
    gmsh.model.occ.synchronize()
    standard_groups()
    loose = bbox_pick(2, lambda b: b[0] > 2.5)
    gmsh.model.addPhysicalGroup(2, loose, 6, "loose")
    gmsh.model.mesh.setSize(gmsh.model.getEntities(0), 0.6)
    gmsh.model.mesh.generate(3)
    write_all("unused")

    # A volume in two physical volumes and a surface in two physical surfaces.
    new_model("multigroup")
    tet_box(1)
    vols = [t for _, t in gmsh.model.getEntities(3)]
    gmsh.model.addPhysicalGroup(3, vols, 11, "steel")
    gmsh.model.addPhysicalGroup(2, bbox_pick(2, at_x(0.0)), 12, "clamp")
    write_all("multigroup")

    gmsh.finalize()
    write_bad()


if __name__ == "__main__":
    main()
