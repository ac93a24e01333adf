"""The calibration estimator's spread and bias over sensor-noise draws of one clutch, against its
Jacobian interval (docs/CALIBRATION.md, "Interval coverage"):

    python benchmarks/bench_calibrate_spread.py --seed 3007 --draws 6

The clutch is bench_calibrate's draw of that seed (use a tuning seed, not 2000-2019); each draw
runs the 120 s plan under IV with another noise seed, logs it and calibrates it without the
bootstrap. Prints per parameter the mean error over the draws in standard deviations of the
draws, and the draws' standard deviation over the Jacobian's (half-width / 1.96).

    python benchmarks/bench_calibrate_spread.py --seed 3007 --parametric 10

instead calibrates one run of the plan (the bootstrap on, as `clutchctl calibrate` does), then
refits N replicates of it made on the calibrated model: the same segments and commands, the
model's open-loop response with fresh noise and the ECU's quantisation on the trace and on each
segment's measured initial state (a parametric bootstrap conditional on the log's design; each
refit as the segment bootstrap's: from a draw around the solution, 15 evaluations). Prints per
parameter, in units of the reported 95 % half-width: the replicates' half-width (t quantile x
their standard deviation), their mean minus the solution (the estimator's bias this design and
quantisation give), and the truth minus the solution.

    python benchmarks/bench_calibrate_spread.py --seed 3007 --basin 4 [--spread 10] [--quantiser] [--no-adc]

instead asks whether stage C ended in the cost's lowest basin: it calibrates one run of the plan
(without calibrate's restarts, which exist for this), then evaluates stage C's own cost (its segments, its soft-L1 loss) at the solution and at the
truth, refits from the truth, and from N starts drawn around the solution (N(solution,
(spread x the Jacobian's sd)^2)). Prints each one's cost, its largest error in the Jacobian's
standard deviations, and how many of the reported intervals hold it. A truth cheaper than the
solution: the fit stopped in another basin (an error the intervals cannot show). It also prints how
far the refit from the truth stopped from the solution, in the reported half-widths. --quantiser
calibrates with the sensors' quantiser modelled; --no-adc simulates the clutch's sensors without
the ECU's quantisation."""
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
    ap.add_argument("--parametric", type=int, default=0, metavar="N",
                    help="a parametric bootstrap of N replicates of one run instead of fresh runs")
    ap.add_argument("--basin", type=int, default=None, metavar="N",
                    help="stage C's cost at the solution, the truth and N restarts around the solution (0: none)")
    ap.add_argument("--quantiser", action="store_true",
                    help="--basin: calibrate with the ADC quantiser modelled (calibrate(quantiser=True))")
    ap.add_argument("--no-adc", action="store_true",
                    help="--basin: the clutch's sensors without the ECU's quantisation (noise only)")
    ap.add_argument("--spread", type=float, default=10.0,
                    help="--basin: the restarts' spread, in the Jacobian's standard deviations")
    args = ap.parse_args()
    if (args.quantiser or args.no_adc) and args.basin is None:
        ap.error("--quantiser and --no-adc go with --basin N (0: no restarts around the solution)")
    if args.parametric:
        return parametric(args)
    if args.basin is not None:
        return basin(args)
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


def stage_c(args, truth, bootstrap: int, **kw):
    """One run of the plan on `truth`, calibrated (kw: calibrate's); and what stage C handed the
    bootstrap (its data, segments, base, names, noise, dead time, solution and the starts'
    covariance)."""
    cap = {}
    real_bootstrap = fit.bootstrap

    def spy(recs, segs, base, names, noise, dead_time, start, **kw):  # what stage C handed on
        cap.update(recs=recs, segs=segs, base=base, names=list(names), noise=noise, dead_time=dead_time,
                   start=dict(start), start_cov=kw.get("start_cov"))
        return real_bootstrap(recs, segs, base, names, noise, dead_time, start, **kw)

    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "run.log")
        B.can_log(cc.simulate(plan.plan_reference(args.valveset, 120.0), "IV", args.valveset, plant=truth), log)
        fit.bootstrap = spy
        try:
            cal = calibrate(log, args.valveset, bootstrap=bootstrap, **kw)
        finally:
            fit.bootstrap = real_bootstrap
    return cal, cap


