#pragma once
// Results folders made by hand for the tests: a summary.yaml with the claims under test and a
// trajectory.csv with the rows, as a session writes them.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "dmu/scenario/scenario.hpp"
#include "dmu/session/trajectory_csv.hpp"

namespace dmu::verify::test {

// A folder of the temporary directory, emptied, named after the test and this process.
inline std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("dmu-verify-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void write_file(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
}

inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// Rows as configurations, ticks 0, 1, 2, ...
inline void write_trajectory(const std::filesystem::path& dir, const Scenario& s,
                             const std::vector<Configuration>& rows) {
  std::string text = trajectory_header(trajectory_columns(s.model));
  for (std::size_t k = 0; k < rows.size(); ++k) append_trajectory_row(text, k, rows[k], {});
  write_file(dir / "trajectory.csv", text);
}

}  // namespace dmu::verify::test
