#pragma once
// Numbers in messages.
#include <sstream>
#include <string>

namespace foamjam {

inline std::string fmt_num(double v, int precision = 10) {
  std::ostringstream s;
  s.precision(precision);
  s << v;
  return s.str();
}

}  // namespace foamjam
