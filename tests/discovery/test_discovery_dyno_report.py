"""What the dyno report tells a user about anyone's files: the split actually used, per-file conditions
from the sidecar tried as constants, short labels, the order of the findings, parameters whose sign
no physical cause can have, and channels that may be a consequence of the force."""
from __future__ import annotations

import numpy as np
import pytest

from discovery import dyno, dyno_report
from discovery.conditions import find_sidecar
from discovery.io import read_recording


def _sine_dyno(path, *, scale=1.0, k_x=0.0, reaction=False, cycles=8, freq=2.0, rate=250.0, seed=0):
    """A sine-stroke damper: force = scale·(600·v + 150·tanh(v/2 mm/s)) + k_x·x + noise, 20 mm amplitude.

    `reaction` adds a column that follows the force (a load cell at the other end of the load path)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, cycles / freq, 1.0 / rate)
    x = 0.02 * np.sin(2 * np.pi * freq * t)
    v = 0.02 * 2 * np.pi * freq * np.cos(2 * np.pi * freq * t)
    f = scale * (600.0 * v + 150.0 * np.tanh(v / 0.002)) + k_x * x + rng.normal(0.0, 2.0, t.size)
    cols = {"time_s": t, "Displacement (mm)": 1e3 * x, "Force (N)": f}
    if reaction:
        cols["reaction (N)"] = -0.8 * f + rng.normal(0.0, 25.0, t.size)
    path.write_text(",".join(cols) + "\n" + "".join(",".join(f"{c[i]:.6g}" for c in cols.values()) + "\n"
                                                    for i in range(t.size)))
    return path


def _prepared(paths):
    sidecar, _ = find_sidecar(paths)
    return [dyno.prepare(read_recording(p, kind="dyno", sidecar=sidecar)) for p in paths]


def test_held_out_names_the_split_each_file_actually_gets(tmp_path):
    paths = [_sine_dyno(tmp_path / n, seed=i) for i, n in enumerate(("a.csv", "b.csv", "lone.csv"))]
    (tmp_path / "conditions.yaml").write_text(
        "files:\n  a.csv: {setting: s1}\n  b.csv: {setting: s1}\n  lone.csv: {setting: s2}\n")
    data = _prepared(paths)
    labels = dyno.held_out(data)
    assert labels["a.csv"].startswith("file by file") and "other 1 file of setting s1" in labels["a.csv"]
    assert labels["lone.csv"].startswith("whole cycles")
    # the words match the folds: a and b are each held out whole, the lone file in parts
    tests = [[d.name for d in test] for _, test in dyno.folds(data)]
    whole = {d.name: d.t.size for d in data}
    for _, test in dyno.folds(data):
        (d,) = test
        assert (d.t.size == whole[d.name]) == labels[d.name].startswith("file by file")
    assert sorted(n for (n,) in tests) == ["a.csv", "b.csv", "lone.csv", "lone.csv"]


def test_a_sidecar_condition_is_tried_as_a_per_file_constant_and_listed(tmp_path):
    """Three tensions of one band damper, force proportional to the tension: the table of one cannot
    predict the others, the condition can; a condition equal in every file of the setting is not tried."""
    tensions = (20.0, 30.0, 40.0)
    paths = [_sine_dyno(tmp_path / f"f{int(T)}.csv", scale=T / 30.0, seed=i) for i, T in enumerate(tensions)]
    (tmp_path / "conditions.yaml").write_text("files:\n" + "".join(
        f"  f{int(T)}.csv: {{setting: band, band_tension_lbf: {T}, frequency_Hz: 2}}\n" for T in tensions))
    res = dyno.analyse(paths, candidates=("coulomb_friction",))
    cond = res.conditions
    assert cond["per_file"]["f20.csv"] == {"band_tension_lbf": 20.0, "frequency_Hz": 2.0}
    assert "frequency_Hz" in cond["skipped"] and "table already carries it" in cond["skipped"]["frequency_Hz"]
    checked = cond["checked"]["band_tension_lbf"]
    assert checked["proportional"]["heldout_gain"] > 0.8
    assert isinstance(checked["additive"], dict)  # every fold is fitted on two tensions
    best = res.findings[0]
    assert any(e.startswith("condition:band_tension_lbf") for e in best.effects) and best.gain > 0.8
    assert best.effect.count("band_tension_lbf") == 1
    assert "test condition 'band_tension_lbf'" in best.evidence["meaning"]
    md = dyno_report.markdown(res)
    assert "`f20.csv`: setting `band` (band_tension_lbf 20, frequency_Hz 2)" in md
    assert "condition `band_tension_lbf`: table proportional to it" in md


def test_two_files_cannot_fit_an_additive_condition_term_and_say_so(tmp_path):
    paths = [_sine_dyno(tmp_path / f"f{T}.csv", scale=T / 30.0, seed=T) for T in (20, 40)]
    (tmp_path / "conditions.yaml").write_text(
        "files:\n  f20.csv: {setting: band, band_tension_lbf: 20, oil_C: 40}\n"
        "  f40.csv: {setting: band, band_tension_lbf: 40}\n")
    res = dyno.analyse(paths, candidates=("coulomb_friction",))
    assert res.conditions["skipped"] == {"oil_C": "not given for every file"}
    checked = res.conditions["checked"]["band_tension_lbf"]
    assert checked["additive"].startswith("not tried")
    assert checked["proportional"]["heldout_gain"] > 0.8


def test_a_channel_finding_is_labelled_once_per_channel():
    assert dyno.label(["gas_spring", "channel:A1 (lbf)", "channel:A1 (lbf)*sign(v)", "channel:A1 (lbf)*v"]) == \
        "gas_spring+channel:A1 (lbf)×(1, sign(v), v)"
    assert dyno.label(["sensor_lag", "data:x*sign(v)", "channel:T"]) == "sensor_lag+data:x*sign(v)+channel:T"
    assert dyno.label(["condition:band*table"]) == "condition:band×(table)"


def test_a_channel_that_follows_the_force_is_reported_as_a_possible_consequence(tmp_path):
    p = _sine_dyno(tmp_path / "r.csv", reaction=True, cycles=6)
    res = dyno.analyse([p], candidates=("coulomb_friction",))
    ch = res.channels
    assert ch.measured == "force" and ch.checked["reaction (N)"].corr_with_measured < -0.9
    assert "consequence" in ch.note and "reaction (N) correlates with the force itself" in ch.note
    labels = [f.effect for f in res.findings]
    assert all(lab.count("reaction (N)") <= 1 for lab in labels)
    assert "consequence" in dyno_report.markdown(res)


def test_findings_follow_the_stated_order_and_a_wrong_signed_stiffness_stands_in(tmp_path):
    """A force falling with the stroke (a negative position term) is fitted by `gas_spring` with k < 0:
    the gain is real, the value is no gas spring's and the report says so."""
    p = _sine_dyno(tmp_path / "neg.csv", k_x=-3e4, cycles=8)
    res = dyno.analyse([p], candidates=("gas_spring", "coulomb_friction"))
    assert "information criterion" in res.findings_order
    ics = [f.evidence["ic"] for f in res.findings]
    assert ics == sorted(ics)
    gas = next(f for f in res.findings if f.effects == ["gas_spring"])
    key = next(k for k in gas.parameters if k.startswith("k_gas_N_per_m@"))
    assert gas.parameters[key] == pytest.approx(-3e4, rel=0.1)
    assert "stands in for something else" in gas.stands_in[key]
    md = dyno_report.markdown(res)
    assert "stands in for something else" in md and res.findings_order in md


