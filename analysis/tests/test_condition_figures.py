"""The figures of the final test mode per input condition (condition_curves for tilts,
location_maps for object locations): what they draw, checked against the run files read by
hand with h5py, and against real tables with constructed modes whose arrows are known."""

import math

import numpy as np
import pandas as pd
import pytest

import ilgm_analysis as ia
from ilgm_analysis import figures

from conftest import final_conditions_by_hand


@pytest.fixture(scope="module")
def se3_dirs(sweeps):
    return [sweeps("se3a"), sweeps("se3b")]


@pytest.fixture(scope="module")
def se3(se3_dirs):
    return ia.open_many(se3_dirs)


@pytest.fixture(scope="module")
def se3_fig(se3):
    return figures.condition_curves(se3)


@pytest.fixture(scope="module")
def se4(sweeps):
    return ia.open_results(sweeps("se4"))


def artists(fig, prefix):
    """Artists of the figure whose gid starts with prefix, by gid."""
    found = {}
    for ax in fig.axes:
        for a in list(ax.lines) + list(ax.collections):
            gid = a.get_gid()
            if gid and gid.startswith(prefix):
                found.setdefault(gid, []).append((ax, a))
    return found


def warnings_of(fig):
    """The visible warning texts of a figure."""
    return [t for t in fig.findobj(lambda a: a.get_gid() == "seed_warning")
            if t.get_visible() and t.get_text()]


def tilt_of(x, spacing=5.0):
    """The tilt (deg) a dodged x position belongs to (tilts lie on a 5 degree lattice)."""
    return np.round(np.asarray(x, float) / spacing) * spacing


def test_condition_curves_mean_per_tilt_is_the_seed_mean(se3, se3_dirs, se3_fig):
    """The plotted mean at every tilt is the mean over seeds of the per-seed final success
    rates in the run files, for training and off-grid tilts, in both folders."""
    success_ax = se3_fig.axes[0]
    lines = artists(se3_fig, "mean:")
    assert len(se3.configs) == 2
    for d in se3_dirs:
        hand = final_conditions_by_hand(d)
        (cfg,) = hand["config"].unique()
        assert cfg in set(se3.configs["config"])
        for flag, style in ((1, "on_grid"), (0, "off_grid")):
            h = hand[hand["on_grid"] == flag]
            want = h.groupby(np.round(np.degrees(h["object_tilt"]), 6))["success_rate"].mean()
            (_, line), = [(ax, a) for ax, a in lines[f"mean:{cfg}:{style}"] if ax is success_ax]
            x, y = tilt_of(line.get_xdata()), np.asarray(line.get_ydata(), float)
            np.testing.assert_allclose(x, want.index.to_numpy(), atol=1e-9)
            np.testing.assert_allclose(y, want.to_numpy(), rtol=0, atol=1e-12)
        # the bank panel: the seeds' mean R_mean_bank in degrees
        h = hand[hand["on_grid"] == 1]
        want = np.degrees(h["R_mean_bank"]).groupby(np.degrees(h["object_tilt"]).round(6)).mean()
        (_, line), = [(ax, a) for ax, a in lines[f"mean:{cfg}:on_grid"] if ax is not success_ax]
        np.testing.assert_allclose(line.get_ydata(), want.to_numpy(), atol=1e-9)
    labels = [t.get_text() for t in se3_fig.axes[1].get_legend().get_texts()]
    for label in se3.configs["label"]:
        assert any(t.startswith(label) for t in labels), (label, labels)
    titles = " ".join(ax.get_title() for ax in se3_fig.axes) + se3_fig._suptitle.get_text()
    for internal in se3.sweep.split(" + ") + ["MODEL.md", "§"] + list(se3.configs["config"]):
        assert internal not in titles


