#include "dmu/session/trajectory_csv.hpp"

#include "dmu/common/number_text.hpp"

namespace dmu {

std::vector<std::string> trajectory_columns(const SceneModel& model) {
  std::vector<std::string> columns;
  for (const auto& actor : model.actors)
    for (const auto& dof : actor.dofs) columns.push_back(actor.name + '.' + dof.name);
  return columns;
}

std::string trajectory_header(const std::vector<std::string>& dof_columns) {
  std::string header = "tick";
  for (const auto& c : dof_columns) header += ',' + c;
  return header + ",contributors\n";
}

void append_trajectory_row(std::string& out, std::uint64_t tick, const Configuration& q,
                           const std::vector<std::string_view>& contributors) {
  out += std::to_string(tick);
  for (const auto& actor : q)
    for (double v : actor) {
      out += ',';
      common::append_shortest(out, v);
    }
  out += ',';
  for (std::size_t i = 0; i < contributors.size(); ++i) {
    if (i) out += ';';
    out += contributors[i];
  }
  out += '\n';
}

}  // namespace dmu
