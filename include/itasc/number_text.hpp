#pragma once
// Numbers in messages and descriptions: the shortest decimal text that reads back as the same
// double (std::to_chars), so that a limit or a pose in an error, a warning or `itasc describe`
// is exact without 17-digit noise ("0.1", "1e+300", "-2.7925268031909272").

#include <charconv>
#include <string>

namespace itasc {

inline std::string shortestNumber(double v) {
  char b[32];
  const auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

}  // namespace itasc
