"""The evaluation matrix (clutchctl.evaluate), its CLI, the plant selection by name it runs on,
and the batch worker hook it uses. The reduced matrix is the CI gate of controller IV: each of
IV's targets is its own test, so a miss names the target, the measured value and the cells."""
import json
import math
import re
import time

import numpy as np
import pytest

import clutchctl as cc
from clutchctl import _core, batch, cli, evaluate, metrics


# ---------------------------------------------------------------------------------------------
# Plant selection by name

def _fields(p):
    return (p.umax_supply, p.umax_exhaust, p.supply_open_delay, p.dead_time, p.flow, p.x1_quant,
            p.p_quant, p.friction.enabled, p.supply_tank.enabled)


@pytest.mark.parametrize("name, preset", [("paper", "PAPER"), ("realistic", "REALISTIC"), ("truck", "TRUCK")])
@pytest.mark.parametrize("valveset", [1, 2])
def test_plant_by_name_is_the_preset(name, preset, valveset):
    p = cc.plant_params(valveset, plant=name)
    assert _fields(p) == _fields(_core.valveset_plant(valveset, getattr(_core.PlantPreset, preset)))


def test_realistic_flag_still_works_and_agrees_with_the_name():
    assert _fields(cc.plant_params(1, True)) == _fields(cc.plant_params(1, plant="realistic"))
    assert _fields(cc.plant_params(1)) == _fields(cc.plant_params(1, plant="paper"))
    # Both given and consistent: fine (the truck has the realistic valves too).
    assert _fields(cc.plant_params(1, True, plant="realistic")) == _fields(cc.plant_params(1, plant="realistic"))
    assert cc.plant_params(2, realistic=True, plant="truck").friction.enabled
    assert _fields(cc.plant_params(1, False, plant="paper")) == _fields(cc.plant_params(1))


@pytest.mark.parametrize("kwargs, message", [
    (dict(realistic=True, plant="paper"), "contradicts"),
    (dict(realistic=False, plant="truck"), "contradicts"),
    (dict(realistic=False, plant="realistic"), "contradicts"),
    (dict(plant="lorry"), "plant must be one of paper, realistic, truck"),
])
def test_contradicting_or_unknown_plant_is_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        cc.plant_params(1, **kwargs)


def test_overrides_apply_on_top_of_the_named_preset():
    p = cc.plant_params(2, plant="truck", Kl=4500.0, seed=7)
    assert p.model.Kl == 4500.0 and p.seed == 7 and p.supply_tank.enabled


def test_simulate_takes_the_plant_name_and_logs_ps_only_with_the_tank():
    ref = cc.sequences.benchmark(1)
    truck = cc.simulate(ref, "III", 1, plant="truck")
    same = cc.simulate(ref, "III", 1, plant=cc.plant_params(1, plant="truck"))
    for name in truck.keys():
        np.testing.assert_array_equal(truck[name], same[name])
    assert "ps" in truck.keys() and len(truck.ps) == len(ref)
    assert 7e5 < truck.ps.min() <= truck.ps.max() <= 1.1e6  # the tank droops, the compressor refills
    for plant in ("paper", "realistic"):
        run = cc.simulate(ref, "III", 1, plant=plant)
        assert "ps" not in run.keys()
        metrics.step_metrics(run)  # the metrics do not need the column
    legacy = cc.simulate(ref, "III", 1, realistic=True)
    np.testing.assert_array_equal(legacy.x1, cc.simulate(ref, "III", 1, plant="realistic").x1)
    with pytest.raises(ValueError, match="contradicts"):
        cc.simulate(ref, "III", 1, realistic=True, plant="paper")


def test_api_plant_takes_the_name():
    assert cc.Plant(valveset=1, plant="truck").params.supply_tank.enabled
    assert not cc.Plant(valveset=1).params.supply_tank.enabled


def _cli(capsys, *argv):
    rc = cli.main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_cli_plant_option(capsys, tmp_path):
    csv = tmp_path / "truck.csv"
    rc, out, _ = _cli(capsys, "simulate", "--repeats", "1", "--plant", "truck", "--json", "--csv", str(csv))
    assert rc == 0
    doc = json.loads(out)
    assert doc["plant"] == "truck" and "truck plant" in doc["config"]
    assert "ps[Pa]" in csv.read_text().splitlines()[0].split(",")
    rc, a, _ = _cli(capsys, "simulate", "--repeats", "1", "--realistic", "--json")
    rc2, b, _ = _cli(capsys, "simulate", "--repeats", "1", "--plant", "realistic", "--json")
    assert rc == rc2 == 0 and json.loads(a)["run"] == json.loads(b)["run"]
    assert json.loads(a)["plant"] == "realistic"


def test_cli_plant_contradiction_is_one_line(capsys):
    rc, _, err = _cli(capsys, "simulate", "--plant", "paper", "--realistic")
    assert rc == 2 and "contradicts" in err and len(err.strip().splitlines()) == 1


def test_cli_compare_config_takes_a_plant(capsys):
    rc, out, _ = _cli(capsys, "compare", "--repeats", "1", "--config", "1/III,plant=truck",
                      "--config", "1/III,realistic=true", "--json")
    assert rc == 0
    doc = json.loads(out)
    assert [c["plant"] for c in doc["configs"]] == ["truck", "realistic"]
    rc, _, err = _cli(capsys, "compare", "--config", "1/III,plant=paper,realistic=true")
    assert rc == 2 and "contradicts" in err


# ---------------------------------------------------------------------------------------------
# The batch worker hook

def _same_table(a, b):
    """Equal column by column (nan equal to nan), the run's own wall time aside."""
    assert a.dtype == b.dtype
    for name in a.dtype.names:
        if name != "wall_s":
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_run_batch_with_its_own_worker_gets_its_columns():
    cases = [dict(valveset=1, plant="paper", load=lo, seed=1, sequence="benchmark", controller="IV")
             for lo in ("nominal", "Kl x1.2")]
    serial = batch.run_batch(cases, executor="serial", progress=False, worker=evaluate.run_cell)
    pool = batch.run_batch(cases, max_workers=2, progress=False, worker=evaluate.run_cell)
    assert "engage_met" in serial.dtype.names and "t_02_max" not in serial.dtype.names
    assert serial["engage_steps"].dtype == np.int64 and serial["end_error_max_mm"].dtype == np.float64
    _same_table(serial, pool)
    # The default worker is unchanged.
    table = batch.run_batch([dict(repeats=1)], executor="serial", progress=False)
    assert set(batch.METRICS) <= set(table.dtype.names)


