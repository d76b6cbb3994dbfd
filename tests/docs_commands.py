#!/usr/bin/python3
"""Every command of the docs runs: the ```sh blocks of README.md, docs/*.md and sample_data/README.md.

usage: docs_commands.py BIN_DIR SCRATCH_DIR [--only SUBSTRING] [--timeout S] | --list

Only fences whose info string is `sh` are run; plain ``` blocks (synopses with placeholders,
outputs) are not. The blocks of one file run in order in one scratch folder per file, so a later
block may use what an earlier one made. That folder holds a copy of sample_data/, links to bench/, studies/
and to the build tree (`build`, the parent of BIN_DIR), as the repository root would; PATH starts
with a folder of links to every tool under its own name and its gx- alias, as installed.

An HTML comment on the line just before the fence changes how a block runs:
  <!-- docs-test: skip REASON -->                      not run (CI itself, tools not installed here)
  <!-- docs-test: replace "OLD" "NEW" [; replace ...] --> run in a reduced form (text substitution)
  <!-- docs-test: expect-exit N -->                    an example of an error: passes on exit N
Prints one line per block and `docs_commands: N passed, M failed, K skipped`; exits 1 on a failure.
"""
import argparse
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TOOLS = ["analyze", "compare", "demsim", "xct2centroids", "xct-synth", "gx-convert", "gx-study"]
MARKER = re.compile(r"^\s*<!--\s*docs-test:(.*?)-->\s*$")
FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})\s*([^`\s]*)")


class DocError(Exception):
    """A marker the test cannot honour: counted as a failure, never silently passed."""


def doc_files():
    return [REPO / "README.md"] + sorted((REPO / "docs").glob("*.md")) + [REPO / "sample_data" / "README.md"]


def parse_marker(text):
    lex = shlex.shlex(text, posix=True, punctuation_chars=";")
    lex.whitespace_split = True
    groups, cur = [], []
    for tok in lex:
        if tok == ";":
            groups.append(cur); cur = []
        else:
            cur.append(tok)
    groups.append(cur)
    m = {"skip": None, "replace": [], "expect": 0}
    for g in groups:
        if not g:
            continue
        if g[0] == "skip" and len(g) > 1:
            m["skip"] = " ".join(g[1:])
        elif g[0] == "replace" and len(g) == 3:
            m["replace"].append((g[1], g[2]))
        elif g[0] == "expect-exit" and len(g) == 2 and g[1].isdigit():
            m["expect"] = int(g[1])
        else:
            raise DocError(f"bad docs-test marker: {' '.join(g)}")
    return m


def blocks(path):
    """(first content line, text, marker) of every ```sh block in file order, and the marker errors
    as (line, message): a misplaced or misspelt marker fails instead of being ignored."""
    lines = path.read_text().splitlines()
    out, errors, i = [], [], 0
    while i < len(lines):
        f = FENCE.match(lines[i])
        mk = MARKER.match(lines[i])
        if mk and not (i + 1 < len(lines) and (g := FENCE.match(lines[i + 1])) and g.group(3) == "sh"):
            errors.append((i + 1, "docs-test marker not on the line before a ```sh fence"))
        if not f:
            i += 1
            continue
        indent, fence, info = f.groups()
        j = i + 1
        close = re.compile(r"^\s*" + re.escape(fence[0]) + "{" + str(len(fence)) + r",}\s*$")
        while j < len(lines) and not close.match(lines[j]):
            j += 1
        if j == len(lines):
            errors.append((i + 1, "fence never closed"))
        if info == "sh":
            prev = MARKER.match(lines[i - 1]) if i > 0 else None
            marker = {"skip": None, "replace": [], "expect": 0}
            if i == 0 and path.name == "README.md" and path.parent == REPO:
                # The README must start with its two commands, so no marker can stand above them:
                # they are CI itself (install Debian packages and build what this test runs).
                marker["skip"] = "the README's own two commands: CI runs them"
            try:
                marker = parse_marker(prev.group(1)) if prev else marker
            except DocError as e:
                errors.append((i, str(e)))
                marker = None
            # Blocks inside list items are indented: drop the fence's indentation.
            body = [l[len(indent):] if l.startswith(indent) else l.lstrip() for l in lines[i + 1:j]]
            if marker:
                out.append((i + 2, "\n".join(body) + "\n", marker))
        i = j + 1
    return out, errors


def prepare(folder, bin_dir):
    shutil.rmtree(folder, ignore_errors=True)
    (folder / "bin").mkdir(parents=True)
    for t in TOOLS:
        for name in {t, t if t.startswith("gx-") else "gx-" + t}:
            (folder / "bin" / name).symlink_to(bin_dir / t)
    work = folder / "work"
    work.mkdir()
    shutil.copytree(REPO / "sample_data", work / "sample_data")
    (work / "bench").symlink_to(REPO / "bench")
    (work / "studies").symlink_to(REPO / "studies")
    (work / "build").symlink_to(bin_dir.parent)
    return work


def run_block(script, work, folder, timeout):
    env = dict(os.environ, OMP_NUM_THREADS="2", PATH=f"{folder / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}")
    err = folder / "err.txt"
    err.unlink(missing_ok=True)
    env["GX_DOCS_ERR"] = str(err)
    # -E: the ERR trap also fires inside functions and $( ); it names the command that failed.
    text = "set -eE -o pipefail\ntrap 'echo \"$LINENO $BASH_COMMAND\" > \"$GX_DOCS_ERR\"' ERR\n" + script
    with open(folder / "out.txt", "w") as log:
        p = subprocess.Popen(["bash", "-c", text], cwd=work, env=env, stdout=log, stderr=subprocess.STDOUT,
                             stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            rc = p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
            rc = None
    failed_at = None
    if err.exists():
        line, _, cmd = err.read_text().strip().partition(" ")
        failed_at = (int(line) - 2, cmd) if line.isdigit() else None
    return rc, failed_at, (folder / "out.txt").read_text(errors="replace").splitlines()


def main():
    ap = argparse.ArgumentParser(description="Run every ```sh block of the docs (see the module comment).")
    ap.add_argument("bin_dir", nargs="?", help="the tools' folder (build/bin)")
    ap.add_argument("scratch", nargs="?", help="scratch folder, one subfolder per doc file")
    ap.add_argument("--only", help="run only the doc files whose path contains this")
    ap.add_argument("--list", action="store_true", help="print the blocks and their markers, run nothing")
    ap.add_argument("--timeout", type=float, default=120, help="seconds per block (default 120)")
    a = ap.parse_args()
    if not a.list and not (a.bin_dir and a.scratch):
        ap.error("BIN_DIR and SCRATCH are needed unless --list")
    timeout = a.timeout
    counts = {"passed": 0, "failed": 0, "skipped": 0}
    start = time.time()
    for path in doc_files():
        rel = str(path.relative_to(REPO))
        if a.only and a.only not in rel:
            continue
        bl, errors = blocks(path)
        for line, msg in errors:
            print(f"{rel}:{line}: fail: {msg}")
            counts["failed"] += 1
        if a.list:
            for line, text, m in bl:
                print(f"--- {rel}:{line} {m}\n{text}", end="")
            continue
        if not bl:
            continue
        bin_dir = Path(a.bin_dir).resolve()
        folder = Path(a.scratch).resolve() / rel.replace("/", "_").removesuffix(".md")
        work = prepare(folder, bin_dir)
        for line, text, m in bl:
            where = f"{rel}:{line}"
            if m["skip"]:
                print(f"{where}: skipped ({m['skip']})", flush=True)
                counts["skipped"] += 1
                continue
            for old, new in m["replace"]:
                if old not in text:
                    text = None
                    print(f"{where}: fail 0.0 s: replace \"{old}\": not in the block")
                    break
                text = text.replace(old, new)
            if text is None:
                counts["failed"] += 1
                continue
            t0 = time.time()
            rc, failed_at, out = run_block(text, work, folder, timeout)
            dt = time.time() - t0
            reduced = " (reduced)" if m["replace"] else ""
            if rc == m["expect"]:
                print(f"{where}: pass {dt:.1f} s{reduced}", flush=True)
                counts["passed"] += 1
                continue
            counts["failed"] += 1
            what = f"timed out after {timeout:.0f} s" if rc is None else f"exit code {rc}, expected {m['expect']}"
            print(f"{where}: fail {dt:.1f} s{reduced}: {what}")
            if failed_at:
                print(f"  failed command (doc line {line + failed_at[0] - 1}): {failed_at[1]}")
            print("  block as run:")
            print("".join(f"    {l}\n" for l in text.splitlines()), end="")
            print("  last 20 lines of its output:")
            print("".join(f"    {l}\n" for l in out[-20:]), end="", flush=True)
    if a.list:
        return 0
    print(f"docs_commands: {counts['passed']} passed, {counts['failed']} failed, {counts['skipped']} skipped"
          f" ({time.time() - start:.0f} s)")
    return 1 if counts["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
