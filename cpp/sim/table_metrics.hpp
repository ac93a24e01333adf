// The batch table's metrics of one run, the one implementation (clutchctl.batch.run_metrics and
// run_case call it), from the run's samples, so that a Monte Carlo run needs no numpy log and no
// numpy calls per run. Every value is the numpy oracle's (tests/python/metrics_oracle.py) bit
// for bit: the same sums in the same order (numpy's pairwise summation for the means), the same
// comparisons (tests/python/test_batch.py checks it on many runs).
#pragma once

#include <cstddef>
#include <cstdint>

namespace clutchctl {

// The definitions the metrics use [m], [s] (clutchctl.metrics holds them; the Python side
// passes its values in, so there is one source).
struct MetricBands {
  double fine = 0.2e-3;          // t_02 band
  double coarse = 0.4e-3;        // t_04 band
  double end_window = 0.050;     // steady-state error window
  double reach_time = 0.1;       // requirement: within `fine` this long after the ramp
  double steady_error = 0.2e-3;  // requirement: steady-state error below this
  double engage_lo = 3e-3, engage_hi = 7e-3;  // the engage area, inclusive
  double period = 1e-3;          // sample period
};

struct TableMetrics {
  double t_02_max, t_04_max, t_02_mean;
  std::int64_t unsettled;
  double end_error_mm_max, end_error_mm_mean;
  std::int64_t engage_steps, engage_met;
  double engage_t_02_max, engage_end_error_mm_max, max_overshoot_mm;
  std::int64_t openings_supply, openings_exhaust;
  double air_supplied_g, air_exhausted_g;
};

// n >= 1 samples of the reference and position [m], the commanded valves (0/1) and the
// cumulative air [kg]. Allocates a few per-step vectors (not for the real-time path).
TableMetrics table_metrics(const double* ref, const double* x1, const std::int8_t* supply_cmd,
                           const std::int8_t* exhaust_cmd, const double* air_in, const double* air_out,
                           std::size_t n, const MetricBands& bands = {});

// numpy's float64 sum of a contiguous array (np.add.reduce: pairwise, 8-way unrolled blocks of
// up to 128), so that a mean here equals np.mean bit for bit.
double numpy_sum(const double* a, std::size_t n) noexcept;

}  // namespace clutchctl
