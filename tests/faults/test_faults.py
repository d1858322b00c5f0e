"""Fault suite: the results folder under concurrent runs, kills, planted links, damaged bytes,
a full disk, a read-only folder and another user. Each test drives the real `ilgm` binary.

    ILGM=build/src/app/ilgm /usr/bin/python3 -m pytest -q tests/faults

The mount and user tests need root (CI runs as root); elsewhere they skip, and under CI=true
they fail, because there a skipped test would check nothing. Trial counts are the defaults of
the FAULT_* variables below; docs/RELIABILITY.md reports a run of them.
"""
import os
import random
import re
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

ILGM = os.environ.get("ILGM", str(Path(__file__).resolve().parents[2] / "build/src/app/ilgm"))
CONCURRENT_TRIALS = int(os.environ.get("FAULT_CONCURRENT_TRIALS", "20"))
KILLS = int(os.environ.get("FAULT_KILLS", "20"))
FLIPS = int(os.environ.get("FAULT_FLIPS", "200"))
IN_CI = os.environ.get("CI", "") not in ("", "0", "false")

SWEEP = """name = "faults"
base = "SE1a"
master_seed = 5
[set]
MAXBABBLE = 300
snapshot_every = 100
curve_block = 50
test_attempts = 10
record_attempts = true
[product]
Randomness = [0.6, 0.9]
[seeds]
replicates = 3
"""
RUNS = 6
#: The run subfolders runs/<ab>/ (a pattern: a process's private directory runs/.ilgm-tmp-*/
#: holds files under the same names while it writes them) and the published run files in them.
SUBFOLDER = "[0-9a-f][0-9a-f]"
PUBLISHED = SUBFOLDER + "/*.h5"


def need_root():
    if os.geteuid() != 0:
        if IN_CI:
            pytest.fail("needs root (mounts a tmpfs); CI runs as root, so this must run")
        pytest.skip("needs root")


@pytest.fixture(scope="module")
def work():
    if not os.access(ILGM, os.X_OK):
        if IN_CI:
            pytest.fail(f"{ILGM} is not built")
        pytest.skip(f"{ILGM} is not built")
    with tempfile.TemporaryDirectory(prefix="ilgm-faults-") as d:
        d = Path(d)
        (d / "faults.toml").write_text(SWEEP)
        yield d


def ilgm(*args, check=None, **kw):
    r = subprocess.run([ILGM, *map(str, args)], capture_output=True, text=True, **kw)
    assert r.returncode >= 0, f"ilgm {args} died by signal {-r.returncode}: {r.stderr[-2000:]}"
    if check is not None:
        assert r.returncode == check, f"ilgm {args}: exit {r.returncode}\n{r.stdout}\n{r.stderr[-3000:]}"
    return r


def run_sweep(work, out, *extra, check=0):
    return ilgm("run", work / "faults.toml", "--output", out, "--threads", "2", *extra, check=check)


def hashes(out):
    """{run key: [sha256 dataset ...]} of every run file, without the file names."""
    result = {}
    for f in sorted((Path(out) / "runs").glob(PUBLISHED)):
        lines = ilgm("hash", f, check=0).stdout.splitlines()
        result[f.stem] = [re.sub(r"  .*?:/", "  /", line) for line in lines]
    return result


def done_count(stderr):
    m = re.search(r"ilgm run: (\d+) done", stderr)
    return int(m.group(1)) if m else 0


def litter(out):
    """Names a finished or failed sweep must not leave: temporaries, private directories, claims,
    empty files."""
    bad = []
    for p in Path(out).rglob("*"):
        n = p.name
        if n.endswith(".tmp") or n.startswith(".ilgm-tmp-") or n.endswith(".claim") or ".stale." in n:
            owner = p / "owner"
            bad.append(str(p) + (f" (owner {owner.read_text()}: {sorted(os.listdir(p))})"
                                 if p.is_dir() and owner.exists() else ""))
        elif p.is_file() and not p.is_symlink() and p.stat().st_size == 0:
            bad.append(str(p))
    return bad