def basin(args) -> int:
    from clutchctl.calibration import pipeline
    if pipeline.LOSS != "soft_l1":
        raise SystemExit(f"--basin evaluates the soft-L1 cost; the pipeline's loss is {pipeline.LOSS}")
    truth = B.draw_clutch(args.seed, args.valveset)
    if args.no_adc:
        truth.x1_quant = truth.p_quant = 0.0
    # Stage C as it ends by itself (no restarts: what they are for), with calibrate's own
    # bootstrap of 10, so that the intervals compared are the ones it reports.
    cal, cap = stage_c(args, truth, bootstrap=10, restarts=0, quantiser=args.quantiser)
    names, sol = cap["names"], cap["start"]
    prob = fit.Problem(cap["recs"], cap["segs"], cap["base"], names, cap["noise"], cap["dead_time"])
    f_scale, nfev = 3.0, 25  # fit_stage's f_scale; calibrate's max_iterations

    def cost(v):  # least_squares' cost of loss soft_l1: f^2 sum (sqrt(1 + (r/f)^2) - 1)
        r = prob.residuals(prob.theta0(v))
        return float(f_scale ** 2 * np.sum(np.sqrt(1.0 + (r / f_scale) ** 2) - 1.0))

    C = fit.fit_stage(prob, sol, max_nfev=1, loss=pipeline.LOSS)  # the Jacobian's sd at the solution
    sd = dict(zip(names, np.sqrt(np.clip(np.diag(C.cov), 1e-300, None))))
    tv = {n: fit.get_value(truth, n) for n in names}
    held = [n for n in names if cal.estimates[n].verdict in ("identified", "weak")]
    hw = {n: (cal.estimates[n].high - cal.estimates[n].low) / 2 for n in held}

    def line(label, v, c):
        z = max(abs(v[n] - tv[n]) / sd[n] for n in names)
        near = sum(abs(v[n] - tv[n]) <= hw[n] for n in held)
        print(f"{label:26s} cost {c:10.1f}   largest |error| {z:6.1f} Jacobian sd   "
              f"within the reported half-width of the truth: {near} of {len(held)}", flush=True)

    print(f"clutch seed {args.seed}, one run of the plan; stage C's cost over its {len(cap['segs'])} segments")
    line("solution", sol, cost(sol))
    line("truth", tv, cost(tv))
    R = fit.fit_stage(prob, tv, max_nfev=nfev, loss=pipeline.LOSS)
    line("refit from the truth", R.values, R.cost)
    # Where the refit from the truth stops against where the fit stopped, in reported half-widths:
    # at about the same cost but far apart, the optimiser's stopping point (on the rough cost of
    # stick-slip) varies more than the intervals say.
    d = {n: (R.values[n] - sol[n]) / hw[n] for n in held}
    print(f"{'':26s} refit from the truth minus the solution: {sum(abs(v) > 1 for v in d.values())} of "
          f"{len(held)} beyond the reported half-width, largest {max(abs(v) for v in d.values()):.2f} of it "
          f"({max(d, key=lambda n: abs(d[n]))})", flush=True)
    rng = np.random.default_rng(args.seed)
    for k in range(args.basin):
        start = {n: float(np.clip(sol[n] + args.spread * sd[n] * rng.standard_normal(), fit.PARAMS[n].lo,
                                  fit.PARAMS[n].hi)) for n in names}
        R = fit.fit_stage(prob, start, max_nfev=nfev, loss=pipeline.LOSS)
        line(f"restart {k + 1} ({args.spread:g} sd)", R.values, R.cost)
    return 0


def parametric(args) -> int:
    from scipy import stats
    from clutchctl.calibration import pipeline
    truth = B.draw_clutch(args.seed, args.valveset)
    cal, cap = stage_c(args, truth, bootstrap=10)
    names, noise, dt, sol = cap["names"], cap["noise"], cap["dead_time"], cap["start"]
    base = fit.Problem(cap["recs"], cap["segs"], cap["base"], names, noise, dt)
    xs, ps = base.simulate(fit.set_values(cap["base"], sol, dt))
    rng = np.random.default_rng(args.seed)
    spread = fit._spread(cap["start_cov"])

    def measured(v, sd, q, size=None):
        y = v + rng.standard_normal(size if size is not None else np.shape(v)) * sd
        return q * np.round(y / q) if q > 0 else y

    reps = []
    for k in range(args.parametric):
        q = fit.Problem(cap["recs"], cap["segs"], cap["base"], names, noise, dt)
        q.x1 = measured(xs, truth.x1_noise, truth.x1_quant)
        q.p = measured(ps, truth.p_noise, truth.p_quant)
        # A segment starts at its rest's median position and mean pressure (fit.find_rests).
        q.x0 = np.array([np.median(measured(x, truth.x1_noise, truth.x1_quant, 50)) for x in base.x0])
        q.p0 = np.array([np.mean(measured(p, truth.p_noise, truth.p_quant, 50)) for p in base.p0])
        start = dict(sol)
        for n, dz in zip(names, rng.standard_normal(len(names)) @ spread.T):
            start[n] = float(np.clip(start[n] + dz, fit.PARAMS[n].lo, fit.PARAMS[n].hi))
        r = fit.fit_stage(q, start, max_nfev=pipeline.BOOT_NFEV, loss=pipeline.LOSS)
        reps.append([r.values[n] for n in names])
        print(f"replicate {k + 1} of {args.parametric}", file=sys.stderr, flush=True)
    reps = np.array(reps)
    tq = float(stats.t.ppf(0.975, len(reps) - 1))
    print(f"clutch seed {args.seed}, one run, {len(reps)} parametric replicates (units: the reported half-width)")
    print(f"{'parameter':24s} {'replicates':>10s} {'mean-sol':>9s} {'truth-sol':>9s} {'covered':>8s}")
    for j, n in enumerate(names):
        e = cal.estimates[n]
        if e.verdict not in ("identified", "weak"):
            continue
        hw = (e.high - e.low) / 2
        tv = fit.get_value(truth, n)
        print(f"{n:24s} {tq * reps[:, j].std(ddof=1) / hw:10.2f} {(reps[:, j].mean() - sol[n]) / hw:+9.2f} "
              f"{(tv - sol[n]) / hw:+9.2f} {str(e.low <= tv <= e.high):>8s}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