def test_a_load_error_reaches_the_plant_only():
    case = dict(valveset=1, plant="realistic", load="Kl x1.2", seed=2, sequence="random 1", controller="IV")
    run = evaluate.simulate_cell(case)
    preset = _core.valveset_model(1)
    assert run.controller.model.Kl == preset.Kl
    assert run.plant.model.Kl == pytest.approx(1.2 * preset.Kl)
    assert (run.plant.x1_noise, run.plant.p_noise, run.plant.seed) == (5e-6, 200.0, 2)
    other = evaluate.load_overrides("other clutch", 1)
    assert other == {"Kl": _core.valveset_model(2).Kl, "Ll": _core.valveset_model(2).Ll}


def test_controllers_of_the_matrix():
    cp = evaluate.controller_for("IV-fine", 2, "truck")
    assert cp.type == cc.ControllerType.ROBUST and not cp.robust.fine and cp.robust.adapt_load
    assert cp.robust.valves.orifice and cp.robust.valves.dead_time > 0  # the datasheet's valves
    ideal = evaluate.controller_for("IV", 1, "paper").robust.valves
    assert not ideal.orifice and ideal.dead_time == 0 and ideal.supply_close_delay == 0
    assert evaluate.controller_for("II", 1, "paper").type == cc.ControllerType.GLOBAL
    with pytest.raises(ValueError, match="ablation"):
        evaluate.controller_for("IV-warp", 1, "paper")
    with pytest.raises(ValueError, match="controller must be"):
        evaluate.controller_for("XII", 1, "paper")


# ---------------------------------------------------------------------------------------------
# Sequences, the matrix, the fill time

@pytest.mark.parametrize("seed", evaluate.RANDOM_SEEDS)
def test_random_sequences(seed):
    steps = evaluate.random_steps(seed)
    assert steps == evaluate.random_steps(seed)
    assert steps[0] == (0.5, 0.0) and steps[-1][0] == evaluate.SEQUENCE_S
    ends = np.array([t for t, _ in steps])
    dwells = np.diff(ends)
    assert np.all(dwells[:-1] >= 0.3 - 1e-9) and np.all(dwells[:-1] <= 1.0 + 1e-9)
    assert 0.3 - 1e-9 <= dwells[-1] <= 1.3 + 1e-9
    x = np.array([r for _, r in steps])
    assert x.min() >= 0 and x.max() <= 20e-3 and np.all(np.abs(np.diff(x)) >= 0.5e-3 - 1e-12)
    assert np.sum((x >= 3e-3) & (x <= 7e-3)) >= 4  # most targets in the engage area
    ref = evaluate.reference(f"random {seed}")
    assert len(ref) == 9000 and not ref.flags.writeable
    assert steps != evaluate.random_steps(seed + 1000)


def test_smooth_sequence_is_an_engagement_ramp():
    ref = evaluate.reference("smooth")
    assert len(ref) == 9000 and ref.max() == pytest.approx(16e-3) and ref[0] == 0.0
    steps = metrics.steps_of(ref)
    # Per pass: 0 -> 16 mm, 16 -> 7, 7 -> 5, 5 -> 4, 4 -> 0 (a step: the ramp and its dwell).
    assert len(steps) == 1 + 2 * 5 and min(b - a for a, b in steps) >= 400
    # The engage-area targets are reached by ramps, not jumps.
    assert np.max(np.abs(np.diff(ref))) < 0.1e-3
    with pytest.raises(ValueError, match="unknown sequence"):
        evaluate.reference("bench")


def test_matrix_definition():
    constant, changing = evaluate.FULL.parts
    assert len(constant) == 2 * 3 * 8 * 3 * 5 * 11 and len(changing) == 2 * 3 * 1 * 3 * 2 * 2
    assert len(evaluate.FULL) == len(evaluate.FULL.cases()) == len(constant) + len(changing)
    keys = {tuple(c.values()) for c in evaluate.FULL.cases()}
    assert len(keys) == len(evaluate.FULL)
    # The load errors of issue 21: x0.75 / x1.25.
    assert {"Kl x0.75", "Kl x1.25", "Ml x0.75", "Ml x1.25", "Ll x0.75", "Ll x1.25"} <= set(evaluate.LOADS)
    # Tuning and evaluation share no sequence and no noise seed.
    tuning = {(c["sequence"], c["seed"]) for c in evaluate.TUNING.cases()}
    assert not {c["sequence"] for c in evaluate.FULL.cases()} & {s for s, _ in tuning}
    assert not set(evaluate.SEEDS) & {s for _, s in tuning}
    assert len(evaluate.with_axes(evaluate.FULL, controllers=("IV",))) == len(constant) // 11 + len(changing) // 2
    assert evaluate.CONTROLLERS[:3] == ("II", "III", "IV")
    assert {f"IV-{a}" for a in evaluate.ABLATIONS} | {"PID", "SMC"} <= set(evaluate.CONTROLLERS)


@pytest.mark.parametrize("valveset", [1, 2])
def test_fill_time(valveset):
    times = {p: evaluate.fill_time(valveset, p) for p in evaluate.PLANTS}
    assert 0.05 < times["paper"] < 0.2
    # Orifice flow and the delays cost a little; the truck's 0.88 supply valve and its tank more.
    assert times["paper"] <= times["realistic"] < times["truck"]
    assert math.isnan(evaluate.fill_time(valveset, "paper", target=24e-3, t_max=0.05))


def test_smallest_moves_reproduce_the_issue_and_show_the_stick():
    # The issue's numbers for one 1 ms command from rest at 5 mm on the realistic plant:
    # +0.60 / -0.27 mm (valveset 1), +0.44 / -0.26 mm (valveset 2); paper about +-0.19 mm.
    for vs, up, down in ((1, 0.60e-3, -0.27e-3), (2, 0.44e-3, -0.26e-3)):
        r = evaluate.smallest_moves(vs, "realistic", 5e-3)
        assert r["up"] == pytest.approx(up, abs=0.01e-3) and r["down"] == pytest.approx(down, abs=0.01e-3)
        assert r["up_pulses"] == r["down_pulses"] == 1
    paper = evaluate.smallest_moves(1, "paper", 5e-3)
    assert paper["up"] == pytest.approx(0.19e-3, abs=0.02e-3) and paper["down"] == pytest.approx(-0.19e-3, abs=0.02e-3)
    # The truck's static friction: a reversal takes several pulses before the piston moves, and
    # the slip then is above 0.1 mm either way.
    truck = evaluate.smallest_moves(1, "truck", 5e-3)
    assert truck["down_pulses"] >= 2
    assert truck["down"] < -0.1e-3 and truck["up"] > 0.1e-3


