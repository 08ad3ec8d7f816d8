#!/usr/bin/env python3
"""Lists the functions of the project's C++ sources longer than a budget (default 120 lines).

A function is a brace block opened at namespace or class scope by a line that looks like a
definition (a parameter list before the brace, not a namespace, class, struct, enum or an
initialiser); its length runs from its signature line to its closing brace, lambdas inside
included. Tables (a brace block opened by `=` or `{` alone) are not functions, and neither is a
function that only builds a table, when the comment line just above it says "[table]". Exit 1 when any
function is over the budget, with one line each: file:line: name: N lines.

Usage: .ci/long_functions.py [--max N] [PATH ...]   (files or directories; default: src render python tests bench)
"""
import argparse
import os
import re
import sys

SCOPE = re.compile(r"^\s*(namespace\b|(template\s*<.*>\s*)?(class|struct|union|enum)\b|extern\s+\"C\")")
CALL = re.compile(r"\)\s*(const|noexcept|override|final|mutable|->[^{]*|\s)*\{\s*(//.*)?$")


def strip(line, state):
    """The line without comments and string literals (state: inside a /* comment)."""
    out, i = [], 0
    while i < len(line):
        if state["block"]:
            j = line.find("*/", i)
            if j < 0:
                return "".join(out)
            state["block"], i = False, j + 2
            continue
        c = line[i]
        if line.startswith("//", i):
            break
        if line.startswith("/*", i):
            state["block"], i = True, i + 2
            continue
        if c in "\"'":
            if c == '"' and i > 0 and line[i - 1] == "R":  # raw string: skip to its end on this line
                j = line.find(')"', i)
                i = len(line) if j < 0 else j + 2
                continue
            j = i + 1
            while j < len(line) and line[j] != c:
                j += 2 if line[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
            continue
        out.append(c)
        i += 1
    return "".join(out)


def functions(path):
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = f.read().split("\n")
    state = {"block": False}
    stack = []  # (kind, start line, name) per open brace
    signature = []  # recent code lines at scope level, for the definition's first line
    found = []
    for n, raw in enumerate(lines, 1):
        code = strip(raw, state)
        in_function = any(k == "function" for k, _, _ in stack)
        if not in_function:
            signature = (signature + [(n, code)])[-6:] if code.strip() else signature
        for ch in code:
            if ch == "{":
                if in_function:
                    stack.append(("block", n, ""))
                    continue
                text = " ".join(c for _, c in signature)
                head = text[: text.rfind("{") + 1] if "{" in text else text
                if SCOPE.search(code) or re.search(r"\b(namespace|class|struct|union|enum)\b[^()]*\{\s*$", head):
                    stack.append(("scope", n, ""))
                elif CALL.search(head.strip()) or re.search(r"\)\s*(const|noexcept|override|final|\s)*\{", head):
                    m = re.search(r"([~\w:<>]+)\s*\([^()]*(\([^()]*\)[^()]*)*\)\s*(const|noexcept|override|final|->[^{]*|\s)*\{\s*$", head)
                    name = m.group(1) if m else "?"
                    start = n
                    for ln, c in reversed(signature):
                        if name != "?" and name.split("::")[-1] in c:
                            start = ln
                            break
                    stack.append(("function", start, name))
                    in_function = True
                else:
                    stack.append(("table", n, ""))
            elif ch == "}" and stack:
                kind, start, name = stack.pop()
                if kind == "function":
                    above = lines[start - 2] if start >= 2 else ""
                    if "[table]" not in above:
                        found.append((start, name, n - start + 1))
                    signature = []
                    in_function = False
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--max", type=int, default=120)
    ap.add_argument("paths", nargs="*", default=["src", "render", "python", "tests", "bench"])
    a = ap.parse_args()
    over = []
    for top in a.paths:
        if not os.path.exists(top):
            ap.error(f"no such file or directory: {top}")
        # A file is checked itself (os.walk of a file yields nothing).
        tree = [(os.path.dirname(top), [], [os.path.basename(top)])] if os.path.isfile(top) else os.walk(top)
        for root, _, files in tree:
            for f in sorted(files):
                if f.endswith((".cc", ".h")):
                    p = os.path.join(root, f)
                    over += [(p, s, name, length) for s, name, length in functions(p) if length > a.max]
    for p, s, name, length in sorted(over, key=lambda x: -x[3]):
        print(f"{p}:{s}: {name}: {length} lines")
    print(f"{len(over)} function(s) over {a.max} lines", file=sys.stderr)
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
