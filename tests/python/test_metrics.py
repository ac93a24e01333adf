"""Metrics on synthetic runs whose answers are worked out by hand, and consistency on a real run."""
import dataclasses
import json
import math
import re

import numpy as np
import pytest

import clutchctl as cc
from clutchctl import metrics as m
from clutchctl import sequences as sq

MM = 1e-3


class FakeRun:
    """The arrays metrics reads, at 1 ms."""

    def __init__(self, ref, x1, supply=None, exhaust=None, law=None, air_in_rate=1e-4, air_out_rate=2e-4):
        n = len(ref)
        self.ref, self.x1 = np.asarray(ref, float), np.asarray(x1, float)
        self.supply_cmd = np.zeros(n, np.int8) if supply is None else np.asarray(supply, np.int8)
        self.exhaust_cmd = np.zeros(n, np.int8) if exhaust is None else np.asarray(exhaust, np.int8)
        self.w = (self.supply_cmd.astype(int) - self.exhaust_cmd).astype(np.int8)
        self.law = np.zeros(n, np.int8) if law is None else np.asarray(law, np.int8)
        # cumulative air [kg]: a fixed mass per sample while a valve is commanded open
        self.air_in = np.cumsum(self.supply_cmd * air_in_rate)
        self.air_out = np.cumsum(self.exhaust_cmd * air_out_rate)
        self.t = np.arange(n) * 1e-3


def engage_step(end_offset_mm=0.1, ripple_mm=0.15):
    """0 mm for 100 ms, then 5 mm for 400 ms. x1 rises 0.25 mm per ms from the step (4.75 mm at
    19 ms, 5.0 mm at 20 ms, 5.5 mm at 22 ms), holds 5.5 mm to 100 ms after the step, then sits at
    5 + end_offset mm with a +-ripple square wave over the last 300 ms."""
    ref = np.r_[np.zeros(100), np.full(400, 5 * MM)]
    x1 = np.zeros(500)
    j = np.arange(400)
    x1[100:] = np.minimum(0.25 * MM * j, 5.5 * MM)
    x1[200:] = (5 + end_offset_mm) * MM
    x1[200:] += ripple_mm * MM * np.where(np.arange(300) % 2 == 0, 1.0, -1.0)
    sup, exh = np.zeros(500), np.zeros(500)
    sup[100:110] = 1
    sup[130:135] = 1
    exh[115:120] = 1
    law = np.zeros(500)
    law[100:120] = 2
    law[120:140] = 1
    return FakeRun(ref, x1, sup, exh, law)


def test_step_metrics_of_a_hand_made_engage_step():
    first, step = m.step_metrics(engage_step())
    assert (first.t_start, first.t_end, first.ref_mm) == (0.0, pytest.approx(0.1), 0.0)
    assert first.meets_requirement is None and not first.in_engage_area
    assert step.t_start == pytest.approx(0.1) and step.t_end == pytest.approx(0.5)
    assert step.ref_mm == pytest.approx(5.0) and step.from_mm == 0.0
    assert step.t_04 == pytest.approx(0.019)     # 4.75 mm: inside 0.4 mm, not 0.2 mm
    assert step.t_02 == pytest.approx(0.020)     # 5.0 mm
    assert step.overshoot_mm == pytest.approx(0.5)
    # last 50 ms: 5.1 +- 0.15 mm alternating -> |e| = 0.25, 0.05 -> mean 0.15 mm
    assert step.end_error_mm == pytest.approx(0.15)
    assert step.limit_cycle_mm == pytest.approx(0.30)   # peak-to-peak of the ripple
    assert (step.openings_supply, step.openings_exhaust) == (2, 1)
    assert step.input_changes == 6                 # 0>S, S>0, 0>E, E>0, 0>S, S>0
    assert step.air_supplied_g == pytest.approx(15 * 1e-4 * 1e3)
    assert step.air_exhausted_g == pytest.approx(5 * 2e-4 * 1e3)
    assert (step.time_global_s, step.time_local_s, step.time_off_s) == pytest.approx((0.020, 0.020, 0.360))
    assert step.ramp_s == 0.0
    assert step.in_engage_area and step.meets_requirement is True


def test_the_run_totals_time_each_law():
    """The run's time per law counts every sample of it, over the whole run: the hand-made step's
    20 ms of the global law and 20 ms of the local one, the other 460 ms off (the closed-loop run
    of test_per_step_values_add_up... has no local-law sample, so it cannot tell)."""
    tot = m.run_metrics(engage_step())
    assert (tot["time_global_s"], tot["time_local_s"], tot["time_off_s"]) == pytest.approx((0.020, 0.020, 0.460))


def test_the_run_totals_count_the_air_of_the_last_sample():
    """The run's air is the cumulative mass at its last sample: with both valves still commanded
    open on the last 3 samples, those samples' air counts (a total read one sample early would
    miss 0.1 mg supplied and 0.2 mg exhausted)."""
    run = engage_step()
    run.supply_cmd[-3:] = 1
    run.exhaust_cmd[-3:] = 1
    run.air_in, run.air_out = np.cumsum(run.supply_cmd * 1e-4), np.cumsum(run.exhaust_cmd * 2e-4)
    tot = m.run_metrics(run)
    assert tot["air_supplied_g"] == pytest.approx((15 + 3) * 1e-4 * 1e3)
    assert tot["air_exhausted_g"] == pytest.approx((5 + 3) * 2e-4 * 1e3)


