#!/usr/bin/env python3
"""Bus load and worst-case response times of the clutchctl frames, from the DBC.

Reproduces the numbers in docs/CAN.md. Cycle times come from the GenMsgCycleTime attributes.
Usage: python can/busload.py [--secoc] [path/to/clutchctl.dbc]   (needs cantools: the `can` extra)
  --secoc  with the SecOC authentication frames (sent only when clutchd has a key)

Frame length of a classic CAN data frame with n data bytes, in bits:
  standard (11-bit ID): 47 + 8n without stuff bits; the 34 + 8n bits from SOF to the end of
  the CRC are stuffed, at most floor((34 + 8n - 1) / 4) stuff bits: 111 and 135 bits for n = 8.
  extended (29-bit ID): 67 + 8n, stuffed region 54 + 8n.
Response times: the sufficient test of Davis, Burns, Bril and Lukkien (2007), "Controller Area
Network (CAN) schedulability analysis: Refuted, revisited and revised", Real-Time Systems
35(3):239-272, with zero queuing jitter and only these frames on the bus:
  w = max(B, C) + sum over higher-priority k of ceil((w + tau_bit) / T_k) * C_k,  R = w + C,
  B = the longest lower-priority frame, all with worst-case stuffing.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

BITRATES = (500_000, 1_000_000)


@dataclass
class Row:
    name: str
    frame_id: int
    cycle_s: float
    rate_hz: float
    bits_nominal: int
    bits_worst: int


def frame_bits(n_bytes: int, extended: bool) -> tuple[int, int]:
    """(bits without stuffing, bits with worst-case stuffing) incl. the 3-bit interframe space."""
    fixed, stuffed = (67, 54) if extended else (47, 34)
    nominal = fixed + 8 * n_bytes
    return nominal, nominal + (stuffed + 8 * n_bytes - 1) // 4


def is_secoc_auth(m) -> bool:
    """A SecOC authentication frame (DBC attribute SecOCAuthenticates, the ID it authenticates)."""
    a = m.dbc.attributes.get("SecOCAuthenticates") if m.dbc is not None else None
    return a is not None and a.value != 0


def frame_rows(db, secoc: bool = False) -> list[Row]:
    rows = []
    for m in sorted(db.messages, key=lambda m: m.frame_id):  # lower ID = higher priority
        if is_secoc_auth(m) and not secoc:
            continue
        if not m.cycle_time:
            raise ValueError(f"{m.name} has no GenMsgCycleTime")
        nominal, worst = frame_bits(m.length, m.is_extended_frame)
        cycle_s = m.cycle_time / 1000.0
        rows.append(Row(m.name, m.frame_id, cycle_s, 1000.0 / m.cycle_time, nominal, worst))
    return rows


def response_times(rows: list[Row], bitrate: float) -> list[float]:
    """Worst-case response time [s] of each frame (rows in priority order); inf if unbounded."""
    tau = 1.0 / bitrate
    out = []
    for i, row in enumerate(rows):
        c = row.bits_worst * tau
        b = max([r.bits_worst * tau for r in rows[i + 1:]] + [c])
        w = b
        for _ in range(1000):
            w_next = b + sum(math.ceil((w + tau) / r.cycle_s) * r.bits_worst * tau for r in rows[:i])
            if math.isclose(w_next, w, rel_tol=0.0, abs_tol=1e-12):
                break
            w = w_next
            if w > 10 * row.cycle_s:
                w = math.inf
                break
        out.append(w + c)
    return out


def main(path: str, secoc: bool = False) -> None:
    try:
        import cantools
    except ModuleNotFoundError:
        print("can/busload.py: error: cantools is not installed: pip install 'clutchctl[can]'", file=sys.stderr)
        raise SystemExit(2) from None
    db = cantools.database.load_file(path)
    rows = frame_rows(db, secoc)
    print("with the SecOC authentication frames" if secoc else "without SecOC (no key configured)")
    n = max([len(r.name) for r in rows] + [len("frame")])
    print(f"{'frame':<{n}} {'ID':>6} {'period':>8} {'frames/s':>9} {'bits':>5} {'bits*':>5} "
          f"{'bit/s':>8} {'bit/s*':>8}")
    for r in rows:
        print(f"{r.name:<{n}} {r.frame_id:>#6x} {r.cycle_s * 1e3:>6g}ms {r.rate_hz:>9g} {r.bits_nominal:>5} "
              f"{r.bits_worst:>5} {r.rate_hz * r.bits_nominal:>8g} {r.rate_hz * r.bits_worst:>8g}")
    nominal = sum(r.rate_hz * r.bits_nominal for r in rows)
    worst = sum(r.rate_hz * r.bits_worst for r in rows)
    print(f"{'total':<{n}} {'':>6} {'':>8} {sum(r.rate_hz for r in rows):>9g} {'':>5} {'':>5} "
          f"{nominal:>8g} {worst:>8g}")
    print("(* = worst-case bit stuffing)")
    print()
    for br in BITRATES:
        print(f"{br / 1000:g} kbit/s: load {100 * nominal / br:.1f} % nominal, {100 * worst / br:.1f} % worst case")
    print()
    print("worst-case response time [us] (Davis et al. 2007, sufficient test, no jitter, no other traffic)")
    print(f"{'frame':<{n}} " + " ".join(f"{br / 1000:>9g}k" for br in BITRATES) + f" {'deadline':>9}")
    rts = [response_times(rows, br) for br in BITRATES]
    for i, r in enumerate(rows):
        print(f"{r.name:<{n}} " + " ".join(f"{rt[i] * 1e6:>10.0f}" for rt in rts) + f" {r.cycle_s * 1e6:>9.0f}")


if __name__ == "__main__":
    args = sys.argv[1:]
    with_secoc = "--secoc" in args
    args = [a for a in args if a != "--secoc"]
    main(args[0] if args else str(Path(__file__).with_name("clutchctl.dbc")), with_secoc)