# ---------------------------------------------------------------------------------------------
# The reduced matrix: the CI gate of controller IV

@pytest.fixture(scope="module")
def reduced():
    t = time.monotonic()
    table = evaluate.run(evaluate.REDUCED, progress=False)
    return table, time.monotonic() - t


def test_reduced_matrix_runs_quickly(reduced):
    table, wall = reduced
    assert len(table) == len(evaluate.REDUCED) and wall < 60
    assert set(table["plant"].tolist()) == set(evaluate.PLANTS)
    assert np.all(table["engage_steps"] > 0)


def test_targets_of_controller_iv_are_measured(reduced):
    # Every target of issue 21 is measured on the reduced matrix (docs/CONTROL.md has the full
    # matrix's); the gate below decides.
    table, _ = reduced
    targets = {t.name: t for t in evaluate.check_targets(table)}
    assert set(targets) == {"pass rate", "pass rate, reachable steps", "worst end error (engage)",
                            "end error <= 0.1 mm (engage steps)", "limit cycle (engage steps)",
                            "openings / 4.5 s (benchmark)", "air vs II (same cell)",
                            "nominal paper plant vs II", "load estimate at a bound", "trips (refused inputs)"}
    for t in targets.values():
        assert t.measured is not None and str(t.measured) != "nan"
    assert "by design, not counted" in targets["nominal paper plant vs II"].measured


def test_the_gate_of_controller_iv_holds_with_its_margins(reduced, capsys):
    """The CI gate: each of IV's targets as a number (not a pass count, which one step's
    micrometre flips) that must hold with the margin evaluate.GATE states. The exact numbers are
    printed (pytest -s, or the failure message)."""
    table, _ = reduced
    rows = evaluate.gate(table)
    report = "\n".join(r.line() for r in rows)
    with capsys.disabled():
        print("\nIV's gate on the reduced matrix:\n" + report)
    assert all(r.passed for r in rows), report


def test_no_worse_than_the_baseline_names_each_worse_metric(reduced):
    table, _ = reduced
    nominal = table[(table["plant"] == "paper") & (table["load"] == "nominal")]
    iv, ii = nominal[nominal["controller"] == "IV"], nominal[nominal["controller"] == "II"]
    assert evaluate._no_worse(ii, ii, "II").met  # nothing is worse than itself
    # A copy of IV's cells with more air and fewer passed steps is worse in exactly those two.
    worse = iv.copy()
    worse["air_per_4s5_g"] *= 2.0
    worse["engage_met"] = 0
    t = evaluate._no_worse(worse, iv, "IV")
    assert not t.met and t.measured.startswith("worse in: pass rate 0.0% vs")
    assert "air / 4.5 s" in t.measured and t.measured.count(";") == 1
    # A metric is named by its heading without the reduction's note: "openings / 4.5 s 40.0 vs".
    more = iv.copy()
    more["openings_per_4s5"] += 40.0
    t = evaluate._no_worse(more, iv, "IV")
    got = re.fullmatch(r"worse in: openings / 4\.5 s (\d+\.\d) vs (\d+\.\d)", t.measured)
    assert got, t.measured   # the heading without "(mean / max)", then both numbers
    assert float(got[1]) - float(got[2]) == pytest.approx(40.0, abs=0.11)
    rate = {c: table["engage_met"][table["controller"] == c].sum() /
               table["engage_steps"][table["controller"] == c].sum() for c in ("II", "IV")}
    assert rate["IV"] > rate["II"]


def test_report_and_json(reduced, tmp_path):
    table, _ = reduced
    text = evaluate.report(table, matrix=evaluate.REDUCED)
    assert "### Per controller" in text and "### Targets of IV" in text and "| IV |" in text
    assert "### Fill time and the 16 mm step" in text
    doc = evaluate.to_json(table)
    json.dumps(doc, allow_nan=False)
    assert len(doc["cells"]) == len(table) and {e["controller"] for e in doc["per_controller"]} == {"II", "IV"}
    iv = next(e for e in doc["per_controller"] if e["controller"] == "IV")
    n, met = (int(table[table["controller"] == "IV"][k].sum()) for k in ("engage_steps", "engage_met"))
    assert iv["pass"] == pytest.approx(met / n)


def test_extreme_cell_is_the_largest_value_and_never_reached_counts_as_largest(reduced):
    table, _ = reduced
    iv = table[(table["controller"] == "IV") & (table["engage_steps"] > 0)]
    row = evaluate.extreme_cell(table, "IV", "end_error_max_mm")
    assert float(row["end_error_max_mm"]) == float(np.nanmax(iv["end_error_max_mm"]))
    never = table.copy()
    k = int(np.flatnonzero((never["controller"] == "IV") & (never["engage_steps"] > 0))[-1])
    never["t02_max_s"][k] = math.nan
    keys = evaluate._CELL_KEYS + ("controller",)
    got = evaluate.extreme_cell(never, "IV", "t02_max_s")
    assert tuple(got[c].item() for c in keys) == tuple(never[k][c].item() for c in keys)
    assert evaluate.extreme_cell(table, "nobody", "end_error_max_mm") is None


def test_cli_evaluate(capsys, caplog, tmp_path):
    md, js, figs = tmp_path / "eval.md", tmp_path / "eval.json", tmp_path / "figs"
    rc, out, err = _cli(capsys, "evaluate", "--reduced", "--controller", "IV", "--executor", "serial",
                        "--markdown", str(md), "--json", str(js), "--plot-dir", str(figs))
    assert rc == 0 and out == "" and err.startswith("clutchctl evaluate: ") and "cells in" in err
    # A diagnostic, through logging (-q hides it).
    assert [r.name for r in caplog.records if "cells in" in r.getMessage()] == ["clutchctl.evaluate"]
    text = md.read_text()
    assert "![pass-rate heat map](figs/pass_rate_heatmap.png)" in text
    assert (figs / "pass_rate_heatmap.png").stat().st_size > 0 and (figs / "worst_IV.png").exists()
    # The worst columns' own cells: the largest end error, and the largest limit cycle where
    # that is another cell.
    cells = [c for c in json.loads(js.read_text())["cells"] if c["engage_steps"] > 0]
    def top(col):
        c = max(cells, key=lambda c: math.inf if c[col] is None or c[col] != c[col] else c[col])
        return tuple(c[k] for k in ("valveset", "plant", "load", "seed", "sequence"))
    assert (figs / "worst_IV_end.png").stat().st_size > 0 and "(figs/worst_IV_end.png)" in text
    other = top("end_error_max_mm") != top("limit_cycle_engage_mm")
    assert (figs / "worst_IV_cycle.png").exists() == other == ("(figs/worst_IV_cycle.png)" in text)
    assert len(json.loads(js.read_text())["cells"]) == len(evaluate.REDUCED) // 2
    rc, _, err = _cli(capsys, "evaluate", "--reduced", "--controller", "IV-warp")
    assert rc == 2 and "ablation" in err


