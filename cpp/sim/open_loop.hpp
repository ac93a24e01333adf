// Open-loop replay of recorded valve commands through the plant, one segment at a time: the
// simulation error that calibration (python clutchctl.calibration) minimises. Each segment
// starts at rest (x2 = 0) at a measured position and pressure with the valves closed and no
// valve event pending, so that nothing before the segment matters (multiple shooting: one
// stick-slip event the model gets wrong spoils one segment, not the fit).
#pragma once

#include <cstddef>
#include <cstdint>

#include "plant/plant.hpp"

namespace clutchctl {

struct OpenLoopSegment {
  std::size_t begin, end;  // ticks [begin, end) of the record
  double x1, p;            // the state at tick begin: position [m], absolute pressure [Pa]
};

// For every segment: the plant set to rest at (x1, p) at tick begin, then stepped with the
// commands cmd[begin .. end-2] (bit 0: supply, bit 1: exhaust, held over one period each);
// x1_out[k] and p_out[k] are the simulated position [m] and pressure [Pa] at tick k for
// begin <= k < end. Other entries are left as they are. Noise and quantisation of the
// parameters are not applied (the true state is returned). Throws std::invalid_argument for
// invalid parameters or a segment outside [0, n) (configure-time errors).
void run_open_loop(const PlantParams& params, const std::uint8_t* cmd, std::size_t n,
                   const OpenLoopSegment* segments, std::size_t n_segments, double* x1_out, double* p_out);

}  // namespace clutchctl
