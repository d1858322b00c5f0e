"""The exception of the package: a results file or directory that cannot be used.

Every loader raises :class:`ResultsError` (never a bare ``KeyError`` or ``OSError`` from h5py)
when a path is missing, incomplete (``.tmp``, ``complete = 0``), truncated, of another format
or inconsistent. The message names the path and says what is wrong and, where there is one,
what to do about it. A run file that fails its completion-record check (docs: analysis/README.md,
"Integrity") raises the subclass :class:`CorruptRunError`; a results directory that leaves such
runs out of its tables says so with a :class:`CorruptRunWarning`.
"""

from __future__ import annotations

import os


class ResultsError(Exception):
    """A results path that cannot be read as what it claims to be.

    Attributes:
        path: the offending file or directory (as given, not resolved).
        problem: what is wrong with it, one sentence.
    """

    def __init__(self, path: "os.PathLike[str] | str", problem: str):
        self.path = os.fspath(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class CorruptRunError(ResultsError):
    """A run file the engine would count as ``corrupt`` and rerun: no completion record, a
    record of another run, file or format, bytes that differ from the recorded size and
    SHA-256, or a symbolic link or other non-file at its name. ``path`` is the run file or its
    record, whichever the problem is about; ``str(e)`` is the engine's reason."""


class CorruptRunWarning(UserWarning):
    """Runs listed as complete (by ``index.h5``, or when a results directory was opened) whose
    run files fail the completion-record check: they are counted as ``corrupt`` and left out of
    every table; the message names each run and its reason."""
