#!/usr/bin/env python3
"""Find files of one crate that import each other, directly or round a circle.

Each `.rs` file under `crates/*/src` is a module (`lib.rs` the crate root,
`foo/mod.rs` the module `foo`). A file depends on another when its code names
a path into it: `crate::a::b`, `super::b`, `self::b`, or in a `use` a child
module the file declares. A path that names an item a module re-exports with
`pub use` leads on to the file that defines it, so a parent that re-exports
its children is not in a circle with them. Inline `mod tests { .. }` blocks
count as part of their file but resolve `super::` from inside. Comments and
string literals are skipped. Prints every circle and exits 1 if there is one.
"""
import os
import re
import sys

PATH = re.compile(r"\b(crate|super|self)((?:\s*::\s*[A-Za-z_][A-Za-z0-9_]*)+)")


def strip(text):
    """Blank out comments, string and char literals, keeping line lengths."""
    out, i, n = [], 0, len(text)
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
        elif c == "r" and re.match(r'r#*"', text[i:i + 10]) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'r(#*)"', text[i:])
            end = text.find('"' + m.group(1), i + len(m.group(0)))
            j = n if end < 0 else end + 1 + len(m.group(1))
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append(re.sub(r"[^\n]", " ", text[i:j + 1]))
            i = j + 1
        elif c == "'" and re.match(r"'(\\.|[^\\'])'|'\\u\{[0-9a-fA-F]+\}'", text[i:i + 12]):
            m = re.match(r"'(\\.|[^\\'])'|'\\u\{[0-9a-fA-F]+\}'", text[i:])
            out.append(" " * len(m.group(0)))
            i += len(m.group(0))
        else:
            out.append(c)
            i += 1
    return "".join(out)


def module_of(src, path):
    rel = os.path.relpath(path, src)[:-3].split(os.sep)
    if rel[-1] in ("lib", "main", "mod"):
        rel = rel[:-1]
    return tuple(rel)


def use_trees(code):
    """Yield (offset, list of paths) for every `use` declaration."""
    for m in re.finditer(r"\buse\s+([^;]*);", code):
        yield m.start(), m.group(1).strip(), expand(re.sub(r"\s+", "", m.group(1)))


def expand(tree):
    """`a::{b, c::{d as e}}` -> [['a','b'], ['a','c','d']] (renames dropped)."""
    out = []

    def walk(prefix, t):
        depth, parts, cur = 0, [], ""
        for ch in t:
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
            if ch == "," and depth == 0:
                parts.append(cur)
                cur = ""
            else:
                cur += ch
        if cur:
            parts.append(cur)
        for p in parts:
            p = re.sub(r"\bas\b.*$", "", p) if "{" not in p else p
            brace = p.find("{")
            if brace >= 0:
                head = [s for s in p[:brace].split("::") if s]
                walk(prefix + head, p[brace + 1:p.rfind("}")])
            else:
                segs = [s for s in re.sub(r"as[A-Za-z_0-9]+$", "", p).split("::") if s]
                out.append(prefix + segs)

    walk([], tree)
    return out


def scopes(code):
    """Inline `mod name {` blocks: list of (start, end, name)."""
    found = []
    for m in re.finditer(r"\bmod\s+([A-Za-z_][A-Za-z0-9_]*)\s*\{", code):
        depth, j = 1, m.end()
        while j < len(code) and depth:
            depth += {"{": 1, "}": -1}.get(code[j], 0)
            j += 1
        found.append((m.start(), j, m.group(1)))
    return found


def inline_path(scopes_, at):
    return [name for s, e, name in scopes_ if s < at < e]


