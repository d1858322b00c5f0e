"""Figures of a factorial sweep stay honest: a colour per level of one factor and a panel per
combination of the others, per-seed points beside the mean and an interval inside [0, 1]
with a warning below 3 seeds, a heat map that does not average over a third factor, grasp
types per seed, titles that tell two folders of one sweep apart, 300 dpi PNGs."""

import struct
import subprocess
import textwrap

import numpy as np
import pytest
from matplotlib.colors import to_hex

import ilgm_analysis as ia
from ilgm_analysis import figures
from ilgm_analysis.report import make_report

from conftest import ilgm_binary


@pytest.fixture(scope="module")
def f3(sweeps):
    return ia.open_results(sweeps("f3"))  # Randomness x negReinforcement x costThreshold x 2


def by_gid(fig, prefix):
    out = {}
    for ax in fig.axes:
        for artist in ax.get_children():
            gid = artist.get_gid()
            if gid and gid.startswith(prefix):
                out[gid] = (ax, artist)
    return out


def test_heatmap_of_three_factors_has_a_panel_per_level_of_the_third(f3):
    fig = figures.final_success_heatmap(f3)
    maps = by_gid(fig, "heatmap:")
    assert set(maps) == {"heatmap:costThreshold=0.8", "heatmap:costThreshold=0.9"}
    ft = f3.final_test()
    xs, ys = [0.85, 1.0], [-0.1, 0.0]       # Randomness on x, negReinforcement on y
    for sub, cost in (("costThreshold=0.8", 0.8), ("costThreshold=0.9", 0.9)):
        M = maps[f"heatmap:{sub}"][1].get_array()
        for i, neg in enumerate(ys):
            for j, rnd in enumerate(xs):
                runs = ft[np.isclose(ft["Randomness"], rnd) & np.isclose(ft["negReinforcement"], neg)
                          & np.isclose(ft["costThreshold"], cost)]
                assert len(runs) == 2  # one configuration's seeds, not four
                assert M[i, j] == pytest.approx(runs["success_rate"].mean())
                text = by_gid(fig, f"cell:{sub}:{i}:{j}")[f"cell:{sub}:{i}:{j}"][1].get_text()
                assert text == f"{runs['success_rate'].mean():.2f}\nn=2"
    assert "no cell averages over them" in fig._suptitle.get_text()


def test_learning_curves_colour_one_factor_and_facet_the_others(f3):
    fig = figures.learning_curves(f3)
    means = by_gid(fig, "mean:")
    assert len(means) == 16  # 8 configurations x (babbling, test)
    panels = {id(ax) for ax, _ in means.values()}
    assert len(panels) == 8  # 4 combinations of negReinforcement x costThreshold, x 2
    colours = {}
    labels = f3.configs.set_index("config")
    for gid, (ax, line) in means.items():
        cfg = gid.split(":")[1]
        colours.setdefault(labels.loc[cfg, "Randomness"], set()).add(to_hex(line.get_color()))
    # one colour per Randomness level, the same in every panel, and the two differ
    assert all(len(c) == 1 for c in colours.values()) and len(colours) == 2
    assert len(set.union(*colours.values())) == 2
    tc = f3.test_curves()
    for gid, (ax, pts) in by_gid(fig, "seeds:").items():
        _, cfg, name = gid.split(":")
        if name != "test":
            continue
        got = np.sort(pts.get_offsets()[:, 1])
        want = np.sort(tc.loc[tc["config"] == cfg, "success_rate"].to_numpy())
        np.testing.assert_array_equal(got, want)   # every seed at every test
    for gid, (ax, band) in by_gid(fig, "band:").items():
        ys = np.concatenate([p.vertices[:, 1] for p in band.get_paths()])
        assert ys.min() >= 0.0 and ys.max() <= 1.0, gid
    warning = [t for t in fig.texts if t.get_gid() == "seed_warning"]
    assert warning and "fewer than 3 seeds" in warning[0].get_text()


def test_no_warning_with_three_seeds(se1a):
    fig = figures.learning_curves(se1a)  # 3 replicates
    assert not [t for t in fig.texts if t.get_gid() == "seed_warning"]


def test_grasp_types_are_shown_per_seed(f3):
    fig = figures.grasp_type_mix(f3)
    curves = f3.curves()
    cols = ["grasp_power", "grasp_precision", "grasp_side", "grasp_other"]
    per_run = curves.groupby(["config", "key"])[cols].sum()
    seen = 0
    for gid, (ax, pts) in by_gid(fig, "seeds:babbling:").items():
        _, _, cfg, kind = gid.split(":")
        runs = per_run.loc[cfg]
        runs = runs[runs.sum(axis=1) > 0]
        want = np.sort((runs[f"grasp_{kind}"] / runs.sum(axis=1)).to_numpy())
        np.testing.assert_allclose(np.sort(pts.get_offsets()[:, 1]), want)
        seen += 1
    assert seen >= 8 * 4 - 4  # every configuration with a successful grasp, every type


def test_maps_say_which_configurations_they_leave_out(f3):
    fig = figures.hand_position_maps(f3)   # 6 panels at most
    assert "the first 6 of 8 configurations" in fig._suptitle.get_text().replace("\n", " ")
    assert "of 8" not in figures.hand_position_maps(f3, max_configs=8)._suptitle.get_text()


def test_a_categorical_palette_for_many_configurations():
    c = [to_hex(x) for x in figures.config_colors(14)]
    assert len(set(c)) == 14


def run_named(binary, where, randomness):
    where.mkdir(parents=True)
    (where / "s.toml").write_text(textwrap.dedent(f"""\
        name = "negrand"
        base = "SE1a"
        master_seed = 1
        [set]
        Randomness = {randomness}
        MAXBABBLE = 50
        snapshot_every = 50
        curve_block = 50
        test_attempts = 5
        """))
    subprocess.run([str(binary), "run", str(where / "s.toml"), "--output", str(where / "out")],
                   check=True, capture_output=True)
    return where / "out"


def test_two_folders_of_one_sweep_are_titled_apart(tmp_path):
    binary = ilgm_binary()
    a, b = run_named(binary, tmp_path / "a", 0.85), run_named(binary, tmp_path / "b", 1.0)
    res = ia.open_many([a, b])
    assert res.sweep == f"negrand ({a}) + negrand ({b})"
    fig = figures.learning_curves(res)
    assert fig._suptitle.get_text().startswith(res.sweep)


def test_report_pngs_are_300_dpi_and_titles_hold_no_internal_references(f3, tmp_path):
    html = make_report(f3, tmp_path / "report")
    out = html.parent
    for png in out.glob("*.png"):
        data = png.read_bytes()
        at = data.index(b"pHYs")
        x, y, unit = struct.unpack(">IIB", data[at + 4:at + 13])
        assert unit == 1 and x == y == round(300 / 0.0254), png.name
        assert (out / f"{png.stem}.svg").exists()
    for fig in (figures.learning_curves(f3), figures.final_success_heatmap(f3),
                figures.grasp_type_mix(f3), figures.hand_position_maps(f3)):
        texts = [t.get_text() for t in fig.texts] + [ax.get_title() for ax in fig.axes]
        if fig._suptitle is not None:
            texts.append(fig._suptitle.get_text())
        for t in texts:
            assert "MODEL.md" not in t and "§" not in t, t
