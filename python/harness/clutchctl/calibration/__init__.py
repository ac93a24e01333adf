"""Calibration: a bench's CAN log becomes that clutch's model, with honest uncertainty
(docs/CALIBRATION.md).

    cal = clutchctl.calibrate(["bench.blf"], valveset=2)
    cal.table(); cal.intervals; cal.to_toml("clutch.toml"); cal.report("report/")
    run = clutchctl.simulate(ref, "IV", 2, plant="clutch.toml")

:mod:`.plan` writes the excitation plan, :mod:`.record` reads logs and run files,
:mod:`.fit` holds the staged grey-box fit, :mod:`.pipeline` runs it, :mod:`.result` is the
Calibration and its clutch.toml, :mod:`.report` the page with figures, :mod:`.cli` the
``clutchctl calibrate`` command.
"""
from .pipeline import calibrate
from .plan import plan_csv, plan_points, plan_reference
from .record import CalibrationInputError, Record, load_record
from .result import Calibration, ClutchFileError, Estimate, is_clutch_file, plant_from_file, read_clutch_toml

__all__ = ["calibrate", "Calibration", "Estimate", "CalibrationInputError", "ClutchFileError", "Record",
           "load_record", "plan_csv", "plan_points", "plan_reference", "plant_from_file", "read_clutch_toml",
           "is_clutch_file"]
