#!/usr/bin/env python3
"""Which CUDA-compiled sources changed since the last recorded GPU pass (a report; never fails).

The last pass is the newest commit (in this history) with a results file
in docs/data/ named gpu_tests_CARD_COMMIT.jsonl (scripts/device_gpu_tests.sh) in which every `gpu` test
ran (its last line says all of them did) and passed (none skipped); before such files existed the record is docs/benchmarks.md's c406a9d.
CUDA-compiled: the sources CMake hands to nvcc (ferro_device_sources in */CMakeLists.txt), the
headers under kernels/, engine/ and engine/stages/ they include, and the gpu tests.

  python3 scripts/gpu_untested.py                 # the report (CI prints it)
  python3 scripts/gpu_untested.py --update-readme  # rewrites README.md's block between the
                                                   # <!-- gpu-untested --> markers
"""
import glob
import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FALLBACK = "c406a9d"  # docs/benchmarks.md: the gpu tests' last pass before results files
MARK = "<!-- gpu-untested -->"


def git(*args):
    r = subprocess.run(["git", "-C", ROOT, *args], capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 else None


def cuda_sources():
    files = set()
    for cm in glob.glob(os.path.join(ROOT, "**", "CMakeLists.txt"), recursive=True):
        text = open(cm).read()
        for m in re.finditer(r"ferro_device_sources\(([^)]*)\)", text):
            if "function" in text[max(0, m.start() - 20):m.start()]:
                continue
            base = os.path.relpath(os.path.dirname(cm), ROOT)
            for f in m.group(1).split():
                if f.startswith("${"):
                    continue
                files.add(os.path.normpath(os.path.join(base, f)))
    for pat in ("kernels/*.h", "engine/*.h", "engine/stages/*.h", "tests/gpu_*.cpp"):
        files.update(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, pat)))
    return sorted(files)


def passes():
    """(commit, card, file) of every results file whose gpu tests all passed."""
    out = []
    for f in glob.glob(os.path.join(ROOT, "docs", "data", "gpu_tests_*_*.jsonl")):
        m = re.match(r"gpu_tests_(.+)_([0-9a-f]{7,40})\.jsonl$", os.path.basename(f))
        if not m:
            continue
        rows = [json.loads(l) for l in open(f) if l.strip()]
        # The last line (scripts/device_gpu_tests.sh) says whether every gpu test ran.
        if not rows or not rows[-1].get("summary") or not rows[-1].get("complete"):
            continue
        # Every test ran and passed: a test that skipped (no GPU seen) is no GPU pass.
        if all(r.get("status") == "run" for r in rows[:-1]):
            out.append((m.group(2), m.group(1), os.path.relpath(f, ROOT)))
    return out


def last_pass():
    best = None
    for commit, card, f in passes():
        if git("merge-base", "--is-ancestor", commit, "HEAD") is None:
            continue  # not in this history
        if best is None or git("merge-base", "--is-ancestor", best[0], commit) is not None:
            best = (commit, card, f)
    return best or (FALLBACK, "H100", "docs/benchmarks.md")


def report():
    commit, card, where = last_pass()
    head = git("rev-parse", "--short=12", "HEAD") or "unknown"
    lines = [f"Last recorded GPU pass: {commit} ({card}, {where}); HEAD {head}."]
    if git("cat-file", "-e", commit + "^{commit}") is None:
        lines.append(f"(commit {commit} is not in this clone's history: no diff)")
        return lines
    changed = git("diff", "--name-only", f"{commit}..HEAD", "--", *cuda_sources()) or ""
    changed = [c for c in changed.splitlines() if c]
    n = git("rev-list", "--count", f"{commit}..HEAD") or "?"
    if not changed:
        lines.append(f"No CUDA-compiled source changed in the {n} commits since.")
    else:
        lines.append(f"CUDA-compiled sources changed in the {n} commits since, untested on a GPU "
                     f"({len(changed)}): " + ", ".join(f"`{c}`" for c in changed) + ".")
    return lines


def main():
    lines = report()
    print("\n".join(lines))
    if "--update-readme" in sys.argv:
        path = os.path.join(ROOT, "README.md")
        text = open(path).read()
        parts = text.split(MARK)
        if len(parts) != 3:
            print(f"gpu_untested.py: README.md needs exactly two {MARK} markers", file=sys.stderr)
            return 0
        parts[1] = "\n" + "\n".join(lines) + "\n"
        open(path, "w").write(MARK.join(parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
