// libFuzzer target: the scene parser. Any input must either parse (and
// resolve to a scene that serialises) or throw InputError; anything else
// (a crash, another exception, a sanitizer report, a hang) is a bug.
// Built and run by scripts/fuzz.sh (clang, -fsanitize=fuzzer,address,undefined).
#include <cstdint>
#include <string>

#include "foamjam/core/error.hpp"
#include "foamjam/scene/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    foamjam::Scene s = foamjam::parse_scene_text(text, "fuzz");
    (void)foamjam::scene_to_json(s);
  } catch (const foamjam::InputError&) {
  }
  return 0;
}