def crate_graph(src):
    files = {}
    for root, _, names in os.walk(src):
        for name in names:
            if name.endswith(".rs"):
                p = os.path.join(root, name)
                files[module_of(src, p)] = (p, strip(open(p, encoding="utf-8").read()))
    # re-exports: module -> {name: absolute path}, globs: module -> [abs path]
    reexp, globs, children = {}, {}, {}
    for mod, (p, code) in files.items():
        children[mod] = set(re.findall(r"\bmod\s+([A-Za-z_][A-Za-z0-9_]*)\s*;", code))
        reexp[mod], globs[mod] = {}, []
        for m in re.finditer(r"\bpub(?:\([^)]*\))?\s+use\s+([^;]*);", code):
            for segs in expand(re.sub(r"\s+", "", m.group(1))):
                ab = absolute(mod, [], segs, children[mod])
                if ab is None:
                    continue
                if segs[-1] == "*":
                    globs[mod].append(ab[:-1])
                else:
                    alias = re.search(r"\bas\s+([A-Za-z_0-9]+)", m.group(1))
                    reexp[mod][segs[-1]] = ab
    edges = {mod: set() for mod in files}

    def resolve(ab, user, seen=0):
        # longest prefix that is a file module
        for k in range(len(ab), -1, -1):
            head = tuple(ab[:k])
            if head in files:
                rest = ab[k:]
                # follow a facade: an ancestor of the naming file re-exporting
                if rest and seen < 16 and user[:len(head)] == head:
                    if rest[0] in reexp[head]:
                        return resolve(reexp[head][rest[0]] + rest[1:], user, seen + 1)
                return head
        return None

    for mod, (p, code) in files.items():
        sc = scopes(code)
        refs = []
        facade = [(m.start(), m.end()) for m in re.finditer(r"\bpub(?:\([^)]*\))?\s+use\s+[^;]*;", code)]
        for m in PATH.finditer(code):
            segs = [m.group(1)] + [s.strip() for s in m.group(2).split("::") if s.strip()]
            refs.append((m.start(), segs))
        refs = [(at, segs) for at, segs in refs]
        for at, _, paths in use_trees(code):
            for segs in paths:
                if segs and segs[0] in children[mod] and not inline_path(sc, at + 4):
                    refs.append((at, segs))
        for at, segs in refs:
            inner = inline_path(sc, at)
            ab = absolute(mod, inner, segs, children[mod])
            if ab is None or segs[-1:] == ["*"] and len(segs) == 1:
                continue
            if ab and ab[-1] == "*":
                ab = ab[:-1]
            target = resolve(ab, mod)
            in_pub_use = any(s <= at < e for s, e in facade)
            if in_pub_use and target is not None and target[:len(mod)] == mod:
                continue  # a parent re-exporting its own children
            if target is not None and target != mod:
                edges[mod].add(target)
    return files, edges


def absolute(mod, inner, segs, kids):
    here = list(mod) + list(inner)
    if segs[0] == "crate":
        return segs[1:]
    if segs[0] == "self":
        return here + segs[1:]
    if segs[0] == "super":
        k = 0
        while k < len(segs) and segs[k] == "super":
            k += 1
        if k > len(here):
            return None
        return here[:len(here) - k] + segs[k:]
    if segs[0] in kids:
        return list(mod) + segs
    return None


def cycles(edges):
    """Strongly connected components with more than one file (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(edges[v]):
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
    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def main():
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    crates = os.path.join(root, "crates")
    bad = 0
    for name in sorted(os.listdir(crates)):
        src = os.path.join(crates, name, "src")
        if not os.path.isdir(src):
            continue
        files, edges = crate_graph(src)
        for comp in cycles(edges):
            bad += 1
            print(f"{name}: files that import each other:", file=sys.stderr)
            for m in comp:
                rel = os.path.relpath(files[m][0], root)
                outs = sorted(os.path.relpath(files[t][0], src) for t in edges[m] if t in comp)
                print(f"  {rel} -> {', '.join(outs)}", file=sys.stderr)
    if bad:
        sys.exit(1)
    print("import cycles: none", file=sys.stderr)


if __name__ == "__main__":
    main()
