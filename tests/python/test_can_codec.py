"""The C++ CAN codec against can/clutchctl.dbc via cantools: identical bytes both ways, the
E2E CRC against an independent implementation of the spec, and the DBC layout against the
codec's own constants, so that the DBC and the codec cannot drift apart unnoticed."""
import importlib.util
import math
import re
import sys
from pathlib import Path

import cantools
import numpy as np
import pytest

import clutchctl
from clutchctl import _core

can = _core.can
ROOT = Path(__file__).resolve().parents[2]
DB = cantools.database.load_file(str(clutchctl.dbc_path()))  # can/clutchctl.dbc, as installed
LAYOUT = {s["name"]: s for s in can.layout()}
N = 3000


def crc8_j1850(data: bytes, reg: int = 0xFF) -> int:
    """Bitwise CRC-8 SAE J1850 register update: poly 0x1D, MSB first (no xor-out)."""
    for b in data:
        reg ^= b
        for _ in range(8):
            reg = ((reg << 1) ^ 0x1D) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
    return reg


def e2e_crc(data_id: int, data: bytes) -> int:
    """Profile 1 style, Data ID both bytes (low first), then data[1..7]; init and xor-out 0xFF."""
    return crc8_j1850(bytes([data_id & 0xFF, data_id >> 8]) + bytes(data[1:8])) ^ 0xFF


def message(name):
    return DB.get_message_by_name(name)


def data_id(msg) -> int:
    return msg.dbc.attributes["E2EDataID"].value


def pack(msg, values) -> bytes:
    """cantools packs the signals; the CRC byte is then computed here from the spec."""
    crc_name = next(s.name for s in msg.signals if s.name.endswith("_Crc"))
    raw = bytearray(msg.encode({**values, crc_name: 0}))
    raw[0] = e2e_crc(data_id(msg), raw)
    return bytes(raw)


def to_dbc(name, si):
    """SI -> DBC unit with the same operation as the codec (si / unit_si)."""
    return si / LAYOUT[name]["unit_si"]


def rng():
    return np.random.default_rng(20110601)


def uniform_si(r, name, n):
    s = LAYOUT[name]
    lo, hi = s["minimum"] * s["unit_si"], s["maximum"] * s["unit_si"]
    return r.uniform(lo, hi, n)