def test_requirement_fails_on_steady_error_and_on_slowness():
    _, step = m.step_metrics(engage_step(end_offset_mm=0.3, ripple_mm=0.0))
    assert step.end_error_mm == pytest.approx(0.3) and step.meets_requirement is False
    # the same step held at 0 for 150 ms: then 5.25 mm (ripple up, 0.25 mm off), then 4.95 mm
    run = engage_step()
    run.x1[100:250] = 0.0
    _, slow = m.step_metrics(run)
    assert slow.t_02 == pytest.approx(0.151) and slow.meets_requirement is False
    # never reached: nan in the dataclass, None in JSON, False for the requirement
    run.x1[100:] = 3 * MM
    _, never = m.step_metrics(run)
    assert math.isnan(never.t_02) and never.meets_requirement is False
    assert never.as_dict()["t_02"] is None
    tot = m.run_metrics(run)
    assert tot["requirement_met"] is False and tot["engage_worst_t_02"] is None
    assert "never" in m.format_table(m.step_metrics(run), tot)


def test_overshoot_follows_the_direction_of_travel():
    # 7 mm, then down to 4 mm: x1 undershoots to 3.6 mm (0.4 mm beyond, downwards), then 4.0
    ref = np.r_[np.full(100, 7 * MM), np.full(200, 4 * MM)]
    x1 = np.r_[np.full(100, 7 * MM), np.full(20, 3.6 * MM), np.full(180, 4 * MM)]
    steps = m.step_metrics(FakeRun(ref, x1))
    assert steps[1].overshoot_mm == pytest.approx(0.4)
    assert steps[1].meets_requirement is True      # 4 mm is in the engage area
    # the same excursion on the far side (above 4 mm) is no overshoot on the way down
    x1[100:120] = 4.3 * MM
    assert m.step_metrics(FakeRun(ref, x1))[1].overshoot_mm == 0.0
    # the first step starts from the initial position: 0 -> 7 mm, x1 stays at 0: no overshoot
    assert steps[0].from_mm == 7.0 and steps[0].overshoot_mm == 0.0


def test_engage_area_bounds_are_inclusive_3_to_7_mm():
    for mm, inside in [(2.9, False), (3.0, True), (5.0, True), (7.0, True), (7.1, False), (16, False)]:
        ref = np.r_[np.zeros(50), np.full(200, mm * MM)]
        steps = m.step_metrics(FakeRun(ref, ref))
        assert steps[1].in_engage_area is inside, mm
        assert steps[1].meets_requirement is (True if inside else None)


def test_a_smooth_ramp_and_its_dwell_are_one_step_timed_from_the_arrival_of_the_reference():
    step = np.r_[np.zeros(100), np.full(400, 5 * MM)]
    ref = sq.smooth(step, 0.150)
    assert len(m.steps_of(ref)) == 2
    x1 = np.zeros(500)
    x1[100:] = np.interp(np.arange(400), [0, 200], [0, 5 * MM])  # arrives 200 ms after the start
    _, s = m.step_metrics(FakeRun(ref, x1))
    assert s.ramp_s == pytest.approx(0.149)       # the reference reaches 5 mm at its 150th sample
    assert 0.180 < s.t_02 <= 0.200                 # within 0.2 mm of the *target*
    assert s.meets_requirement is True             # 0.2 s - 0.149 s <= 0.1 s


def test_per_step_values_add_up_to_the_run_totals_on_a_real_run(simulated):
    run = simulated("III", 2, repeats=2, realistic=True, x1_noise=3e-6, seed=5)
    steps = m.step_metrics(run)
    tot = m.run_metrics(run)
    assert len(steps) == 13 == tot["steps"]       # the 0 mm dwells at 4.0-5.0 s are one step
    for key in ("openings_supply", "openings_exhaust", "input_changes"):
        assert sum(getattr(s, key) for s in steps) == tot[key], key
    for key in ("air_supplied_g", "air_exhausted_g", "time_local_s", "time_global_s", "time_off_s"):
        assert sum(getattr(s, key) for s in steps) == pytest.approx(tot[key], abs=1e-9), key
    assert tot["time_local_s"] + tot["time_global_s"] + tot["time_off_s"] == pytest.approx(9.0)
    assert tot["engage_steps"] == 6                 # 7, 5 and 4 mm, twice
    assert tot["openings_supply"] > 0 and tot["air_supplied_g"] > 0


def test_json_and_tables():
    run = engage_step()
    doc = m.summary(run)
    text = json.dumps(doc, allow_nan=False)        # no NaN in the output
    back = json.loads(text)
    assert back["run"]["requirement_met"] is True and len(back["steps"]) == 2
    table = m.format_table(m.step_metrics(run), m.run_metrics(run))
    assert len(table.splitlines()) == 1 + 2 + 2
    assert "1 of 1 steps pass: MET" in table
    cmp = m.format_comparison([("first", m.run_metrics(run)), ("second config", m.run_metrics(run))])
    assert len(cmp.splitlines()) == 3 and "second config" in cmp and "1/1" in cmp
    assert m.to_jsonable({"a": [np.float64("nan"), np.int8(3)]}) == {"a": [None, 3]}


# --- the requirement at its boundaries ---------------------------------------------------------

HAIR = 1e-9   # [m] 1 nm: far below anything a sensor resolves, far above the rounding of 5 mm


