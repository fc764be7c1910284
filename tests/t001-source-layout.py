#!/usr/bin/env python3
"""t001: the source tree keeps the layers that src/README.md draws.

Reads the map (src/README.md) and checks the code against it:
  1. every folder of src/ and every public header (include/periporo/) is in the map's table,
     once;
  2. no include runs from a lower layer to a higher one: a file may include the public
     headers of its own layer and of the layers below, and private headers (src/<folder>/*.h)
     of its own folder only;
  3. inside a folder whose order the map gives, a file includes private headers of files
     before it (or its own) only;
  4. no file over 800 lines, no function over 120 lines unless the map names it with a reason.
Prints each breach as FILE:LINE: what, then one line per check; exits non-zero on a breach.
"""
import os
import re
import sys

TOP = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
MAX_FILE, MAX_FUNC = 800, 120


def read(path):
    with open(os.path.join(TOP, path), encoding="utf-8") as f:
        return f.read()


def parse_map():
    """Layers {folder: (rank, [headers])}, folder orders {folder: [stems]}, long functions."""
    text = read("src/README.md")
    layers, orders, long_ok = {}, {}, set()
    for line in text.splitlines():
        m = re.match(r"\|\s*(\d+)\s*\|\s*`([a-z]+)/`\s*\|([^|]*)\|", line)
        if m:
            heads = re.findall(r"`([a-z_]+\.h)`", m.group(3))
            if m.group(2) in layers:
                sys.exit(f"src/README.md: folder {m.group(2)}/ listed twice")
            layers[m.group(2)] = (int(m.group(1)), heads)
        m = re.match(r"Order inside `([a-z]+)/`:(.*)", line)
        if m:
            orders[m.group(1)] = re.findall(r"`([a-z_]+)`", m.group(2))
        m = re.match(r"- `([A-Za-z_0-9]+)` \(`([^`]+)`\):", line)
        if m:
            long_ok.add((m.group(2), m.group(1)))
    return layers, orders, long_ok


def strip_code(src):
    """The source with comments, strings and character literals blanked (lines kept)."""
    out, i, n = [], 0, len(src)
    while i < n:
        c = src[i]
        if src.startswith("/*", i):
            j = src.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", src[i:j]))
            i = j
        elif src.startswith("//", i):
            j = src.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and src[j] != c:
                j += 2 if src[j] == "\\" else 1
            out.append(c + re.sub(r"[^\n]", " ", src[i + 1:j]) + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(src):
    """(name, first line, lines) of every function definition at file scope."""
    code = strip_code(src)
    code = re.sub(r"(?m)^[ \t]*#.*$", lambda m: " " * len(m.group(0)), code)  # preprocessor
    found, depth, head, head_line, name, first = [], 0, "", 0, None, 0
    line = 1
    for ch in code:
        if ch == "\n":
            line += 1
        if depth == 0:
            if ch == "{":
                m = re.search(r"([A-Za-z_]\w*)\s*\([^;{}]*\)\s*$", head)
                is_func = m and "=" not in head and not re.search(r"\b(struct|enum|union)\b", head)
                name, first = (m.group(1), head_line) if is_func else (None, 0)
                depth = 1
                head = ""
                continue
            if ch in ";}":
                head = ""
            else:
                if not head.strip() and not ch.isspace():
                    head_line = line
                head += ch
        else:
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
                if depth == 0 and name:
                    found.append((name, first, line - first + 1))
    return found


def main():
    layers, orders, long_ok = parse_map()
    checks = {}  # check name -> list of breaches

    def breach(check, msg):
        checks.setdefault(check, []).append(msg)

    for c in ("map", "includes", "order", "file size", "function size"):
        checks.setdefault(c, [])
    # 1. the map covers the tree
    folders = sorted(d for d in os.listdir(os.path.join(TOP, "src"))
                     if os.path.isdir(os.path.join(TOP, "src", d)))
    for d in folders:
        if d not in layers:
            breach("map", f"src/{d}/: a folder the map (src/README.md) does not list")
    for d in layers:
        if d not in folders:
            breach("map", f"src/README.md: lists {d}/, which src/ does not have")
    header_layer = {}
    for d, (_, heads) in layers.items():
        for h in heads:
            if h in header_layer:
                breach("map", f"src/README.md: {h} is listed under {header_layer[h]}/ and {d}/")
            header_layer[h] = d
    public = sorted(os.listdir(os.path.join(TOP, "include", "periporo")))
    for h in public:
        if h not in header_layer:
            breach("map", f"include/periporo/{h}: a header the map does not list under any folder")
    for h in header_layer:
        if h not in public:
            breach("map", f"src/README.md: lists {h}, which include/periporo/ does not have")

    # the files and the layer each belongs to
    files = []
    for d in folders:
        for f in sorted(os.listdir(os.path.join(TOP, "src", d))):
            if f.endswith((".c", ".h")):
                files.append((f"src/{d}/{f}", d))
    for h in public:
        files.append((f"include/periporo/{h}", header_layer.get(h)))

    for path, layer in files:
        if layer not in layers:
            continue
        rank = layers[layer][0]
        src = read(path)
        stem = os.path.splitext(os.path.basename(path))[0]
        # 2. and 3. includes
        for no, text in enumerate(src.splitlines(), 1):
            m = re.match(r'\s*#\s*include\s+"([^"]+)"', text)
            if not m:
                continue
            inc = m.group(1)
            if inc.startswith("periporo/"):
                h = inc[len("periporo/"):]
                to = header_layer.get(h)
                if to is None:
                    breach("includes", f"{path}:{no}: includes {inc}, which the map does not list")
                elif layers[to][0] > rank:
                    breach("includes", f"{path}:{no}: {layer}/ (layer {rank}) includes {inc} of "
                                       f"{to}/ (layer {layers[to][0]}), a higher layer")
            elif inc == "pp_config.h":
                continue  # the build's own defines (version, paths), for every layer
            else:
                if path.startswith("include/") or not os.path.exists(
                        os.path.join(TOP, "src", layer, inc)):
                    breach("includes", f"{path}:{no}: includes \"{inc}\", not a private header of "
                                       f"{layer}/")
                    continue
                order = orders.get(layer)
                if order:
                    a, b = stem, os.path.splitext(inc)[0]
                    if a not in order or b not in order:
                        breach("order", f"{path}:{no}: {a} or {b} is missing from the map's order "
                                        f"of {layer}/")
                    elif order.index(b) > order.index(a):
                        breach("order", f"{path}:{no}: {a} includes {inc}, which comes after it in "
                                        f"{layer}/'s order")
        # 4. sizes
        lines = src.count("\n")
        if lines > MAX_FILE:
            breach("file size", f"{path}: {lines} lines (at most {MAX_FILE})")
        if path.endswith(".c"):
            for name, first, n in functions(src):
                if n > MAX_FUNC and (os.path.basename(path), name) not in long_ok:
                    breach("function size", f"{path}:{first}: {name} is {n} lines (at most "
                                            f"{MAX_FUNC} unless src/README.md says why)")
    # the command (src/cli) is checked as a folder too; tests and bench may use any layer
    passed = failed = 0
    for c, msgs in checks.items():
        for m in msgs:
            print(m)
        if msgs:
            failed += 1
            print(f"t001: {c}: {len(msgs)} breach(es)")
        else:
            passed += 1
            print(f"t001: {c}: ok")
    print(f"t001: {passed} of {passed + failed} checks hold")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
