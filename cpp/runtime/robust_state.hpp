// Controller IV's load estimate between two runs of clutchd (docs/DEPLOY.md, "Controller IV's
// saved load estimate"): written once at shutdown, read once at start, never on the 1 ms path
// (allocates, does file I/O). A small TOML file that toml_doc (toml++) reads back.
#pragma once

#include <string>

#include "controller/robust.hpp"

namespace clutchctl::runtime {

// The first bytes of every file write_load_state writes: a file without them is not ours.
inline constexpr const char* kLoadStateMagic = "# clutchd: controller IV's load estimate";

struct LoadStateRead {
  // Foreign: the path names something else (not a regular file, or one without the magic
  // header): neither used nor ever overwritten.
  enum class Status { Ok, Missing, Bad, Foreign } status = Status::Missing;
  LoadEstimate estimate;  // when Ok: Kl, Ml, Ll, Fc, updates (p_std is not stored)
  std::string message;    // when not Ok: why, naming the file (and the key and line)
};

// Reads and checks a saved estimate: every key present and finite, Kl, Ml, Ll, Fc inside
// `range` (the projection of the current configuration: a file from another clutch or
// valveset is refused, not clamped), updates a whole number >= 0. Never throws.
LoadStateRead read_load_state(const std::string& path, const LoadRange& range);

// Writes the estimate (to path + ".tmp", then renamed over path, so that a crash mid-write
// leaves the previous file). Refuses to replace a path (or a leftover .tmp) that is not new or
// not of our format. "" on success, else why. Never throws.
std::string write_load_state(const std::string& path, const LoadEstimate& L);

}  // namespace clutchctl::runtime