def test_the_papers_requirement_constants_are_pinned():
    """Sec. IV of the paper: "reach the reference point within 0.1 s, and a steady state
    position error of less than 0.2 mm in the area where the clutch engage/disengage around
    5 mm"; the dead band (0.4 mm) is the t_04 band. Changing any of these changes what
    "requirement met" means: it must be a decision, not an edit that slips through."""
    assert m.BAND_FINE == 0.2e-3
    assert m.REQ_STEADY_ERROR == 0.2e-3
    assert m.REQ_REACH_TIME == 0.1
    assert m.ENGAGE_AREA == (3e-3, 7e-3)
    assert m.BAND_COARSE == 0.4e-3
    assert m.END_WINDOW == 0.050
    # The C++ table metrics' defaults say the same (batch passes the Python values in).
    bands = cc._core.MetricBands()
    assert (bands.fine, bands.steady_error, bands.reach_time, bands.coarse, bands.end_window,
            bands.engage_lo, bands.engage_hi) == (0.2e-3, 0.2e-3, 0.1, 0.4e-3, 0.050, 3e-3, 7e-3)
    # And the requirement as printed is the one computed.
    line = m.requirement_line(m.run_metrics(engage_step()))
    assert f"t<{m.BAND_FINE * 1e3:g}mm <= {m.REQ_REACH_TIME:g} s" in line
    assert f"end |e| < {m.REQ_STEADY_ERROR * 1e3:g} mm" in line


def _engage_run(offset_m, reach_index=0, tail_offset_m=None):
    """0 mm for 100 ms, then a jump to 5 mm held 400 ms. x1 is 1 mm short of the target until
    `reach_index` samples after the jump, then `offset_m` above it; over the last 50 ms (the
    end window) `tail_offset_m` above it (default: the same offset)."""
    ref = np.r_[np.zeros(100), np.full(400, 5 * MM)]
    x1 = np.r_[np.zeros(100), np.full(400, 4 * MM)]
    x1[100 + reach_index:] = 5 * MM + offset_m
    x1[-50:] = 5 * MM + (offset_m if tail_offset_m is None else tail_offset_m)
    return FakeRun(ref, x1)


def _requirement(run):
    """(t_02 [s], end error [mm], met) of the run's one engage step, from metrics.step_metrics,
    checked to be what the table metrics (C++, batch.run_metrics) and their numpy oracle say too."""
    from clutchctl import batch
    import metrics_oracle

    step = m.step_metrics(run)[1]
    assert step.in_engage_area
    for got in (batch.run_metrics(run), metrics_oracle.table_metrics(run)):
        assert got["engage_steps"] == 1
        assert got["engage_met"] == int(step.meets_requirement)
        assert got["engage_end_error_mm_max"] == step.end_error_mm
        t02 = got["engage_t_02_max"]
        assert t02 == step.t_02 or (math.isnan(t02) and math.isnan(step.t_02))
    return step.t_02, step.end_error_mm, step.meets_requirement


def test_the_band_is_strictly_below_0_2_mm_a_hair_decides():
    # 0.2 mm - 1 nm off the target from the jump on: inside the band at once, steady error
    # below 0.2 mm: met. 0.2 mm + 1 nm: never inside the band, steady error above it: missed.
    for sign in (1, -1):
        t02, err, met = _requirement(_engage_run(sign * (0.2 * MM - HAIR)))
        assert t02 == 0.0 and err == pytest.approx(0.2 - HAIR / MM, abs=1e-9) and met is True
        t02, err, met = _requirement(_engage_run(sign * (0.2 * MM + HAIR)))
        assert math.isnan(t02) and err == pytest.approx(0.2 + HAIR / MM, abs=1e-9) and met is False
    # The two halves of the rule on their own: reached early (on target), but the end window
    # sits 0.2 mm -/+ a hair off: only the steady error decides.
    assert _requirement(_engage_run(0.0, tail_offset_m=0.2 * MM - HAIR))[1:] == (pytest.approx(0.2, abs=1e-5), True)
    assert _requirement(_engage_run(0.0, tail_offset_m=0.2 * MM + HAIR))[1:] == (pytest.approx(0.2, abs=1e-5), False)
    # t_02 is the first sample a hair inside: 1 mm off, on target only in the end window
    # (350 ms after the jump), and one sample 30 ms after the jump 0.2 mm -/+ a hair off.
    run = _engage_run(1 * MM, tail_offset_m=0.0)
    assert _requirement(run)[0] == pytest.approx(0.350)
    run.x1[100 + 30] = 5 * MM + 0.2 * MM - HAIR
    assert _requirement(run)[0] == pytest.approx(0.030)
    run.x1[100 + 30] = 5 * MM + 0.2 * MM + HAIR
    assert _requirement(run)[0] == pytest.approx(0.350)


def test_the_reach_time_is_0_1_s_inclusive_one_period_decides():
    # Within 0.2 mm (on target) from 99, 100 or 101 samples after the jump, 1 mm short before:
    # t_02 = 0.099, 0.100, 0.101 s; the requirement allows 0.1 s, inclusive.
    period = 1e-3
    for k, want in ((99, True), (100, True), (101, False)):
        t02, err, met = _requirement(_engage_run(0.0, reach_index=k))
        assert t02 == pytest.approx(k * period, abs=1e-12)
        assert err == 0.0
        assert met is want, k