@pytest.fixture(scope="module")
def reference(work):
    out = work / "ref"
    run_sweep(work, out)
    ref = hashes(out)
    assert len(ref) == RUNS
    return ref


def test_concurrent_runs_compute_each_run_once_and_match_a_clean_run(work, reference):
    rng = random.Random(1)
    for trial in range(CONCURRENT_TRIALS):
        n = 2 if trial % 2 == 0 else 3
        out = work / f"conc{trial}"
        procs = []
        for i in range(n):
            procs.append(subprocess.Popen(
                [ILGM, "run", work / "faults.toml", "--output", out, "--threads", "1"],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
            time.sleep(rng.uniform(0, 0.15))
        done = 0
        for p in procs:
            stdout, stderr = p.communicate(timeout=300)
            assert p.returncode == 0, f"trial {trial}: exit {p.returncode}\n{stderr[-3000:]}"
            done += done_count(stderr)
        assert done == RUNS, f"trial {trial}: {done} runs computed for {RUNS}"
        assert hashes(out) == reference, f"trial {trial}: results differ from a clean run"
        assert litter(out) == [], f"trial {trial}"
        shutil.rmtree(out)
    print(f"\nconcurrent: {CONCURRENT_TRIALS} trials (2 and 3 processes), each run computed once, "
          "all bit-identical to a clean run")


STORM_RUNS = 96
STORM_SWEEP = SWEEP.replace("MAXBABBLE = 300", "MAXBABBLE = 1000").replace(
    "replicates = 3", "replicates = 48").replace('name = "faults"', 'name = "storm"')


def test_a_kill_storm_ends_bit_identical(work):
    """SIGKILL at random moments, resuming each time, until KILLS kills have landed on a running
    sweep (96 runs of about 0.5 s each). Every fourth start is killed 0-0.3 s after it has
    published a run (a finished run is published about a second after it ends, later on a loaded
    machine), so kills land after publications too; the others are killed within a second,
    among runs in progress and runs waiting to be published."""
    sweep = work / "storm.toml"
    sweep.write_text(STORM_SWEEP)
    ilgm("run", sweep, "--output", work / "storm-ref", "--threads", "2", check=0)
    reference = hashes(work / "storm-ref")
    rng = random.Random(2)
    out = work / "storm"
    kills = starts = 0
    while kills < KILLS and starts < 3 * KILLS:
        starts += 1
        p = subprocess.Popen([ILGM, "run", sweep, "--output", out, "--threads", "2"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if starts % 4 == 0:
            before = len(list(out.glob("runs/" + PUBLISHED)))
            deadline = time.time() + 120
            while (p.poll() is None and time.time() < deadline
                   and len(list(out.glob("runs/" + PUBLISHED))) <= before):
                time.sleep(0.01)
            time.sleep(rng.uniform(0.0, 0.3))
        else:
            time.sleep(rng.uniform(0.05, 1.0))
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            kills += 1
        p.wait()
        if p.returncode == 0:
            break  # the sweep completed before this kill
        r = ilgm("verify", out)
        assert r.returncode == 0, f"a kill left a damaged file:\n{r.stdout}"
    assert kills == KILLS, f"the sweep completed after {kills} kills in {starts} starts"
    published = len(list((out / "runs").glob(PUBLISHED)))
    assert published > 0, "no run was published before the final resume"
    r = ilgm("run", sweep, "--output", out, "--threads", "2", check=0)
    # On a quiet machine the storm may have published every run; the resume then has nothing
    # to do, and says so.
    expected = (f"{published} already complete" if published < STORM_RUNS
                else f"all {STORM_RUNS} runs are already complete")
    assert expected in r.stderr, r.stderr
    assert hashes(out) == reference
    assert litter(out) == []
    print(f"\nkill storm: {kills} SIGKILLs in {starts} starts, {published} of {STORM_RUNS} runs published "
          "before the last resume, no damaged file, bit-identical end")


def test_sigterm_stops_cleanly_and_a_resume_completes(work, reference):
    out = work / "term"
    p = subprocess.Popen([ILGM, "run", work / "faults.toml", "--output", out, "--threads", "1"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not list(out.glob("runs/" + SUBFOLDER + "/*.claim")):
        time.sleep(0.005)  # until a run is being computed
    p.send_signal(signal.SIGTERM)
    _, stderr = p.communicate(timeout=60)
    assert p.returncode in (0, 128 + signal.SIGTERM), stderr
    assert litter(out) == []
    run_sweep(work, out)
    assert hashes(out) == reference


SENTINEL = "not ilgm's to write\n"


def test_no_planted_link_is_followed(work, reference):
    out = work / "links"
    victim = work / "victim"
    victim.mkdir()
    run_sweep(work, work / "links-plan", "--no-index")  # to learn the run keys
    keys = [f.stem for f in (work / "links-plan" / "runs").glob(PUBLISHED)]
    (out / "runs").mkdir(parents=True)
    targets = []

    def plant(link):
        target = victim / f"target{len(targets)}"
        target.write_text(SENTINEL)
        targets.append(target)
        os.symlink(target, link)

    for k in keys:
        (out / "runs" / k[:2]).mkdir(exist_ok=True)
        for suffix in (".h5", ".done.json", ".failed.json", ".h5.tmp", ".failed.json.tmp"):
            plant(out / "runs" / k[:2] / (k + suffix))
        for suffix in (".h5", ".done.json", ".failed.json", ".claim"):  # the flat layout's names
            plant(out / "runs" / (k + suffix))
    for name in ("index.h5", "summary.csv", "index.h5.tmp", "summary.csv.tmp"):
        plant(out / name)
    # A link at a claim's name is no one's claim: taken over, never followed.
    plant(out / "runs" / keys[0][:2] / (keys[0] + ".claim"))
    run_sweep(work, out)
    for t in targets:
        assert t.read_text() == SENTINEL, f"{t} was written through a link"
    for k in keys:
        for suffix in (".h5", ".done.json"):
            assert not (out / "runs" / k[:2] / (k + suffix)).is_symlink(), k + suffix
    assert not (out / "index.h5").is_symlink() and not (out / "summary.csv").is_symlink()
    assert hashes(out) == reference
    v = ilgm("verify", out)  # the planted links that ilgm had no reason to replace are listed
    assert v.returncode == 1 and f"{RUNS} intact, 0 damaged" in v.stdout, v.stdout
    assert ".h5.tmp: a symbolic link" in v.stdout, v.stdout
    assert f"runs/{keys[0]}.h5: a symbolic link" in v.stdout, v.stdout

    # A link at the manifest or at runs/ is reported, never used.
    out2 = work / "links2"
    out2.mkdir()
    plant(out2 / "manifest.json")
    r = ilgm("run", work / "faults.toml", "--output", out2)
    assert r.returncode == 2 and "symbolic link" in r.stderr, r.stderr
    out3 = work / "links3"
    out3.mkdir()
    (victim / "dir").mkdir()
    os.symlink(victim / "dir", out3 / "runs")
    r = ilgm("run", work / "faults.toml", "--output", out3)
    assert r.returncode in (1, 2) and "symbolic link" in r.stderr, r.stderr
    assert list((victim / "dir").iterdir()) == []

    # A link at a run subfolder runs/<ab>, to a folder holding that subfolder's genuine files:
    # nothing is read or written through it; its runs fail and are reported, the others complete.
    out4 = work / "links4"
    sub = keys[0][:2]
    shutil.copytree(work / "links-plan" / "runs" / sub, victim / "sub")
    planted = {p.name: p.read_bytes() for p in (victim / "sub").iterdir()}
    (out4 / "runs").mkdir(parents=True)
    os.symlink(victim / "sub", out4 / "runs" / sub)
    r = ilgm("run", work / "faults.toml", "--output", out4, "--threads", "2")
    assert r.returncode == 1 and f"runs/{sub}: is a symbolic link" in r.stderr, r.stderr
    assert {p.name: p.read_bytes() for p in (victim / "sub").iterdir()} == planted
    behind = sum(k.startswith(sub) for k in keys)
    assert f"{RUNS - behind} done" in r.stderr, r.stderr
    s = ilgm("status", out4)
    assert s.returncode == 1 and f"done     {RUNS - behind}\n" in s.stdout, s.stdout
    v = ilgm("verify", out4)
    assert v.returncode == 1 and f"{RUNS - behind} intact, {behind} damaged" in v.stdout, v.stdout
    assert f"runs/{sub}: a symbolic link (never followed)" in v.stdout, v.stdout
    for t in targets:
        assert t.read_text() == SENTINEL
    print(f"\nlinks: {len(targets) + 1} planted, none followed")


def test_every_damaged_byte_is_detected_and_rerun(work, reference):
    rng = random.Random(3)
    out = work / "flips"
    shutil.copytree(work / "ref", out)
    files = sorted((out / "runs").glob(PUBLISHED))
    for i in range(FLIPS):
        f = rng.choice(files)
        data = bytearray(f.read_bytes())
        pos = rng.randrange(len(data))
        data[pos] ^= 1 << rng.randrange(8)
        f.write_bytes(data)
        v = ilgm("verify", out)
        assert v.returncode == 1 and f.stem in v.stdout, f"flip {i} at {pos} of {f.name}:\n{v.stdout}"
        assert ilgm("status", out).returncode == 1
        assert ilgm("hash", f).returncode == 2
        ilgm("index", out, check=0)
        r = run_sweep(work, out, "--no-index")
        assert done_count(r.stderr) == 1, r.stderr
        assert ilgm("verify", out).returncode == 0
    assert hashes(out) == reference
    print(f"\nflips: {FLIPS} single-bit changes, each detected by verify and rerun by resume")


def test_a_full_disk_fails_cleanly_and_a_larger_one_resumes(work, reference):
    need_root()
    mnt = work / "small"
    mnt.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", mnt], check=True)
    try:
        out = mnt / "o"
        for attempt in range(3):
            r = ilgm("run", work / "faults.toml", "--output", out, "--threads", "2")
            assert r.returncode in (1, 2), r.stderr
            assert "No space left on device" in r.stderr, r.stderr[-2000:]
            assert litter(out) == [], attempt
        subprocess.run(["mount", "-o", "remount,size=32m", mnt], check=True)
        run_sweep(work, out)
        assert hashes(out) == reference
        assert litter(out) == []
        # Read-only: a clear message with the path and the errno text, nothing written.
        first = sorted(reference)[0]
        for f in (out / "runs" / first[:2]).glob(f"{first}.*"):
            f.unlink()
        subprocess.run(["mount", "-o", "remount,ro", mnt], check=True)
        r = ilgm("run", work / "faults.toml", "--output", out)
        assert r.returncode == 1 and "Read-only file system" in r.stderr and str(out) in r.stderr, r.stderr
    finally:
        subprocess.run(["umount", "-l", mnt], check=False)


def test_another_user_without_write_permission_gets_a_message(work):
    need_root()
    out = work / "owned"
    run_sweep(work, out, "--no-index")
    first = sorted((out / "runs").glob(PUBLISHED))[0]
    first.unlink()
    os.chmod(work, 0o755)
    r = subprocess.run(["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups", ILGM, "run",
                        work / "faults.toml", "--output", out], capture_output=True, text=True)
    assert r.returncode in (1, 2), r.stderr
    assert "Permission denied" in r.stderr, r.stderr