def test_condition_curves_intervals_stay_in_the_unit_interval(se3, se3_dirs, se3_fig):
    """Every success interval lies in [0, 1] and within the range of the seeds' values at its
    tilt (a percentile bootstrap over seeds)."""
    success_ax = se3_fig.axes[0]
    intervals = artists(se3_fig, "interval:")
    hand = pd.concat([final_conditions_by_hand(d) for d in se3_dirs])
    n = 0
    for gid, items in intervals.items():
        _, cfg, style = gid.split(":")
        for ax, coll in items:
            if ax is not success_ax:
                continue
            h = hand[(hand["config"] == cfg) & (hand["on_grid"] == (style == "on_grid"))]
            rng = h.groupby(np.degrees(h["object_tilt"]).round(6))["success_rate"].agg(
                ["min", "max"])
            for seg in coll.get_segments():
                (x0, lo), (x1, hi) = seg
                assert x0 == x1 and 0.0 <= lo <= hi <= 1.0
                r = rng.loc[float(tilt_of(x0))]
                assert r["min"] - 1e-12 <= lo and hi <= r["max"] + 1e-12
                n += 1
    assert n == 2 * (10 + 11)  # two configurations, 10 training and 11 off-grid tilts each


def test_off_grid_tilts_are_open_markers_one_per_condition(se3, se3_dirs, se3_fig):
    lines = artists(se3_fig, "mean:")
    for d in se3_dirs:
        hand = final_conditions_by_hand(d)
        cfg = hand["config"].iloc[0]
        n_off = int((hand.groupby("condition")["on_grid"].first() == 0).sum())
        n_on = int((hand.groupby("condition")["on_grid"].first() == 1).sum())
        assert (n_on, n_off) == (10, 11)
        for ax, line in lines[f"mean:{cfg}:off_grid"]:
            assert line.get_markerfacecolor() == "none" and line.get_marker() == "o"
            assert len(line.get_xdata()) == n_off
        for ax, line in lines[f"mean:{cfg}:on_grid"]:
            assert line.get_markerfacecolor() != "none"
            assert len(line.get_xdata()) == n_on
        # the seeds' points: as many as runs x conditions, open for the off-grid ones
        for style, count in (("on_grid", n_on), ("off_grid", n_off)):
            for ax, pts in artists(se3_fig, f"seeds:{cfg}:{style}")[f"seeds:{cfg}:{style}"]:
                assert len(pts.get_offsets()) == hand["key"].nunique() * count
                faces = pts.get_facecolors()
                assert (len(faces) == 0) if style == "off_grid" else (len(faces) > 0)


def test_condition_curves_warn_below_three_seeds(se3, se3_fig):
    """Two seeds per configuration: a visible warning naming them; with a third seed (a copy
    of a run under a new key) the warning is gone."""
    texts = warnings_of(se3_fig)
    assert len(texts) == 1 and texts[0].get_visible()
    msg = texts[0].get_text().replace("\n", " ")
    assert "fewer than 3 seeds" in msg and "every configuration has 2 seed(s)" in msg
    # one configuration short of seeds: named with its count
    t = se3.test_conditions(final=True)
    cfg0, cfg1 = se3.configs["config"]
    g = t[(t["config"] == cfg1) & (t["key"] == t.loc[t["config"] == cfg1, "key"].iloc[0])]
    fig = figures.condition_curves(se3, table=pd.concat([t, g.assign(key="extra", replicate=9)]))
    (w,) = warnings_of(fig)
    label0 = se3.configs.set_index("config").loc[cfg0, "label"]
    label1 = se3.configs.set_index("config").loc[cfg1, "label"]
    assert f"{label0} (n = 2)" in w.get_text().replace("\n", " ")
    assert label1 not in w.get_text().replace("\n", " ")
    t = se3.test_conditions(final=True)
    extra = []
    for cfg, g in t.groupby("config"):
        first = g[g["key"] == g["key"].iloc[0]]
        extra.append(first.assign(key=first["key"] + "x", replicate=99))
    fig = figures.condition_curves(se3, table=pd.concat([t] + extra, ignore_index=True))
    assert not warnings_of(fig)


