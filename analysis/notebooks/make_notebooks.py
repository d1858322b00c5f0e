"""Writes the notebooks of this folder (tour.ipynb, se1a.ipynb ... se4.ipynb) with nbformat.

The committed .ipynb files are the output of this script (without outputs); edit the cells
here and rerun ``/usr/bin/python3 analysis/notebooks/make_notebooks.py``. Every notebook reads
the results directory named by the environment variable ILGM_RESULTS (default: the paper sweep
of its experiment under ``results/``) and must run top to bottom without edits, also against
the small sweeps the tests make.
"""

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = '''\
import os, sys
from pathlib import Path

# The package lives in analysis/ (this notebook's parent folder): no installation needed.
ANALYSIS = next(p for p in [Path.cwd(), *Path.cwd().parents] if (p / "ilgm_analysis").is_dir())
sys.path.insert(0, str(ANALYSIS))

%matplotlib inline
import numpy as np
import pandas as pd
import ilgm_analysis as ia
from ilgm_analysis import figures, stats, layers

pd.set_option("display.width", 160)
pd.set_option("display.max_columns", 30)
# ILGM_RESULTS: a results directory (or index.h5); several separated by ':' are read together.
DEFAULT = os.pathsep.join(str(ANALYSIS.parent / "results" / d) for d in {default!r}.split(":"))
RESULTS = os.environ.get("ILGM_RESULTS", DEFAULT)
res = ia.open_many(RESULTS)
res'''


def notebook(name: str, cells):
    nb = new_notebook()
    nb.metadata["kernelspec"] = {"display_name": "Python 3", "language": "python",
                                 "name": "python3"}
    nb.metadata["language_info"] = {"name": "python"}
    out = []
    for i, (kind, text) in enumerate(cells):
        cell = new_markdown_cell(text) if kind == "md" else new_code_cell(text)
        cell.id = f"{name}-{i:02d}"  # stable ids: rerunning the script changes nothing
        out.append(cell)
    nb.cells = out
    path = HERE / f"{name}.ipynb"
    nbformat.validate(nb)
    path.write_text(nbformat.writes(nb) + "\n", encoding="utf-8")
    return path


def md(text):
    return ("md", text)


def code(text):
    return ("code", text)


def source_note(sweep_cmd: str, default: str) -> str:
    where = " and ".join(f"`results/{d}`" for d in default.split(":"))
    return (f"**Results.** Set the environment variable `ILGM_RESULTS` to a results directory "
            f"(or its `index.h5`; several separated by `:` are read together) before starting "
            f"Jupyter; the default is {where} in the repository, made by\n\n"
            f"```sh\n{sweep_cmd}\n```\n\n"
            f"The tests run this notebook against a small sweep of a few hundred attempts per "
            f"learner: its numbers are then noise, only the full sweep shows the effect.")


