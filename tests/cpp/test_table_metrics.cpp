// The batch table's metrics in C++ (sim/table_metrics.hpp): numpy's summation order, and the
// metrics of a hand-made run whose values are known. tests/python/test_batch.py checks them
// against the numpy reference on many simulated runs.
#include <vector>

#include "check.hpp"
#include "sim/table_metrics.hpp"

using namespace clutchctl;

TEST_CASE("numpy_sum adds in numpy's pairwise order") {
  std::vector<double> a;
  for (int i = 0; i < 40; ++i) a.insert(a.end(), {1e16, 1.0, -1e16, 1.0});
  a.insert(a.end(), 7, 3.0);
  // np.sum(a[:n]) for these n (a left-to-right sum gives 0, 1, 1e16, 1e16, 22).
  CHECK(numpy_sum(a.data(), 7) == 0.0);
  CHECK(numpy_sum(a.data(), 8) == 0.0);
  CHECK(numpy_sum(a.data(), 17) == 1e16);
  CHECK(numpy_sum(a.data(), 129) == 1e16);
  CHECK(numpy_sum(a.data(), 167) == 149.0);
}

TEST_CASE("the metrics of a run with known reach times, overshoot and errors") {
  // 100 samples at 0, then a jump to 5 mm: 30 samples 1 mm short, 20 at 5.3 mm, 150 at 5.1 mm.
  const std::size_t n = 300;
  std::vector<double> ref(n, 0.0), x1(n, 0.0), air_in(n, 0.0), air_out(n, 0.0);
  std::vector<std::int8_t> sup(n, 0), exh(n, 0);
  for (std::size_t k = 100; k < n; ++k) {
    ref[k] = 5e-3;
    x1[k] = k < 130 ? 4e-3 : k < 150 ? 5.3e-3 : 5.1e-3;
    sup[k] = k < 130;
    exh[k] = k >= 130 && k < 136;
    air_in[k] = 2e-3;
  }
  exh[0] = 1;  // open from the first sample: an opening
  const TableMetrics m = table_metrics(ref.data(), x1.data(), sup.data(), exh.data(), air_in.data(),
                                       air_out.data(), n);
  CHECK_CLOSE(m.t_04_max, 0.030, 1e-12, 0.0);
  CHECK_CLOSE(m.t_02_max, 0.050, 1e-12, 0.0);
  CHECK_CLOSE(m.t_02_mean, 0.025, 1e-12, 0.0);  // the first step (at rest on 0) takes 0 s
  CHECK(m.unsettled == 0);
  CHECK_CLOSE(m.max_overshoot_mm, 0.3, 1e-9, 0.0);
  CHECK_CLOSE(m.end_error_mm_max, 0.1, 1e-9, 0.0);
  CHECK_CLOSE(m.end_error_mm_mean, 0.05, 1e-9, 0.0);
  CHECK(m.engage_steps == 1 && m.engage_met == 1);
  CHECK_CLOSE(m.engage_t_02_max, 0.050, 1e-12, 0.0);
  CHECK(m.openings_supply == 1 && m.openings_exhaust == 2);
  CHECK_CLOSE(m.air_supplied_g, 2.0, 1e-12, 0.0);
  CHECK(m.air_exhausted_g == 0.0);
}

TEST_CASE("a step never reached is nan, and the worst of the engage steps") {
  const std::size_t n = 200;
  std::vector<double> ref(n, 5e-3), x1(n, 1e-3), air(n, 0.0);
  std::vector<std::int8_t> cmd(n, 0);
  const TableMetrics m = table_metrics(ref.data(), x1.data(), cmd.data(), cmd.data(), air.data(), air.data(), n);
  CHECK(std::isnan(m.t_02_max) && std::isnan(m.t_04_max) && std::isnan(m.t_02_mean));
  CHECK(m.unsettled == 1);
  CHECK(m.engage_steps == 1 && m.engage_met == 0 && std::isnan(m.engage_t_02_max));
  CHECK_CLOSE(m.end_error_mm_max, 4.0, 1e-9, 0.0);
  CHECK(m.max_overshoot_mm == 0.0);
}

TEST_MAIN()
