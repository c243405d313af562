#include "dmu/agents/registry.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace dmu {

std::string_view to_string(ParamType t) {
  switch (t) {
    case ParamType::Number:
      return "number";
    case ParamType::Integer:
      return "integer";
    case ParamType::Flag:
      return "true|false";
    case ParamType::Choice:
      return "choice";
    case ParamType::Name:
      return "name";
    case ParamType::Text:
      return "text";
    case ParamType::Names:
      return "list of names";
    case ParamType::Vector3:
      return "[x, y, z]";
    case ParamType::NumberMap:
      return "map of DOF: number";
    case ParamType::RangeMap:
      return "map of joint: [low, high]";
  }
  return "?";
}

const AgentKind* find_agent_kind(std::string_view name) {
  for (const auto& k : agent_registry())
    if (k.name == name) return &k;
  return nullptr;
}

const ParamSpec* find_param(const AgentKind& kind, std::string_view name) {
  for (const auto& p : kind.params)
    if (p.name == name) return &p;
  return nullptr;
}

const std::vector<std::string>& agent_kinds() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& k : agent_registry())
      if (k.make) n.push_back(k.name);
    return n;
  }();
  return names;
}

std::unique_ptr<AgentAlgorithm> make_agent(const SessionDescription& description,
                                           std::size_t agent) {
  const AgentSpec& spec = description.agents.at(agent);
  const AgentKind* kind = find_agent_kind(spec.kind);
  if (!kind) throw AgentConfigError("agent '" + spec.id + "': unknown kind '" + spec.kind + "'");
  if (!kind->make)
    throw AgentConfigError("agent '" + spec.id + "' is an " + kind->name + ": it runs in " +
                           kind->runs_in + ", not in dmu-agent");
  return kind->make(description, spec);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  // Levenshtein, one row.
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const std::string* best = nullptr;
  std::size_t best_distance = 0;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (!best || d < best_distance) {
      best = &c;
      best_distance = d;
    }
  }
  if (!best || best_distance > std::max<std::size_t>(1, word.size() / 3)) return {};
  return " (did you mean '" + *best + "'?)";
}

namespace {
// For people: 15 digits show 0.1 as 0.1, and every default of the schema exactly.
std::string number_text(double v) {
  std::ostringstream os;
  os << std::setprecision(15) << v;
  return os.str();
}
}  // namespace

std::string range_text(const ParamSpec& p) {
  auto num = [](double v) { return number_text(v); };
  std::string low, high;
  if (p.min) low = std::string(p.min_open ? "> " : ">= ") + num(*p.min);
  if (p.max) high = std::string(p.max_open ? "< " : "<= ") + num(*p.max);
  return low.empty() ? high : high.empty() ? low : low + " and " + high;
}

namespace {

std::vector<std::string> param_names(const AgentKind& kind) {
  std::vector<std::string> names;
  for (const auto& p : kind.params) names.push_back(p.name);
  return names;
}

std::string list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

// The problem with a number of parameter `p` (the whole value or one element), or "".
std::optional<std::string> number_problem(const ParamSpec& p, const YAML::Node& n, bool whole) {
  if (!p.expects.empty()) {
    // One message for every way to miss it.
    const ParamSpec plain = [&] {
      ParamSpec q = p;
      q.expects.clear();
      return q;
    }();
    if (number_problem(plain, n, whole))
      return "must be " + p.expects + (n.IsScalar() ? ", not " + n.Scalar() : std::string());
    return std::nullopt;
  }
  const std::string what = whole ? "a whole number" : "a number";
  if (!n.IsScalar()) return "must be " + what;
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    return "must be " + what + ", not '" + n.Scalar() + "'";
  }
  if (!std::isfinite(v)) return "must be finite, not '" + n.Scalar() + "'";
  if (whole && v != std::floor(v)) return "must be " + what + ", not '" + n.Scalar() + "'";
  const bool below = p.min && (p.min_open ? v <= *p.min : v < *p.min);
  const bool above = p.max && (p.max_open ? v >= *p.max : v > *p.max);
  if (below || above)
    return "must be " + range_text(p) + (p.unit.empty() ? "" : " (" + p.unit + ")") + ", not " +
           n.Scalar();
  return std::nullopt;
}