def test_the_comparison_shows_each_runs_worst_t02_and_end_error():
    """format_comparison's columns carry the run's own numbers (a mutation survivor printed
    "never" in place of both and no test looked)."""
    tot = dict(m.run_metrics(engage_step()), engage_worst_t_02=0.0423, engage_worst_end_error_mm=0.1234)
    row = m.format_comparison([("cfg", tot)]).splitlines()[1].split()
    assert row[:4] == ["cfg", "1/1", "0.042", "0.123"]
    never = dict(tot, engage_worst_t_02=None)
    assert m.format_comparison([("cfg", never)]).splitlines()[1].split()[2] == "never"


def test_the_step_table_judges_only_engage_area_steps():
    """A step outside the engage area gets no verdict in the table; one inside says met or
    MISSED (a mutation survivor printed a placeholder in the empty cell)."""
    run = engage_step()
    steps = m.step_metrics(run)
    rows = m.format_table(steps, m.run_metrics(run)).splitlines()[1:1 + len(steps)]
    for s, row in zip(steps, rows):
        last = row.split()[-1]
        if s.meets_requirement is None:
            assert last == str(s.input_changes), row
        else:
            assert last == ("met" if s.meets_requirement else "MISSED"), row
    assert any(s.meets_requirement is None for s in steps) and any(s.meets_requirement for s in steps)


def test_the_step_tables_numbers_end_under_their_headings():
    """Each number of a step row ends where its heading ends, up to the cycle column (a
    mutation survivor widened the cycle field by one and no test looked)."""
    run = engage_step()
    steps = m.step_metrics(run)
    lines = m.format_table(steps, m.run_metrics(run)).splitlines()
    head = lines[0]
    ends = [head.index(h) + len(h) for h in ("start[s]", "ref[mm]", "t<0.2mm[s]", "t<0.4mm[s]", "overshoot[mm]",
                                            "end|e|[mm]", "cycle p-p[mm]")]
    for row in lines[1:1 + len(steps)]:
        got = [mt.end() for mt in re.finditer(r"\S+", row)][:len(ends)]
        assert got == ends, (row, head)


def test_the_worst_engage_step_is_the_largest_and_one_never_reached_makes_it_none():
    """run_metrics' worst engage-area t_02, end error and limit cycle are the largest over those
    steps, None when one never reached its band (a mutation survivor always gave None)."""
    run = engage_step()
    steps = m.step_metrics(run)
    a = next(s for s in steps if s.in_engage_area)
    tot = m.run_metrics(run, steps=steps)
    assert tot["engage_worst_t_02"] == pytest.approx(a.t_02) and a.t_02 > 0
    assert tot["engage_worst_end_error_mm"] == pytest.approx(a.end_error_mm) and a.end_error_mm > 0
    more = steps + [dataclasses.replace(a, t_02=a.t_02 + 0.03, end_error_mm=a.end_error_mm + 0.04,
                                        limit_cycle_mm=a.limit_cycle_mm / 3)]
    tot2 = m.run_metrics(run, steps=more)
    assert tot2["engage_worst_t_02"] == pytest.approx(a.t_02 + 0.03)
    assert tot2["engage_worst_end_error_mm"] == pytest.approx(a.end_error_mm + 0.04)
    assert tot2["engage_worst_limit_cycle_mm"] == pytest.approx(a.limit_cycle_mm)
    never = steps + [dataclasses.replace(a, t_02=math.nan)]
    assert m.run_metrics(run, steps=never)["engage_worst_t_02"] is None


def test_the_summary_uses_the_runs_period():
    """summary(run, period) measures its steps with that period (a mutation survivor dropped
    it for the default)."""
    run = engage_step()
    for period in (m.PERIOD, 2e-3):
        doc = m.summary(run, period)
        assert doc["steps"] == m.to_jsonable([s.as_dict() for s in m.step_metrics(run, period)])
    assert m.summary(run, 2e-3)["steps"][1]["t_start"] == pytest.approx(2 * m.summary(run)["steps"][1]["t_start"])


def test_the_run_lasts_its_samples_times_the_period():
    """run_metrics' duration is samples x period (a mutation survivor divided them)."""
    assert m.run_metrics(engage_step())["duration_s"] == pytest.approx(0.5)
    assert m.run_metrics(engage_step(), period=2e-3)["duration_s"] == pytest.approx(1.0)


def test_the_requirement_line_gives_the_verdict_and_the_count():
    """MET only when every engage-area step passes (a mutation survivor always printed MET)."""
    assert m.requirement_line(m.run_metrics(engage_step())).endswith(": 1 of 1 steps pass: MET")
    missed = m.requirement_line(m.run_metrics(engage_step(end_offset_mm=0.3, ripple_mm=0.0)))
    assert missed.endswith(": 0 of 1 steps pass: NOT MET")
    assert m.requirement_line({"requirement_met": None}).endswith("mm): no such step")


def test_the_comparison_columns_stand_under_their_headings():
    """Each value of format_comparison's row ends where its heading ends (the table is read by
    eye: a column one character off shifts every one after it)."""
    tot = dict(m.run_metrics(engage_step()), engage_worst_t_02=0.0423, engage_worst_end_error_mm=0.1234)
    head, row = m.format_comparison([("cfg", tot)]).splitlines()
    for heading, value in (("req met", "1/1"), ("worst t<0.2mm[s]", "0.042"), ("worst end|e|[mm]", "0.123")):
        end = head.index(heading) + len(heading)
        assert row[end - len(value):end] == value, (heading, head, row)


