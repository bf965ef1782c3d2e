#pragma once
// Inputs nested deeper than any scene or sweep needs are refused before
// parsing: nlohmann_json's serializer (used to quote a bad value in a
// message) recurses once per level, and 5000 levels overflowed the stack
// under AddressSanitizer (found by tests/corpus/scenes/deep_nesting.json).
#include <string>

#include "foamjam/core/error.hpp"

namespace foamjam {

inline void check_json_depth(const std::string& text, const std::string& origin, int max_depth = 64) {
  int depth = 0;
  bool in_string = false, escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '[' || c == '{') {
      if (++depth > max_depth)
        throw InputError(origin + ": not valid input (arrays and objects nested deeper than " + std::to_string(max_depth) +
                         " levels)");
    } else if (c == ']' || c == '}') --depth;
  }
}

}  // namespace foamjam
