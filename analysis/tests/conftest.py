"""Fixtures: small real sweeps run by the real engine.

The binary is ``$ILGM_BIN`` (default ``build/src/app/ilgm`` under the repository root). A
missing binary, or one without ``ilgm run``, fails the tests that need it with a message
saying how to build it; nothing is skipped.

Each sweep fixture runs once per test session into a temporary directory. The sweeps are
tiny (200 attempts per learner) so that the whole suite stays near two minutes on 2 cores.
"""

from __future__ import annotations

import csv
import os
import struct
import subprocess
import sys
import textwrap
import zlib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ANALYSIS = REPO / "analysis"
if str(ANALYSIS) not in sys.path:
    sys.path.insert(0, str(ANALYSIS))

import matplotlib  # noqa: E402

matplotlib.use("Agg")

# Common settings of every test sweep: short sessions, every table written.
_SMALL = """\
MAXBABBLE = 200
snapshot_every = 50
curve_block = 50
test_attempts = 20
record_attempts = true
posture_samples = 8
"""

#: name -> sweep file text. se1a is the base sweep of most tests (6 runs).
SWEEPS = {
    "se1a": f"""\
name = "t_se1a"
base = "SE1a"
master_seed = 11
description = "test sweep: SE1a, Randomness 0.85 vs 1.0 x 3 replicates"
[set]
{_SMALL}
[product]
Randomness = [0.85, 1.0]
[seeds]
replicates = 3
""",
    "se1b": f"""\
name = "t_se1b"
base = "SE1b"
master_seed = 12
[set]
{_SMALL}
MAXROTATE = 5
[product]
negReinforcement = [-0.1, 0.0]
Randomness = [0.95, 1.0]
[seeds]
replicates = 2
""",
    "se2": f"""\
name = "t_se2"
base = "SE2"
master_seed = 13
[set]
{_SMALL}
[[zip]]
costThreshold = [0.8, 0.9]
palmThreshold = [150, 175]
[seeds]
replicates = 2
""",
    "se3": f"""\
name = "t_se3"
base = "SE3a"
master_seed = 14
[set]
{_SMALL}
MAXROTATE = 5
[product]
affordance_sees_condition = [false, true]
[[zip]]
maxTILT = [90.0, 45.0]
tilt_code_len = [10, 5]
[seeds]
replicates = 2
""",
    # Three factors of 2 levels: figures and comparisons must not average over any of them.
    "f3": f"""\
name = "t_f3"
base = "SE1a"
master_seed = 17
[set]
{_SMALL}
[product]
Randomness = [0.85, 1.0]
negReinforcement = [-0.1, 0.0]
costThreshold = [0.8, 0.9]
[seeds]
replicates = 2
""",
    # The paper keeps SE3a and SE3b in separate sweeps (sweeps/paper/se3a.toml, se3b.toml):
    # the SE3 notebook reads the two directories together.
    "se3a": f"""\
name = "t_se3a"
base = "SE3a"
master_seed = 16
[set]
{_SMALL}
MAXROTATE = 5
test_conditions = "both"
[seeds]
replicates = 2
""",
    "se3b": f"""\
name = "t_se3b"
base = "SE3b"
master_seed = 16
[set]
{_SMALL}
MAXROTATE = 5
test_conditions = "both"
[seeds]
replicates = 2
""",
    "se4": f"""\
name = "t_se4"
base = "SE4"
master_seed = 15
[set]
{_SMALL}
MAXROTATE = 5
MAXREACH = 2
test_conditions = "both"
[seeds]
replicates = 2
""",
}


