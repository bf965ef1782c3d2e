// libFuzzer target: the sweep parser and job expansion (base scenes inline
// or as paths relative to the fuzzer's working directory). Any input must
// parse or throw InputError; anything else is a bug (scripts/fuzz.sh).
#include <cstdint>
#include <string>

#include "foamjam/core/error.hpp"
#include "foamjam/sweep/sweep.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    foamjam::Sweep sw = foamjam::parse_sweep_text(text, "fuzz", ".");
    (void)sw;
  } catch (const foamjam::InputError&) {
  }
  return 0;
}
