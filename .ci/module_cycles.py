#!/usr/bin/env python3
"""Fails if the files of any crate import each other in a loop.

For every crate (a folder with Cargo.toml and src/), each file is a module (lib.rs and main.rs
the crate root, a/mod.rs or a.rs the module a). Every `use` path and every inline path that
starts with `crate::`, `super::` or `self::` is resolved to the deepest module it names; the
file of that module is an import of the file the path stands in (re-exports count where they
stand: `use crate::X` imports lib.rs even when lib.rs re-exports X from elsewhere). A loop in
that graph is a module cycle. Usage: module_cycles.py [ROOT]; exit 1 with the loops printed.
"""
import os
import re
import sys


def modules_of(src):
    """Module path (tuple) -> file, for one crate's src folder."""
    mods = {}
    for dirpath, _, files in os.walk(src):
        for f in files:
            if not f.endswith(".rs"):
                continue
            full = os.path.join(dirpath, f)
            rel = os.path.relpath(full, src)[:-3].split(os.sep)
            if rel[-1] == "mod":
                rel = rel[:-1]
            if rel in (["lib"], ["main"]):
                rel = []
            if rel and rel[0] == "bin":
                continue
            mods.setdefault(tuple(rel), full)
    return mods


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    return re.sub(r'"(\\.|[^"\\])*"', '""', text)


def expand(tree):
    """`a::{b, c::d}` -> [['a','b'], ['a','c','d']] (globs and `self` kept as segments)."""
    tree = tree.strip()
    depth, i = 0, None
    for k, ch in enumerate(tree):
        if ch == "{" and depth == 0:
            i = k
            break
    if i is None:
        return [[s.strip().split(" as ")[0] for s in tree.split("::") if s.strip()]]
    prefix = [s for s in tree[:i].split("::") if s.strip()]
    inner = tree[i + 1 : tree.rindex("}")]
    parts, depth, cur = [], 0, ""
    for ch in inner:
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        depth += ch == "{"
        depth -= ch == "}"
        cur += ch
    parts.append(cur)
    out = []
    for p in parts:
        if p.strip():
            for tail in expand(p):
                out.append(prefix + tail)
    return out or [prefix]


def blocks(text, here):
    """`(module path, text)` of a file and of each inline `mod name { ... }` in it (their
    `super` is the file's module), the inline bodies cut out of the outer text."""
    out, outer, pos = [], "", 0
    for m in re.finditer(r"\bmod\s+([A-Za-z_][A-Za-z0-9_]*)\s*\{", text):
        if m.start() < pos:
            continue
        depth, k = 1, m.end()
        while k < len(text) and depth:
            depth += text[k] == "{"
            depth -= text[k] == "}"
            k += 1
        outer += text[pos : m.start()]
        out += blocks(text[m.end() : k - 1], here + (m.group(1),))
        pos = k
    outer += text[pos:]
    return [(here, outer)] + out


def paths_in(text):
    """Every `use` path and every inline `a::b` path of a piece of source."""
    paths = []
    for m in re.finditer(r"\buse\s+([^;]+);", text):
        paths += expand(m.group(1))
    for m in re.finditer(
        r"(?<![A-Za-z0-9_:])((?:[A-Za-z_][A-Za-z0-9_]*)(?:::[A-Za-z_][A-Za-z0-9_]*)+)", text
    ):
        paths.append(m.group(1).split("::"))
    return paths


def real(here, mods):
    while here and here not in mods:
        here = here[:-1]
    return here


def resolve(path, here, mods):
    """The module a path names, from the module `here`."""
    if not path:
        return None
    if path[0] == "crate":
        at, rest = (), path[1:]
    elif path[0] == "super":
        at, rest = here, path
        while rest and rest[0] == "super":
            at, rest = at[:-1], rest[1:]
    elif path[0] == "self":
        at, rest = here, path[1:]
    elif here + (path[0],) in mods or real(here, mods) + (path[0],) in mods:
        # A child module named without `self::` (2018 paths).
        at, rest = here, path
    else:
        return None
    # An inline module is not a file: its paths resolve from the file's module.
    while at and at not in mods:
        at = at[:-1]
    for seg in rest:
        if at + (seg,) in mods:
            at = at + (seg,)
        else:
            break
    return at


def check(root):
    loops = []
    for dirpath, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if d not in ("target", ".git", "node_modules")]
        if "Cargo.toml" not in files or not os.path.isdir(os.path.join(dirpath, "src")):
            continue
        mods = modules_of(os.path.join(dirpath, "src"))
        edges = {f: set() for f in mods.values()}
        for mod, f in mods.items():
            text = strip_comments(open(f, encoding="utf-8").read())
            for here, block in blocks(text, mod):
                for p in paths_in(block):
                    target = resolve(p, here, mods)
                    if target is not None and target in mods and mods[target] != f:
                        edges[f].add(mods[target])
        # Tarjan's strongly connected components.
        index, low, stack, on, comps, counter = {}, {}, [], set(), [], [0]

        def visit(v):
            index[v] = low[v] = counter[0]
            counter[0] += 1
            stack.append(v)
            on.add(v)
            for w in edges[v]:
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
                    comps.append(sorted(comp))

        sys.setrecursionlimit(10000)
        for v in edges:
            if v not in index:
                visit(v)
        loops += comps
    return loops


if __name__ == "__main__":
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    loops = check(root)
    for comp in loops:
        print("module cycle: " + " <-> ".join(os.path.relpath(f, root) for f in comp))
    if loops:
        sys.exit(1)
    print("no module cycles")