def ilgm_binary() -> Path:
    """The engine binary; fails (not skips) with instructions when it is missing."""
    env = os.environ.get("ILGM_BIN")
    path = Path(env) if env else REPO / "build" / "src" / "app" / "ilgm"
    if not path.is_absolute():
        path = REPO / path
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(
            f"ilgm binary not found at {path} (set ILGM_BIN, or build it: cmake -S . -B build "
            f"-G Ninja -DCMAKE_BUILD_TYPE=Release && cmake --build build -j2)", pytrace=False)
    probe = subprocess.run([str(path), "run", "--help"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.fail(f"{path} has no working 'ilgm run' command (exit {probe.returncode}): "
                    f"{(probe.stderr or probe.stdout).strip()[:300]}", pytrace=False)
    return path


def engine_final_test(results_dir) -> dict:
    """Per configuration hash: n, mean, sd, ci95_low, ci95_high of the test success rate at the
    last test step, as the engine (C++, not ilgm_analysis) wrote them to summary.csv."""
    last = {}
    with open(Path(results_dir) / "summary.csv", newline="") as f:
        for row in csv.DictReader(f):
            if row["curve"] != "test" or row["metric"] != "success_rate":
                continue
            step = int(row["step"])
            if row["config"] not in last or step > last[row["config"]][0]:
                last[row["config"]] = (step, row)
    if not last:
        pytest.fail(f"{results_dir}/summary.csv has no test success_rate rows", pytrace=False)
    return {config: {k: float(row[k]) for k in ("n", "mean", "sd", "ci95_low", "ci95_high")}
            for config, (_, row) in last.items()}


def png_pixels(data: bytes):
    """Decodes a PNG's structure without an image library: checks the signature and every
    chunk's CRC, reads IHDR and inflates the IDAT stream, whose length must match the declared
    size. Returns (width, height, channels, filtered scanlines as bytes)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        (crc,) = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])
        assert zlib.crc32(kind + body) & 0xFFFFFFFF == crc, f"bad CRC of chunk {kind!r}"
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
        pos += 12 + n
    assert ihdr is not None, "no IHDR chunk"
    width, height, depth, color, _, _, interlace = ihdr
    assert depth == 8 and interlace == 0, ihdr
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[color]
    raw = zlib.decompress(idat)
    assert len(raw) == height * (1 + width * channels), "pixel data does not fit the header"
    return width, height, channels, raw


def drawn_share(raw: bytes, width: int, channels: int) -> float:
    """Share of nonzero filtered pixel bytes (filter-type bytes left out). A blank canvas filters
    to zeros (every row equals the one above, every pixel its left neighbour); lines, text and
    filled areas do not."""
    import numpy as np
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(-1, 1 + width * channels)[:, 1:]
    return float(np.count_nonzero(rows)) / rows.size


@pytest.fixture(scope="session")
def ilgm_bin() -> Path:
    return ilgm_binary()


def run_sweep(binary: Path, name: str, text: str, where: Path) -> Path:
    """Writes the sweep file, runs it with ``ilgm run ... --output`` and returns the results
    directory. Fails with the engine's output when the run fails."""
    where.mkdir(parents=True, exist_ok=True)
    sweep = where / f"{name}.toml"
    sweep.write_text(textwrap.dedent(text))
    out = where / "results"
    proc = subprocess.run([str(binary), "run", str(sweep), "--output", str(out), "--threads", "2"],
                          capture_output=True, text=True, cwd=where)
    if proc.returncode != 0:
        pytest.fail(f"ilgm run {sweep} failed (exit {proc.returncode}):\n{proc.stdout[-2000:]}\n"
                    f"{proc.stderr[-2000:]}", pytrace=False)
    if not (out / "index.h5").exists():
        pytest.fail(f"ilgm run {sweep} wrote no index.h5 in {out}", pytrace=False)
    return out


class SweepCache:
    """Runs each test sweep at most once per session."""

    def __init__(self, factory):
        self.factory = factory
        self.done = {}

    def __call__(self, name: str) -> Path:
        if name not in self.done:
            binary = ilgm_binary()
            self.done[name] = run_sweep(binary, name, SWEEPS[name],
                                        self.factory.mktemp(f"sweep_{name}"))
        return self.done[name]


@pytest.fixture(scope="session")
def sweeps(tmp_path_factory) -> SweepCache:
    return SweepCache(tmp_path_factory)


@pytest.fixture(scope="session")
def se1a_dir(sweeps) -> Path:
    """Results directory of the base test sweep (SE1a, 2 configurations x 3 replicates)."""
    return sweeps("se1a")


@pytest.fixture(scope="session")
def se3_dir(sweeps) -> Path:
    return sweeps("se3")


@pytest.fixture(scope="session")
def se1a(se1a_dir):
    import ilgm_analysis as ia
    return ia.open_results(se1a_dir)


#: The published run files of a results directory, runs/<ab>/<key>.h5 (a pattern: a process's
#: private directory runs/.ilgm-tmp-*/ holds files of the same names while it writes them).
PUBLISHED = "runs/[0-9a-f][0-9a-f]/*.h5"


def run_name(results_dir, key: str, suffix: str = ".h5") -> Path:
    """The name the engine publishes run ``key``'s file ``<key><suffix>`` under:
    ``runs/<ab>/<key><suffix>`` (``ab``: the key's first two characters)."""
    return Path(results_dir) / "runs" / key[:2] / (key + suffix)


def to_flat_layout(results_dir) -> None:
    """Moves every run's files from its subfolder to ``runs/<key>.*`` and removes the empty
    subfolders: a results directory as older versions of the engine wrote it."""
    runs = Path(results_dir) / "runs"
    for sub in runs.glob("[0-9a-f][0-9a-f]"):
        for f in sub.iterdir():
            f.rename(runs / f.name)
        sub.rmdir()


def final_conditions_by_hand(results_dir: Path):
    """Every run file's last /test_conditions row read with h5py (not through the package):
    one row per run x condition with the /conditions fields, every metric, condition, config
    (the hex hash), key and replicate."""
    import h5py
    import numpy as np
    import pandas as pd
    frames = []
    for path in sorted(Path(results_dir).glob(PUBLISHED)):
        with h5py.File(path, "r") as f:
            fields = [str(m) for m in f["conditions"].attrs["metrics"]]
            metrics = [str(m) for m in f["test_conditions"].attrs["metrics"]]
            df = pd.DataFrame(f["conditions"][...], columns=fields)
            df = pd.concat([df, pd.DataFrame(f["test_conditions"][-1], columns=metrics)], axis=1)
            df["condition"] = np.arange(len(df))
            df["config"] = "%016x" % int(f.attrs["config_hash"])
            df["key"] = str(f.attrs["key"])
            df["replicate"] = int(f.attrs["replicate"])
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def reseal_record(run_path) -> None:
    """Rewrites the completion record beside a run file so that it vouches for the file's
    present bytes: a file as if the engine had published it so, for testing the checks that
    come after the record's."""
    import hashlib
    import json
    run_path = Path(run_path)
    record = run_path.with_name(run_path.name[:-3] + ".done.json")
    data = run_path.read_bytes()
    r = json.loads(record.read_text())
    r.update(bytes=len(data), sha256=hashlib.sha256(data).hexdigest())
    record.write_text(json.dumps(r, indent=1) + "\n")