def test_the_step_tables_columns_stand_under_their_headings():
    """Each number of format_table's step rows ends where its heading ends, with the decimals the
    module gives it (mutation survivors widened the t<0.2mm column by one character and gave it a
    fourth decimal; every column after it moves)."""
    run = engage_step()
    steps = m.step_metrics(run)
    lines = m.format_table(steps, m.run_metrics(run)).splitlines()
    head, row = lines[0], lines[2]               # the 5 mm step: t_02 0.020 s, t_04 0.019 s
    for heading, value in (("start[s]", "0.100"), ("ref[mm]", "5.00"), ("t<0.2mm[s]", "0.020"),
                           ("t<0.4mm[s]", "0.019"), ("overshoot[mm]", "0.500"), ("end|e|[mm]", "0.150"),
                           ("cycle p-p[mm]", "0.300")):
        end = head.index(heading) + len(heading)
        assert row[end - len(value):end] == value and row[end - len(value) - 1] == " ", (heading, head, row)
    # the openings' counts sit under "open S/E", the changes end under theirs, and the verdict
    # starts under "requirement" (they stood one character right of their headings)
    s = steps[1]
    opened = f"{s.openings_supply:4d}/{s.openings_exhaust:<4d}"
    start = head.index("open S/E")
    assert row[start:start + len(opened)] == opened, (head, row)
    end = head.index("changes") + len("changes")
    assert row[end - len(str(s.input_changes)):end] == str(s.input_changes) and row[end] == " ", (head, row)
    req = "met" if s.meets_requirement else "MISSED"
    assert row[head.index("requirement"):] == req, (head, row)


def test_the_limit_cycle_of_a_short_dwell_is_over_the_last_half_of_its_constant_part():
    """A dwell shorter than twice CYCLE_WINDOW (200 ms) measures its limit cycle over the last half
    of the part where the reference is constant, not over the transient before it (a mutation
    survivor took a window that starts past the step's end: nan)."""
    ref = np.r_[np.zeros(100), np.full(200, 5 * MM), np.full(600, 4 * MM)]
    x1 = ref.copy()
    x1[100:200] = 5.6 * MM                        # the first half: 0.6 mm above, the transient
    x1[200:300] += 0.1 * MM * np.where(np.arange(100) % 2 == 0, 1.0, -1.0)  # then +-0.1 mm
    x1[300:400] = 4.5 * MM                        # the 600 ms dwell: 0.5 mm off for 100 ms ...
    x1[700:900] += 0.05 * MM * np.where(np.arange(200) % 2 == 0, 1.0, -1.0)  # ... +-0.05 mm at its end
    _, short, long = m.step_metrics(FakeRun(ref, x1))
    assert short.limit_cycle_mm == pytest.approx(0.2)   # the last 100 ms of 200
    assert long.limit_cycle_mm == pytest.approx(0.1)    # the last 200 ms (CYCLE_WINDOW)
    # after a smooth ramp: the constant part starts where the reference arrives
    ramped = sq.smooth(np.r_[np.zeros(100), np.full(300, 5 * MM)], 0.101)
    x1 = ramped.copy()
    x1[200:300] = 5.7 * MM                        # the constant part's first half, 0.7 mm off
    x1[300:400] += 0.1 * MM * np.where(np.arange(100) % 2 == 0, 1.0, -1.0)
    _, step = m.step_metrics(FakeRun(ramped, x1))
    assert step.ramp_s == pytest.approx(0.1) and step.limit_cycle_mm == pytest.approx(0.2)


def test_a_step_dict_keeps_its_numbers_and_only_nan_becomes_none():
    """StepMetrics.as_dict is what the JSON reports carry: every number as it is, only a nan
    (never reached) as None (a mutation survivor made every value None)."""
    _, step = m.step_metrics(engage_step())
    d = step.as_dict()
    assert d["ref_mm"] == pytest.approx(5.0) and d["t_02"] == pytest.approx(0.020)
    assert (d["openings_supply"], d["openings_exhaust"], d["input_changes"]) == (2, 1, 6)
    assert d["in_engage_area"] is True and d["meets_requirement"] is True
    assert d == {k: getattr(step, k) for k in d} and len(d) == len(m.StepMetrics.__dataclass_fields__)
    run = engage_step()
    run.x1[100:] = 3 * MM
    never = m.step_metrics(run)[1].as_dict()
    assert never["t_02"] is None and never["t_04"] is None and never["ref_mm"] == pytest.approx(5.0)


def test_a_valve_open_on_the_first_sample_is_an_opening():
    """The run starts with both valves closed: a valve commanded open on sample 0 is one opening
    of the first step, as the run's total counts it (a mutation survivor took the supply valve as
    open before the run)."""
    ref = np.r_[np.zeros(100), np.full(200, 5 * MM)]
    sup, exh = np.zeros(300), np.zeros(300)
    sup[0:5] = 1
    sup[120:130] = 1
    exh[0:3] = 1       # not a real command (both at once), but the counts are per valve
    first, step = m.step_metrics(FakeRun(ref, ref, sup, exh))
    assert (first.openings_supply, first.openings_exhaust) == (1, 1)
    assert (step.openings_supply, step.openings_exhaust) == (1, 0)
    tot = m.run_metrics(FakeRun(ref, ref, sup, exh))
    assert (tot["openings_supply"], tot["openings_exhaust"]) == (2, 1)