def test_cli_evaluate_in_parts_and_from_json(capsys, tmp_path, reduced):
    # The reduced matrix's parts: the constant part's IV cells from the fixture's table, the
    # changing part (the supply sag) run here; then both reported together from their JSON.
    table, _ = reduced
    part0, part1 = tmp_path / "part0.json", tmp_path / "part1.json"
    constant = table[~np.isin(table["sequence"], list(evaluate.parts_of(evaluate.REDUCED)[1].sequences))]
    part0.write_text(json.dumps(evaluate.to_json(constant[constant["controller"] == "IV"])))
    rc, _, err = _cli(capsys, "evaluate", "--reduced", "--part", "1", "--controller", "IV", "--executor", "serial",
                      "--json", str(part1), "--markdown", str(tmp_path / "p1.md"))
    assert rc == 0, err
    md = tmp_path / "both.md"
    rc, _, err = _cli(capsys, "evaluate", "--reduced", "--controller", "IV", "--from-json", str(part0), str(part1),
                      "--markdown", str(md))
    assert rc == 0, err
    text = md.read_text()
    assert "Matrix: 30 cells, in 2 parts" in text and "Reported from saved runs" in text and "| sag 1 | IV |" in text
    both = evaluate.table_from_json([json.loads(part0.read_text()), json.loads(part1.read_text())])
    iv = table[table["controller"] == "IV"]
    for name in ("engage_met", "engage_steps", "trips", "at_bound", "end_error_max_mm"):
        np.testing.assert_array_equal(both[name], iv[name], err_msg=name)
    rc, _, err = _cli(capsys, "evaluate", "--reduced", "--controller", "IV", "--from-json", str(part1))
    assert rc == 2 and "the files hold 6 cells, the matrix 30" in err
    rc, _, err = _cli(capsys, "evaluate", "--reduced", "--part", "2")
    assert rc == 2 and "0 to 1" in err


def test_dask_executor_gives_the_same_table():
    import distributed  # a test dependency: a missing one fails here, it is not skipped
    del distributed
    small = evaluate.Matrix(plants=("truck",), loads=("nominal",), seeds=(1,), sequences=("benchmark",),
                            controllers=("II", "IV"), valvesets=(1,))
    a = evaluate.run(small, executor="dask", max_workers=1, progress=False)
    b = evaluate.run(small, executor="serial", progress=False)
    _same_table(a, b)


# ---------------------------------------------------------------------------------------------
# A clutch that changes during a run (issue 21, part 3)

def test_changing_sequences_and_their_schedules():
    assert [t for t, _ in evaluate.changes("wear 1")] == [0.0, evaluate.WEAR_S]
    assert evaluate.changes("wear 1")[1][1] == {"Kl": 0.75, "Ll": 1.15, "supply_capacity": 0.8,
                                                 "exhaust_capacity": 0.8, "close_delay": 1.4}
    assert [c["supply_max"] for _, c in evaluate.changes("sag 1")] == [9.5e5, 9.5e5, 7e5, 7e5, 9.5e5]
    assert evaluate.changes("random 1") == [] and not evaluate.is_changing("smooth")
    wear, sag = evaluate.reference("wear 1"), evaluate.reference("sag 1")
    assert len(wear) == 1_200_000 and len(sag) == 120_000
    # The long sequences are the random ones of the same seed, only longer.
    steps = evaluate.random_steps(1, evaluate.SAG_S)
    assert steps[:5] == evaluate.random_steps(1)[:5] and steps[-1][0] == evaluate.SAG_S
    np.testing.assert_array_equal(evaluate.reference("sag 1"), cc.sequences.from_steps(steps))
    with pytest.raises(ValueError, match="unknown sequence"):
        evaluate.reference("wear x")


def test_a_changing_cell_reaches_the_plant_and_is_reproducible():
    ref = evaluate.reference("sag 1")[:60_000]
    knots = evaluate.changes("sag 1")
    a = cc.simulate(ref, "IV", 1, plant="truck", changes=knots, signals=("x1", "ps"))
    b = cc.simulate(ref, "IV", 1, plant="truck", changes=knots, signals=("x1", "ps"))
    np.testing.assert_array_equal(a.x1, b.x1)
    # The change of t_k is applied as period k starts: the sample logged at t_k shows the last
    # period's supply.
    assert a.ps[:20_001].max() <= 9.5e5 and a.ps[50_001:].max() <= 7e5
    assert a.ps[55_000] == pytest.approx(7e5)
    none = cc.simulate(ref, "IV", 1, plant="truck", signals=("x1", "ps"))
    assert none.ps[55_000] > 7.5e5 and not np.array_equal(none.x1, a.x1)
    # The identity schedule is no schedule, bit for bit.
    same = cc.simulate(ref[:9000], "IV", 2, plant="realistic", changes=[(0.0, {}), (5.0, {})], signals=("x1",))
    np.testing.assert_array_equal(same.x1, cc.simulate(ref[:9000], "IV", 2, plant="realistic", signals=("x1",)).x1)
    with pytest.raises(ValueError, match="times must increase"):
        cc.simulate(ref[:100], "IV", 1, changes=[(1.0, {}), (0.5, {})])
    with pytest.raises(TypeError):
        cc.simulate(ref[:100], "IV", 1, changes=[(0.0, {"Kx": 2.0})])
    # A step's reach bound is the plant's at that time: a 7 bar supply reaches slower.
    knots = cc.sim.change_knots(evaluate.changes("sag 1"))
    assert _core.change_at(knots, 60.0).supply_max == 7e5 and _core.change_at(knots, 10.0).supply_max == 9.5e5


def test_ablations_are_the_registrys_flagged_switches():
    """ABLATIONS is read from the C++ registry (FieldInfo::kAblation on RobustParams), not kept
    by hand: every flagged field is a bool that is on in the preset, and only those."""
    fields = {f["name"]: f for f in _core.RobustParams.fields()}
    assert evaluate.ABLATIONS == tuple(n for n, f in fields.items() if f["ablation"])
    assert set(evaluate.ABLATIONS) >= {"adapt_load", "fine", "learn_moving"}
    assert all(fields[a]["kind"] == "bool" and getattr(_core.RobustParams(), a) for a in evaluate.ABLATIONS)
    assert not fields["stick_seen"]["ablation"]  # a bool, but a rule, not a part to switch off


