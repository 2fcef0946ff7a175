"""Issue 26 item 4: durability outputs, checked against hand formulas and against fatpack counting the expanded history."""
from __future__ import annotations

import re

import fatpack
import numpy as np
import pytest

import life.durability as du
from life.fatigue import LoadHistory, cycles_from_to, turning_points

CH = """
reference_cycles: {ref}
channels:
  damper_force_N:
    stress_per_unit: {spu}
    sn: {{Sc: 90, Nc: 2.0e6, m1: 5, Nd: 1.0e7, m2: 9}}
    mean_stress: {ms}
    gate: {gate}
    scatter: 2
    bins: {{lo: -200, hi: 200, width: 10}}
"""


def _file(ref=1e6, spu=1.0, ms="{method: none}", gate=0):
    return du.parse_durability(CH.format(ref=ref, spu=spu, ms=ms, gate=gate), "d.yaml")


def _history(points, repeat=1) -> LoadHistory:
    h = LoadHistory()
    h.add(np.asarray(points, dtype=float), repeat)
    return h


def test_the_documented_example_reads_and_bad_files_name_line_and_field():
    example = re.search(r"```yaml\n(.*?)```", du.__doc__, re.S).group(1)
    d = du.parse_durability(example, "example.yaml")
    assert d.channels["damper_force_N"].sn.Nd == 1e7
    with pytest.raises(du.DurabilityFileError, match=r"d.yaml:4: channels.damper_force_N.mean_stress: .*ultimate"):
        du.parse_durability("channels:\n  damper_force_N:\n    sn: {Sc: 90}\n    mean_stress: {method: goodman}\n"
                            "    bins: {lo: 0, hi: 10, width: 1}\n", "d.yaml")
    with pytest.raises(du.DurabilityFileError, match=r"whole number"):
        du.parse_durability("channels:\n  travel_m:\n    sn: {Sc: 90}\n    bins: {lo: 0, hi: 10, width: 3}\n", "d.yaml")
    with pytest.raises(du.DurabilityFileError, match=r"unknown \['nonsense'\]"):
        du.parse_durability("channels:\n  nonsense:\n    sn: {Sc: 90}\n    bins: {lo: 0, hi: 10, width: 1}\n", "d.yaml")


def test_bilinear_sn_with_its_knee_and_the_damage_equivalent_load():
    """N = Nc·(Sc/S)^m1 above the knee, Nd·(Sd/S)^m2 below; constant amplitude: DEL at its own count is the range."""
    d = _file(ref=1000)
    ch = d.channels["damper_force_N"]
    sd = 90 * (2e6 / 1e7) ** (1 / 5)  # the knee's stress range
    for s in (150.0, 0.5 * sd):  # one range above the knee, one below
        f = du.channel_figures(_history([0.0, s], 1001), ch, 1000)
        n_fail = 2e6 * (90 / s) ** 5 if s >= sd else 1e7 * (sd / s) ** 9
        # 0, s, 0, s, … s: 1000 closed cycles and the residue's half cycle 0 → s
        assert f["cycles"] == 1000.5
        assert f["damage"] == pytest.approx(f["cycles"] / n_fail, rel=1e-9)
        assert f["damage_equivalent_range"] == pytest.approx(s * (f["cycles"] / 1000) ** (1 / 5), rel=1e-9)


def test_goodman_raises_the_equivalent_range_with_the_mean():
    ch = _file(ms="{method: goodman, ultimate: 500}").channels["damper_force_N"]
    plain = _file().channels["damper_force_N"]
    f = du.channel_figures(_history([50.0, 150.0], 101), ch, 1e6)  # range 100 at mean 100
    g = du.channel_figures(_history([50.0, 150.0], 101), plain, 1e6)
    assert f["damage_equivalent_range"] == pytest.approx(g["damage_equivalent_range"] / (1 - 100 / 500), rel=1e-9)


def test_the_gate_leaves_the_cycles_a_racetrack_filter_leaves():
    """Dropping cycles below the gate = counting after fatpack's racetrack filter of the same width."""
    rng = np.random.default_rng(4)
    y = np.cumsum(rng.normal(size=3000))
    h = 4.0
    ch = _file(gate=h).channels["damper_force_N"]
    ours = du.channel_figures(_history(turning_points(y)), ch, 1e6, matrices=False)
    rev, _ = fatpack.find_reversals_racetrack_filtered(y, h, k=100_000)
    closed, residue = fatpack.find_rainflow_cycles(rev)
    peer = np.abs(closed[:, 1] - closed[:, 0]).tolist() + (0.5 * np.ones(len(residue) - 1)).tolist()
    n_peer = closed.shape[0] + 0.5 * (len(residue) - 1)
    assert ours["cycles"] == pytest.approx(n_peer, abs=3)  # the discretised filter may split one or two cycles
    assert ours["gated_cycles"] > 100 and len(peer) > 0