def test_a_valve_closed_just_before_a_step_and_open_on_its_first_sample_is_an_opening_of_it():
    """Each step counts an opening on its first sample from the valve's state one sample before
    the step (a mutation survivor, step_metrics_184, looked two samples back for the exhaust)."""
    ref = np.r_[np.zeros(100), np.full(200, 5 * MM)]
    sup, exh = np.zeros(300), np.zeros(300)
    for v in (sup, exh):
        v[97:99] = 1     # open two samples before the step, closed on the sample before it
        v[100:104] = 1   # open again on the step's first sample
    first, step = m.step_metrics(FakeRun(ref, ref, sup, exh))
    assert (first.openings_supply, first.openings_exhaust) == (1, 1)
    assert (step.openings_supply, step.openings_exhaust) == (1, 1)


def test_run_totals_over_no_steps_have_no_overshoot_and_no_requirement():
    """run_metrics given an empty list of steps: the largest overshoot of none is 0 mm and there
    is no requirement verdict (a mutation survivor, run_metrics_86, had max() of none fail)."""
    tot = m.run_metrics(engage_step(), steps=[])
    assert tot["max_overshoot_mm"] == 0.0
    assert tot["engage_steps"] == 0 and tot["requirement_met"] is None


def test_the_run_totals_measure_their_steps_at_the_runs_period():
    """run_metrics(run, period) without steps measures the steps at that period, as summary does:
    at 2 ms a sample the engage step reaches 0.2 mm in 40 ms, not 20 ms (a mutation survivor
    measured them at the default 1 ms)."""
    run = engage_step()
    at_2ms = m.run_metrics(run, 2e-3)
    assert at_2ms["engage_worst_t_02"] == pytest.approx(0.040)
    assert at_2ms == m.run_metrics(run, 2e-3, m.step_metrics(run, 2e-3))
    assert m.run_metrics(run)["engage_worst_t_02"] == pytest.approx(0.020)


def test_dwells_are_the_constant_pieces_of_the_reference():
    """dwells(ref): (start, stop) sample indices of each piece of constant reference, stop
    exclusive, covering the run (the CLI's per-dwell tables; no other test calls it here)."""
    ref = np.r_[np.zeros(100), np.full(200, 5 * MM), np.full(50, 3 * MM)]
    assert [(int(a), int(b)) for a, b in m.dwells(ref)] == [(0, 100), (100, 300), (300, 350)]
    assert [(int(a), int(b)) for a, b in m.dwells(np.zeros(7))] == [(0, 7)]


def test_a_missed_step_and_a_time_never_reached_read_as_such_in_the_table():
    """The requirement cell of a missed step says MISSED in capitals, and a time never reached
    reads "never", right-aligned under its heading like the numbers (CI-draw survivors)."""
    run = engage_step()
    steps = m.step_metrics(run)
    steps[1] = dataclasses.replace(steps[1], t_02=float("nan"), meets_requirement=False)
    head, _, row = m.format_table(steps, m.run_metrics(run)).splitlines()[:3]
    end = head.index("t<0.2mm[s]") + len("t<0.2mm[s]")
    assert row[end - len("never"):end] == "never" and row[end - len("never") - 1] == " ", (head, row)
    assert row[head.index("requirement"):] == "MISSED", (head, row)


def test_the_air_of_a_span_and_of_the_run_counts_its_first_and_last_samples():
    """_air_between(cum, a, b) is the air of samples a..b-1 from the cumulative trace, also for a
    span starting at sample 1; the run's air is the trace's last value (an exhaust on the last
    sample counts)."""
    cum = np.array([1.0, 3.0, 6.0, 10.0])
    assert m._air_between(cum, 0, 2) == 3.0
    assert m._air_between(cum, 1, 3) == 5.0
    assert m._air_between(cum, 2, 4) == 7.0
    exh = np.zeros(500)
    exh[-1] = 1
    run = FakeRun(np.full(500, 5 * MM), np.full(500, 5 * MM), exhaust=exh)
    assert m.run_metrics(run)["air_exhausted_g"] == pytest.approx(0.2)   # 2e-4 kg on the last sample


def test_a_reference_that_changes_at_its_second_sample_starts_a_step_there():
    """The first sample counts as a constant stretch: a reference that moves at sample 1 has a
    one-sample first step, then its own (the old first-sample rule kept them one step)."""
    assert m.steps_of(np.array([0.0, 1.0, 1.0, 1.0])) == [(0, 1), (1, 4)]
    assert m.steps_of(np.array([0.0, 0.0, 1.0, 1.0])) == [(0, 2), (2, 4)]


def test_a_steps_air_is_taken_in_double_precision_from_a_float32_trace():
    """A run read back from a file may carry float32 traces: a step's air is the difference of
    the cumulative trace in float64, not rounded to float32 first."""
    ref = np.r_[np.zeros(100), np.full(100, 5 * MM)]
    run = FakeRun(ref, ref)
    cum = np.zeros(200, np.float32)
    cum[:100] = np.float32(1e-3)
    cum[100:] = np.float32(1.0)
    run.air_in = cum
    exact = (float(cum[199]) - float(cum[99])) * 1e3
    assert exact != float(np.float32(cum[199] - cum[99])) * 1e3   # float32 rounding would show
    assert m.step_metrics(run)[1].air_supplied_g == exact