def test_missed_targets_name_their_cells_and_what_was_measured(reduced):
    """check_targets on a copy of the reduced table where IV misses some targets in one cell
    each (mutation survivors: the flags, the targets' texts, the cells of a miss, the benchmark
    filter)."""
    from clutchctl.evaluate.table import worst_of
    from clutchctl.evaluate.targets import cell_label
    t = reduced[0].copy()
    iv = t["controller"] == "IV"
    # First every target met, then one miss each.
    t["engage_met"][iv] = t["engage_steps"][iv]
    if "engage_met_feasible" in t.dtype.names:
        t["engage_met_feasible"][iv] = t["engage_feasible"][iv]
    t["engage_end_fine"][iv] = t["engage_steps"][iv]
    t["at_bound"][iv] = 0
    t["trips"][iv] = 0
    for col, v in (("limit_cycle_engage_mm", 0.0), ("end_error_max_mm", 0.0), ("openings_per_4s5", 10.0),
                   ("air_per_4s5_g", 0.0)):
        t[col][iv] = v
    assert all(x.met for x in evaluate.check_targets(t) if not x.name.startswith("nominal"))
    first = int(np.flatnonzero(iv & (t["engage_steps"] > 0))[0])
    t["engage_met"][first] = t["engage_steps"][first] - 1
    t["limit_cycle_engage_mm"][first] = 0.25
    bench = int(np.flatnonzero(iv & (t["sequence"] == "benchmark"))[0])
    t["openings_per_4s5"][bench] = 31.0
    t["air_per_4s5_g"][bench] = 1e3
    t["at_bound"][first] = 1
    t["trips"][bench] = 2
    got = {x.name: x for x in evaluate.check_targets(t)}
    ab, tr = got["load estimate at a bound"], got["trips (refused inputs)"]
    assert (ab.met, ab.target, ab.cells) == (False, "in no cell", [cell_label(t[first])])
    assert (tr.met, tr.target, tr.cells) == (False, "none", [cell_label(t[bench])])
    assert tr.measured.startswith("2 periods in 1/")
    n, m = int(t["engage_steps"][iv].sum()), int(t["engage_met"][iv].sum())
    assert got["pass rate"].met is False and got["pass rate"].target == "100 %"
    assert got["pass rate"].measured == f"{m}/{n} ({m / n:.1%})"
    assert got["pass rate"].cells == [cell_label(t[first])]
    from clutchctl.evaluate.targets import END_ERROR_MAX_MM
    assert got["worst end error (engage)"].target == f"<= {END_ERROR_MAX_MM} mm" and END_ERROR_MAX_MM == 0.2
    lc = got["limit cycle (engage steps)"]
    assert (lc.met, lc.measured, lc.cells) == (False, "0.250 mm", [cell_label(t[first])])
    op = got["openings / 4.5 s (benchmark)"]
    assert (op.met, op.measured, op.cells) == (False, "31.0", [cell_label(t[bench])])
    air = got["air vs II (same cell)"]
    assert air.met is False and air.cells == [cell_label(t[bench])]
    # The fill times: per (valveset, plant), IV's worst t_02 over its nominal benchmark cells.
    ft = evaluate.fill_times(t)
    assert ft
    for e in ft:
        rows = t[iv & (t["sequence"] == "benchmark") & (t["valveset"] == e["valveset"]) & (t["plant"] == e["plant"])]
        nominal = rows[rows["load"] == "nominal"]
        assert nominal.size and e["t02_nominal_s"] == worst_of(nominal["t02_16mm_s"])
        assert e["t02_all_s"] == worst_of(rows["t02_16mm_s"])


def test_a_gate_row_states_its_numbers_kind_and_target():
    from clutchctl.evaluate.targets import GateRow
    row = GateRow("worst end error", "mm", 0.1, 0.2, 0.05, target="< 0.2 mm")
    assert row.line() == ("worst end error: 0.1 mm <= 0.2 mm with margin 0.05 mm (spare 0.1; target, "
                          "target < 0.2 mm): ok")
    low = GateRow("share", "", 0.96, 0.97, 0.005, at_least=True, kind="regression bound")
    assert low.line() == "share: 0.96  >= 0.97  with margin 0.005  (spare -0.01; regression bound): FAIL"


def test_one_engage_step_is_all_of_the_shares(reduced):
    """A table whose IV has a single engage-area step: the pass rates and the fine share are of
    that one step, 100 % (mutation survivors divided by max(n, 2), which only a table of one step
    tells apart)."""
    t = reduced[0].copy()
    iv = np.flatnonzero(t["controller"] == "IV")
    keep = np.ones(len(t), bool)
    keep[iv[1:]] = False
    t = t[keep]
    one = int(np.flatnonzero(t["controller"] == "IV")[0])
    for col in ("engage_steps", "engage_met", "engage_end_fine", "engage_feasible", "engage_met_feasible"):
        t[col][one] = 1
    got = {x.name: x for x in evaluate.check_targets(t)}
    assert got["pass rate"].measured == "1/1 (100.0%)"
    assert got["pass rate, reachable steps"].measured.startswith("1/1 (100.0%); 0 steps cannot be reached")
    assert got["end error <= 0.1 mm (engage steps)"].measured == "1/1 (100.00%)"
    v = evaluate.targets._gate_values(t, "IV", "II")
    assert v["end_fine_share"] == 1.0


def test_the_gate_reads_the_benchmarks_openings_and_the_nominal_paper_cells(reduced):
    """The gate's openings are the worst of IV's benchmark cells, and the no-worse target
    compares the nominal cells of the paper plant only (mutation survivors read no benchmark
    cell, and every plant but the paper one)."""
    table = reduced[0]
    iv = table[(table["controller"] == "IV") & (table["sequence"] == "benchmark")]
    assert iv.size and evaluate.targets._gate_values(table, "IV", "II")["openings"] == float(np.max(iv["openings_per_4s5"]))
    names = {x.name for x in evaluate.check_targets(table[table["plant"] != "paper"])}
    assert "nominal paper plant vs II" not in names and "pass rate" in names
    # IV's nominal paper cells made worse in air only: the target names air, whatever the other plants do.
    t = table.copy()
    paper_iv = (t["controller"] == "IV") & (t["plant"] == "paper") & (t["load"] == "nominal")
    t["air_per_4s5_g"][paper_iv] *= 3.0
    t["air_per_4s5_g"][(t["controller"] == "IV") & (t["plant"] != "paper")] = 0.0
    nominal = {x.name: x for x in evaluate.check_targets(t)}["nominal paper plant vs II"]
    assert not nominal.met and "air / 4.5 s" in nominal.measured


