#pragma once
// The hash that names a cache file after the text of its key (driver/settle_cache.hpp,
// driver/evaluation_cache.hpp): 64-bit FNV-1a, written as 16 hex digits. Not cryptographic; a
// collision is harmless because every cache file stores its full key text and a reader compares
// it before using the file (a collision is a miss, never a wrong result).
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace thixodem::io {

inline std::uint64_t fnv1a_64(std::string_view s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

// 16 lower-case hex digits of fnv1a_64(s).
inline std::string content_hash_hex(std::string_view s) {
  char b[17];
  std::snprintf(b, sizeof b, "%016" PRIx64, fnv1a_64(s));
  return b;
}

}  // namespace thixodem::io
