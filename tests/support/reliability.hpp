#pragma once
// What the fault tests measured, for docs/reliability.md: one JSON line per fault appended to
// $DMU_RELIABILITY_OUT when it is set (deploy/reliability.sh sets it and writes the table).

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace dmu::test {

struct FaultRecord {
  std::string fault;                      // what was injected
  int injected = 1;                       // how many times
  bool survived = false;                  // the session went on to its expected end
  std::optional<double> detect_seconds;   // median time until the blackboard noticed
  std::optional<double> recover_seconds;  // median time until it was whole again
  std::string data_lost;  // what was lost (ticks, contributions): "none" is the goal
  std::string test;       // the test that measured it
};

inline void record_fault(const FaultRecord& r) {
  const char* out = std::getenv("DMU_RELIABILITY_OUT");
  if (!out || !*out) return;
  nlohmann::json j = {
      {"fault", r.fault},          {"injected", r.injected}, {"survived", r.survived},
      {"data_lost", r.data_lost},  {"test", r.test},         {"detect_seconds", nullptr},
      {"recover_seconds", nullptr}};
  if (r.detect_seconds) j["detect_seconds"] = *r.detect_seconds;
  if (r.recover_seconds) j["recover_seconds"] = *r.recover_seconds;
  std::ofstream(out, std::ios::app) << j.dump() << "\n";
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace dmu::test