def test_condition_curves_of_one_folder(sweeps):
    res = ia.open_results(sweeps("se3b"))
    fig = figures.condition_curves(res)
    assert len(artists(fig, "mean:")) == 2  # one configuration: training and off-grid series


def test_location_maps_colours_are_the_per_location_means(se4, sweeps):
    """The success colour of every square (grid node) and circle (off-grid location) is the
    mean over seeds of the per-seed rates in the run files (masked where no seed had a
    trial); there are 100 squares and 121 circles."""
    fig = figures.location_maps(se4)
    hand = final_conditions_by_hand(sweeps("se4"))
    cfg = se4.configs["config"].iloc[0]
    want = hand.groupby("condition").agg(
        on_grid=("on_grid", "first"), az=("object_azimuth", "first"),
        el=("object_elevation", "first"), mean=("success_rate", "mean"))
    for flag, style, count in ((1, "on_grid", 100), (0, "off_grid", 121)):
        (ax, pc), = artists(fig, f"success:{cfg}:{style}")[f"success:{cfg}:{style}"]
        values = pc.get_array()
        centres = np.array([[(b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2]
                            for b in (p.get_extents() for p in pc.get_paths())])
        assert len(values) == len(centres) == count
        w = want[want["on_grid"] == flag]
        for (x, y), v in zip(centres, values):
            d = np.hypot(np.degrees(w["az"]) - x, np.degrees(w["el"]) - y)
            row = w.iloc[int(d.argmin())]
            assert d.min() < 0.5
            if math.isnan(row["mean"]):
                assert v is np.ma.masked
            else:
                assert v == pytest.approx(row["mean"], abs=1e-12)
        assert np.ma.count(values) == w["mean"].notna().sum() > 0
    # one arrow per grid node
    (ax, q), = artists(fig, f"direction:{cfg}")[f"direction:{cfg}"]
    assert len(q.U) == 100
    assert warnings_of(fig)  # two seeds


def test_location_arrows_point_where_the_via_point_is(se4):
    """A via-point offset at H azimuth +90 degrees lies on the side of growing object azimuth
    (the engine's via offset (-cos e cos a, -cos e sin a, sin e) against the object's
    direction (cos e cos a, -cos e sin a, sin e)), so its arrow points right; at elevation +90
    degrees up; at (0, 0), straight behind the object, the arrow has no length. Seeds that
    disagree shorten nothing but lower the agreement."""
    t = se4.test_conditions(final=True)
    step = 10.0  # SE4's grid spacing (deg)
    for az, el, u, v in ((90, 0, 1, 0), (-90, 0, -1, 0), (0, 90, 0, 1), (0, 0, 0, 0)):
        fake = t.assign(H_mode_azimuth=math.radians(az), H_mode_elevation=math.radians(el))
        fig = figures.location_maps(se4, table=fake)
        (_, q), = list(artists(fig, "direction:").values())[0]
        np.testing.assert_allclose(q.U, u * 0.9 * step, atol=1e-9)
        np.testing.assert_allclose(q.V, v * 0.9 * step, atol=1e-9)
        np.testing.assert_allclose(q.get_array(), 1.0)
    keys = t["key"].unique()
    fake = t.assign(H_mode_azimuth=np.where(t["key"] == keys[0], math.radians(90),
                                            math.radians(-90)), H_mode_elevation=0.0)
    d = figures.location_directions(fake)
    assert (d["agreement"] < 1e-12).all()  # opposite directions cancel


def test_figures_need_their_kind_of_conditions(se1a, se4, sweeps):
    with pytest.raises(ValueError, match="no tilt conditions"):
        figures.condition_curves(se4)
    with pytest.raises(ValueError, match="no location conditions"):
        figures.location_maps(ia.open_results(sweeps("se3a")))
    for f, what in ((figures.condition_curves, "tilt"), (figures.location_maps, "location")):
        with pytest.raises(ValueError, match=f"no {what} conditions"):
            f(se1a)
    assert set(figures.condition_kinds(se1a).values()) == {"none"}
    assert set(figures.condition_kinds(se4).values()) == {"location"}
