#!/usr/bin/python3
"""Checks that the tests catch the mutants of tests/mutants/mutants.toml.

For each mutant: apply it to a copy of the source tree, build the targets it names, run the
tests it names, and require that at least one of them FAILS. Exits 1 if a mutant survives
(its tests pass) and 2 on a broken mutant (its original text is not in its file exactly once,
or the mutated tree does not build) or when the chosen tests fail without any mutant.

The copy and its build live in WORK (default build-mutants/ in the repository, which
.gitignore leaves out): WORK/src holds the tracked and untracked, not ignored, files of the
repository (written only where their content changed, so a rerun rebuilds only what changed),
WORK/build one Release build with the test hooks. Each mutant is reverted (with a fresh
modification time, so that Ninja rebuilds the file) before the next is applied: between two
mutants only the mutated files recompile.

    tests/mutants/run_mutants.py [--work DIR] [--only NAME ...] [--list] [--jobs N]
                                 [--mutants FILE]
"""

import argparse
import json
import os
import re
import subprocess
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MUTANTS = Path(__file__).resolve().parent / "mutants.toml"
TEST_TIMEOUT_S = 120  # per test; the chosen ones take seconds, a hang under a mutant fails


def log(*args):
    print("[mutants]", *args, flush=True)


def run(cmd, **kw):
    return subprocess.run(cmd, text=True, **kw)


def load_mutants(listing):
    with open(listing, "rb") as f:
        mutants = tomllib.load(f)["mutant"]
    names = set()
    for m in mutants:
        missing = {"name", "file", "original", "replacement", "targets", "tests"} - m.keys()
        if missing:
            sys.exit(f"{listing}: mutant {m.get('name', '?')} lacks {sorted(missing)}")
        if m["name"] in names:
            sys.exit(f"{listing}: two mutants are called {m['name']}")
        names.add(m["name"])
        re.compile(m["tests"])
    return mutants


def check_snippets(mutants, src):
    """Every original text occurs exactly once in its file: otherwise the list is out of date."""
    broken = []
    for m in mutants:
        path = src / m["file"]
        if not path.is_file():
            broken.append(f"{m['name']}: no file {m['file']}")
            continue
        n = path.read_text().count(m["original"])
        if n != 1:
            broken.append(f"{m['name']}: the original text occurs {n} times in {m['file']} "
                          f"(expected once):\n    {m['original']}")
    return broken


def sync_tree(src):
    """Makes `src` a copy of the repository's files, rewriting only files whose bytes differ."""
    listing = run(["git", "-C", str(ROOT), "ls-files", "-z", "--cached", "--others",
                   "--exclude-standard"], capture_output=True, check=True).stdout
    files = {f for f in listing.split("\0") if f and (ROOT / f).is_file()}
    written = 0
    for f in files:
        data = (ROOT / f).read_bytes()
        dest = src / f
        if dest.is_file() and dest.read_bytes() == data:
            continue
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_bytes(data)
        os.chmod(dest, (ROOT / f).stat().st_mode & 0o777)
        written += 1
    removed = 0
    for path in src.rglob("*"):
        if path.is_file() and path.relative_to(src).as_posix() not in files:
            path.unlink()
            removed += 1
    return written, removed


def build(build_dir, targets, jobs):
    r = run(["ninja", "-C", str(build_dir), f"-j{jobs}", *targets], capture_output=True)
    return r.returncode == 0, r.stdout + r.stderr


def test_names(build_dir):
    """Every test ctest knows in the build (the GoogleTest cases are discovered when built)."""
    r = run(["ctest", "--test-dir", str(build_dir), "--show-only=json-v1"], capture_output=True,
            check=True)
    return [t["name"] for t in json.loads(r.stdout)["tests"]]


def chosen(names, regex):
    return [n for n in names if re.search(regex, n)]


def cmake_literal(text):
    """`text` as a CMake regular expression matching it literally."""
    return re.sub(r"([][.*+?^$|()\\])", r"\\\1", text)