@pytest.mark.parametrize("value, std, flagged", [(-5e5, 1e4, True), (-1.0, 10.0, False), (5e5, 1e4, False)])
def test_stand_in_only_for_a_wrong_sign_beyond_its_uncertainty(value, std, flagged):
    out = dyno.stand_ins({"k_gas_N_per_m@s": value, "delay_s@s": -value}, {"k_gas_N_per_m@s": std, "delay_s@s": std})
    assert ("k_gas_N_per_m@s" in out) is flagged and "delay_s@s" not in out


def test_image_links_are_relative_to_the_report_however_the_paths_are_spelled(tmp_path, monkeypatch):
    """`--plots` given absolute and `--report` relative (or the other way) must not break the report."""
    from discovery.images import image_links

    monkeypatch.chdir(tmp_path)
    (tmp_path / "out" / "plots").mkdir(parents=True)
    inside, outside = tmp_path / "out" / "plots" / "a.png", tmp_path / "b.png"
    assert image_links([inside, outside], rel_to=tmp_path / "out") == ["![a](plots/a.png)",
                                                                        f"![b]({outside.as_posix()})"]
    assert image_links([inside], rel_to=type(tmp_path)("out")) == ["![a](plots/a.png)"]
    assert image_links([type(tmp_path)("out/plots/a.png")], rel_to=tmp_path / "out") == ["![a](plots/a.png)"]
    assert image_links([inside], rel_to=None) == [f"![a]({inside.as_posix()})"]