TOUR = [
    md("# A tour of `ilgm_analysis`\n\n"
       "From a sweep's results directory to the run table, curves, statistics across seeds, "
       "the learned maps and a picture of a learned grasp. The on-disk layout is "
       "`docs/HDF5.md`; the model is `docs/MODEL.md`.\n\n"
       + source_note("./build/src/app/ilgm run sweeps/default.toml", "default")),
    code(SETUP.format(default="default")),
    md("## The run table\n\nOne row per run (one learner = one configuration × one "
       "replicate): key, configuration hash, replicate, seed, status, wall time and the "
       "varied keys. `res.configs` has one row per configuration."),
    code("res.runs"),
    code("print(res.status_counts().to_dict())\nres.configs"),
    md("## Tidy curves\n\n`res.curves()` is the learning (babbling) curve, one row per run × "
       "block; `res.test_curves()` the test curve, one row per run × test evaluation "
       "(weights as at `attempt`, α = 0, learning off). Both are ready for `groupby`."),
    code("curves = res.curves()\ntests = res.test_curves()\n"
         "print(len(curves), 'block rows,', len(tests), 'test rows')\ntests.head()"),
    code("figures.learning_curves(res)"),
    md("## Statistics across seeds\n\nPer configuration and step: n, mean, sd, standard error, "
       "95% CI (Student t) and a percentile bootstrap CI (seeded: the same numbers every run)."),
    code("stats.curve_statistics(res, curve='test').head(10)"),
    code("final = stats.final_statistics(res)\nfinal"),
    md("Two configurations compared: difference of final test success (b − a) with its Welch "
       "CI, Welch's t-test and a permutation test (exact when the seeds are few)."),
    code("ok = res.configs[res.configs['complete'] > 0]['config'].tolist()\n"
         "if len(ok) >= 2:\n"
         "    c = stats.compare_configs(res, ok[0], ok[1])\n"
         "    print(res.configs.set_index('config').loc[[ok[0], ok[1]], 'label'].tolist())\n"
         "    display(pd.Series(c.as_dict()))\n"
         "else:\n"
         "    print('only one configuration: nothing to compare')"),
    code("fig = figures.final_success_heatmap(res)\n"
         "print(figures.heatmap_axes(res))\nfig"),
    md("## The learned maps\n\np_H = N(W_AH·a) over azimuth × elevation of the via point "
       "(summed over radius), and — where the configuration learns the wrist (not SE1a) — p_R "
       "over bank × pitch given the most likely H and V units. Any snapshot (`snapshot=0` is "
       "the first) and any input condition can be drawn."),
    code("figures.hand_position_maps(res, snapshot=-1)"),
    code("try:\n    display(figures.wrist_rotation_maps(res, snapshot=-1))\n"
         "except ValueError as e:\n    print('no R map:', e)"),
    md("Weights of one run, reshaped to the layer grids (unit numbering: first dimension "
       "slowest, so `reshape(n0, n1, n2)`):"),
    code("rf = res.run(res.complete_runs['key'].iloc[0])\n"
         "L = layers.layers_of(rf.config)\nW = rf.weights(-1)\n"
         "print(rf)\nprint({k: v.shape for k, v in W.items()})\n"
         "pH = layers.hand_position(W, L, condition=0)   # [azimuth, elevation, radius]\n"
         "print('H grid', L.H.shape, 'most likely:', layers.mode_units(W, L, 0)['H'])"),
    md("## Grasps\n\nGrasp types of the successful grasps (MODEL.md §6), and a stored final "
       "posture drawn in 3D with the object."),
    code("figures.grasp_counts(res)"),
    code("figures.grasp_type_mix(res)"),
    code("try:\n    rf, sample = figures.best_posture(res)\n"
         "    display(figures.grasp_picture(rf, sample))\n"
         "    display(rf.postures().iloc[[sample]])\n"
         "except ValueError as e:\n    print(e)"),
    md("## Per-attempt table\n\nPresent when the sweep sets `record_attempts = true`: one row "
       "per attempt with the chosen units, the outcome, E and the grasp type."),
    code("att = res.attempts()\n"
         "if att.empty:\n    print('no run recorded attempts (record_attempts = false)')\n"
         "else:\n"
         "    display(att.groupby(['config', 'outcome'], observed=True).size().unstack(fill_value=0))"),
]

SE1A = [
    md("# SE1a — reaching yields grasping\n\n"
       "Power grasp of a sphere with automatic hand orientation (no R layer; MODEL.md §6, paper "
       "Appendix 3 table a). Expected: the **test** success (α = 0) rises far above the random "
       "babbling rate within 1000 attempts, and the grasps are whole-hand (power) grasps with "
       "the palm. With α = 1 the babbling rate cannot rise; only the test rate shows what was "
       "learned.\n\n" + source_note("scripts/run-experiments.sh se1a", "paper-se1a")),
    code(SETUP.format(default="paper-se1a")),
    code("cfg = res.config_of(res.configs['config'].iloc[0])\n"
         "print('object:', cfg['object'], '| auto_hand_orientation:', cfg['auto_hand_orientation'],"
         " '| MAXBABBLE:', cfg['MAXBABBLE'])\nres.configs"),
    md("## Test success rises above babbling"),
    code("figures.learning_curves(res)"),
    code("first = res.test_curves().query('snapshot == 0')[['key', 'config', 'success_rate']]\n"
         "last = res.final_test()[['key', 'success_rate']]\n"
         "gain = first.merge(last, on='key', suffixes=('_start', '_end'))\n"
         "gain['gain'] = gain['success_rate_end'] - gain['success_rate_start']\n"
         "display(gain.merge(res.configs[['config', 'label']]).groupby('label')"
         "[['success_rate_start', 'success_rate_end', 'gain']].mean())\n"
         "stats.describe(gain['gain'])"),
    code("stats.final_statistics(res)"),
    md("## Where the hand approaches from\n\nThe learned Hand Position map: the via-point "
       "offset (azimuth × elevation around the object) the learner now prefers."),
    code("figures.hand_position_maps(res)"),
    md("## Power grasps"),
    code("figures.grasp_type_mix(res)"),
    code("try:\n    rf, sample = figures.best_posture(res)\n"
         "    display(figures.grasp_picture(rf, sample))\n"
         "except ValueError as e:\n    print(e)"),
]