def test_the_no_worse_target_states_its_exempt_columns_with_both_values(reduced):
    from clutchctl.evaluate.table import COLUMNS, format_value, reduce_column
    table = reduced[0]
    nominal = table[(table["plant"] == "paper") & (table["load"] == "nominal")]
    iv, ii = nominal[nominal["controller"] == "IV"], nominal[nominal["controller"] == "II"]
    plain = evaluate._no_worse(iv, iv, "II")
    assert plain.target == "no metric worse than II's" and plain.measured == f"none of {len(COLUMNS)} worse"
    col, heading, how, fmt = COLUMNS[0]
    how = "mean" if how == "meanmax" else how
    t = evaluate._no_worse(iv, ii, "II", exempt=(col,))
    assert t.target == "no metric worse than II's but the fine pair's overshoot"
    name = heading.replace(" (mean / max)", "").replace(" (mean)", "")
    assert (f"{name} {format_value(reduce_column(iv, col, how), fmt)} vs "
            f"{format_value(reduce_column(ii, col, how), fmt)} (by design, not counted)") in t.measured


# --- the gate's values and the no-worse target on hand-made tables (mutation round 7) ---------

_FIELDS = [("controller", "U8"), ("valveset", "i8"), ("plant", "U12"), ("load", "U12"), ("seed", "i8"),
           ("sequence", "U16"), ("engage_steps", "i8"), ("engage_met", "i8"), ("engage_end_fine", "i8"),
           ("at_bound", "i8"), ("trips", "i8")] + [(c, "f8") for c in (
    "air_per_4s5_g", "end_error_reachable_max_mm", "t02_reachable_max_s", "lag_reachable_max_s",
    "limit_cycle_engage_mm", "openings_per_4s5", "end_error_max_mm", "end_error_median_mm", "t02_max_s",
    "overshoot_max_mm", "limit_cycle_max_mm", "t02_16mm_s", "t04_16mm_s")] + [
    ("engage_feasible", "i8"), ("engage_met_feasible", "i8")]


def _table(*rows):
    """A structured table of the evaluation's columns from dicts (absent fields 0)."""
    t = np.zeros(len(rows), dtype=_FIELDS)
    for i, r in enumerate(rows):
        for k, v in r.items():
            t[k][i] = v
    return t


def _cell(controller, vs, plant, seq, **kw):
    return dict(controller=controller, valveset=vs, plant=plant, load="nominal", seed=1, sequence=seq, **kw)


def _gate_table(end_b=0.12):
    """IV: A (benchmark, 4 engage steps), B (6 steps), C (benchmark, no engage step: its
    engage columns are not read), D (1 step, no II cell beside it: no air ratio); II beside
    A, B and C."""
    return _table(
        _cell("IV", 1, "paper", "benchmark", engage_steps=4, engage_met=4, engage_end_fine=3, air_per_4s5_g=2.0,
              end_error_reachable_max_mm=0.10, lag_reachable_max_s=0.02, limit_cycle_engage_mm=0.3, openings_per_4s5=20),
        _cell("IV", 1, "truck", "random 1", engage_steps=6, engage_met=5, engage_end_fine=5, air_per_4s5_g=3.0,
              end_error_reachable_max_mm=end_b, lag_reachable_max_s=0.04, limit_cycle_engage_mm=0.5, openings_per_4s5=40,
              at_bound=1, trips=2),
        _cell("IV", 2, "paper", "benchmark", air_per_4s5_g=1.0, end_error_reachable_max_mm=9.0,
              lag_reachable_max_s=9.0, limit_cycle_engage_mm=9.0, openings_per_4s5=25),
        _cell("IV", 2, "truck", "random 2", engage_steps=1, engage_met=1, engage_end_fine=1, air_per_4s5_g=100.0,
              end_error_reachable_max_mm=0.15, lag_reachable_max_s=0.05, limit_cycle_engage_mm=0.2),
        _cell("II", 1, "paper", "benchmark", engage_steps=4, engage_met=2, air_per_4s5_g=2.5),
        _cell("II", 1, "truck", "random 1", engage_steps=6, engage_met=3, air_per_4s5_g=2.0),
        _cell("II", 2, "paper", "benchmark", air_per_4s5_g=1.0))


def test_the_gate_values_of_a_hand_made_table():
    """Each gate value worked out by hand: worst over IV's cells that have engage-area steps
    (a cell with one such step counts, one with none does not), shares over IV's 11 steps, the
    openings of IV's benchmark cells, IV's air over II's in the same cell (a cell without II's
    not counted), and a never-reached step (nan) as infinitely bad."""
    v = evaluate.targets._gate_values(_gate_table(), "IV", "II")
    assert v == {
        "end_reachable": 0.15, "lag_reachable": 0.05, "end_fine_share": 9 / 11, "limit_cycle": 0.5,
        "openings": 25.0, "air_ratio": 1.5, "at_bound": 1.0, "trips": 2.0,
        "pass_over_ii": 10 / 11 - 5 / 10}
    assert evaluate.targets._gate_values(_gate_table(end_b=math.nan), "IV", "II")["end_reachable"] == math.inf


def test_the_gate_values_of_a_table_with_nothing_to_judge():
    """No engage-area step, no benchmark cell, no II cell beside IV's: every worst value and the
    air ratio are 0 (nothing measured is nothing over a limit); II's one step, met, makes IV's
    pass rate 1 below II's."""
    t = _table(_cell("IV", 1, "paper", "random 1", air_per_4s5_g=2.0),
               _cell("II", 2, "paper", "random 1", engage_steps=1, engage_met=1, air_per_4s5_g=2.0))
    v = evaluate.targets._gate_values(t, "IV", "II")
    assert v == {"end_reachable": 0.0, "lag_reachable": 0.0, "end_fine_share": 0.0, "limit_cycle": 0.0,
                 "openings": 0.0, "air_ratio": 0.0, "at_bound": 0.0, "trips": 0.0, "pass_over_ii": -1.0}


