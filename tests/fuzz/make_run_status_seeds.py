#!/usr/bin/env python3
"""Writes the seeds of fuzz_run_status into corpus/run_status/: inputs laid out as the target's
FuzzedDataProvider reads them (strings from the front, integers from the back), one for each
branch worth starting from. Run it again after changing how the target reads its input."""
import hashlib
import json
from pathlib import Path

KEY = "0123456789abcdef"
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def string(s: bytes) -> bytes:
    """ConsumeRandomLengthString's encoding: backslashes doubled, ended by a backslash pair."""
    return s.replace(b"\\", b"\\\\") + b"\\e"


def record(data: bytes, **changes) -> bytes:
    r = {"format": "ilgm-record", "record_version": 1, "key": KEY, "file": KEY + ".h5",
         "format_version": 4, "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest(),
         "published": "2026-12-23T00:00:00.000Z"}
    r.update(changes)
    return (json.dumps(r, indent=1) + "\n").encode()


def seed(file_kind=0, record_kind=0, failure=False, claim=False, mode=1, data=b"", side=b"",
         front=b"", back=(), flat=False, folder_link=False):
    """file_kind 0 regular, 5 none, 6 link, 7 directory; record_kind 0 regular, 2 none, 3 link;
    mode 0 raw record (front), 1 valid, 2 one field replaced, 3 bytes edited; flat: the files in
    runs/ itself; folder_link: the subfolder runs/01 a link. `back` are the one-byte integers
    the mode reads, in the order it reads them."""
    layout = (file_kind | record_kind << 3 | failure << 5 | claim << 6 | mode << 7 | flat << 9
              | (3 if folder_link else 0) << 10)
    ints = [layout >> 8, layout & 0xFF, *back]  # each read from the end of what is left
    return string(data) + string(side) + front + bytes(reversed(ints))


FILE = HDF5_SIGNATURE + bytes(range(56))
FIELDS = ["format", "record_version", "key", "file", "format_version", "bytes", "sha256",
          "published"]
SEEDS = {
    "valid": seed(data=FILE),
    "valid_empty_file": seed(data=b""),
    "raw_valid": seed(mode=0, data=FILE, front=record(FILE)),
    "raw_float_bytes": seed(mode=0, data=FILE, front=record(FILE, bytes=64.0)),
    "raw_not_json": seed(mode=0, data=FILE, front=b"{not json"),
    "raw_other_run": seed(mode=0, data=FILE, front=record(FILE, key="fedcba9876543210")),
    # field 5 (bytes), kept (erase draw 1), value kind 7 (near miss), +1 (draw 3 -> -2 + 3).
    "bytes_plus_one": seed(mode=2, data=FILE, back=(5, 1, 7, 3)),
    # field 6 (sha256), kept, value kind 0 (a string from the front).
    "sha256_string": seed(mode=2, data=FILE, front=string(b"ABC"), back=(6, 1, 0)),
    # field 4 (format_version), erased (draw 0).
    "no_format_version": seed(mode=2, data=FILE, back=(4, 0)),
    # cut 20 bytes at offset 150 (into the sha256), insert nothing.
    "edited": seed(mode=3, data=FILE, front=string(b""), back=(150, 20)),
    "link_at_name": seed(file_kind=6, data=FILE),
    "link_record": seed(record_kind=3, data=FILE),
    "directory_at_name": seed(file_kind=7),
    "no_record": seed(record_kind=2, data=FILE),
    "failed_and_claimed": seed(file_kind=5, failure=True, claim=True,
                               side=b'{"reason": "injected", "time": "2026-12-23T00:00:00.000Z"}'),
    "claimed": seed(file_kind=5, claim=True,
                    side=b'{"owner": {"host": "h", "pid": 1, "start_ticks": 0}, '
                         b'"since": "2026-12-23T00:00:00.000Z"}'),
    "nothing": seed(file_kind=5),
    "flat_valid": seed(data=FILE, flat=True),
    "flat_no_record": seed(record_kind=2, data=FILE, flat=True),
    "flat_failed": seed(file_kind=5, failure=True, flat=True,
                        side=b'{"reason": "injected", "time": "2026-12-23T00:00:00.000Z"}'),
    "folder_link_valid": seed(data=FILE, folder_link=True),
    "folder_link_flat_valid": seed(data=FILE, flat=True, folder_link=True),
}

if __name__ == "__main__":
    out = Path(__file__).resolve().parent / "corpus" / "run_status"
    out.mkdir(parents=True, exist_ok=True)
    for name, data in SEEDS.items():
        (out / name).write_bytes(data)
