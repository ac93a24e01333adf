"""SecOC on the Python side of the SocketCAN tests (docs/SAFETY.md, "SecOC"): an independent
CMAC-AES-128 (the `cryptography` package, not our C++ wrapper) to sign the TCU's reference
frames, to check every authentication frame clutch-plant and clutchd put on the bus, and to
build what a forger without the key can send."""
from __future__ import annotations

import os
import tempfile

from cryptography.hazmat.primitives.ciphers import algorithms
from cryptography.hazmat.primitives.cmac import CMAC

SENSOR_ID, VALVE_CMD_ID, REFERENCE_ID = 0x100, 0x101, 0x110
AUTH_ID = {SENSOR_ID: 0x102, VALVE_CMD_ID: 0x103, REFERENCE_ID: 0x111}
DATA_ID = {SENSOR_ID: 0xC100, VALVE_CMD_ID: 0xC101, REFERENCE_ID: 0xC110}


def tag(key: bytes, data_id: int, data: bytes, freshness: int) -> bytes:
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
    follows it, as the receiver does: (verified, failed) counts, freshness strictly increasing.
    Frames of another sender on the ID (a forger's) fail, so the caller compares counts."""
    ok = bad = 0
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
            else:
                bad += 1
            held = None
    return ok, bad