def test_the_gate_rows_carry_the_spec_and_the_measured_value():
    """gate() gives one row per entry of GATE: its name, unit, limit, margin, direction, kind and
    target as written there, measured from the table against the baseline named."""
    table = _gate_table()
    v = evaluate.targets._gate_values(table, "IV", "II")
    rows = evaluate.targets.gate(table)
    assert [(r.name, r.unit, r.measured, r.limit, r.margin, r.at_least, r.kind, r.target) for r in rows] == [
        (name, unit, v[key], limit, margin, at_least, kind, target)
        for key, name, unit, limit, margin, at_least, kind, target in evaluate.targets.GATE]
    air = {r.name: r for r in rows}["air against II's in the same cell, worst cell"]
    assert air.measured == 1.5 and not air.passed


def _no_worse_rows(**kw):
    base = dict(engage_steps=2, engage_met=2, end_error_max_mm=0.10, end_error_median_mm=0.05, t02_max_s=0.05,
                overshoot_max_mm=0.30, limit_cycle_engage_mm=0.10, limit_cycle_max_mm=0.20, openings_per_4s5=8.0,
                air_per_4s5_g=2.5)
    return _table(_cell("X", 1, "paper", "benchmark", **dict(base, **kw)))


def test_the_no_worse_target_names_each_worse_column_and_the_exempt_one():
    """The measured text as it reads: the worse columns with both values, the exempt column
    shown but not counted, the heading without its '(mean)' or '(mean / max)'."""
    no_worse = evaluate.targets._no_worse
    ii = _no_worse_rows()
    t = no_worse(_no_worse_rows(overshoot_max_mm=0.50, openings_per_4s5=10.0, air_per_4s5_g=3.0), ii, "II")
    assert (t.name, t.target, t.met) == ("nominal paper plant vs II", "no metric worse than II's", False)
    assert t.measured == ("worse in: max overshoot [mm] 0.50 vs 0.30; openings / 4.5 s 10.0 vs 8.0; "
                          "air / 4.5 s [g] 3.00 vs 2.50")
    t = no_worse(_no_worse_rows(overshoot_max_mm=0.50, openings_per_4s5=10.0), ii, "II", exempt=("overshoot_max_mm",))
    assert t.target == "no metric worse than II's but the fine pair's overshoot" and not t.met
    assert t.measured == "worse in: openings / 4.5 s 10.0 vs 8.0; max overshoot [mm] 0.50 vs 0.30 (by design, not counted)"
    t = no_worse(_no_worse_rows(overshoot_max_mm=0.50), ii, "II", exempt=("overshoot_max_mm",))
    assert t.met and t.measured == "none of 8 worse; max overshoot [mm] 0.50 vs 0.30 (by design, not counted)"
    assert no_worse(ii, ii, "II").measured == "none of 9 worse"


def test_fill_times_group_the_benchmark_cells_by_valveset_and_plant():
    """One entry per (valveset, plant) that has IV benchmark cells, in the table's order, each
    with its own plant's fill time: a group of one cell counts, a combination without cells is
    skipped and the next plant still read; t_02 worst over the nominal cells and over all loads
    (a cell that never got there: inf); II's and other sequences' cells are not read."""
    t = _table(
        _cell("IV", 1, "paper", "benchmark", t02_16mm_s=0.20, t04_16mm_s=0.15),
        dict(_cell("IV", 1, "paper", "benchmark", t02_16mm_s=math.nan, t04_16mm_s=0.18), load="Kl x0.75"),
        _cell("IV", 2, "truck", "benchmark", t02_16mm_s=0.25, t04_16mm_s=0.21),
        _cell("IV", 1, "realistic", "benchmark", t02_16mm_s=0.30, t04_16mm_s=0.28),
        _cell("IV", 1, "truck", "random 1", t02_16mm_s=9.0, t04_16mm_s=9.0),
        _cell("II", 2, "paper", "benchmark", t02_16mm_s=9.0, t04_16mm_s=9.0))
    got = evaluate.targets.fill_times(t)
    fill = evaluate.fill_time
    assert got == [
        {"valveset": 1, "plant": "paper", "fill_s": fill(1, "paper"), "t02_nominal_s": 0.20, "t02_all_s": math.inf,
         "t04_all_s": 0.18},
        {"valveset": 1, "plant": "realistic", "fill_s": fill(1, "realistic"), "t02_nominal_s": 0.30,
         "t02_all_s": 0.30, "t04_all_s": 0.28},
        {"valveset": 2, "plant": "truck", "fill_s": fill(2, "truck"), "t02_nominal_s": 0.25, "t02_all_s": 0.25,
         "t04_all_s": 0.21}]
    assert fill(2, "truck") != fill(2, "paper")      # so the plant's own fill time is what is read


def _targets_table():
    """IV and II on the same 14 cells. IV: r0 the paper benchmark (all 4 steps met), r1 a truck
    cell that misses (2 of 3 met, 1 of 2 reachable, end error exactly 0.2 mm, limit cycle 0.25 mm,
    1.5x II's air, at a bound, 3 trips), r2 a paper cell with no engage-area step (its 9 mm are
    not read), r3 a one-step benchmark cell with 31 openings, r4-r13 ten cells at a bound."""
    common = dict(end_error_median_mm=0.05, t02_max_s=0.05, overshoot_max_mm=0.5, limit_cycle_max_mm=0.1)
    iv = [_cell("IV", 1, "paper", "benchmark", engage_steps=4, engage_met=4, engage_feasible=4, engage_met_feasible=4,
                engage_end_fine=4, end_error_max_mm=0.10, limit_cycle_engage_mm=0.10, openings_per_4s5=20,
                air_per_4s5_g=2.0, **common),
          _cell("IV", 1, "truck", "random 1", engage_steps=3, engage_met=2, engage_feasible=2, engage_met_feasible=1,
                engage_end_fine=1, end_error_max_mm=0.2, limit_cycle_engage_mm=0.25, openings_per_4s5=40,
                air_per_4s5_g=3.0, at_bound=1, trips=3, **common),
          _cell("IV", 2, "paper", "random 2", end_error_max_mm=9.0, limit_cycle_engage_mm=9.0, air_per_4s5_g=1.0, **common),
          _cell("IV", 2, "truck", "benchmark", engage_steps=1, engage_met=1, engage_feasible=1, engage_met_feasible=1,
                engage_end_fine=1, end_error_max_mm=0.15, limit_cycle_engage_mm=0.05, openings_per_4s5=31,
                air_per_4s5_g=1.0, **common)]
    iv += [_cell("IV", 1, "realistic", f"random {k}", air_per_4s5_g=1.0, at_bound=1) for k in range(3, 13)]
    ii = [dict(r, controller="II", air_per_4s5_g=a, at_bound=0, trips=0, overshoot_max_mm=0.3)
          for r, a in zip(iv, [2.5, 2.0] + [1.0] * 12)]
    return _table(*iv, *ii)


