// libFuzzer target for clutchd's configuration parser (cpp/node/config.hpp): arbitrary text.
// The parser may refuse the text only with a ConfigError (anything else escaping is a bug:
// clutchd reports ConfigError as one line and exits 2), and a configuration it accepts must
// build a controller node (parse_config validates, so the node's constructor must not throw)
// that ticks with a safe command.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_input.hpp"
#include "node/config.hpp"

using namespace clutchctl::node;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  DaemonConfig cfg;
  try {
    cfg = parse_config(text, "fuzz.toml");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    FUZZ_CHECK(what.rfind("fuzz.toml", 0) == 0);  // the message names the file
    return 0;
  }
  ControllerNode node(cfg.node);
  const ControllerTick t = node.tick(0);
  FUZZ_CHECK(!t.cmd.supply);  // no sensor, no reference: never supply air
  return 0;
}
