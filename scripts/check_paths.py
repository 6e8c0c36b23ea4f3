#!/usr/bin/env python3
"""Fails on any dead repository path cited in the docs, comments and scripts.

Looks in README.md, docs/*.md, cases/README.md and every source and script file (engine/, io/,
kernels/, tests/, scripts/, .ci/, CMake files) for paths that start at a top-level folder of the
repository (`engine/cli/run.cpp`, `kernels/*.h`, `docs/accuracy.md#presets`), and for Markdown links
relative to the document (`[x](cases/README.md)`), and checks each names a file or folder that
exists (a path with `*` must match one). In C++ files only comments are read; a path
written `COMMIT:path` (git's syntax for a file at a commit) is history and not checked. Paths under folders a run or build makes (runs/,
build/, .deps/, ...) are not checked.

  python3 scripts/check_paths.py             # exit 0, or 1 with file:line: path for each dead one
  python3 scripts/check_paths.py --root DIR  # check another tree
  python3 scripts/check_paths.py --self-test # it must report the one dead path of a made-up tree
"""
import glob
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
if len(sys.argv) == 3 and sys.argv[1] == "--root":  # another tree
    ROOT = os.path.abspath(sys.argv[2])
TOP = ("engine", "io", "kernels", "tests", "scripts", "cases", "docs", ".ci")
# A path from the repository root: a top-level folder, then name characters and slashes.
PATH = re.compile(r"(?<![\w./$:-])(?:%s)/[\w.*/+-]*[\w*]" % "|".join(re.escape(t) for t in TOP))
LINK = re.compile(r"\]\(([^)\s#]+)(?:#[^)]*)?\)")
SOURCES = ("*.md", "*.cpp", "*.h", "*.cu", "*.cmake", "CMakeLists.txt", "*.sh", "*.py", "*.toml",
           "*.grid", "run")
SKIP_DIRS = {".git", "build", "runs", "out", ".deps", ".whl", ".gl", "__pycache__", "data",
             "images", "corpus"}


def files():
    for d, subdirs, names in os.walk(ROOT):
        rel = os.path.relpath(d, ROOT)
        subdirs[:] = [s for s in subdirs
                      if s not in SKIP_DIRS and not s.startswith(("build", ".venv", "wt-"))]
        for n in names:
            if any(glob.fnmatch.fnmatch(n, p) for p in SOURCES):
                if rel == "." and n not in ("README.md", "CMakeLists.txt"):
                    continue
                yield os.path.normpath(os.path.join(rel, n))


def exists(rel):
    rel = rel.rstrip("/.")
    if "*" in rel:
        return bool(glob.glob(os.path.join(ROOT, rel)))
    return os.path.exists(os.path.join(ROOT, rel))


def self_test():
    import subprocess
    import tempfile
    e, d = "engine", "docs"  # spelt apart so this file cites no made-up path itself
    with tempfile.TemporaryDirectory() as t:
        os.makedirs(os.path.join(t, e))
        os.makedirs(os.path.join(t, d))
        with open(os.path.join(t, e, "here.cpp"), "w") as f:
            f.write(f'// see {e}/here.cpp\nconst char* s = "{e}/nothing.cpp";\n')
        with open(os.path.join(t, d, "a.md"), "w") as f:
            f.write(f"[live](../{e}/here.cpp), `{e}/here.cpp`, `{e}/gone.cpp`, "
                    f"[dead](missing.md), `abc123:{e}/old.cpp`\n")
        r = subprocess.run([sys.executable, os.path.abspath(__file__), "--root", t],
                           capture_output=True, text=True)
        want = [f"{d}/a.md:1: {e}/gone.cpp: no such file or folder",
                f"{d}/a.md:1: missing.md: no such file or folder"]
        got = [ln for ln in r.stdout.splitlines() if "no such file" in ln]
        ok = r.returncode == 1 and got == want
        print(("self-test passed" if ok else "self-test FAILED") + f": exit {r.returncode}, " +
              f"reported {got}")
        return 0 if ok else 1


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    dead = []
    for f in files():
        with open(os.path.join(ROOT, f), encoding="utf-8", errors="replace") as fh:
            lines = fh.read().split("\n")
        for ln, line in enumerate(lines, 1):
            # In C++ only the comments cite paths (strings in tests name made-up files).
            text = line.split("//", 1)[1] if f.endswith((".cpp", ".h", ".cu")) and "//" in line \
                else ("" if f.endswith((".cpp", ".h", ".cu")) else line)
            for m in PATH.finditer(text):
                p = m.group(0)
                # A path built in code (tests/bad_cases/ + name) ends at a slash: check the folder.
                if p.endswith(".") or not exists(p):
                    if not exists(p.rstrip(".")):
                        dead.append((f, ln, p))
            if f.endswith(".md"):
                for m in LINK.finditer(line):
                    target = m.group(1)
                    if re.match(r"^[a-z]+:", target):  # http:, mailto:
                        continue
                    rel = os.path.normpath(os.path.join(os.path.dirname(f), target))
                    if not exists(rel):
                        dead.append((f, ln, target))
    for f, ln, p in dead:
        print(f"{f}:{ln}: {p}: no such file or folder")
    n = len(list(files()))
    print(f"check_paths: {len(dead)} dead path(s) in {n} files")
    return 1 if dead else 0


if __name__ == "__main__":
    sys.exit(main())
