"""``clutchctl calibrate``: the excitation plan, and a bench's logs to clutch.toml.

  clutchctl calibrate plan --valveset 2 --out plan.csv [--seconds 120]
  clutchctl calibrate bench.blf [more logs] --valveset 2 --out clutch.toml [--report DIR] [--json FILE]
      [--design-bootstrap N --plan PLAN]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any


def _cmd(args: argparse.Namespace) -> int:
    from ..cli_common import UserError
    from ..metrics import to_jsonable
    from .plan import plan_csv
    if args.logs and args.logs[0] == "plan" and not os.path.exists("plan"):
        if len(args.logs) > 1:
            raise UserError("calibrate plan takes no logs (give --valveset, --out and optionally --seconds)")
        if not args.out:
            raise UserError("calibrate plan: --out PLAN.csv is required")
        try:
            text = plan_csv(args.valveset, 120.0 if args.seconds is None else args.seconds)
        except ValueError as e:
            raise UserError(str(e)) from None
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)
        print(f"wrote {args.out}: run it with `clutchctl simulate --sequence {args.out} --controller IV "
              f"--valveset {args.valveset}` or on a bench with `clutchctl bridge --node tcu -i socketcan -c can0 "
              f"--sequence {args.out} --repeats 1`")
        return 0
    if args.seconds is not None:
        raise UserError("--seconds is an option of `calibrate plan`")
    if args.plan is not None and not args.design_bootstrap:
        raise UserError("--plan is read by --design-bootstrap N (the plan the bench ran, repeated N times)")
    if not args.out:
        raise UserError("calibrate: --out clutch.toml is required")
    if not args.out.lower().endswith(".toml"):
        raise UserError(f"--out {args.out!r}: the calibration is a .toml file")
    from .pipeline import calibrate
    from .record import CalibrationInputError
    try:
        cal = calibrate(args.logs, args.valveset, base=args.base, supply_bar=args.supply_bar, progress=True,
                        design_bootstrap=args.design_bootstrap, plan=args.plan)
    except CalibrationInputError as e:
        raise UserError(str(e)) from None
    cal.to_toml(args.out)
    print(cal.text())
    fitp = cal.fit.get("position_fit_percent")
    fitq = cal.fit.get("pressure_fit_percent")
    if fitp is not None:
        print(f"held-out segments: position fit {fitp:.1f} %, pressure fit {fitq:.1f} % "
              f"({cal.fit['segments_held_out']} segments)")
    print(f"fit in {cal.fit['seconds']:.1f} s; cost per residual {cal.fit['cost_per_residual']:.2f} "
          "(about 0.5 when the model explains the data down to the sensor noise)")
    if cal.fit.get("design_replicates"):
        print(f"intervals: the wider of the log's own and {cal.fit['design_replicates']} repeats of the plan on the "
              "calibrated model (the design bootstrap)")
    print(f"wrote {args.out}")
    if args.report:
        print(f"wrote {cal.report(args.report)}")
    if args.json:
        text = json.dumps(to_jsonable(cal.as_dict()), indent=2)
        if args.json == "-":
            sys.stdout.write(text + "\n")
        else:
            with open(args.json, "w", encoding="utf-8") as f:
                f.write(text + "\n")
    return 0


def register_cli(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "calibrate", help="a bench's CAN logs to this clutch's model (clutch.toml), or the excitation plan",
        description="`clutchctl calibrate plan --valveset V --out PLAN.csv` writes the excitation plan (a "
                    "sequence file). `clutchctl calibrate LOG [LOG ...] --valveset V --out clutch.toml` fits "
                    "the plant model to the logs (any python-can log: .asc .blf .csv .db .log .mf4 .trc, "
                    "candump -L; or run files of `clutchctl simulate --npz/--csv/--parquet`): load curve, "
                    "friction, valve latencies and capacities, V0, M, D, with 95 % intervals; a parameter "
                    "the data do not determine is marked so and held at the preset. clutch.toml goes "
                    "wherever a plant preset does (--plant clutch.toml). docs/CALIBRATION.md. Exit 2: "
                    "input it cannot use (one line saying why).")
    p.add_argument("logs", nargs="+", metavar="LOG", help="logs or run files (or the word 'plan')")
    p.add_argument("--valveset", type=int, choices=(1, 2), default=2, help="the actuator's valveset (default 2)")
    p.add_argument("--out", metavar="FILE", help="clutch.toml to write (plan: the sequence file)")
    p.add_argument("--report", metavar="DIR", help="write the report page with figures into DIR")
    p.add_argument("--json", metavar="FILE", help="the result as JSON into FILE ('-': stdout)")
    p.add_argument("--supply-bar", type=float, default=None,
                   help="the bench's supply pressure [bar, absolute] (default: the preset's 9.5)")
    p.add_argument("--base", choices=("truck", "realistic", "paper"), default="truck",
                   help="preset the uncalibrated quantities come from (default truck)")
    p.add_argument("--seconds", type=float, default=None, help="plan: its length [s] (30-300, default 120)")
    p.add_argument("--design-bootstrap", type=int, default=0, metavar="N",
                   help="widen the intervals by N repeats of the plan on the calibrated model, each calibrated "
                        "again: the run-to-run spread one log cannot show (needs --plan; costs about N "
                        "calibrations, on 2 processes; docs/CALIBRATION.md)")
    p.add_argument("--plan", metavar="PLAN", help="the sequence file the bench ran (--design-bootstrap repeats it)")
    p.set_defaults(fn=_cmd)