SE1B = [
    md("# SE1b — learning the wrist rotation\n\n"
       "The same sphere, but the wrist rotation is learned by the R layer (bank × pitch × "
       "heading). Expected: test success rises as in SE1a, and the learned p_R concentrates on "
       "rotations that bring the palm toward the object.\n\n"
       + source_note("scripts/run-experiments.sh se1b", "paper-se1b")),
    code(SETUP.format(default="paper-se1b")),
    code("figures.learning_curves(res)"),
    code("stats.final_statistics(res)"),
    code("fig = figures.final_success_heatmap(res)\nfig"),
    md("## The Wrist Rotation map before and after learning\n\nFirst snapshot (near-uniform "
       "weights) against the last: p_R given the most likely H and V units, summed over "
       "heading."),
    code("cfg0 = res.configs.loc[res.configs['complete'] > 0, 'config'].iloc[0]\n"
         "figures.wrist_rotation_maps(res, snapshot=0, configs=[cfg0])"),
    code("figures.wrist_rotation_maps(res, snapshot=-1)"),
    md("How peaked did p_R become? Entropy of p_R (nats; uniform = log of the number of "
       "units) per run, first vs last snapshot."),
    code("rows = []\nfor key in res.complete_runs['key']:\n"
         "    rf = res.run(key)\n    L = layers.layers_of(rf.config)\n"
         "    for s in (0, -1):\n"
         "        p = layers.wrist_rotation(rf.weights(s), L).ravel()\n"
         "        p = p[p > 0]\n"
         "        rows.append({'key': key, 'config': rf.config_hash, 'snapshot': s,\n"
         "                     'entropy': float(-(p * np.log(p)).sum()),\n"
         "                     'uniform': float(np.log(L.R.size))})\n"
         "ent = pd.DataFrame(rows)\nent.groupby('snapshot')[['entropy', 'uniform']].mean()"),
    code("figures.hand_position_maps(res)"),
    code("try:\n    rf, sample = figures.best_posture(res)\n"
         "    display(figures.grasp_picture(rf, sample))\n"
         "except ValueError as e:\n    print(e)"),
]

SE2 = [
    md("# SE2 — task constraints shape the grasp\n\n"
       "A coin (a flat cylinder) with the index fingertip as the reach target (INDEX2). "
       "Expected: precision grips (thumb against the index/middle pads, no palm) and side "
       "grips emerge instead of the power grasps of SE1.\n\n"
       + source_note("scripts/run-experiments.sh se2", "paper-se2")),
    code(SETUP.format(default="paper-se2")),
    code("cfg = res.config_of(res.configs['config'].iloc[0])\n"
         "print('object:', cfg['object'], '| Reach2Target:', cfg['Reach2Target'])\n"
         "figures.learning_curves(res)"),
    md("## Grasp types"),
    code("counts = figures.grasp_counts(res)\n"
         "counts.assign(**{g + '_share': counts[g] / counts['total'].where(counts['total'] > 0)\n"
         "                 for g in ia.GRASP_TYPES})"),
    code("figures.grasp_type_mix(res)"),
    md("Grasp types over learning (all configurations and seeds pooled): the share of each "
       "type among the successful babbling grasps per block."),
    code("cv = res.curves()\nby = cv.groupby('block')[[f'grasp_{g}' for g in ia.GRASP_TYPES]].sum()\n"
         "share = by.div(by.sum(axis=1).where(by.sum(axis=1) > 0), axis=0)\nshare"),
    md("## Pictures of the grasps\n\nOne picture per grasp type that occurred among the "
       "stored postures (lowest E of each type)."),
    code("post = res.postures()\nshown = 0\n"
         "for gt in ia.GRASP_TYPES:\n"
         "    p = post[post['grasp_type'].astype(str) == gt] if not post.empty else post\n"
         "    if p.empty:\n        continue\n"
         "    best = p.loc[p['E'].idxmin()]\n    rf = res.run(best['key'])\n"
         "    rp = rf.postures()\n"
         "    sample = int(((rp['attempt'] == best['attempt'])).to_numpy().argmax())\n"
         "    display(figures.grasp_picture(rf, sample))\n    shown += 1\n"
         "print(shown, 'grasp types pictured')"),
    code("figures.hand_position_maps(res)"),
    code("try:\n    display(figures.wrist_rotation_maps(res))\n"
         "except ValueError as e:\n    print(e)"),
]

