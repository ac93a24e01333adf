"""`make wheel-check`, second part: the installed wheel with the extras a user adds
(`clutchctl[parquet,mdf,fmu]`), run from outside the source tree: Run.to_pandas with units,
the MDF4 and PDF files `clutchctl simulate` wrote (run.mf4, run.pdf in the cwd), and the two
exported FMUs (ctl.fmu, plant.fmu) in closed loop under FMPy, bit-identical to simulate."""
import sys
from pathlib import Path

import numpy as np

import clutchctl as cc

assert cc.__file__.startswith(sys.prefix), cc.__file__  # the wheel, not the tree
ref = cc.sequences.benchmark()
run = cc.simulate(ref, controller="III", valveset=1)
df = run.to_pandas()
assert len(df) == len(run.t) and df.attrs["units"]["x1"] == "m", df.attrs

import asammdf  # noqa: E402  (the mdf extra)

mdf = asammdf.MDF("run.mf4")
x1 = mdf.get("x1")
assert x1.unit == "m" and len(x1.samples) == len(run.t), (x1.unit, len(x1.samples))
assert Path("run.pdf").read_bytes()[:5] == b"%PDF-"

from clutchctl import fmu  # noqa: E402

loop = fmu.cosimulate("ctl.fmu", "plant.fmu", run.ref)
assert np.array_equal(loop["x1"], run.x1), "FMU closed loop differs from simulate"
print(f"wheel extras: to_pandas {df.shape}, MDF4 x1 [{x1.unit}] {len(x1.samples)} samples, PDF, "
      f"FMU closed loop bit-identical over {len(run.t)} periods")
