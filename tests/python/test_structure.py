"""The crate's file structure (`tools/structure.py`): no import cycle between
files or between the pipeline's modules, the data flowing one way as
DESIGN.md's module table says, and no function longer than a reader can
take in (two screens)."""

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import structure  # noqa: E402

#: The longest function allowed in `src/` (lines, signature to closing brace).
MAX_FUNCTION_LINES = 150

#: What each top-level module may use (DESIGN.md: data flows one way).
ALLOWED = {
    "rng": set(),
    "mesh": set(),
    "io": set(),
    "fem": {"mesh"},
    "sparse": {"rng"},
    "eigen": {"sparse", "rng"},
    "reduce": {"mesh", "fem", "sparse", "eigen", "io"},
    "body": {"mesh", "fem", "reduce", "io"},
    "config": {"mesh", "fem", "reduce", "io"},
    "runtime": {"body", "io"},
}


@pytest.fixture(scope="module")
def crate():
    c = structure.Crate(ROOT / "src")
    return c, c.edges()


def write(root: Path, files: dict):
    for name, text in files.items():
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)


def test_the_checker_sees_cycles(tmp_path):
    """A sibling cycle, a cycle through an inline path and a parent ↔ child
    cycle are found; a re-export, a comment, a string and an inline test
    module are not uses, `super` in an inline module is the file itself, and an item a `mod.rs` re-exports is its child's."""
    write(
        tmp_path,
        {
            "lib.rs": "mod a;\nmod b;\nmod c;\nmod d;\nmod h;\npub fn f() { h::g() }\n",
            "h.rs": "pub fn g() {}\nmod avx2 {\n    use super::ROW;\n}\n",
            "a.rs": "use super::b::{X, y::Z};\n",
            "b.rs": "pub fn f() { crate::a::g(); }\n",
            "c.rs": (
                "// use crate::d::X;\nconst S: &str = \"crate::d::X\";\n"
                "#[cfg(test)]\nmod tests {\n    use crate::d::X;\n}\n"
            ),
            "d.rs": "pub use crate::c::Y;\n",
            "e/mod.rs": "mod leaf;\npub use leaf::T;\npub fn run() { leaf::go() }\npub struct Options;\n",
            "e/leaf.rs": "use super::Options;\n",
            "f/mod.rs": "mod leaf;\nmod types;\npub use types::Options;\npub fn run() { leaf::go() }\n",
            "f/leaf.rs": "use super::Options;\n",
            "f/types.rs": "pub struct Options;\n",
        },
    )
    c = structure.Crate(tmp_path)
    found = [sorted(str(p.relative_to(tmp_path)) for p in comp) for comp in structure.cycles(c.edges())]
    assert ["a.rs", "b.rs"] in found
    assert ["e/leaf.rs", "e/mod.rs"] in found
    assert not any("c.rs" in comp or "d.rs" in comp for comp in found), found
    # h.rs's `super::ROW` inside its inline module is h.rs's own item.
    assert not any("h.rs" in comp for comp in found), found
    # f/leaf.rs's `super::Options` is f/types.rs's, re-exported by f/mod.rs: no cycle.
    assert not any(comp[0].startswith("f/") for comp in found), found


def test_the_checker_measures_functions(tmp_path):
    body = "\n".join(f"    let x{i} = '{{';" for i in range(40))
    write(tmp_path, {"lib.rs": f"pub fn long() {{\n{body}\n    let s = \"}}\";\n}}\nfn decl();\n"})
    fns = structure.functions(tmp_path / "lib.rs")
    assert fns == [("long", 1, 43)]


def test_no_import_cycle_between_files(crate):
    c, graph = crate
    cycles = [" ↔ ".join(str(p.relative_to(c.root)) for p in comp) for comp in structure.cycles(graph)]
    assert not cycles, "import cycles between files:\n" + "\n".join(cycles)


def test_modules_depend_as_designed(crate):
    c, graph = crate
    modules = structure.module_graph(c, graph)
    assert not structure.cycles(modules)
    wrong = {m: sorted(uses - ALLOWED[m]) for m, uses in modules.items() if m in ALLOWED and uses - ALLOWED[m]}
    assert not wrong, f"modules using stages they must not know about: {wrong}"
    assert set(ALLOWED) <= set(modules) | {"sparse"}


def test_no_function_longer_than_two_screens(crate):
    c, _ = crate
    long = [
        f"{f.relative_to(c.root)}:{line} fn {name}: {n} lines"
        for f in c.files
        for name, line, n in structure.functions(f)
        if n > MAX_FUNCTION_LINES
    ]
    assert not long, "functions to split into named steps:\n" + "\n".join(long)


def test_a_reexport_of_another_stage_is_the_reexporting_modules_api(tmp_path):
    write(
        tmp_path,
        {
            "lib.rs": "mod x;\nmod y;\nmod z;\n",
            "x/mod.rs": "mod types;\npub use crate::y::T;\npub use types::U;\n",
            "x/types.rs": "pub struct U;\n",
            "y.rs": "pub struct T;\n",
            "z.rs": "use crate::x::{T, U};\n",
        },
    )
    c = structure.Crate(tmp_path)
    graph = c.edges()
    assert graph[tmp_path / "z.rs"] == {tmp_path / "x/mod.rs", tmp_path / "x/types.rs"}
    assert structure.module_graph(c, graph)["z"] == {"x"}