SE3 = [
    md("# SE3 — pre-orienting the hand to a tilted cylinder\n\n"
       "A rod tilted 0…90° about the forward axis. In SE3a the Affordance layer does not see "
       "the tilt (\"poor vision\", `affordance_sees_condition = false`); in SE3b it encodes the "
       "tilt in 10 units. Expected: with tilt input the learned **bank follows the tilt** and "
       "success is **higher** than without.\n\n"
       + source_note("scripts/run-experiments.sh se3a se3b   # the paper's two sweeps\n"
                     "# or one sweep with both: ./build/src/app/ilgm run sweeps/se3_tilt_input.toml",
                     "paper-se3a:paper-se3b")),
    code(SETUP.format(default="paper-se3a:paper-se3b")),
    code("res.configs"),
    code("figures.learning_curves(res)"),
    md("## Success with vs without tilt input\n\nFor every setting of the other swept keys: "
       "final test success with tilt input (b) minus without (a)."),
    code("if 'affordance_sees_condition' in res.varied:\n"
         "    cmp = stats.compare_along(res, 'affordance_sees_condition', False, True)\n"
         "    display(cmp)\n"
         "else:\n"
         "    print('this sweep does not vary affordance_sees_condition; final success:')\n"
         "    display(stats.final_statistics(res))"),
    code("fig = figures.final_success_heatmap(res)\nfig"),
    md("## Success and bank per tilt\n\n"
       "The final test mode per tilt, as the engine stored it for every test condition "
       "(`/test_conditions`): the success rate and the learned bank, the mean of p_R given the "
       "most likely H and V units. With tilt input the bank can follow the tilt; blind to the "
       "tilt, A gives the same plan for every tilt, so its bank line is flat. With "
       "`test_conditions = \"both\"` the off-grid tilts (open markers, halfway between the "
       "trained ones and half a step beyond the ends) show how the plans carry over to tilts "
       "that were never trained."),
    code("figures.condition_curves(res)"),
    code("tc = res.configs[['config', 'label']].merge(res.test_conditions(final=True), on='config')\n"
         "tc = tc.assign(tilt_deg=np.degrees(tc['object_tilt']).round(1),\n"
         "               bank_deg=np.degrees(tc['R_mean_bank']))\n"
         "tc.pivot_table(index=['on_grid', 'tilt_deg'], columns='label',\n"
         "               values=['success_rate', 'bank_deg']).round(3)"),
    md("The same numbers with their intervals across seeds (`stats.condition_statistics`; "
       "`boot_low`/`boot_high`: percentile bootstrap over seeds)."),
    code("stats.condition_statistics(res)[['label', 'condition', 'on_grid', 'object_tilt', 'n',\n"
         "                                  'mean', 'boot_low', 'boot_high']].head(12)"),
    code("figures.wrist_rotation_maps(res)"),
    md("Babbling success per tilt condition (from the per-attempt tables, when recorded)."),
    code("cs = stats.condition_success(res)\n"
         "cs.pivot_table(index='tilt_deg', columns='label', values='success_rate')"
         " if not cs.empty else 'no per-attempt tables (record_attempts = false)'"),
    code("try:\n    rf, sample = figures.best_posture(res)\n"
         "    display(figures.grasp_picture(rf, sample))\n"
         "except ValueError as e:\n    print(e)"),
]

