#!/usr/bin/env python3
"""The crate's structure as a reader meets it: which file uses which, and
how long each function is.

    python3 tools/structure.py [--root src] [--longest N] [--graph]

prints the import cycles between files (a file's ``use`` of ``super::…`` or
``crate::…`` paths, and such paths written inline, resolved to the file that
defines the module), the cycles between the top-level modules (``mesh``,
``fem``, ``sparse``, …) and the ``N`` longest functions. It exits 1 when
there is a cycle between files or modules.

Rules of the resolution:

* a path resolves to the longest prefix that names a module file
  (``a/b.rs`` or ``a/b/mod.rs``); an item of a ``mod.rs`` is an edge to that
  ``mod.rs``, or, when the ``mod.rs`` re-exports it from a file of the same
  top-level module, to that file (a re-export of another stage's item is the
  re-exporting module's own API: ``runtime`` naming ``body::Interface`` uses
  ``body``);
* ``pub use`` re-exports are not uses of the file that holds them;
* ``#[cfg(test)] mod tests { … }`` blocks inside a file are skipped: they are
  part of the file that holds them and use it from below;
* a separate test file (``mod tests;`` under ``#[cfg(test)]``) is a leaf that
  may use anything of its parent.

Used by ``tests/python/test_structure.py``.
"""

from __future__ import annotations

import argparse
import itertools
import re
import sys
from pathlib import Path

PATH_RE = re.compile(r"\b(crate|super|self)((?:\s*::\s*[A-Za-z_][A-Za-z0-9_]*)+)")
USE_RE = re.compile(r"\b(?:pub(?:\([^)]*\))?\s+)?use\s+([^;]+);", re.S)
FN_RE = re.compile(
    r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+)?(?:async\s+)?(?:unsafe\s+)?"
    r"(?:extern\s+\"[^\"]*\"\s+)?fn\s+([A-Za-z_][A-Za-z0-9_]*)"
)


def strip_comments_and_strings(text: str) -> str:
    """The text with comments, string and char literals blanked (newlines kept)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "r" and re.match(r'r#*"', text[i:]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r"r(#*)\"", text[i:]).group(1)
            end = text.find('"' + hashes, i + 2 + len(hashes))
            j = n if end < 0 else end + 1 + len(hashes)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == '"' or (c == "b" and text.startswith('b"', i)):
            j = i + (2 if c == "b" else 1)
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            j += 1
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "'":
            m = re.match(r"'(\\.[^']*|[^\\'])'", text[i:])
            if m:  # a char literal; otherwise a lifetime
                out.append(" " * len(m.group(0)))
                i += len(m.group(0))
            else:
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def drop_inline_tests(text: str) -> str:
    """Blank ``#[cfg(test)] mod name { … }`` blocks."""
    for m in list(re.finditer(r"#\[cfg\(test\)\]\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+\w+\s*\{", text)):
        start, depth, j = m.start(), 1, m.end()
        while j < len(text) and depth:
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
        text = text[:start] + re.sub(r"[^\n]", " ", text[start:j]) + text[j:]
    return text


def inline_modules(text: str) -> list[tuple[int, int]]:
    """The spans of the inline ``mod name { … }`` blocks of a file."""
    spans = []
    for m in re.finditer(r"\bmod\s+\w+\s*\{", text):
        depth, j = 1, m.end()
        while j < len(text) and depth:
            depth += {"{": 1, "}": -1}.get(text[j], 0)
            j += 1
        spans.append((m.start(), j))
    return spans


def leave_inline(path: str, pos: int, spans: list[tuple[int, int]]) -> str | None:
    """``path`` written at ``pos``, as seen from the file's own module: each
    leading ``super`` first leaves one enclosing inline module. ``None``
    when the path stays inside the file."""
    depth = sum(a <= pos < b for a, b in spans)
    segs = path.split("::")
    if depth == 0 or segs[0] not in ("super", "self"):
        return path
    supers = len(list(itertools.takewhile(lambda s: s == "super", segs)))
    if supers <= depth:
        return None
    return "::".join(segs[depth:])


def expand_use_tree(tree: str) -> list[str]:
    """``a::{b, c::{d, e}}`` → ``['a::b', 'a::c::d', 'a::c::e']``."""
    tree = re.sub(r"\s+", "", tree)
    brace = tree.find("{")
    if brace < 0:
        return [re.sub(r"\bas\w+$", "", tree)]
    prefix, inner = tree[:brace], tree[brace + 1 : tree.rfind("}")]
    parts, depth, cur = [], 0, ""
    for ch in inner:
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += {"{": 1, "}": -1}.get(ch, 0)
        cur += ch
    parts.append(cur)
    out = []
    for p in parts:
        if not p:
            continue
        for q in expand_use_tree(p):
            out.append(prefix + q if q != "self" else prefix.rstrip(":"))
    return out


