#pragma once
// How the commands print numbers and durations on the terminal (one place for every cmd_*.cpp).
#include <cmath>
#include <cstdio>
#include <string>

namespace thixodem::app {

// A number with `digits` significant digits ("%g").
inline std::string g(double x, int digits = 4) {
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, x);
  return b;
}

// "42 s", "3 min 05 s", "2 h 10 min"; "?" when not finite (an ETA not known yet).
inline std::string duration_text(double s) {
  if (!std::isfinite(s)) return "?";
  char b[48];
  if (s < 60.0)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 3600.0)
    std::snprintf(b, sizeof b, "%d min %02d s", static_cast<int>(s / 60.0), static_cast<int>(std::fmod(s, 60.0)));
  else
    std::snprintf(b, sizeof b, "%d h %02d min", static_cast<int>(s / 3600.0),
                  static_cast<int>(std::fmod(s, 3600.0) / 60.0));
  return b;
}

}  // namespace thixodem::app
