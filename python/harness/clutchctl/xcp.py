"""XCP on CAN: the controller node as an XCP slave, and its A2L (docs/XCP.md).

The protocol is the C++ slave of ``cpp/node/xcp.hpp`` (``_core.node.XcpSlave``), the very one
``clutchd`` runs; this module puts it on a python-can bus beside the controller node
(:class:`XcpControllerBridge`, a :class:`clutchctl.canbridge.ControllerBridge`) and writes the
A2L (:func:`a2l_text`, ``clutchctl a2l OUT.a2l``) from the parameter registry and the signal
list, as ``clutchd --a2l OUT`` does.

Accepted calibration writes are logged through :mod:`logging` (logger ``clutchctl.xcp``).
"""
from __future__ import annotations

import argparse
import logging
from typing import Any, List, Optional, Tuple

from . import _core, canbridge
from .params import controller_list

node = _core.node
log = logging.getLogger(__name__)

CRO_ID: int = node.XCP_CRO_ID  # master -> slave (commands)
DTO_ID: int = node.XCP_DTO_ID  # slave -> master (responses, DAQ)

Frame = Tuple[int, bytes]


class XcpControllerBridge(canbridge.ControllerBridge):
    """The controller node with its XCP slave, in the runner's order per period: the queued XCP
    commands answered (between ticks: a calibration write lands here), the node's tick, then the
    DAQ sample of that tick."""

    def __init__(self, config: Optional[Any] = None, **kw: Any) -> None:
        super().__init__(config, **kw)
        self.xcp = node.XcpSlave(self.node)
        self.writes: List[dict] = []  # every accepted write, as logged

    def receive(self, msg, now_ns: int) -> None:
        if (not msg.is_error_frame and not msg.is_extended_id and not msg.is_remote_frame
                and self.xcp.on_frame(msg.arbitration_id, bytes(msg.data))):
            return
        super().receive(msg, now_ns)

    def tick(self, now_ns: int, periods: int = 1) -> List[Frame]:
        out = list(self.xcp.service())
        for w in self.xcp.pop_writes():
            log.info("xcp: %s %.17g -> %.17g at tick %d", w["name"], w["before"], w["after"], w["tick"])
            self.writes.append(w)
        out += super().tick(now_ns, periods)
        out += self.xcp.sample(self.last_tick)
        return out


def a2l_text(config: Optional[Any] = None, *, bitrate: int = 1_000_000, **kw: Any) -> str:
    """The A2L of the controller node built from ``config`` (a ControllerNodeConfig; default:
    :func:`clutchctl.canbridge.controller_config` of ``kw``)."""
    cfg = config if config is not None else canbridge.controller_config(**kw)
    n = node.ControllerNode(cfg)
    from . import __version__
    return node.XcpSlave(n).a2l(version=__version__, bitrate=int(bitrate))


def _cmd_a2l(args: argparse.Namespace) -> int:
    if args.config is not None:
        text = a2l_text(config_file=args.config, bitrate=args.bitrate)
    else:
        text = a2l_text(valveset=args.valveset, controller=args.controller, bitrate=args.bitrate)
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(text)
    print(f"{args.out}: {text.count('/begin CHARACTERISTIC')} characteristics, "
          f"{text.count('/begin MEASUREMENT')} measurements, XCP on CAN 0x{CRO_ID:X}/0x{DTO_ID:X}")
    return 0


def register_cli(sub: Any) -> None:
    p = sub.add_parser("a2l", help="write the A2L of clutchd's XCP slave (parameters, signals, CAN IDs)",
                       description="Writes the ASAM MCD-2 MC (A2L) description of the controller "
                                   "node's XCP on CAN slave: every controller parameter a "
                                   "CHARACTERISTIC, every signal a MEASUREMENT, IF_DATA XCP_ON_CAN "
                                   "with the CAN IDs (docs/XCP.md). Same text as clutchd --a2l.")
    p.add_argument("out", metavar="OUT.a2l")
    p.add_argument("--valveset", type=int, choices=(1, 2), default=1, help="Appendix A preset (default 1)")
    p.add_argument("--controller", default="III", help=controller_list("III"))
    p.add_argument("--config", default=None, metavar="clutch.toml", help="clutchd's configuration file (instead of --valveset/--controller)")
    p.add_argument("--bitrate", type=int, default=1_000_000, help="bus bitrate in the A2L [bit/s] (default 1000000)")
    p.set_defaults(fn=_cmd_a2l)
