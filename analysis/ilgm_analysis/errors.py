"""The one exception of the package: a results file or directory that cannot be used.

Every loader raises :class:`ResultsError` (never a bare ``KeyError`` or ``OSError`` from h5py)
when a path is missing, incomplete (``.tmp``, ``complete = 0``), truncated, of another format
or inconsistent. The message names the path and says what is wrong and, where there is one,
what to do about it.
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