class Crate:
    def __init__(self, root: Path):
        self.root = root
        self.files = sorted(p for p in root.rglob("*.rs") if "bin" not in p.relative_to(root).parts)
        self._reexports: dict[Path, dict[str, str]] = {}

    def module_of(self, path: Path) -> tuple[str, ...]:
        rel = path.relative_to(self.root).with_suffix("")
        parts = rel.parts
        if parts[-1] in ("mod", "lib"):
            parts = parts[:-1]
        return tuple(parts)

    def top(self, path: Path) -> str:
        """The top-level module of a file (``lib`` for the crate root)."""
        m = self.module_of(path)
        return m[0] if m else "lib"

    def file_of(self, module: tuple[str, ...]) -> Path | None:
        if not module:
            return self.root / "lib.rs"
        base = self.root.joinpath(*module)
        for cand in (base.with_suffix(".rs"), base / "mod.rs"):
            if cand.exists():
                return cand
        return None

    def reexports(self, f: Path) -> dict[str, str]:
        """Item name → path of the ``pub use`` re-exports of file ``f``."""
        if f not in self._reexports:
            text = drop_inline_tests(strip_comments_and_strings(f.read_text()))
            out = {}
            for m in USE_RE.finditer(text):
                if m.group(0).startswith("pub"):
                    for p in expand_use_tree(m.group(1)):
                        name = p.split("::")[-1]
                        if p.split("::")[0] not in ("crate", "super", "self"):
                            p = "self::" + p
                        out[name] = p
            self._reexports[f] = out
        return self._reexports[f]

    def resolve(self, here: Path, path: str, depth: int = 0) -> Path | None:
        segs = [s for s in path.split("::") if s]
        own = self.module_of(here)
        if segs[0] == "crate":
            mod, segs = [], segs[1:]
        elif segs[0] == "self":
            mod, segs = list(own), segs[1:]
        else:
            mod = list(own)
            while segs and segs[0] == "super":
                mod, segs = mod[:-1], segs[1:]
        best = self.file_of(tuple(mod))
        for i, s in enumerate(segs):
            f = self.file_of(tuple(mod + [s]))
            if f is None:
                # An item of `best`: where it is defined when `best` re-exports it.
                target = self.reexports(best).get(s) if best is not None else None
                if target is not None and depth < 8:
                    found = self.resolve(best, target, depth + 1)
                    # A re-export of another module's item is the re-exporting
                    # module's own API: its users depend on it, not beyond.
                    if found is not None and self.top(found) == self.top(best):
                        return found
                break
            mod.append(s)
            best = f
        return best

    def edges(self) -> dict[Path, set[Path]]:
        graph: dict[Path, set[Path]] = {}
        for f in self.files:
            text = drop_inline_tests(strip_comments_and_strings(f.read_text()))
            children = set(re.findall(r"^\s*(?:pub(?:\([^)]*\))?\s+)?mod\s+(\w+)\s*;", text, re.M))
            spans = inline_modules(text)
            paths = []
            for m in USE_RE.finditer(text):
                if m.group(0).startswith("pub"):
                    continue  # a re-export: the module's façade, not a use
                for p in expand_use_tree(m.group(1)):
                    head = p.split("::")[0]
                    if head in ("crate", "super", "self"):
                        paths.append(leave_inline(p, m.start(), spans))
                    elif head in children:  # a path relative to this module
                        paths.append("self::" + p)
            body = USE_RE.sub(lambda m: re.sub(r"[^\n]", " ", m.group(0)), text)
            paths += [
                leave_inline(m.group(1) + re.sub(r"\s+", "", m.group(2)), m.start(), spans)
                for m in PATH_RE.finditer(body)
            ]
            paths = [p for p in paths if p is not None]
            for c in children:
                if re.search(rf"(?<![:\w]){c}\s*::", body):
                    paths.append("self::" + c)
            targets = {self.resolve(f, p) for p in paths}
            graph[f] = {t for t in targets if t is not None and t != f}
        return graph


def cycles(graph: dict) -> list[list]:
    """Every strongly connected component with more than one node (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def module_graph(crate: Crate, graph: dict[Path, set[Path]]) -> dict[str, set[str]]:
    top = crate.top

    out: dict[str, set[str]] = {}
    for f, ts in graph.items():
        a = top(f)
        out.setdefault(a, set())
        out[a] |= {top(t) for t in ts if top(t) not in (a, "lib")}
    return out


def functions(path: Path) -> list[tuple[str, int, int]]:
    """``(name, first line, line count)`` of every function with a body."""
    text = strip_comments_and_strings(path.read_text())
    lines = text.split("\n")
    offsets = [0]
    for ln in lines:
        offsets.append(offsets[-1] + len(ln) + 1)
    out = []
    for i, ln in enumerate(lines):
        m = FN_RE.match(ln)
        if not m:
            continue
        j, depth, start = offsets[i] + m.end(), 0, None
        while j < len(text):
            ch = text[j]
            if ch == ";" and start is None and depth == 0:
                break  # a declaration without a body
            if ch == "{":
                start = j if start is None else start
                depth += 1
            elif ch == "}":
                depth -= 1
                if depth == 0 and start is not None:
                    break
            j += 1
        if start is None:
            continue
        end_line = text.count("\n", 0, j)
        out.append((m.group(1), i + 1, end_line - i + 1))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", default=str(Path(__file__).resolve().parent.parent / "src"))
    ap.add_argument("--longest", type=int, default=15)
    ap.add_argument("--graph", action="store_true", help="print the module graph")
    a = ap.parse_args(argv)
    crate = Crate(Path(a.root))
    graph = crate.edges()
    rel = lambda p: str(p.relative_to(crate.root))  # noqa: E731
    bad = 0
    for comp in cycles(graph):
        bad += 1
        print("file cycle:", " ↔ ".join(rel(p) for p in comp))
    mods = module_graph(crate, graph)
    for comp in cycles(mods):
        bad += 1
        print("module cycle:", " ↔ ".join(comp))
    if a.graph:
        for m in sorted(mods):
            print(f"{m} → {', '.join(sorted(mods[m])) or '—'}")
    fns = sorted(
        ((n, rel(f), line, length) for f in crate.files for n, line, length in functions(f)),
        key=lambda t: -t[3],
    )
    for n, f, line, length in fns[: a.longest]:
        print(f"{length:5d} lines  {f}:{line}  fn {n}")
    print(f"{len(crate.files)} files, {bad} cycle(s)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
