// Campaign sizing and measured figures for the reliability tests.
//
// Every test runs a small variant by default (ctest, also under ASan) and
// its full trial counts when SG_REL_FULL=1 (tools/reliability.sh).
// Each measured figure is appended as one JSON line to the file named by
// SG_REL_OUT (if set), under the name of the test case that measured it;
// tools/reliability_report.py files test cases under the report's numbered
// checks and turns those lines into reliability-report.md. Nothing here is
// typed in: every value is measured.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace rel {

inline bool full_campaign() {
  const char* v = std::getenv("SG_REL_FULL");
  return v != nullptr && v[0] == '1';
}

/// The trial count of this run: `small` by default, `full` in the campaign.
inline uint64_t trials(uint64_t small, uint64_t full) { return full_campaign() ? full : small; }

/// Seed offset so that the campaign and the small run draw different trials.
inline uint64_t seed_base() {
  const char* v = std::getenv("SG_REL_SEED");
  return v != nullptr ? std::strtoull(v, nullptr, 10) : 1;
}

inline std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o.push_back('\\');
    o.push_back(c);
  }
  return o;
}

/// The name of the doctest test case now running, kept by the listener in
/// test_main.cpp: a figure is filed under the test that measured it, so the
/// tests need not know how the report numbers its checks.
inline std::string& current_test_case() {
  static std::string name;
  return name;
}

/// Records one measured figure: what was measured, the value, its unit, the
/// criterion as text, whether it passed, and the trial count.
inline void figure(const std::string& what, double value, const std::string& unit, const std::string& criterion,
                   bool pass, uint64_t n_trials) {
  const char* path = std::getenv("SG_REL_OUT");
  if (path == nullptr || path[0] == '\0') return;
  FILE* f = std::fopen(path, "a");
  if (f == nullptr) return;
  const double v = std::isfinite(value) ? value : -1.0;
  std::fprintf(f,
               "{\"test\": \"%s\", \"what\": \"%s\", \"value\": %.9g, \"unit\": \"%s\", \"criterion\": \"%s\", "
               "\"pass\": %s, \"trials\": %llu, \"variant\": \"%s\"}\n",
               json_escape(current_test_case()).c_str(), json_escape(what).c_str(), v, json_escape(unit).c_str(), json_escape(criterion).c_str(),
               pass ? "true" : "false", static_cast<unsigned long long>(n_trials), full_campaign() ? "full" : "small");
  std::fclose(f);
}

/// Small deterministic generator (splitmix64): every trial is reproducible from its seed.
class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}
  uint64_t next() {
    uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  bool chance(double p) { return p > 0.0 && uniform() < p; }
  uint32_t below(uint32_t n) { return static_cast<uint32_t>(next() % n); }
  uint8_t byte() { return static_cast<uint8_t>(next()); }

 private:
  uint64_t s_;
};

}  // namespace rel
