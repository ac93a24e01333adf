"""SecOC on the Python side of the SocketCAN tests (docs/SAFETY.md, "SecOC"): an independent
CMAC-AES-128 (the `cryptography` package, not our C++ wrapper) to sign the TCU's reference
frames, to check every authentication frame clutch-plant and clutchd put on the bus, and to
build what a forger without the key can send."""
from __future__ import annotations

import json
import os
import sys
import tempfile
import time

SENSOR_ID, VALVE_CMD_ID, REFERENCE_ID = 0x100, 0x101, 0x110
AUTH_ID = {SENSOR_ID: 0x102, VALVE_CMD_ID: 0x103, REFERENCE_ID: 0x111}
DATA_ID = {SENSOR_ID: 0xC100, VALVE_CMD_ID: 0xC101, REFERENCE_ID: 0xC110}


def tag(key: bytes, data_id: int, data: bytes, freshness: int) -> bytes:
    from cryptography.hazmat.primitives.ciphers import algorithms  # not in the forger: it has no key
    from cryptography.hazmat.primitives.cmac import CMAC
    c = CMAC(algorithms.AES(key))
    c.update(data_id.to_bytes(2, "big") + bytes(data) + freshness.to_bytes(8, "big"))
    return c.finalize()


def auth_frame(key: bytes, can_id: int, data: bytes, freshness: int) -> bytes:
    """The authentication frame of the data frame `data` sent under can_id."""
    return (freshness & 0xFFFFFFFF).to_bytes(4, "little") + tag(key, DATA_ID[can_id], data, freshness)[:4]


def reconstruct(last: int, truncated: int) -> int:
    c = (last & ~0xFFFFFFFF) | truncated
    return c if c > last else c + (1 << 32)


def write_key(key: bytes) -> str:
    """A root-only key file (mode 0600) in a fresh private directory; returns its path."""
    d = tempfile.mkdtemp(prefix="clutchctl-secoc-")
    path = os.path.join(d, "secoc.key")
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(key.hex() + "\n")
    return path


def verify_log(key: bytes, msgs, can_id: int, reference: int = 0):
    """Pairs every data frame of can_id in a recorded bus with the authentication frame that
    follows it, as the receiver does: (verified, failed, unsure). A failed pair has the next
    freshness value (nothing of the stream is missing in between) and the wrong MAC; an unsure
    one fails with a gap in the freshness, where the log itself may have lost the matching half
    (candump drops frames in a loaded guest). A forger's frames fail or are unsure."""
    ok = bad = unsure = 0
    last = reference
    held = None
    for m in msgs:
        if m.arbitration_id == can_id:
            held = bytes(m.data)
        elif m.arbitration_id == AUTH_ID[can_id] and held is not None:
            a = bytes(m.data)
            fv = reconstruct(last, int.from_bytes(a[:4], "little"))
            if len(a) == 8 and tag(key, DATA_ID[can_id], held, fv)[:4] == a[4:]:
                ok += 1
                last = fv
            elif fv == last + 1 and last != reference:
                bad += 1
            else:
                unsure += 1
            held = None
    return ok, bad, unsure


def e2e_crc(data_id: int, data: bytes) -> int:
    """CRC-8 SAE J1850 of the Data ID (low, high) and data[1..7] (docs/CAN.md), as any node can."""
    reg = 0xFF
    for b in bytes([data_id & 0xFF, data_id >> 8]) + bytes(data[1:8]):
        reg ^= b
        for _ in range(8):
            reg = ((reg << 1) ^ 0x1D) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
    return reg ^ 0xFF


def forged_sensor(genuine: bytes, x1_mm: float, p_bar: float) -> bytes:
    """A sensor frame with the genuine counter + 1, the given reading and a correct CRC."""
    counter = genuine[1] & 0x0F
    counter = 0 if counter >= 14 else counter + 1
    raw = (counter << 8) | (round((x1_mm + 2.0) / 0.0005) << 16) | (round(p_bar / 1e-5) << 32)
    d = bytearray(raw.to_bytes(8, "little"))
    d[0] = e2e_crc(DATA_ID[SENSOR_ID], d)
    return bytes(d)


def forge(iface: str, scale: float, base: float, t_from: float, t_to: float) -> dict:
    """A node without the key on the sensor ID, from t_from to t_to [s of node time] after the
    wall-clock time `base`, every 3 ms: alternately a sensor frame with a correct CRC and the
    genuine counter + 1 claiming 0 mm, with a made-up MAC, and a genuine pair recorded 100 ms
    before (a replay). Light on the guest's one CPU: a raw socket of the standard library (in
    the guest importing python-can takes minutes), sleeps between its frames."""
    import socket
    import struct
    fmt = "=IB3x8s"  # struct can_frame
    sock = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    sock.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER,
                    struct.pack("=IIII", SENSOR_ID, 0x7FF, AUTH_ID[SENSOR_ID], 0x7FF))
    sock.bind((iface,))
    sock.setblocking(False)
    counts = {"forged": 0, "replayed": 0}
    seen = []  # (wall time, sensor data, auth data) of the pairs on the bus
    held = None
    nxt = base + t_from * scale
    k = 0
    try:
        while time.time() < base + t_to * scale:
            time.sleep(max(0.0, nxt - time.time()))
            nxt = max(nxt + 0.003 * scale, time.time())  # a starved forger skips, never bursts
            for _ in range(64):  # bounded: on a starved CPU the frames may come faster than it reads
                try:
                    can_id, _, data = struct.unpack(fmt, sock.recv(16))
                except BlockingIOError:
                    break
                if can_id == SENSOR_ID:
                    held = (time.time(), data)
                elif held is not None:
                    seen.append((held[0], held[1], data))
                    held = None
            del seen[:-400]
            if not seen:
                continue
            k += 1
            old = [p for p in seen if p[0] <= time.time() - 0.1 * scale]
            if k % 2 == 0 and old:
                _, data, auth = old[-1]
                counts["replayed"] += 1
            else:
                data = forged_sensor(seen[-1][1], 0.0, 1.2)
                auth = os.urandom(8)
                counts["forged"] += 1
            for can_id, d in ((SENSOR_ID, data), (AUTH_ID[SENSOR_ID], auth)):
                try:
                    sock.send(struct.pack(fmt, can_id, 8, d))
                except BlockingIOError:  # the TX queue is full: drop, as a real node would retry
                    pass
    finally:
        sock.close()
    return counts


if __name__ == "__main__" and len(sys.argv) == 5 and sys.argv[1] == "forge":
    # Started before the daemons (the guest's interpreter takes seconds to start): says
    # "ready", then reads the scenario's start time (wall clock) from stdin.
    print("ready", flush=True)
    base = float(sys.stdin.readline())
    print(json.dumps(forge(sys.argv[2], float(sys.argv[3]), base, *map(float, sys.argv[4].split(",")))))