def test_a_run_without_engage_steps_shows_a_dash_under_req_met():
    """No engage-area step: the requirement is not judged, and the comparison says '-' there."""
    tot = m.run_metrics(FakeRun(np.full(500, 10 * MM), np.full(500, 10 * MM)))
    assert tot["requirement_met"] is None
    head, row = m.format_comparison([("cfg", tot)]).splitlines()
    end = head.index("req met") + len("req met")
    assert row[end - len("req met"):end] == "      -"


def test_a_valve_open_on_the_last_sample_is_no_state_before_the_first_step():
    """The first step counts its openings from closed valves, not from the run's last sample (a
    mutation survivor, step_metrics_182, read exhaust[-1] for the state before sample 0): a valve
    open on the first and on the last sample is one opening of the first step."""
    ref = np.r_[np.zeros(100), np.full(200, 5 * MM)]
    sup, exh = np.zeros(300), np.zeros(300)
    for v in (sup, exh):
        v[0:4] = 1
        v[290:] = 1
    first, step = m.step_metrics(FakeRun(ref, ref, sup, exh))
    assert (first.openings_supply, first.openings_exhaust) == (1, 1)
    assert (step.openings_supply, step.openings_exhaust) == (1, 1)


def test_a_period_longer_than_twice_the_limit_cycle_window_gives_no_limit_cycle():
    """At a period over 0.4 s the 200 ms window rounds to no sample: the limit cycle is unknown
    (nan), not an error (a mutation survivor, step_metrics_192, took np.ptp of the empty window)."""
    ref = np.r_[np.zeros(4), np.full(6, 5 * MM)]
    x1 = np.r_[np.zeros(4), np.full(6, 4.9 * MM)]
    steps = m.step_metrics(FakeRun(ref, x1), period=0.5)
    assert len(steps) == 2
    assert all(math.isnan(s.limit_cycle_mm) for s in steps)
    assert steps[1].end_error_mm == pytest.approx(0.1)


# --- the whole-room mutation run's survivors (docs/TESTING.md, "Round 7") ----------------------

def test_the_bands_are_open_a_sample_exactly_on_the_band_is_not_within():
    """t_04 and t_02 count |e| < band, not <=: a step down to 0 mm (so the error is x1 itself,
    exact in floating point) sits exactly on 0.4 mm, then exactly on 0.2 mm, then at 0.1 mm."""
    ref = np.r_[np.full(100, 5 * MM), np.zeros(300)]
    x1 = np.r_[np.full(110, 3 * MM), np.full(10, m.BAND_COARSE), np.full(10, m.BAND_FINE), np.full(270, 0.1 * MM)]
    _, step = m.step_metrics(FakeRun(ref, x1))
    assert step.t_04 == pytest.approx(0.020)    # the first sample at 0.2 mm, not the one at 0.4
    assert step.t_02 == pytest.approx(0.030)    # the first sample at 0.1 mm, not the one at 0.2


def test_an_end_error_of_exactly_0_2_mm_does_not_meet_the_requirement():
    """The paper's steady error is "less than 0.2 mm": a step whose end error is exactly 0.2 mm
    in floating point misses. The errors are multiples of 2^-59 m around a 4 mm target, so every
    subtraction and the end window's sum are exact: 49 samples at 0.2 mm + 3 ulp-sized steps and
    one 15 steps below average to 0.2 mm exactly."""
    g, target = 2.0 ** -59, 4 * MM
    j = np.full(50, round(m.REQ_STEADY_ERROR / g))
    j[0] -= 15
    ref = np.r_[np.zeros(100), np.full(400, target)]
    x1 = np.r_[np.zeros(100), np.linspace(0.0, target, 20), np.full(330, target), target + j * g]
    _, step = m.step_metrics(FakeRun(ref, x1))
    assert step.end_error_mm == m.REQ_STEADY_ERROR * 1e3     # exactly on the requirement
    assert step.t_02 == pytest.approx(0.019) and step.meets_requirement is False


def test_times_scale_with_the_period():
    """Every time of a step is samples x period: the hand-made step read at 2 ms a sample."""
    first, step = m.step_metrics(engage_step(), period=2e-3)
    assert (step.t_start, step.t_04, step.t_02) == pytest.approx((0.2, 0.038, 0.040))
    assert (step.time_global_s, step.time_local_s, step.time_off_s) == pytest.approx((0.040, 0.040, 0.720))


def test_openings_and_input_changes_belong_to_the_step_they_happen_in():
    """A valve open across a step boundary opened in the earlier step; the later one counts no
    opening for it. A change of w counts in the step whose samples it changes into, the first
    step's from its second sample on."""
    ref = np.r_[np.zeros(100), np.full(100, 5 * MM)]
    sup, exh = np.zeros(200), np.zeros(200)
    sup[95:105] = 1          # opens in step 1, closes in step 2
    exh[1:3] = 1             # w changes at samples 1 and 3 of step 1
    exh[150:160] = 1
    steps = m.step_metrics(FakeRun(ref, ref, sup, exh))
    assert (steps[0].openings_supply, steps[1].openings_supply) == (1, 0)
    assert (steps[0].openings_exhaust, steps[1].openings_exhaust) == (1, 1)
    assert (steps[0].input_changes, steps[1].input_changes) == (3, 3)   # 0>E, E>0, 0>S; S>0, 0>E, E>0
    # the same opening of both valves across the boundary, the exhaust's this time
    sup2, exh2 = np.zeros(200), np.zeros(200)
    exh2[98:102] = 1
    s2 = m.step_metrics(FakeRun(ref, ref, sup2, exh2))
    assert (s2[0].openings_exhaust, s2[1].openings_exhaust) == (1, 0)
    assert (s2[0].input_changes, s2[1].input_changes) == (1, 1)         # 0>E at 98; E>0 at 102


