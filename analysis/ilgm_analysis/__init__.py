"""ilgm_analysis — read ilgm sweep results (HDF5) into pandas, statistics across seeds,
figures and an HTML report.

From a notebook in ``analysis/notebooks/``::

    import sys; sys.path.insert(0, "..")      # analysis/, where this package lives
    import ilgm_analysis as ia
    res = ia.open_results("../../results/default")

From the shell: ``ilgm-analysis report results/default`` once installed
(``pip install --no-build-isolation --no-deps -e analysis`` in a venv made with
``--system-site-packages``), or ``python3 -m ilgm_analysis report results/default`` (from
``analysis/``, or with ``PYTHONPATH=analysis`` from the repository root).
"""

from .errors import CorruptRunError, CorruptRunWarning, ResultsError
from .integrity import verify_run_file
from .runfile import (GRASP_TYPES, JOINT_NAMES, OUTCOMES, RunFile)
from .results import CombinedResults, Results, open_many, open_results, STATUS_NAMES
from . import stats, layers, objects

__all__ = ["ResultsError", "CorruptRunError", "CorruptRunWarning", "verify_run_file", "RunFile",
           "Results", "CombinedResults", "open_results", "open_many", "stats", "layers",
           "objects", "GRASP_TYPES", "JOINT_NAMES", "OUTCOMES", "STATUS_NAMES"]
