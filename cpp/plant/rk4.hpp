// The classic RK4 weights, written once for the plant's two integrators: the scalar step of
// the paper and realistic plants (plant.cpp) and the Eigen step of the truck (truck.cpp). Both
// take their four stage derivatives and add h/6 (k1 + 2 k2 + 2 k3 + k4); T is a double or an
// Eigen vector, evaluated element by element in this order, so both keep their arithmetic
// (the goldens are bit-identical). benchmarks/pyloop.py writes the same sum in Python.
#pragma once

namespace clutchctl {

// The increment of one RK4 step of length h from the stage derivatives k1..k4.
// Returns T (not an Eigen expression, which would outlive nothing safely).
template <class T>
inline T rk4_increment(double h, const T& k1, const T& k2, const T& k3, const T& k4) noexcept {
  const double h6 = h / 6.0;  // the RK4 weight
  return h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace clutchctl