def test_a_change_of_w_just_before_a_step_is_the_earlier_steps():
    """w goes 0 -> S at sample 99 (the last of step 1) and back at 101: step 2 counts only the
    change at 101, not the one between 98 and 99."""
    ref = np.r_[np.zeros(100), np.full(100, 5 * MM)]
    sup = np.zeros(200)
    sup[99:101] = 1
    steps = m.step_metrics(FakeRun(ref, ref, sup))
    assert (steps[0].input_changes, steps[1].input_changes) == (1, 1)


def test_the_first_step_starts_from_the_first_sample():
    """The first step's origin is x1[0], where the plant starts, even when x1 moves at once."""
    ref = np.r_[np.full(100, 2 * MM), np.full(100, 5 * MM)]
    x1 = np.r_[1 * MM, np.full(99, 2 * MM), np.full(100, 5 * MM)]
    first, _ = m.step_metrics(FakeRun(ref, x1))
    assert first.from_mm == pytest.approx(1.0) and first.overshoot_mm == 0.0


def test_a_run_ending_inside_a_ramp_targets_its_last_sample():
    """A step's target is the reference's last sample in it: a run that stops 50 samples into a
    ramp to 5 mm targets where the ramp had got to."""
    ref = np.r_[np.zeros(100), np.linspace(0.0, 5 * MM, 100)[:50]]
    _, step = m.step_metrics(FakeRun(ref, ref))
    assert step.ref_mm == pytest.approx(ref[-1] * 1e3) and step.ref_mm != pytest.approx(ref[-2] * 1e3)


def test_no_reference_no_steps():
    assert m.steps_of(np.array([])) == [] and m.steps_of([]) == []


def test_the_engage_areas_tolerance_is_inclusive_at_both_ends():
    """The area is [3, 7] mm with 1e-12 m for rounding: a target exactly at 7 mm + 1e-12 m (or
    3 mm - 1e-12 m) is inside, the next double beyond is not."""
    lo, hi = m.ENGAGE_AREA
    for target, inside in [(hi + 1e-12, True), (np.nextafter(hi + 1e-12, 1.0), False),
                           (lo - 1e-12, True), (np.nextafter(lo - 1e-12, 0.0), False)]:
        ref = np.r_[np.zeros(50), np.full(200, target)]
        assert m.step_metrics(FakeRun(ref, ref))[1].in_engage_area is inside, target


def test_metrics_of_single_precision_arrays_are_computed_in_double():
    """A run handed in float32 (an MDF or parquet file) gives the metrics of the same values in
    float64, to the bit: the limit cycle's peak-to-peak and the air's differences are not
    rounded to single precision."""
    rng = np.random.default_rng(7)
    run = engage_step()
    run.x1 = (run.x1 + rng.normal(0.0, 0.3 * MM, 500)).astype(np.float32)
    run.air_in = np.cumsum(rng.uniform(0.0, 1e-4, 500)).astype(np.float32)
    run.air_out = np.cumsum(rng.uniform(0.0, 3e-4, 500)).astype(np.float32)
    run.ref = run.ref.astype(np.float32)
    as64 = engage_step()
    as64.x1, as64.air_in, as64.air_out, as64.ref = (np.asarray(a, np.float64) for a in (run.x1, run.air_in, run.air_out, run.ref))
    assert m.step_metrics(run) == m.step_metrics(as64)
    assert m.run_metrics(run) == m.run_metrics(as64)


def test_the_printed_requirement_and_headings_read_whole():
    """The requirement line and the comparison's heading as a reader sees them."""
    tot = m.run_metrics(engage_step())
    line = m.requirement_line(tot)
    assert line == "requirement (t<0.2mm <= 0.1 s, end |e| < 0.2 mm, targets in [3, 7] mm): 1 of 1 steps pass: MET"
    assert m.format_table(m.step_metrics(engage_step()), tot).splitlines()[-1] == "  " + line
    head = m.format_comparison([("cfg", tot)]).splitlines()[0]
    assert head == ("  configuration  req met  worst t<0.2mm[s]  worst end|e|[mm]  max overshoot[mm]"
                    "  open S/E   changes  air in/out[g]  local/global/off[s]")


@pytest.mark.skipif(np.finfo(np.longdouble).eps >= np.finfo(np.float64).eps,
                    reason="long double is double on this platform: no wider type to tell apart")
def test_a_long_double_reference_is_read_as_double():
    """The reference is read in double: one handed in long double (x86's 80 bits) gives the
    metrics of its values rounded to double, not errors computed in the wider type."""
    run = engage_step()
    run.ref = np.r_[np.zeros(100), np.full(400, np.longdouble(5) / np.longdouble(1000))]
    as64 = engage_step()
    as64.ref = np.asarray(run.ref, np.float64)
    assert m.step_metrics(run) == m.step_metrics(as64)
