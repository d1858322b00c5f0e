"""Completion records: is a run file the one the engine published, byte for byte?

Beside every run file ``runs/<ab>/<key>.h5`` it publishes (``ab``: the key's first two
characters), the engine writes ``runs/<ab>/<key>.done.json``::

    {"format": "ilgm-record", "record_version": 1, "key": K, "file": "K.h5",
     "format_version": 6, "bytes": N, "sha256": "<64 lower-case hex digits>", "published": T}

A run file is trusted only if that record exists, parses, names this key and file and the
current run format, and gives the file's size and SHA-256; anything else at the run file's name
(a symbolic link, never followed, or not a regular file) is not trusted either. These are the
rules of the engine's ``run_status()`` (src/store/run_file_read.cpp) with the same reasons, so
``ilgm index`` and this package agree on which runs are complete. The check reads the file as
bytes before h5py opens it: a damaged file is refused, never parsed, and a value edited after
publication (with h5py or otherwise) changes the hash like any other damage.

Hashing costs one read of the file (about 1 s per GB); :class:`DigestCache` computes each
file's digest once per version of the file.

Folders written by older versions of the engine hold the same names in ``runs/`` itself (the
flat layout); :func:`run_path` finds a run's files in either, as the engine does.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import stat
from pathlib import Path
from typing import Dict, Optional, Tuple

#: ``format`` of a completion record.
RECORD_FORMAT = "ilgm-record"
#: ``record_version`` the engine writes and reads (kRecordVersion).
RECORD_VERSION = 1
#: Root attribute ``format_version`` of the run files the engine writes and reads
#: (kRunFormatVersion in include/ilgm/store/run_file.hpp); a record must name it.
RUN_FORMAT_VERSION = 6
#: Name of the record of run ``key``: ``<key>.done.json`` beside ``<key>.h5``.
RECORD_SUFFIX = ".done.json"

_RECORD_LIMIT = 64 * 1024  # the engine refuses larger records
_BLOCK = 1 << 20


class _Refused(Exception):
    """A check that failed: ``where`` (the run file or its record) and what is wrong."""

    def __init__(self, where, problem: str):
        super().__init__(problem)
        self.where = os.fspath(where)
        self.problem = problem


def record_path(run_path: "os.PathLike[str] | str", key: str) -> Path:
    """The completion record of run ``key`` whose file is ``run_path``."""
    return Path(run_path).with_name(key + RECORD_SUFFIX)


def run_path(results_dir: "os.PathLike[str] | str", key: str, suffix: str = ".h5") -> Path:
    """Where run ``key``'s file ``<key><suffix>`` (``.h5``, ``.done.json``, ``.failed.json``)
    is read in a results directory, by the engine's rule (``found_run_path()``): in the run's
    subfolder, ``runs/<ab>/<key><suffix>``, if anything is there, else ``runs/<key><suffix>``
    if anything is there (the flat layout of folders written by older versions), else the
    subfolder's name. Links are not followed; check :func:`run_dir_refusal` first."""
    runs = Path(results_dir) / "runs"
    fanned = runs / key[:2] / (key + suffix)
    flat = runs / (key + suffix)
    if not os.path.lexists(fanned) and os.path.lexists(flat):
        return flat
    return fanned


def run_dir_refusal(results_dir: "os.PathLike[str] | str", key: str) -> str:
    """Why run ``key``'s subfolder ``runs/<ab>`` is never looked into, in the engine's words
    (a symbolic link, or not a directory: the run is corrupt); "" for a directory or nothing."""
    sub = Path(results_dir) / "runs" / key[:2]
    try:
        st = os.lstat(sub)
    except OSError:
        return ""
    if stat.S_ISLNK(st.st_mode):
        return f"{sub}: is a symbolic link (never followed)"
    if not stat.S_ISDIR(st.st_mode):
        return f"{sub}: not a directory"
    return ""