def test_matrices_on_fixed_bins_match_fatpack_on_the_expanded_history_and_add_up():
    rng = np.random.default_rng(2)
    block = turning_points(np.round(rng.normal(scale=50, size=40), 3))
    hist = LoadHistory()
    hist.add(turning_points(rng.normal(scale=50, size=15)))
    hist.add(block, 7)
    ch = _file().channels["damper_force_N"]
    m = du.range_mean_from_to(*cycles_from_to(hist), ch.bins)
    # the peer: fatpack counting the written-out history, its residue as half cycles
    closed, residue = fatpack.find_rainflow_cycles(turning_points(hist.expanded()))
    pairs = np.vstack([closed, np.column_stack((residue[:-1], residue[1:]))])
    counts = np.concatenate([np.ones(closed.shape[0]), 0.5 * np.ones(len(residue) - 1)])
    edges = ch.bins.edges()
    peer = fatpack.find_rainflow_matrix(pairs, edges, edges, counts=counts)
    # a repeated block's full cycles may be read the other way round (the block is closed from its maximum):
    # from–to agrees up to the orientation of full cycles, range–mean exactly
    ft = np.array(m["from_to"]["cycles"])
    np.testing.assert_allclose(ft + ft.T, peer + peer.T, atol=1e-9)
    rng_edges = 10.0 * np.arange(41)
    peer_rm = fatpack.find_rainflow_matrix(np.column_stack((np.abs(pairs[:, 1] - pairs[:, 0]), pairs.mean(axis=1))),
                                           rng_edges, edges, counts=counts)
    np.testing.assert_allclose(np.array(m["range_mean"]["cycles"]), peer_rm, atol=1e-9)
    assert np.sum(peer_rm) > 100
    # the edges are what the file says, and two configurations' matrices add bin by bin
    assert np.allclose(np.diff(m["from_to"]["edges"]), 10.0) and len(m["from_to"]["edges"]) == 41
    assert np.allclose(np.diff(m["range_mean"]["range_edges"]), 10.0)
    other = du.range_mean_from_to(*cycles_from_to(_history(block, 3)), ch.bins)
    assert other["range_mean"]["mean_edges"] == m["range_mean"]["mean_edges"]
    summed = np.add(m["range_mean"]["cycles"], other["range_mean"]["cycles"])
    assert summed.sum() == pytest.approx(np.sum(m["range_mean"]["cycles"]) + np.sum(other["range_mean"]["cycles"]))


def test_level_crossings_count_the_signals_upward_crossings():
    block = np.array([0.0, 55.0, 12.0, 103.0, -40.0])
    hist = _history(block, 50)
    f = du.channel_figures(hist, _file().channels["damper_force_N"], 1e6, matrices=False)
    x = hist.expanded()
    levels = np.array(f["level_crossings"]["levels"])
    direct = [int(np.count_nonzero((x[:-1] < lv) & (x[1:] >= lv))) for lv in levels]
    # closed cycles cross exactly; the residue's half cycles count a half each (at most one per level)
    assert np.max(np.abs(np.array(f["level_crossings"]["upward"]) - direct)) <= 1.0
    assert max(direct) == 100  # 0 → 103 and back, twice per block: the levels between 12 and 55


def test_camdrum_life_durability_and_export(tmp_path, quarter_car):
    import csv

    from life.cli import main

    prog = tmp_path / "p.yaml"
    prog.write_text("name: p\nsteps:\n  - {speed_kmh: 25, rotations: 8}\n")
    dfile = tmp_path / "d.yaml"
    dfile.write_text(CH.format(ref=1e6, spu=0.05, ms="{method: goodman, ultimate: 500}", gate=20)
                     .replace("lo: -200, hi: 200, width: 10", "lo: -8000, hi: 8000, width: 100"))
    from .conftest import EXAMPLES

    out, js = tmp_path / "exp", tmp_path / "r.json"
    assert main([str(prog), "--run", str(EXAMPLES / "quarter_car.yaml"), "--durability", str(dfile),
                 "--export", str(out), "--json", str(js), "--settings", str(_no_ensemble(tmp_path))]) == 0
    import json

    rep = json.loads(js.read_text())["durability"]["damper_force_N"]
    assert rep["total"]["life_repeats"] == pytest.approx(1 / (2 * rep["total"]["damage"]))
    with open(out / "cycles.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["part"] == "total"]
    assert sum(float(r["count"]) for r in rows) == pytest.approx(rep["total"]["cycles"])
    assert all(float(r["range"]) >= 20 for r in rows)
    hist = np.genfromtxt(out / "history_p1s1.csv", delimiter=",", names=True)
    assert hist.dtype.names == ("time_s", "spring_force_N", "damper_force_N", "tire_force_N", "travel_m")
    assert np.allclose(np.diff(hist["time_s"]), 1e-4)


def _no_ensemble(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("ensemble: {members: 0}\n")
    return f
