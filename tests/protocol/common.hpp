// Shared helpers of the protocol tests.
#pragma once

#include <string>
#include <vector>

#include "json_lite.hpp"
#include "sg/proto/messages.hpp"

namespace pt {

inline json::Value load(const char* file) { return json::parse_file(std::string(SG_PROTO_VECTORS) + "/" + file); }

inline std::string hex(const uint8_t* p, size_t n) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (size_t i = 0; i < n; ++i) {
    s += d[p[i] >> 4];
    s += d[p[i] & 15];
  }
  return s;
}
inline std::string hex(const std::vector<uint8_t>& v) { return hex(v.data(), v.size()); }

inline sg::Status status_from(const std::string& name) {
  for (int i = 0; i < 256; ++i) {
    const auto s = static_cast<sg::Status>(i);
    if (name == sg::status_name(s)) return s;
  }
  throw std::runtime_error("unknown status " + name);
}

}  // namespace pt
