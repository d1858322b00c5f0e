"""Command line: ``ilgm-analysis COMMAND RESULTS`` once the package is installed
(``analysis/pyproject.toml``), or ``python3 -m ilgm_analysis COMMAND RESULTS`` from
``analysis/`` (or with ``PYTHONPATH=analysis``).

    report RESULTS... [--out DIR] [--snapshot N] [--seed S]   figures + report.html
    summary RESULTS [--csv]                                 the per-configuration summary
    runs RESULTS                                            the run table (status of each run)

RESULTS is a results directory (``results/<sweep>``) or its ``index.h5``. Exit status 0 on
success, 2 for results that cannot be read (the message names the path and the problem). Runs
whose files fail their completion-record check are left out and named on stderr
(``warning: ...``); the command still succeeds with the other runs.
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings

import matplotlib

matplotlib.use("Agg")


def main(argv=None) -> int:
    prog = ("ilgm-analysis" if os.path.basename(sys.argv[0]) == "ilgm-analysis"
            else "python3 -m ilgm_analysis")
    p = argparse.ArgumentParser(prog=prog,
                                description="Analyse ilgm sweep results (HDF5).")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("report", help="write figures and report.html into RESULTS/report/")
    r.add_argument("results", nargs="+",
                   help="results directory or its index.h5; several are read together")
    r.add_argument("--out", help="output directory (default RESULTS/report)")
    r.add_argument("--snapshot", type=int, default=-1,
                   help="weight snapshot for the maps (index, negative from the end; default -1)")
    r.add_argument("--seed", type=int, default=0, help="seed of bootstrap/permutation draws")
    s = sub.add_parser("summary", help="print final test success per configuration")
    s.add_argument("results")
    s.add_argument("--csv", action="store_true", help="CSV instead of a text table")
    t = sub.add_parser("runs", help="print the run table")
    t.add_argument("results")
    args = p.parse_args(argv)
    with warnings.catch_warnings():
        warnings.showwarning = _plain_warnings(warnings.showwarning)
        return _run(args)


def _plain_warnings(show):
    """Shows a CorruptRunWarning as ``warning: ...`` on stderr: a command-line user needs the
    runs left out and why, not the package's source line. Other warnings as usual."""
    from .errors import CorruptRunWarning

    def showwarning(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, CorruptRunWarning):
            print(f"warning: {message}", file=sys.stderr if file is None else file)
        else:
            show(message, category, filename, lineno, file, line)
    return showwarning


def _run(args) -> int:
    from .errors import ResultsError
    try:
        if args.command == "report":
            from .report import make_report
            path = make_report(list(args.results), args.out, snapshot=args.snapshot, seed=args.seed)
            print(path)
        elif args.command == "summary":
            from .report import summary_table
            from .results import open_results
            table = summary_table(open_results(args.results))
            print(table.to_csv(index=False) if args.csv else table.to_string(index=False))
        elif args.command == "runs":
            import pandas as pd
            from .results import open_results
            with pd.option_context("display.width", 200, "display.max_rows", None):
                print(open_results(args.results).runs.to_string(index=False))
    except ResultsError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
