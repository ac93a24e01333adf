// The last K trusted samples of position and pressure, newest first: what IV's rest test
// (rest_detector.hpp) and its velocity fit (savitzky_golay.hpp) read. Fixed size, no allocation.
#pragma once

#include <array>

namespace clutchctl {

template <int K>
class SampleWindow {
  static_assert(K > 0, "a window holds at least one sample");

 public:
  static constexpr int kCapacity = K;

  void push(double x1, double p) noexcept {
    x_[i_] = x1;
    p_[i_] = p;
    i_ = (i_ + 1) % K;
    if (n_ < K) ++n_;
  }
  // The samples so far no longer count (a refused period): the window refills from the next.
  void restart() noexcept { n_ = 0; }
  void reset() noexcept { n_ = i_ = 0; }
  // Samples held, at most K.
  int size() const noexcept { return n_; }
  // The sample `age` periods old (0: the newest); age < size().
  double x1(int age) const noexcept { return x_[at(age)]; }
  double p(int age) const noexcept { return p_[at(age)]; }

 private:
  int at(int age) const noexcept { return (i_ - 1 - age + 2 * K) % K; }

  std::array<double, K> x_{}, p_{};
  int n_ = 0, i_ = 0;  // samples held, slot of the next one
};

}  // namespace clutchctl
