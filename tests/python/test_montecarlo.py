"""clutchctl.montecarlo: a small Monte Carlo of the benchmark is the same table on every executor
for one seed, its summary is the table's statistics, and the files carry the units."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import clutchctl
from clutchctl import batch, cli, metrics, montecarlo

RUNS = 40


@pytest.fixture(scope="module")
def serial():
    return montecarlo.run(RUNS, seed=11, executor="serial", progress=False)


def assert_same(a, b):
    """Every column but the runs' own wall times equal (nan equal to nan)."""
    assert a.dtype == b.dtype
    for name in a.dtype.names:
        if name != "wall_s":
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_same_seed_same_table_on_serial_process_pool_and_dask(serial):
    pooled = montecarlo.run(RUNS, seed=11, executor="process", max_workers=2, chunksize=7, progress=False)
    dask = montecarlo.run(RUNS, seed=11, executor="dask", max_workers=2, progress=False)
    assert_same(serial, pooled)
    assert_same(serial, dask)
    other = montecarlo.run(4, seed=12, executor="serial", progress=False)
    assert not np.array_equal(other["plant.Kl"], serial["plant.Kl"][:4])


def test_the_draws_follow_the_stated_distributions(serial):
    pp = clutchctl.plant_params(1, plant="realistic")
    d = montecarlo.distributions(1, "realistic")
    assert set(d) == {"plant.Kl", "plant.Ml", "plant.Ll", "x1_noise", "p_noise", "umax_supply", "umax_exhaust",
                      "supply_open_delay", "supply_close_delay", "exhaust_open_delay", "exhaust_close_delay"}
    assert d["plant.Kl"] == ("normal", pp.model.Kl, 0.05 * pp.model.Kl)
    assert np.all((serial["x1_noise"] >= 0) & (serial["x1_noise"] < 10e-6))
    lo, hi = 0.5 * pp.supply_close_delay, 1.5 * pp.supply_close_delay
    assert np.all((serial["supply_close_delay"] >= lo) & (serial["supply_close_delay"] < hi))
    assert abs(np.mean(serial["plant.Kl"]) - pp.model.Kl) < 4 * 0.05 * pp.model.Kl / math.sqrt(RUNS)
    assert len(set(serial["seed"])) == RUNS
    # The paper plant has no valve delays to scatter.
    assert "supply_open_delay" not in montecarlo.distributions(1, "paper")


def test_plant_prefix_reaches_the_plant_only():
    short = dict(reference=[(0.1, 0.0), (0.5, 5e-3)], plant="realistic")
    both, plant_only, nominal = (batch.run_case(dict(short, **kw)) for kw in
                                 ({"Kl": 4600.0}, {"plant.Kl": 4600.0}, {}))
    assert plant_only["air_supplied_g"] != nominal["air_supplied_g"]
    assert plant_only["air_supplied_g"] != both["air_supplied_g"]  # the controller kept its Kl


def test_summary_is_the_tables_statistics(serial):
    s = montecarlo.summarize(serial)
    assert s["runs"] == RUNS and s["failed"] == 0
    v = serial["engage_end_error_mm_max"]
    fin = v[np.isfinite(v)]
    st = s["metrics"]["engage_end_error_mm_max"]
    assert st["unit"] == "mm" and st["never"] == RUNS - fin.size
    assert st["mean"] == pytest.approx(fin.mean(), rel=1e-12)
    assert st["p95"] == pytest.approx(np.quantile(fin, 0.95), rel=1e-12)
    assert (st["min"], st["max"]) == (fin.min(), fin.max())
    t = serial["engage_t_02_max"]
    assert s["metrics"]["engage_t_02_max"]["never"] == int(np.count_nonzero(np.isnan(t)))
    r = s["requirement"]
    met = int(np.count_nonzero(serial["engage_met"] == serial["engage_steps"]))
    assert r["runs_with_engage_steps"] == RUNS and r["runs_met"] == met
    assert r["engage_steps"] == int(serial["engage_steps"].sum())
    lo, hi = r["fraction_met_95ci"]
    assert lo <= r["fraction_met"] <= hi
    # A known Wilson interval: 8 of 10, 95 %.
    assert montecarlo._wilson(8, 10) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    # The engage metrics are the worst engage step's, as run_metrics says for one run.
    row = serial[0]
    case = {k: row[k].item() for k in ("valveset", "controller", "plant", "reference", "repeats", "plant.Kl",
                                       "plant.Ml", "plant.Ll", "x1_noise", "p_noise", "umax_supply",
                                       "umax_exhaust", "supply_open_delay", "supply_close_delay",
                                       "exhaust_open_delay", "exhaust_close_delay", "seed")}
    totals = metrics.run_metrics(_run_of(case))
    assert row["engage_end_error_mm_max"] == totals["engage_worst_end_error_mm"]
    assert row["engage_met"] == totals["engage_steps_met"]
    text = montecarlo.format_summary(s)
    assert "engage_end_error_mm_max" in text and f"of {RUNS} runs" in text


def _run_of(case):
    """The run of a Monte Carlo case, built here without the batch machinery."""
    c = dict(case)
    plant_only = {k[len("plant."):]: c.pop(k) for k in list(c) if k.startswith("plant.")}
    valveset, controller, plant = c.pop("valveset"), c.pop("controller"), c.pop("plant")
    ref = clutchctl.sequences.benchmark(c.pop("repeats"))
    c.pop("reference")
    pp = clutchctl.plant_params(valveset, plant=plant, **c, **plant_only)
    return clutchctl.simulate(ref, controller, valveset, plant=pp)


def test_files_carry_the_units(serial, tmp_path):
    npz = montecarlo.write(serial, tmp_path / "mc.npz", meta={"seed": 11})
    with np.load(npz) as f:
        units = json.loads(str(f["units"]))
        assert units["plant.Kl"] == "N" and units["engage_t_02_max"] == "s" and units["x1_noise"] == "m"
        np.testing.assert_array_equal(f["engage_met"], serial["engage_met"])
        assert json.loads(str(f["meta"])) == {"seed": 11}
    csv = montecarlo.write(serial, tmp_path / "mc.csv")
    lines = csv.read_text().splitlines()
    assert "plant.Kl[N]" in lines[0].split(",") and "engage_end_error_mm_max[mm]" in lines[0].split(",")
    assert len(lines) == RUNS + 1
    import pyarrow.parquet as pq  # a test dependency: a missing one fails here, it is not skipped
    t = pq.read_table(montecarlo.write(serial, tmp_path / "mc.parquet"))
    assert t.schema.field("p_noise").metadata[b"unit"] == b"Pa"
    np.testing.assert_array_equal(t.column("engage_steps").to_numpy(), serial["engage_steps"])
    with pytest.raises(ValueError, match="npz, .csv or .parquet"):
        montecarlo.write(serial, tmp_path / "mc.xlsx")


def test_cli(tmp_path, capsys):
    out, js = tmp_path / "mc.npz", tmp_path / "s.json"
    rc = cli.main(["montecarlo", "--runs", "6", "--executor", "serial", "--seed", "3", "--repeats", "1",
                   "--out", str(out), "--json", str(js)])
    text = capsys.readouterr().out
    assert rc == 0 and out.is_file()
    assert "6 runs" in text and "requirement met in" in text
    s = json.loads(js.read_text())
    assert s["runs"] == 6 and s["seed"] == 3 and s["distributions"]["plant.Kl"][0] == "normal"
    assert cli.main(["montecarlo", "--runs", "2", "--load-spread", "0.9", "--executor", "serial"]) == 2
    assert "load_spread" in capsys.readouterr().err