def test_check_targets_on_a_hand_made_table():
    """Every target's name, requirement, measured text, verdict and missed cells worked out by
    hand: an end error exactly at the 0.2 mm limit meets it; the cells list stops at 10."""
    t = _targets_table()
    label = evaluate.targets.cell_label
    iv = t[t["controller"] == "IV"]
    r1 = [label(iv[1])]
    T = evaluate.targets.Target
    # r0 and r2 against II's: IV uses less air, overshoots more (by design, not counted)
    nominal = T("nominal paper plant vs II", "no metric worse than II's but the fine pair's overshoot",
                "none of 8 worse; max overshoot [mm] 0.50 vs 0.30 (by design, not counted)", True, [])
    assert evaluate.check_targets(t) == [
        T("pass rate", "100 %", "7/8 (87.5%)", False, r1),
        T("pass rate, reachable steps", "100 %",
          "6/7 (85.7%); 1 steps cannot be reached in 0.1 s with the valve held open", False, r1),
        T("worst end error (engage)", "<= 0.2 mm", "0.200 mm", True, []),
        T("end error <= 0.1 mm (engage steps)", ">= 99% of the steps", "6/8 (75.00%)", False, r1),
        T("limit cycle (engage steps)", "<= 0.2 mm", "0.250 mm", False, r1),
        T("openings / 4.5 s (benchmark)", "<= 30", "31.0", False, [label(iv[3])]),
        T("air vs II (same cell)", "<= II's", "worst 1.50x II's; above in 1/14 cells", False, r1),
        nominal,
        T("load estimate at a bound", "in no cell", "11/14 cells", False, [label(iv[k]) for k in [1] + list(range(4, 13))]),
        T("trips (refused inputs)", "none", "3 periods in 1/14 cells", False, r1)]


def test_check_targets_at_their_edges():
    """No engage-area step: the worst values are 0 mm, met; exactly 99 % of the steps within
    0.1 mm meets that target; a table without the controller is refused by name."""
    t = _table(_cell("IV", 1, "truck", "random 1", air_per_4s5_g=1.0, end_error_max_mm=9.0),
               _cell("II", 1, "truck", "random 1", air_per_4s5_g=1.0))
    got = {x.name: x for x in evaluate.check_targets(t)}
    assert (got["worst end error (engage)"].measured, got["worst end error (engage)"].met) == ("0.000 mm", True)
    assert (got["limit cycle (engage steps)"].measured, got["limit cycle (engage steps)"].met) == ("0.000 mm", True)
    t = _table(_cell("IV", 1, "truck", "random 1", engage_steps=100, engage_met=100, engage_end_fine=99,
                     engage_feasible=100, engage_met_feasible=100, air_per_4s5_g=1.0),
               _cell("II", 1, "truck", "random 1", air_per_4s5_g=1.0))
    fine = {x.name: x for x in evaluate.check_targets(t)}["end error <= 0.1 mm (engage steps)"]
    assert (fine.measured, fine.met) == ("99/100 (99.00%)", True)
    with pytest.raises(ValueError) as info:
        evaluate.check_targets(t, "IV-x")
    assert str(info.value) == "no IV-x cells in the table"
    # Exactly 30 openings, air exactly II's x (1 + 1e-9), one trip: the first two within their
    # targets, the trip not.
    t = _table(_cell("IV", 1, "truck", "benchmark", openings_per_4s5=30.0, air_per_4s5_g=2.0 * (1.0 + 1e-9), trips=1),
               _cell("II", 1, "truck", "benchmark", air_per_4s5_g=2.0))
    got = {x.name: x for x in evaluate.check_targets(t)}
    assert (got["openings / 4.5 s (benchmark)"].met, got["openings / 4.5 s (benchmark)"].cells) == (True, [])
    assert (got["air vs II (same cell)"].met, got["air vs II (same cell)"].cells) == (True, [])
    assert got["trips (refused inputs)"].measured == "1 periods in 1/1 cells" and not got["trips (refused inputs)"].met
    # A cell of one engage-area step holds the worst end error: it counts.
    t = _table(_cell("IV", 1, "truck", "random 1", engage_steps=5, engage_met=5, end_error_max_mm=0.1),
               _cell("IV", 1, "truck", "random 2", engage_steps=1, engage_met=0, end_error_max_mm=0.3),
               _cell("II", 1, "truck", "random 1", air_per_4s5_g=1.0), _cell("II", 1, "truck", "random 2", air_per_4s5_g=1.0))
    worst = {x.name: x for x in evaluate.check_targets(t)}["worst end error (engage)"]
    assert (worst.measured, worst.met, len(worst.cells)) == ("0.300 mm", False, 1)
    # The nominal paper plant is compared on its constant sequences: a changing clutch's cell
    # ('wear 1'), where IV uses more air than II, is not among them.
    t = _table(_cell("IV", 1, "paper", "benchmark", air_per_4s5_g=1.0), _cell("II", 1, "paper", "benchmark", air_per_4s5_g=1.0),
               _cell("IV", 1, "paper", "wear 1", air_per_4s5_g=1.0), _cell("II", 1, "paper", "wear 1", air_per_4s5_g=0.5))
    nominal = {x.name: x for x in evaluate.check_targets(t)}["nominal paper plant vs II"]
    assert nominal.met and nominal.measured.startswith("none of 8 worse")
    # A cell where II used no air (a sequence that never moves): IV using none is as much, any
    # air is infinitely more (no ZeroDivisionError).
    t = _table(_cell("IV", 1, "truck", "random 1"), _cell("II", 1, "truck", "random 1"),
               _cell("IV", 1, "truck", "random 2", air_per_4s5_g=0.5), _cell("II", 1, "truck", "random 2"))
    air = {x.name: x for x in evaluate.check_targets(t)}["air vs II (same cell)"]
    assert (air.measured, air.met, len(air.cells)) == ("worst infx II's; above in 1/2 cells", False, 1)
    assert evaluate.targets._gate_values(t, "IV", "II")["air_ratio"] == math.inf
    # Without the baseline's cells neither the air nor the nominal plant is compared.
    alone = evaluate.check_targets(_table(_cell("IV", 1, "paper", "benchmark", engage_steps=1, engage_met=1)))
    assert [x.name for x in alone] == ["pass rate", "pass rate, reachable steps", "worst end error (engage)",
                                       "end error <= 0.1 mm (engage steps)", "limit cycle (engage steps)",
                                       "openings / 4.5 s (benchmark)", "load estimate at a bound", "trips (refused inputs)"]