SE4 = [
    md("# SE4 — grasping over the workspace\n\n"
       "The sphere appears at locations on a 10 × 10 grid (azimuth × elevation); A encodes the "
       "location as a Gaussian bump. Expected: the modes of H and R **vary smoothly with "
       "location**, and off-grid locations succeed too.\n\n"
       + source_note("scripts/run-experiments.sh se4", "paper-se4")),
    code(SETUP.format(default="paper-se4")),
    code("cfg = res.config_of(res.configs['config'].iloc[0])\n"
         "print('condition:', cfg['condition'], '| A sees it:', cfg['affordance_sees_condition'],\n"
         "      '| grid:', cfg['obj_locMER_code_len'], 'x', cfg['obj_locPAR_code_len'])\n"
         "figures.learning_curves(res)"),
    code("stats.final_statistics(res)"),
    md("## Success and hand position over location\n\n"
       "The final test mode per location, as the engine stored it (`/test_conditions`). Left: "
       "the success rate, mean over seeds (squares: the trained grid nodes; circles: off-grid "
       "locations, with `test_conditions = \"both\"`). Right: where the most likely H unit "
       "puts the via point relative to the object, seen from the front, averaged over seeds; "
       "the colour says how well the seeds agree."),
    code("figures.location_maps(res)"),
    md("How smooth? Per run, the mean angle between the H mode directions of neighbouring "
       "grid locations against that of random pairs of locations (ratio near 0: smooth, near "
       "1: unrelated to the location), and the correlation of the mode's azimuth and elevation "
       "with the object's (definitions: `stats.location_smoothness`)."),
    code("stats.location_smoothness(res)"),
    code("stats.smoothness_statistics(res)"),
    md("The learned bank per location (mean of p_R given the H and V modes, mean over seeds, "
       "deg)."),
    code("tc = res.test_conditions(final=True)\n"
         "on = tc[tc['on_grid'] == 1]\n"
         "on.assign(azimuth_deg=np.degrees(on['object_azimuth']).round(1),\n"
         "          elevation_deg=np.degrees(on['object_elevation']).round(1),\n"
         "          bank_deg=np.degrees(on['R_mean_bank'])).pivot_table(\n"
         "    index='elevation_deg', columns='azimuth_deg', values='bank_deg').round(1)"),
    md("## Off the grid\n\nFinal test success on the trained grid nodes and on the off-grid "
       "locations (when the sweep tested them), mean over runs."),
    code("tc.groupby('on_grid')[['trials', 'successes']].sum()"
         ".assign(success_rate=lambda d: d['successes'] / d['trials'])"),
    md("The learned p_H for a location between grid points (A's Gaussian "
       "bump is centred off the grid) next to its neighbours on the grid."),
    code("c = layers.layers_of(cfg).conditions\n"
         "az = sorted(c['azimuth_deg'].unique()); el = sorted(c['elevation_deg'].unique())\n"
         "off = {'azimuth_deg': (az[0] + az[1]) / 2 if len(az) > 1 else az[0],\n"
         "       'elevation_deg': (el[0] + el[1]) / 2 if len(el) > 1 else el[0]}\n"
         "print('off-grid location:', off)\n"
         "figures.hand_position_maps(res, conditions=[0, off], configs=res.configs['config'][:1])"),
    md("Babbling success per location (from the per-attempt tables, when recorded)."),
    code("cs = stats.condition_success(res)\n"
         "cs.pivot_table(index='elevation_deg', columns='azimuth_deg', values='success_rate')"
         " if not cs.empty else 'no per-attempt tables (record_attempts = false)'"),
    code("try:\n    rf, sample = figures.best_posture(res)\n"
         "    display(figures.grasp_picture(rf, sample))\n"
         "except ValueError as e:\n    print(e)"),
]

NOTEBOOKS = {"tour": TOUR, "se1a": SE1A, "se1b": SE1B, "se2": SE2, "se3": SE3, "se4": SE4}

if __name__ == "__main__":
    for name, cells in NOTEBOOKS.items():
        print(notebook(name, cells))
