#!/usr/bin/env python3
"""t002-readme-links: the READMEs hold what a newcomer and a script rely on.

- README.md's first fenced code block starts with the two commands: the first sets up and runs
  the main job (`bash .ci/setup && build/periporo run ...`), the second sets up and runs the
  tests (`bash .ci/setup && bash tests/run`), and .ci/run runs that same test command.
- Every relative link and picture in every README.md of the tree ([text](path), ![alt](path))
  names a file or folder that exists (addresses with a scheme and pure #anchors are skipped;
  a path#anchor is checked for its path).
Prints one line per finding and the number of checks held; fails on any finding.
"""
import os
import re
import subprocess
import sys

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def readmes():
    try:
        out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                             cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        out = [os.path.relpath(os.path.join(d, f), ROOT) for d, _, fs in os.walk(ROOT) for f in fs]
    return sorted(p for p in out if os.path.basename(p) == "README.md" and not p.startswith("build"))


def first_block(text):
    m = re.search(r"^```[^\n]*\n(.*?)^```", text, re.S | re.M)
    return [l for l in m.group(1).splitlines() if l.strip()] if m else []


def main():
    bad = 0
    checks = 0
    readme = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
    block = first_block(readme)
    checks += 1
    if len(block) < 2:
        print("README.md: the first fenced block has fewer than two commands")
        bad += 1
    else:
        main_job, tests = block[0].strip(), block[1].strip()
        if not re.match(r"bash \.ci/setup && build/periporo run\b", main_job):
            print(f"README.md: the first command does not set up and run the main job: {main_job!r}")
            bad += 1
        if tests != "bash .ci/setup && bash tests/run":
            print(f"README.md: the second command is not the test command: {tests!r}")
            bad += 1
        ci = open(os.path.join(ROOT, ".ci", "run"), encoding="utf-8").read()
        checks += 1
        if "(" + tests + ")" not in ci and tests not in ci:
            print(f".ci/run does not run README's test command {tests!r}")
            bad += 1
    for path in readmes():
        text = open(os.path.join(ROOT, path), encoding="utf-8").read()
        text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)  # code is not links
        for target in LINK.findall(text):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
                continue
            checks += 1
            rel = target.split("#", 1)[0]
            full = os.path.normpath(os.path.join(ROOT, os.path.dirname(path), rel))
            if not os.path.exists(full):
                print(f"{path}: the link {target!r} names nothing in the tree")
                bad += 1
    print(f"t002: {checks - bad} of {checks} checks hold")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