def _open_regular(path: Path) -> int:
    """A descriptor of ``path`` opened without following a link at its name, or _Refused."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise _Refused(path, "is a symbolic link (never followed)") from None
        raise _Refused(path, f"cannot open: {os.strerror(e.errno)}") from None
    try:
        st = os.fstat(fd)
    except OSError:
        os.close(fd)
        raise
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise _Refused(path, "not a regular file")
    return fd


def file_version(st: os.stat_result) -> tuple:
    """What identifies one version of a file: device, inode, size, modification and change
    times (ns). Writing to a file, replacing it or touching it changes it."""
    return (st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)


class DigestCache:
    """(size, SHA-256) of files, each computed once per version of a file.

    A digest is reused only while the file's path, device, inode, size, modification and
    change times (ns) are those it was computed for, so a file rewritten, replaced or edited in
    place since is read again; ``computed`` counts the files actually read.
    """

    def __init__(self):
        self._known: Dict[str, Tuple[tuple, Tuple[int, str]]] = {}
        self.computed = 0

    def digest(self, path: "os.PathLike[str] | str") -> Tuple[int, str]:
        """(bytes, lower-case hex SHA-256) of a regular file; _Refused for anything else."""
        return self.versioned_digest(path)[1]

    def versioned_digest(self, path: "os.PathLike[str] | str") -> Tuple[tuple, Tuple[int, str]]:
        """(file_version, (bytes, SHA-256)) of a regular file: the version the digest is of."""
        path = Path(path)
        fd = _open_regular(path)
        try:
            # From the open descriptor: a file swapped in after this cannot borrow the entry.
            version = file_version(os.fstat(fd))
            hit = self._known.get(str(path))
            if hit is not None and hit[0] == version:
                return hit
            sha = hashlib.sha256()
            n = 0
            while True:
                try:
                    block = os.read(fd, _BLOCK)
                except OSError as e:
                    raise _Refused(path, f"cannot read: {os.strerror(e.errno)}") from None
                if not block:
                    break
                sha.update(block)
                n += len(block)
        finally:
            os.close(fd)
        self._known[str(path)] = (version, (n, sha.hexdigest()))
        self.computed += 1
        return self._known[str(path)]


def _read_record(path: Path) -> bytes:
    fd = _open_regular(path)
    try:
        data = b""
        while True:
            block = os.read(fd, 8192)
            if not block:
                return data
            data += block
            if len(data) > _RECORD_LIMIT:
                raise _Refused(path, f"larger than {_RECORD_LIMIT} bytes")
    except OSError as e:
        raise _Refused(path, f"cannot read: {os.strerror(e.errno)}") from None
    finally:
        os.close(fd)


class _Incomplete(Exception):
    pass


def _number(j: dict, name: str) -> int:
    """Field ``name`` as an integer, converted as the engine's JSON reader does (numbers and
    booleans; a fraction is cut off)."""
    if name not in j:
        raise _Incomplete(f"key '{name}' not found")
    v = j[name]
    if isinstance(v, bool) or isinstance(v, int):
        return int(v)
    if isinstance(v, float):
        if v != v or v in (float("inf"), float("-inf")):  # 1e400 parses as inf
            raise _Incomplete(f"'{name}' is not a finite number")
        return int(v)
    raise _Incomplete(f"'{name}' must be a number, but is {_json_type(v)}")


def _string(j: dict, name: str, default: Optional[str] = None) -> str:
    if name not in j:
        if default is not None:
            return default
        raise _Incomplete(f"key '{name}' not found")
    v = j[name]
    if not isinstance(v, str):
        raise _Incomplete(f"'{name}' must be a string, but is {_json_type(v)}")
    return v


def _json_type(v) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, (int, float)):
        return "number"
    if isinstance(v, list):
        return "array"
    if isinstance(v, dict):
        return "object"
    return "string"


def _no_constant(name):
    raise ValueError(f"{name} is not JSON")


def parse_record(data: bytes, where: Path) -> dict:
    """The fields of a completion record (key, file, format_version, bytes, sha256,
    published); _Refused naming ``where`` for text that is not one."""
    try:
        j = json.loads(data.decode("utf-8"), parse_constant=_no_constant)
    except (UnicodeDecodeError, ValueError):
        j = None
    try:
        if not isinstance(j, dict) or _string(j, "format", "") != RECORD_FORMAT:
            raise _Refused(where, "not an ilgm completion record")
        version = _number(j, "record_version")
        if version != RECORD_VERSION:
            raise _Refused(where, f"completion record version {json.dumps(j['record_version'])} "
                                  f"(this ilgm reads {RECORD_VERSION})")
        r = {"key": _string(j, "key"), "file": _string(j, "file"),
             "format_version": _number(j, "format_version"), "bytes": _number(j, "bytes"),
             "sha256": _string(j, "sha256"), "published": _string(j, "published", "")}
    except _Incomplete as e:
        raise _Refused(where, f"incomplete completion record ({e})") from None
    if len(r["sha256"]) != 64:
        raise _Refused(where, "malformed sha256")
    return r


def check_run_path(path: "os.PathLike[str] | str", key: Optional[str] = None,
                   digests: Optional[DigestCache] = None) -> tuple:
    """Raises _Refused unless ``path`` is the run file of ``key`` (default: its stem) exactly
    as published: a regular file named ``<key>.h5`` whose record ``<key>.done.json`` beside it
    names this key and file and the current format and gives the file's size and SHA-256.
    Returns the file_version of the bytes checked."""
    path = Path(path)
    name = path.name
    if key is None:
        if not name.endswith(".h5") or name == ".h5":
            raise _Refused(path, "not named <key>.h5, so no completion record can vouch for "
                                 "it")
        key = name[:-3]
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        raise _Refused(path, "no such file") from None
    except OSError as e:
        raise _Refused(path, f"cannot open: {os.strerror(e.errno)}") from None
    if stat.S_ISLNK(st.st_mode):
        raise _Refused(path, "is a symbolic link (never followed)")
    if not stat.S_ISREG(st.st_mode):
        raise _Refused(path, "not a regular file")
    if name != key + ".h5":
        raise _Refused(path, f"not named {key}.h5: run {key} is trusted only under its own "
                             f"name, beside its completion record")
    rec_path = record_path(path, key)
    try:
        os.lstat(rec_path)
    except OSError:
        raise _Refused(path, f"no completion record ({rec_path.name}): not published by this "
                             f"ilgm, or its publication was cut short; rerun it") from None
    r = parse_record(_read_record(rec_path), rec_path)
    if r["key"] != key or r["file"] != name:
        raise _Refused(rec_path, f"records run {r['key']}, expected {key}")
    if r["format_version"] != RUN_FORMAT_VERSION:
        raise _Refused(path, f"format_version {r['format_version']} (this ilgm writes and reads "
                             f"{RUN_FORMAT_VERSION}; rerun it)")
    version, (n, sha) = (digests or DigestCache()).versioned_digest(path)
    if n != r["bytes"] or sha != r["sha256"]:
        raise _Refused(path, f"damaged: its bytes ({n}, SHA-256 {sha[:12]}...) differ from "
                             f"those recorded at publication ({r['bytes']}, "
                             f"{r['sha256'][:12]}...)")
    return version


def verify_run_path(path: "os.PathLike[str] | str", key: Optional[str] = None,
                    digests: Optional[DigestCache] = None) -> Tuple[bool, str]:
    """(True, "") if ``path`` is the run file of ``key`` (default: its stem) as published,
    else (False, reason): see :func:`verify_run_file`."""
    try:
        check_run_path(path, key, digests)
    except _Refused as e:
        return False, f"{e.where}: {e.problem}"
    return True, ""


def verify_run_file(results_dir: "os.PathLike[str] | str", key: str,
                    digests: Optional[DigestCache] = None) -> Tuple[bool, str]:
    """Whether run ``key``'s file in ``results_dir`` may be trusted, by the engine's rules.

    The file is :func:`run_path` (``runs/<ab>/<key>.h5``, or ``runs/<key>.h5`` in a folder of
    the flat layout). Returns (True, "") when its subfolder is not a symbolic link, the file is
    a regular file (a symbolic link at its name is never followed) and ``<key>.done.json``
    beside it exists, is an ``ilgm-record`` of version 1, names
    ``key`` and ``<key>.h5``, gives ``format_version`` 6 and the file's size and SHA-256 (read in
    1 MiB blocks). Otherwise (False, reason), the reason as the engine words it (a run it counts
    as ``corrupt``): it names the run file or the record and what is wrong. ``digests`` reuses
    digests already computed (see :class:`DigestCache`).
    """
    refusal = run_dir_refusal(results_dir, key)
    if refusal:
        return False, refusal
    return verify_run_path(run_path(results_dir, key), key, digests)