def on_grid_si(r, name, n):
    """Exact raw counts, and exact half counts (rounding ties), as SI values."""
    s = LAYOUT[name]
    raw = r.integers(s["raw_min"], s["raw_max"], n, endpoint=True).astype(float)
    raw[: n // 2] = np.minimum(raw[: n // 2] + 0.5, s["raw_max"])
    return (raw * s["scale"] + s["offset"]) * s["unit_si"]


def close(a, b, name):
    """Within half a resolution step (plus float noise), in SI."""
    s = LAYOUT[name]
    return abs(a - b) <= 0.5 * s["scale"] * s["unit_si"] * (1 + 1e-9) + 1e-12 * abs(b)


# ---- the DBC itself ------------------------------------------------------------------------


def test_dbc_loads_with_the_expected_frames():
    assert {m.name for m in DB.messages} == {f["name"] for f in can.frames()}
    for f in can.frames():
        msg = DB.get_message_by_frame_id(f["id"])
        assert msg.name == f["name"]
        assert msg.length == f["dlc"] == 8
        assert not msg.is_extended_frame and not msg.is_fd
        assert msg.cycle_time == round(f["cycle_s"] * 1000)
        assert msg.senders == [f["sender"]]
        assert data_id(msg) == f["data_id"]
    assert (can.SENSOR_ID, can.VALVE_CMD_ID, can.REFERENCE_ID, can.STATUS_ID, can.LOAD_ESTIMATE_ID) == (
        0x100, 0x101, 0x110, 0x180, 0x181)


def test_dbc_signal_layout_equals_the_codec_constants():
    dbc = {(m.frame_id, s.name): s for m in DB.messages for s in m.signals}
    assert set(dbc) == {(s["frame_id"], s["name"]) for s in can.layout()}
    for s in can.layout():
        d = dbc[(s["frame_id"], s["name"])]
        assert d.start == s["start_bit"], s["name"]
        assert d.length == s["length"], s["name"]
        assert d.byte_order == s["byte_order"], s["name"]
        assert d.is_signed == s["is_signed"], s["name"]
        assert d.scale == s["scale"], s["name"]
        assert d.offset == s["offset"], s["name"]
        assert d.minimum == pytest.approx(s["minimum"], rel=1e-12, abs=1e-12), s["name"]
        assert d.maximum == pytest.approx(s["maximum"], rel=1e-12, abs=1e-12), s["name"]
        assert (d.unit or "") == s["unit"], s["name"]
        invalid = [raw for raw, label in (d.choices or {}).items() if str(label) == "Invalid"]
        assert invalid == ([] if s["raw_invalid"] is None else [s["raw_invalid"]]), s["name"]


def norm(label):
    return str(label).replace("_", "").lower()


@pytest.mark.parametrize(
    "signal,enum",
    [("STS_ActiveLaw", can.LawCode), ("STS_OffReason", can.OffReasonCode), ("LDE_Mode", can.RobustModeCode)],
)
def test_dbc_value_tables_equal_the_codec_enums(signal, enum):
    choices = next(s for m in DB.messages for s in m.signals if s.name == signal).choices
    assert {k: norm(v) for k, v in choices.items()} == {int(v): norm(n) for n, v in enum.__members__.items()}
    assert max(choices) == LAYOUT[signal]["raw_max"]


def test_dbc_type_tables_cover_the_codec_codes():
    for name in ("REF_TypeRequest", "STS_ControllerType"):
        choices = next(s for m in DB.messages for s in m.signals if s.name == name).choices
        assert sorted(choices) == sorted(int(v) for v in can.TypeCode.__members__.values())
        for code in ("LOCAL", "GLOBAL", "COMBINED", "ROBUST", "PID", "SMC"):
            assert norm(choices[int(can.TypeCode.__members__[code])]) == norm(code)
        assert max(choices) == LAYOUT[name]["raw_max"]


def test_the_bus_codes_equal_the_controller_enums():
    """IV's type, reasons and modes as the controller numbers them."""
    for code, t in (("ROBUST", _core.ControllerType.ROBUST), ("PID", _core.ControllerType.PID),
                    ("SMC", _core.ControllerType.SMC)):
        assert int(can.TypeCode.__members__[code]) == int(t)
    for name, r in _core.OffReason.__members__.items():
        assert int(can.OffReasonCode.__members__[name]) == int(r)
    for name, m in _core.RobustMode.__members__.items():
        assert int(can.RobustModeCode.__members__[name]) == int(m)


def test_dbc_fault_comment_lists_the_codec_fault_bits():
    comment = message("ClutchStatus").get_signal_by_name("STS_FaultCode").comment
    listed = {name: int(bit) for bit, name in re.findall(r"bit (\d+) (\w+)", comment)}
    assert listed == can.fault_bits()


# ---- CRC -----------------------------------------------------------------------------------


def test_crc_matches_an_independent_implementation():
    assert can.crc8_j1850(b"123456789") == 0x4B == crc8_j1850(b"123456789") ^ 0xFF
    assert (can.CRC_POLY, can.CRC_INIT, can.CRC_XOR_OUT) == (0x1D, 0xFF, 0xFF)
    r = rng()
    for _ in range(N):
        data = r.integers(0, 256, r.integers(0, 17)).astype(np.uint8).tobytes()
        assert can.crc8_j1850(data) == crc8_j1850(data) ^ 0xFF
        frame = r.integers(0, 256, 8).astype(np.uint8).tobytes()
        did = int(r.integers(0, 1 << 16))
        assert can.e2e_crc(did, frame) == e2e_crc(did, frame)


# ---- frames, both ways ---------------------------------------------------------------------


def check_both_ways(msg, values, cpp_bytes, decoded_cpp, compare):
    """cantools bytes == C++ bytes; each side decodes the other's bytes to the same values."""
    ref = pack(msg, values)
    assert cpp_bytes == ref, (values, cpp_bytes.hex(), ref.hex())
    assert cpp_bytes[0] == e2e_crc(data_id(msg), cpp_bytes)
    compare(msg.decode(cpp_bytes, decode_choices=False), values)
    status, frame = decoded_cpp(ref)
    assert status == can.DecodeStatus.OK
    return frame


def counters(r, n):
    return r.integers(0, can.COUNTER_MAX, n, endpoint=True)


@pytest.mark.parametrize("values", ["uniform", "grid"])
def test_sensor_frame_matches_cantools(values):
    r = rng()
    gen = uniform_si if values == "uniform" else on_grid_si
    x1 = gen(r, "SNS_Position", N)
    p = gen(r, "SNS_Pressure", N)
    msg = message("ClutchSensor")
    for xi, pi, ci in zip(x1, p, counters(r, N)):
        xi, pi, ci = float(xi), float(pi), int(ci)
        vals = {"SNS_AliveCounter": ci, "SNS_Position": to_dbc("SNS_Position", xi),
                "SNS_Pressure": to_dbc("SNS_Pressure", pi)}

        def cmp(dec, v):
            assert dec["SNS_AliveCounter"] == v["SNS_AliveCounter"]
            assert close(dec["SNS_Position"] * 1e-3, xi, "SNS_Position")
            assert close(dec["SNS_Pressure"] * 1e5, pi, "SNS_Pressure")

        f = check_both_ways(msg, vals, can.encode(can.SensorFrame(xi, pi, ci)), can.decode_sensor, cmp)
        assert close(f.x1_m, xi, "SNS_Position") and close(f.p_pa, pi, "SNS_Pressure")
        assert f.counter == ci


def test_sensor_saturation_and_invalid_marker_match_cantools():
    msg = message("ClutchSensor")
    lo = {n: LAYOUT[n]["minimum"] for n in ("SNS_Position", "SNS_Pressure")}
    hi = {n: LAYOUT[n]["maximum"] for n in ("SNS_Position", "SNS_Pressure")}
    cases = [((-1.0, -1e6), lo), ((1.0, 1e9), hi), ((-math.inf, -math.inf), lo), ((math.inf, math.inf), hi)]
    for (x, p), want in cases:
        got = can.encode(can.SensorFrame(x, p, 2))
        assert got == pack(msg, {"SNS_AliveCounter": 2, **want})
    got = can.encode(can.SensorFrame(math.nan, math.nan, 2))
    assert got == pack(msg, {"SNS_AliveCounter": 2, "SNS_Position": "Invalid", "SNS_Pressure": "Invalid"})
    dec = msg.decode(got)
    assert dec["SNS_Position"] == "Invalid" and dec["SNS_Pressure"] == "Invalid"
    status, f = can.decode_sensor(got)
    assert status == can.DecodeStatus.OK and math.isnan(f.x1_m) and math.isnan(f.p_pa)


def test_valve_cmd_frame_matches_cantools():
    msg = message("ClutchValveCmd")
    for c in range(can.COUNTER_MAX + 1):
        for supply, exhaust in ((False, False), (True, False), (False, True)):
            vals = {"VLV_AliveCounter": c, "VLV_Supply": int(supply), "VLV_Exhaust": int(exhaust)}

            def cmp(dec, v):
                assert {k: dec[k] for k in v} == v

            f = check_both_ways(msg, vals, can.encode(can.ValveCmdFrame(supply, exhaust, c)),
                                can.decode_valve_cmd, cmp)
            assert (f.supply, f.exhaust, f.counter) == (supply, exhaust, c)
    # Both open: never sent (both closed instead), rejected when a faulty sender does.
    assert can.encode(can.ValveCmdFrame(True, True, 3)) == can.encode(can.ValveCmdFrame(False, False, 3))
    both = pack(msg, {"VLV_AliveCounter": 3, "VLV_Supply": 1, "VLV_Exhaust": 1})
    status, f = can.decode_valve_cmd(both)
    assert status == can.DecodeStatus.OUT_OF_RANGE and not f.supply and not f.exhaust


@pytest.mark.parametrize("values", ["uniform", "grid"])
def test_reference_frame_matches_cantools(values):
    r = rng()
    x = (uniform_si if values == "uniform" else on_grid_si)(r, "REF_TargetPosition", N)
    msg = message("ClutchReference")
    types = list(can.TypeCode.__members__.values())
    for xi, ci, en, ti in zip(x, counters(r, N), r.integers(0, 2, N), r.integers(0, len(types), N)):
        xi, ci, en, t = float(xi), int(ci), bool(en), types[int(ti)]
        vals = {"REF_AliveCounter": ci, "REF_Enable": int(en), "REF_TypeRequest": int(t),
                "REF_TargetPosition": to_dbc("REF_TargetPosition", xi)}

        def cmp(dec, v):
            assert {k: dec[k] for k in ("REF_AliveCounter", "REF_Enable", "REF_TypeRequest")} == \
                {k: v[k] for k in ("REF_AliveCounter", "REF_Enable", "REF_TypeRequest")}
            assert close(dec["REF_TargetPosition"] * 1e-3, xi, "REF_TargetPosition")

        f = check_both_ways(msg, vals, can.encode(can.ReferenceFrame(xi, en, t, ci)), can.decode_reference, cmp)
        assert close(f.x1_ref_m, xi, "REF_TargetPosition")
        assert (f.enable, f.type_request, f.counter) == (en, t, ci)
    got = can.encode(can.ReferenceFrame(math.nan, True, can.TypeCode.LOCAL, 1))
    assert message("ClutchReference").decode(got)["REF_TargetPosition"] == "Invalid"
    # The one undefined code of the 3-bit request is rejected, not aliased.
    seven = bytearray(pack(msg, {"REF_AliveCounter": 1, "REF_Enable": 1, "REF_TypeRequest": 0,
                                 "REF_TargetPosition": 5.0}))
    seven[1] |= 0xE0
    seven[0] = e2e_crc(data_id(msg), seven)
    status, f = can.decode_reference(bytes(seven))
    assert status == can.DecodeStatus.OUT_OF_RANGE and not f.enable


def test_status_frame_matches_cantools():
    r = rng()
    msg = message("ClutchStatus")
    laws = list(can.LawCode.__members__.values())
    reasons = list(can.OffReasonCode.__members__.values())
    types = list(can.TypeCode.__members__.values())
    late = np.concatenate([uniform_si(r, "STS_MaxLateness", N // 2), on_grid_si(r, "STS_MaxLateness", N - N // 2)])
    for k in range(N):
        f_in = can.StatusFrame(
            law=laws[int(r.integers(0, len(laws)))], enabled=bool(r.integers(0, 2)),
            timing_limited=bool(r.integers(0, 2)), off_reason=reasons[int(r.integers(0, len(reasons)))],
            controller_type=types[int(r.integers(0, len(types)))], faults=int(r.integers(0, 1 << 16)),
            overruns=int(r.integers(0, 256)), max_lateness_s=float(late[k]),
            sensor_rx_errors=int(r.integers(0, 16)), reference_rx_errors=int(r.integers(0, 16)),
            counter=int(r.integers(0, can.COUNTER_MAX + 1)))
        vals = {"STS_AliveCounter": f_in.counter, "STS_ActiveLaw": int(f_in.law), "STS_Enabled": int(f_in.enabled),
                "STS_TimingLimited": int(f_in.timing_limited), "STS_OffReason": int(f_in.off_reason),
                "STS_ControllerType": int(f_in.controller_type), "STS_FaultCode": f_in.faults,
                "STS_OverrunCount": f_in.overruns, "STS_MaxLateness": to_dbc("STS_MaxLateness", f_in.max_lateness_s),
                "STS_SensorRxErrors": f_in.sensor_rx_errors, "STS_ReferenceRxErrors": f_in.reference_rx_errors}

        def cmp(dec, v):
            for key, want in v.items():
                if key == "STS_MaxLateness":
                    assert close(dec[key] * 1e-6, f_in.max_lateness_s, key)
                else:
                    assert dec[key] == want, key

        f = check_both_ways(msg, vals, can.encode(f_in), can.decode_status, cmp)
        for attr in ("law", "enabled", "timing_limited", "off_reason", "controller_type", "faults", "overruns",
                     "sensor_rx_errors", "reference_rx_errors", "counter"):
            assert getattr(f, attr) == getattr(f_in, attr), attr
        assert close(f.max_lateness_s, f_in.max_lateness_s, "STS_MaxLateness")


LDE_SI = {"LDE_Kl": "Kl_n", "LDE_Ml": "Ml_n_per_m", "LDE_Ll": "Ll_per_m", "LDE_Fc": "Fc_n",
          "LDE_PeqStd": "p_eq_std_pa"}


@pytest.mark.parametrize("values", ["uniform", "grid"])
def test_load_estimate_frame_matches_cantools(values):
    r = rng()
    gen = uniform_si if values == "uniform" else on_grid_si
    si = {name: gen(r, name, N) for name in LDE_SI}
    modes = list(can.RobustModeCode.__members__.values())
    msg = message("ClutchLoadEstimate")
    for k in range(N):
        kw = {attr: float(si[name][k]) for name, attr in LDE_SI.items()}
        f_in = can.LoadEstimateFrame(mode=modes[int(r.integers(0, len(modes)))], updates=int(r.integers(0, 16)),
                                     counter=int(r.integers(0, can.COUNTER_MAX + 1)), **kw)
        vals = {"LDE_AliveCounter": f_in.counter, "LDE_Updates": f_in.updates, "LDE_Mode": int(f_in.mode),
                **{name: to_dbc(name, kw[attr]) for name, attr in LDE_SI.items()}}

        def cmp(dec, v):
            for key in ("LDE_AliveCounter", "LDE_Updates", "LDE_Mode"):
                assert dec[key] == v[key], key
            for name, attr in LDE_SI.items():
                assert close(dec[name] * LAYOUT[name]["unit_si"], kw[attr], name)

        f = check_both_ways(msg, vals, can.encode(f_in), can.decode_load_estimate, cmp)
        assert (f.mode, f.updates, f.counter) == (f_in.mode, f_in.updates, f_in.counter)
        for name, attr in LDE_SI.items():
            assert close(getattr(f, attr), kw[attr], name)


def test_load_estimate_saturation_invalid_and_bad_mode():
    msg = message("ClutchLoadEstimate")
    hi = {name: LAYOUT[name]["maximum"] for name in LDE_SI}
    lo = {name: LAYOUT[name]["minimum"] for name in LDE_SI}
    big = can.LoadEstimateFrame(updates=200, counter=4, **{a: 1e9 for a in LDE_SI.values()})
    assert can.encode(big) == pack(msg, {"LDE_AliveCounter": 4, "LDE_Updates": 15, "LDE_Mode": 0, **hi})
    neg = can.LoadEstimateFrame(counter=4, **{a: -math.inf for a in LDE_SI.values()})
    assert can.encode(neg) == pack(msg, {"LDE_AliveCounter": 4, "LDE_Updates": 0, "LDE_Mode": 0, **lo})
    nan = can.encode(can.LoadEstimateFrame(counter=4, **{a: math.nan for a in LDE_SI.values()}))
    assert nan == pack(msg, {"LDE_AliveCounter": 4, "LDE_Updates": 0, "LDE_Mode": 0,
                             **{name: "Invalid" for name in LDE_SI}})
    status, f = can.decode_load_estimate(nan)
    assert status == can.DecodeStatus.OK and all(math.isnan(getattr(f, a)) for a in LDE_SI.values())
    bad = pack(msg, {"LDE_AliveCounter": 4, "LDE_Updates": 0, "LDE_Mode": 0, **lo})
    bad = bytearray(bad)
    bad[7] |= 0xE0  # mode 7
    bad[0] = e2e_crc(data_id(msg), bad)
    status, f = can.decode_load_estimate(bytes(bad))
    assert status == can.DecodeStatus.OUT_OF_RANGE and f.counter == can.COUNTER_INVALID
    # A status frame's bytes fail under the load estimate's Data ID.
    assert can.decode_load_estimate(can.encode(can.StatusFrame()))[0] == can.DecodeStatus.BAD_CRC


# ---- E2E semantics seen from Python --------------------------------------------------------


def test_decode_rejects_bad_dlc_crc_counter():
    good = can.encode(can.SensorFrame(5e-3, 3e5, 4))
    assert can.decode_sensor(good)[0] == can.DecodeStatus.OK
    assert can.decode_sensor(good[:7])[0] == can.DecodeStatus.BAD_DLC
    assert can.decode_sensor(good, dlc=9)[0] == can.DecodeStatus.BAD_DLC
    bad = bytes([good[0] ^ 0x01]) + good[1:]
    status, f = can.decode_sensor(bad)
    assert status == can.DecodeStatus.BAD_CRC and math.isnan(f.x1_m) and f.counter == can.COUNTER_INVALID
    c15 = bytearray(good)
    c15[1] |= 0x0F
    c15[0] = e2e_crc(can.frames()[0]["data_id"], c15)
    assert can.decode_sensor(bytes(c15))[0] == can.DecodeStatus.BAD_COUNTER
    # Another frame's bytes fail the CRC through the Data ID.
    assert can.decode_valve_cmd(good)[0] == can.DecodeStatus.BAD_CRC
    with pytest.raises(ValueError):
        can.decode_sensor(bytes(9))


def test_counter_helpers():
    assert [can.next_counter(c) for c in (0, 13, 14)] == [1, 14, 0]
    assert can.check_counter(14, 0) == can.CounterStatus.OK
    assert can.check_counter(3, 3) == can.CounterStatus.REPEATED
    assert can.check_counter(3, 6, max_delta=3) == can.CounterStatus.OK_SOME_LOST
    assert can.check_counter(3, 7, max_delta=3) == can.CounterStatus.WRONG_SEQUENCE
    t = can.CounterTracker(max_delta=2)
    assert [t.update(c) for c in (5, 6, 8, 8, 12)] == [
        can.CounterStatus.INITIAL, can.CounterStatus.OK, can.CounterStatus.OK_SOME_LOST,
        can.CounterStatus.REPEATED, can.CounterStatus.WRONG_SEQUENCE]


# ---- bus load (can/busload.py, the numbers in docs/CAN.md) ---------------------------------


def load_busload():
    spec = importlib.util.spec_from_file_location("busload", ROOT / "can" / "busload.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def test_busload_with_secoc_matches_the_docs():
    """The SecOC authentication frames (only with a key) double the 1 ms traffic: 1 Mbit/s only."""
    bl = load_busload()
    rows = bl.frame_rows(DB, secoc=True)
    auth = [r for r in rows if r.name.endswith("Auth")]
    assert [r.frame_id for r in auth] == [0x102, 0x103, 0x111]
    for m in (DB.get_message_by_frame_id(r.frame_id) for r in auth):
        assert m.dbc.attributes["SecOCAuthenticates"].value == {0x102: 0x100, 0x103: 0x101, 0x111: 0x110}[m.frame_id]
        assert m.cycle_time == DB.get_message_by_frame_id(m.dbc.attributes["SecOCAuthenticates"].value).cycle_time
    assert sum(r.rate_hz for r in rows) == 4500  # with the supervisor frame (0x182)
    assert sum(r.rate_hz * r.bits_nominal for r in rows) == 499_500
    assert sum(r.rate_hz * r.bits_worst for r in rows) == 607_500
    rt = dict(zip((r.name for r in rows), bl.response_times(rows, 1_000_000)))
    assert round(rt["ClutchValveCmdAuth"] * 1e6) == 675 and all(
        t <= r.cycle_s for t, r in zip(rt.values(), rows))
    assert math.isinf(max(bl.response_times(rows, 500_000)))
    for doc in ("CAN.md", "SAFETY.md"):
        text = (ROOT / "docs" / doc).read_text()
        for number in ("499 500", "607 500", "60.8 %", "121.5 %", "675 µs"):
            assert number in text, (doc, number)


def test_busload_numbers_match_the_doc():
    bl = load_busload()
    rows = bl.frame_rows(DB)
    assert sum(r.rate_hz for r in rows) == 2400
    assert sum(r.rate_hz * r.bits_nominal for r in rows) == 266_400
    assert sum(r.rate_hz * r.bits_worst for r in rows) == 324_000
    doc = (ROOT / "docs" / "CAN.md").read_text()
    for text in ("266 400", "324 000", "53.3 %", "64.8 %", "26.6 %", "32.4 %"):
        assert text in doc, text
    # Without the load estimate frame (controllers I-III and the baselines).
    rest = [r for r in rows if r.name != "ClutchLoadEstimate"]
    assert sum(r.rate_hz * r.bits_nominal for r in rest) == 255_300
    assert sum(r.rate_hz * r.bits_worst for r in rest) == 310_500
    for text in ("255 300", "310 500"):
        assert text in doc, text
    rt = bl.response_times(rows, 500_000)
    assert all(r <= row.cycle_s for r, row in zip(rt, rows))