std::optional<ParamProblem> value_problem(const ParamSpec& p, const YAML::Node& n) {
  auto problem = [&](const YAML::Node& at, const std::string& what) {
    return ParamProblem{at, p.name + " " + what};
  };
  auto name_problem = [&](const YAML::Node& at) -> std::optional<std::string> {
    if (!at.IsScalar() || at.Scalar().empty()) return "must be a name";
    return std::nullopt;
  };
  switch (p.type) {
    case ParamType::Number:
    case ParamType::Integer:
      if (auto e = number_problem(p, n, p.type == ParamType::Integer)) return problem(n, *e);
      return std::nullopt;
    case ParamType::Flag: {
      bool ok = n.IsScalar();
      if (ok) {
        try {
          (void)n.as<bool>();
        } catch (const YAML::Exception&) {
          ok = false;
        }
      }
      if (!ok) return problem(n, "must be true or false");
      return std::nullopt;
    }
    case ParamType::Choice:
      if (!n.IsScalar() ||
          std::find(p.choices.begin(), p.choices.end(), n.Scalar()) == p.choices.end())
        return problem(n, "must be one of " + list(p.choices) +
                              (n.IsScalar() ? ", not '" + n.Scalar() + "'" +
                                                  did_you_mean(n.Scalar(), p.choices)
                                            : std::string()));
      return std::nullopt;
    case ParamType::Name:
      if (auto e = name_problem(n)) return problem(n, *e);
      return std::nullopt;
    case ParamType::Text:
      if (!n.IsScalar()) return problem(n, "must be text");
      return std::nullopt;
    case ParamType::Names:
      if (!n.IsSequence()) return problem(n, "must be a list of names");
      for (const auto& e : n)
        if (auto why = name_problem(e)) return problem(e, "lists something that " + *why);
      return std::nullopt;
    case ParamType::Vector3:
      if (!n.IsSequence() || n.size() != 3) return problem(n, "must be [x, y, z]");
      for (const auto& e : n)
        if (auto why = number_problem(p, e, false)) return problem(e, "[x, y, z]: each " + *why);
      return std::nullopt;
    case ParamType::NumberMap:
      if (!n.IsMap()) return problem(n, "must map names to numbers");
      for (const auto& kv : n) {
        if (auto why = name_problem(kv.first)) return problem(kv.first, "key " + *why);
        if (auto why = number_problem(p, kv.second, false))
          return problem(kv.second, kv.first.Scalar() + " " + *why);
      }
      return std::nullopt;
    case ParamType::RangeMap:
      if (!n.IsMap()) return problem(n, "must map names to [low, high]");
      for (const auto& kv : n) {
        if (auto why = name_problem(kv.first)) return problem(kv.first, "key " + *why);
        const YAML::Node& r = kv.second;
        if (!r.IsSequence() || r.size() != 2)
          return problem(r, kv.first.Scalar() + " must be [low, high]");
        for (const auto& e : r)
          if (auto why = number_problem(p, e, false))
            return problem(e, kv.first.Scalar() + ": each " + *why);
      }
      return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace

std::optional<ParamProblem> check_params(const AgentKind& kind, const YAML::Node& params) {
  const bool none = !params.IsDefined() || params.IsNull();
  if (!none && !params.IsMap()) return ParamProblem{params, "params must be a mapping"};
  if (!none)
    for (const auto& kv : params) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string();
      const ParamSpec* p = find_param(kind, key);
      if (!p) {
        const auto names = param_names(kind);
        return ParamProblem{kv.first, "unknown parameter '" + key + "' of kind " + kind.name +
                                          did_you_mean(key, names) + " (parameters: " +
                                          (names.empty() ? "none" : list(names)) + ")"};
      }
      if (auto problem = value_problem(*p, kv.second)) return problem;
    }
  for (const auto& p : kind.params)
    if (p.required && (none || !params[p.name]))
      return ParamProblem{
          params, "kind " + kind.name + " needs the parameter '" + p.name + "' (" + p.help + ")"};
  return std::nullopt;
}

std::string describe_kind(const AgentKind& kind) {
  std::ostringstream os;
  os << kind.name << ": " << kind.summary << "\n";
  os << "  DOFs: "
     << (kind.dofs == DofUse::Any      ? "any of its actor's (root DOFs and joints)"
         : kind.dofs == DofUse::Joints ? "joints of its actor (not the root DOFs)"
         : kind.dofs == DofUse::Root   ? "root DOFs of its actor (x, y, z, roll, pitch, yaw, theta)"
                                       : "revolute joints of its actor")
     << "\n";
  std::string shows;
  if (kind.display.contact_lines)
    shows += ", the lines it draws (intersection lines, a planned way)";
  if (kind.display.view_cone) shows += ", its view cone";
  if (kind.display.comfort) shows += ", its joints' comfort ranges";
  for (const PlottedMetric& m : kind.display.metrics)
    shows += ", its " + std::string(m.diagnostic) + " in the " + std::string(m.metric) + " plot" +
             (m.combine == PlottedMetric::Combine::Sum ? " (summed over the agents)" : "");
  if (!shows.empty()) os << "  viewer draws: " << shows.substr(2) << "\n";
  if (!kind.make) os << "  runs in: " << kind.runs_in << " (not dmu-agent)\n";
  if (kind.params.empty()) {
    os << "  params: none\n";
    return os.str();
  }
  os << "  params:\n";
  for (const auto& p : kind.params) {
    os << "    " << p.name << " (" << to_string(p.type);
    if (p.type == ParamType::Choice) os << ": " << list(p.choices);
    if (!p.unit.empty()) os << ", " << p.unit;
    if (!p.expects.empty())
      os << ", " << p.expects;
    else if (const auto r = range_text(p); !r.empty())
      os << ", " << r;
    os << ")";
    if (p.required)
      os << " required";
    else if (p.default_value)
      os << " default " << number_text(*p.default_value);
    else if (!p.default_text.empty())
      os << " default " << p.default_text;
    os << ": " << p.help << "\n";
  }
  return os.str();
}

}  // namespace dmu