def ctest(build_dir, tests, jobs):
    """Runs the named tests: (how many ran, the names of those that failed, exit code, output).
    The names go to ctest as one alternation: CMake's regexes allow at most 10 groups."""
    regex = "^(" + "|".join(cmake_literal(t) for t in tests) + ")$"
    r = run(["ctest", "--test-dir", str(build_dir), "-R", regex, "-j", str(jobs),
             "--timeout", str(TEST_TIMEOUT_S), "--output-on-failure"], capture_output=True)
    out = r.stdout + r.stderr
    ran = re.search(r"tests passed, \d+ tests failed out of (\d+)", out)
    failed = []
    if "The following tests FAILED:" in out:
        section = out.split("The following tests FAILED:", 1)[1]
        failed = re.findall(r"^\s*\d+ - (\S+) \(", section, re.M)
    return (int(ran.group(1)) if ran else 0), failed, r.returncode, out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, default=ROOT / "build-mutants",
                        help="the copy and its build (default: build-mutants/)")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="these mutants only")
    parser.add_argument("--mutants", type=Path, default=MUTANTS,
                        help="the list of mutants (default: tests/mutants/mutants.toml)")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    args = parser.parse_args()

    mutants = load_mutants(args.mutants)
    if args.list:
        for m in mutants:
            print(f"{m['name']:45} {m['file']:28} tests {m['tests']}")
        return 0
    if args.only:
        unknown = set(args.only) - {m["name"] for m in mutants}
        if unknown:
            sys.exit(f"unknown mutants: {sorted(unknown)}")
        mutants = [m for m in mutants if m["name"] in args.only]

    start = time.monotonic()
    work = args.work.resolve()
    src, build_dir = work / "src", work / "build"
    src.mkdir(parents=True, exist_ok=True)
    written, removed = sync_tree(src)
    log(f"source copy {src}: {written} files written, {removed} removed")
    broken = check_snippets(mutants, src)
    if broken:
        for b in broken:
            log("BROKEN", b)
        return 2

    if not (build_dir / "build.ninja").exists():
        r = run(["cmake", "-S", str(src), "-B", str(build_dir), "-G", "Ninja",
                 "-DCMAKE_BUILD_TYPE=Release", "-DILGM_TEST_HOOKS=ON", "-DILGM_BUILD_BENCH=OFF"],
                capture_output=True)
        if r.returncode != 0:
            log("cmake failed:\n" + r.stdout + r.stderr)
            return 2
    # Every mutant builds all the targets: a test binary a mutant did not rebuild would still
    # hold an earlier mutant.
    targets = sorted({t for m in mutants for t in m["targets"]})
    t0 = time.monotonic()
    ok, out = build(build_dir, targets, args.jobs)
    if not ok:
        log("the unmutated tree does not build:\n" + out)
        return 2
    log(f"built {' '.join(targets)} in {time.monotonic() - t0:.0f} s")

    # The chosen tests pass without a mutant: a failure under a mutant then means it was caught.
    names = test_names(build_dir)
    tests = {m["name"]: chosen(names, m["tests"]) for m in mutants}
    for m in mutants:
        if not tests[m["name"]]:
            log(f"BROKEN {m['name']}: no test matches {m['tests']}")
            return 2
    union = sorted({t for ts in tests.values() for t in ts})
    ran, failed, rc, out = ctest(build_dir, union, args.jobs)
    if rc != 0 or ran != len(union):
        log(f"the chosen tests do not pass without a mutant ({ran} ran, failed: {failed}):\n{out}")
        return 2
    log(f"{ran} chosen tests pass without a mutant")

    results = []
    for m in mutants:
        t0 = time.monotonic()
        path = src / m["file"]
        original = path.read_text()
        try:
            path.write_text(original.replace(m["original"], m["replacement"], 1))
            ok, out = build(build_dir, targets, args.jobs)
            if not ok:
                results.append((m, "BROKEN", "does not build", time.monotonic() - t0))
                log(f"{m['name']}: BROKEN, the mutated tree does not build:\n{out[-3000:]}")
                continue
            ran, failed, rc, out = ctest(build_dir, tests[m["name"]], args.jobs)
        finally:
            path.write_text(original)  # a fresh mtime: the next build compiles it again
        seconds = time.monotonic() - t0
        if ran == 0:
            results.append((m, "BROKEN", "no test matches", seconds))
        elif rc != 0:
            results.append((m, "killed", ", ".join(failed) or "(see ctest output)", seconds))
        else:
            results.append((m, "SURVIVED", "these pass: " + ", ".join(tests[m["name"]]), seconds))
        log(f"{m['name']}: {results[-1][1]} ({seconds:.0f} s) {results[-1][2]}")

    print()
    for m, verdict, detail, seconds in results:
        print(f"{verdict:9} {m['name']:45} {seconds:5.0f} s  {detail}")
    survived = [r for r in results if r[1] == "SURVIVED"]
    bad = [r for r in results if r[1] == "BROKEN"]
    print(f"\n{len(results) - len(survived) - len(bad)} of {len(results)} mutants killed, "
          f"{len(survived)} survived, {len(bad)} broken, in {time.monotonic() - start:.0f} s")
    if bad:
        return 2
    return 1 if survived else 0


if __name__ == "__main__":
    sys.exit(main())
