#pragma once
// Numbers and vectors in the engine's error messages and diagnostics: %g with enough digits to
// recognise a value in a scene file (6 by default) without drowning the message.
#include <cstdio>
#include <string>

#include "dem/vec3.hpp"

namespace thixodem::dem {

inline std::string format_number(double x, int digits = 6) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, x);
  return b;
}

inline std::string format_vector(const Vec3& v, int digits = 6) {
  return "(" + format_number(v.x(), digits) + ", " + format_number(v.y(), digits) + ", " +
         format_number(v.z(), digits) + ")";
}

}  // namespace thixodem::dem
