"""The calibration estimator's spread and bias over sensor-noise draws of one clutch, against its
Jacobian interval (docs/CALIBRATION.md, "Interval coverage"):

    python benchmarks/bench_calibrate_spread.py --seed 3007 --draws 6

The clutch is bench_calibrate's draw of that seed (use a tuning seed, not 2000-2019); each draw
runs the 120 s plan under IV with another noise seed, logs it and calibrates it without the
bootstrap. Prints per parameter the mean error over the draws in standard deviations of the
draws, and the draws' standard deviation over the Jacobian's (half-width / 1.96)."""
import argparse
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_calibrate as B  # noqa: E402

import clutchctl as cc  # noqa: E402
from clutchctl.calibration import calibrate, fit, plan  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seed", type=int, default=3007)
    ap.add_argument("--draws", type=int, default=6)
    ap.add_argument("--valveset", type=int, default=2)
    args = ap.parse_args()
    truth0 = fit.clone(B.draw_clutch(args.seed, args.valveset))
    ref = plan.plan_reference(args.valveset, 120.0)
    est = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.draws):
            t = fit.clone(truth0)
            t.seed = truth0.seed + 100 * (k + 1)
            log = os.path.join(tmp, f"draw{k}.log")
            B.can_log(cc.simulate(ref, "IV", args.valveset, plant=t), log)
            cal = calibrate(log, args.valveset, bootstrap=0)
            est.append({n: (e.value, (e.high - e.low) / 2) for n, e in cal.estimates.items()
                        if n in fit.PARAMS and e.verdict in ("identified", "weak")})
            print(f"draw {k + 1} of {args.draws}", file=sys.stderr, flush=True)
    print(f"clutch seed {args.seed}, {args.draws} noise draws")
    print(f"{'parameter':24s} {'bias/sd':>8s} {'sd/sd_jac':>10s} {'bias/value':>11s}")
    for n in est[0]:
        tv = fit.get_value(truth0, n)
        e = np.array([d[n][0] for d in est if n in d])
        hw = np.array([d[n][1] for d in est if n in d])
        sd = e.std(ddof=1)
        print(f"{n:24s} {(e.mean() - tv) / sd:+8.2f} {sd / (np.median(hw) / 1.96):10.2f} {(e.mean() - tv) / tv:+11.1e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
