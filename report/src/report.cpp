#include "dmu/report/report.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <system_error>

#include "dmu/common/html_text.hpp"
#include "dmu/common/json_text.hpp"
#include "dmu/common/number_text.hpp"
#include "dmu/model/kinematics.hpp"

namespace dmu {

namespace {

constexpr double kDegrees = 180.0 / std::numbers::pi;
// A joint this close to its URDF limit is at its maximum: the blackboard clamps to the limit
// exactly, so anything closer than rounding noise is the clamp.
constexpr double kAtLimit = 1e-6;
// RULA scores a twisted or side-bent neck +1 without giving an angle; below 5° a neck counts
// as straight (the reading a person taking the posture from a picture would make).
constexpr double kRulaTwistDegrees = 5.0;
constexpr double kRulaSideBendDegrees = 5.0;

// --- text -------------------------------------------------------------------------------

// The figures in the files are exact: the shortest text that reads back to the same double.
using common::shortest;

// For people: a fixed number of decimals, "n/a" when there is no number.
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  // "-0.0" reads as a sign where there is none.
  std::string s = common::fixed(v, decimals);
  if (s.find_first_not_of("-0.") == std::string::npos && s.front() == '-') s.erase(0, 1);
  return s;
}

// A value and its unit, or "n/a" alone.
std::string with_unit(double v, int decimals, std::string_view unit) {
  return std::isfinite(v) ? fixed(v, decimals) + std::string(unit) : "n/a";
}
std::string degrees_text(double radians) {
  return with_unit(radians * kDegrees, 1, "°");
}
std::string metres_text(double metres) {
  return with_unit(metres, 3, " m");
}

using common::html_escape;

// --- JSON -------------------------------------------------------------------------------

// JSON has no NaN or infinity: a figure that is not finite, or not there, is null.
using common::Json;
using common::json_number;

// An optional count, or null.
Json json_count(std::optional<std::uint64_t> v) {
  return v ? Json(*v) : Json(nullptr);
}

// --- files ------------------------------------------------------------------------------

void write_file(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + file.string());
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write " + file.string());
}

// A report's files (name, text) into its folder, made if need be.
void write_report_files(const std::filesystem::path& dir,
                        const std::vector<std::pair<std::string, std::string>>& files) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error)
    throw std::runtime_error("cannot create the report folder " + dir.string() + ": " +
                             error.message());
  for (const auto& [name, text] : files) write_file(dir / name, text);
}

// --- figures over the run ---------------------------------------------------------------

struct RunFigures {
  std::optional<double> cone_radius_reached, cone_radius_max;
  std::optional<double> collision_final, collision_max;
  std::optional<double> cone_length_final, cone_length_max;
};

RunFigures run_figures(const std::vector<ViewSample>& samples) {
  RunFigures f;
  auto keep_max = [](std::optional<double>& m, double v) {
    if (std::isfinite(v) && (!m || v > *m)) m = v;
  };
  for (const auto& s : samples) {
    if (s.cone_radius) {
      f.cone_radius_reached = *s.cone_radius;
      keep_max(f.cone_radius_max, *s.cone_radius);
    }
    keep_max(f.collision_max, s.collision_length);
    keep_max(f.cone_length_max, s.cone_length);
  }
  if (!samples.empty()) {
    f.collision_final = samples.back().collision_length;
    f.cone_length_final = samples.back().cone_length;
  }
  return f;
}

// The comfort range the task gives a joint, if any.
const ComfortRange* comfort_range(const VisibilityTask& task, const std::string& joint) {
  for (const auto& r : task.comfort)
    if (!joint.empty() && r.joint == joint) return &r;
  return nullptr;
}

// --- SVG plots --------------------------------------------------------------------------

// Steps of 1, 2 or 5 times a power of ten, about `count` of them over `range`.
double nice_step(double range, int count) {
  if (!(range > 0) || !std::isfinite(range)) return 1.0;
  const double raw = range / count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / magnitude;
  return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10) * magnitude;
}

int step_decimals(double step) {
  return std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 9);
}

// A plot area and the map from data to pixels (SVG y grows downwards).
struct PlotFrame {
  double x0, x1, y0, y1;  // data range
  double left, top, width, height;
  double px(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  double py(double y) const { return top + height - (y - y0) / (y1 - y0) * height; }
};

std::string px_text(double v) {
  return fixed(v, 1);
}

// Grid, axes, tick labels and axis titles.
std::string axes(const PlotFrame& f, double x_step, double y_step, const std::string& x_title,
                 const std::string& y_title) {
  std::string s;
  const int xd = step_decimals(x_step), yd = step_decimals(y_step);
  const std::string bottom = px_text(f.top + f.height), right = px_text(f.left + f.width);
  for (double i = std::ceil(f.x0 / x_step - 1e-9); i * x_step <= f.x1 + 1e-9 * x_step; ++i) {
    const std::string x = px_text(f.px(i * x_step));
    s += "<line class=\"grid\" x1=\"" + x + "\" y1=\"" + px_text(f.top) + "\" x2=\"" + x +
         "\" y2=\"" + bottom + "\"/>";
    s += "<text x=\"" + x + "\" y=\"" + px_text(f.top + f.height + 14) +
         "\" text-anchor=\"middle\">" + fixed(i * x_step, xd) + "</text>";
  }
  for (double i = std::ceil(f.y0 / y_step - 1e-9); i * y_step <= f.y1 + 1e-9 * y_step; ++i) {
    const std::string y = px_text(f.py(i * y_step));
    s += "<line class=\"grid\" x1=\"" + px_text(f.left) + "\" y1=\"" + y + "\" x2=\"" + right +
         "\" y2=\"" + y + "\"/>";
    s += "<text x=\"" + px_text(f.left - 5) + "\" y=\"" + y +
         "\" text-anchor=\"end\" dominant-baseline=\"middle\">" + fixed(i * y_step, yd) + "</text>";
  }
  s += "<rect class=\"frame\" x=\"" + px_text(f.left) + "\" y=\"" + px_text(f.top) + "\" width=\"" +
       px_text(f.width) + "\" height=\"" + px_text(f.height) + "\"/>";
  s += "<text x=\"" + px_text(f.left + f.width / 2) + "\" y=\"" + px_text(f.top + f.height + 32) +
       "\" text-anchor=\"middle\">" + html_escape(x_title) + "</text>";
  s += "<text transform=\"translate(14 " + px_text(f.top + f.height / 2) +
       ") rotate(-90)\" text-anchor=\"middle\">" + html_escape(y_title) + "</text>";
  return s;
}

std::string svg_open(int width, int height, const std::string& title) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " + std::to_string(width) + " " +
         std::to_string(height) + "\" width=\"" + std::to_string(width) + "\" height=\"" +
         std::to_string(height) + "\" role=\"img\"><title>" + html_escape(title) + "</title>";
}

struct ReferenceLine {
  double value;
  std::string label;
};

constexpr int kPlotWidth = 720, kPlotHeight = 230;
constexpr const char* kBlue = "#1f5fa8";

// One figure over the ticks of a run: the ticks where it has a finite value, and the ticks the
// whole run spans (every plot spans the whole run, so that they line up one above the other).
struct TickSeries {
  std::vector<std::pair<double, double>> points;  // tick, value
  double t0 = 0.0, t1 = 0.0;
};

// The series of value(sample) (a std::optional<double>) over samples of any kind with a tick.
template <class Sample, class Value>
TickSeries tick_series(const std::vector<Sample>& samples, Value value) {
  TickSeries series;
  series.points.reserve(samples.size());
  for (const auto& s : samples)
    if (const std::optional<double> v = value(s); v && std::isfinite(*v))
      series.points.emplace_back(static_cast<double>(s.tick), *v);
  if (!samples.empty()) {
    series.t0 = series.t1 = static_cast<double>(samples.front().tick);
    for (const auto& s : samples) {
      series.t0 = std::min(series.t0, static_cast<double>(s.tick));
      series.t1 = std::max(series.t1, static_cast<double>(s.tick));
    }
  }
  return series;
}

// A line over ticks of one figure, with horizontal reference lines. At most two points per
// pixel column (the column's minimum and maximum, in the order they occur), so a run of 100k
// ticks draws as fast as one of 600 and its peaks stay visible. Non-finite values are left out.
std::string line_plot(const std::string& title, const std::string& unit, const TickSeries& series,
                      const std::vector<ReferenceLine>& references, const std::string& colour) {
  const auto& points = series.points;
  std::string svg = svg_open(kPlotWidth, kPlotHeight, title);
  svg += "<text class=\"plot-title\" x=\"64\" y=\"16\">" + html_escape(title) + "</text>";
  if (points.empty()) {
    svg += "<text x=\"360\" y=\"120\" text-anchor=\"middle\">no values reported</text></svg>\n";
    return svg;
  }

  const double t0 = series.t0;
  double t1 = series.t1;
  double lo = 0.0, hi = 0.0;  // every figure here is a length, a width or an angle: from 0
  for (const auto& [t, v] : points) lo = std::min(lo, v), hi = std::max(hi, v);
  for (const auto& r : references)
    if (std::isfinite(r.value)) lo = std::min(lo, r.value), hi = std::max(hi, r.value);
  if (t1 <= t0) t1 = t0 + 1;
  if (hi <= lo) hi = lo + (lo == 0 ? 1.0 : std::abs(lo) * 0.1);
  const double y_step = nice_step(hi - lo, 5);
  lo = std::floor(lo / y_step + 1e-9) * y_step;  // -1e-17 is 0, not a step below it
  hi = std::ceil(hi / y_step - 1e-9) * y_step;
  const double x_step = std::max(1.0, nice_step(t1 - t0, 6));
  const PlotFrame f{t0, t1, lo, hi, 64, 28, kPlotWidth - 64 - 110, kPlotHeight - 28 - 44};

  svg += axes(f, x_step, y_step, "tick", unit);

  const int columns = static_cast<int>(f.width);
  std::string line;
  line.reserve(static_cast<std::size_t>(columns) * 24);
  auto add = [&](double t, double v) { line += px_text(f.px(t)) + "," + px_text(f.py(v)) + " "; };
  const auto column = [&](double t) {
    return static_cast<int>((t - t0) / (t1 - t0) * (columns - 1));
  };
  std::size_t i = 0;
  while (i < points.size()) {
    const int c = column(points[i].first);
    std::size_t min_i = i, max_i = i;
    std::size_t j = i;
    for (; j < points.size() && column(points[j].first) == c; ++j) {
      if (points[j].second < points[min_i].second) min_i = j;
      if (points[j].second > points[max_i].second) max_i = j;
    }
    const std::size_t first = std::min(min_i, max_i), second = std::max(min_i, max_i);
    add(points[first].first, points[first].second);
    if (second != first) add(points[second].first, points[second].second);
    i = j;
  }
  if (points.size() == 1) add(points[0].first, points[0].second);  // a dot still shows
  svg += "<polyline fill=\"none\" stroke=\"" + colour +
         "\" stroke-width=\"1.5\" stroke-linejoin=\"round\" points=\"" + line + "\"/>";
  if (points.size() == 1)
    svg += "<circle cx=\"" + px_text(f.px(points[0].first)) + "\" cy=\"" +
           px_text(f.py(points[0].second)) + "\" r=\"2.5\" fill=\"" + colour + "\"/>";

  for (const auto& r : references) {
    if (!std::isfinite(r.value)) continue;
    const std::string y = px_text(f.py(r.value));
    svg += "<line class=\"reference\" x1=\"" + px_text(f.left) + "\" y1=\"" + y + "\" x2=\"" +
           px_text(f.left + f.width) + "\" y2=\"" + y + "\"/>";
    svg += "<text class=\"reference-label\" x=\"" + px_text(f.left + f.width + 6) + "\" y=\"" + y +
           "\" dominant-baseline=\"middle\">" + html_escape(r.label) + "</text>";
  }
  return svg + "</svg>\n";
}

// A path in a plane: (horizontal, vertical) of the samples, a stride keeping it under ~2000
// points (the last one always drawn), non-finite points left out. a(sample) and b(sample) are
// the two coordinates.
template <class Sample, class A, class B>
std::vector<std::pair<double, double>> plane_path(const std::vector<Sample>& samples, A a, B b) {
  std::vector<std::pair<double, double>> points;
  const std::size_t stride = std::max<std::size_t>(1, samples.size() / 2000);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (i % stride != 0 && i + 1 != samples.size()) continue;
    const double u = a(samples[i]), v = b(samples[i]);
    if (std::isfinite(u) && std::isfinite(v)) points.emplace_back(u, v);
  }
  return points;
}

// A named point in a plane view: the target, in the view's two coordinates.
struct PlaneMark {
  double u = 0.0, v = 0.0;
  std::string name;
};

// A path in a plane at equal scale on both axes (so that a detour looks like one), with its
// start and end and the target marked.
std::string plane_view(const std::string& title, const std::string& u_title,
                       const std::string& v_title,
                       const std::vector<std::pair<double, double>>& points,
                       const std::optional<PlaneMark>& target) {
  constexpr int kWidth = 560, kHeight = 440;
  std::string svg = svg_open(kWidth, kHeight, title);
  svg += "<text class=\"plot-title\" x=\"64\" y=\"16\">" + html_escape(title) + "</text>";
  if (points.empty() && !target) {
    svg += "<text x=\"280\" y=\"220\" text-anchor=\"middle\">no positions reported</text></svg>\n";
    return svg;
  }

  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  auto include = [&](double x, double y) {
    x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  };
  for (const auto& [x, y] : points) include(x, y);
  if (target) include(target->u, target->v);
  const double pad = std::max(0.2, 0.1 * std::max(x1 - x0, y1 - y0));
  x0 -= pad, x1 += pad, y0 -= pad, y1 += pad;
  // Equal scale on both axes: a square frame over the wider range, centred on the data.
  const double side = kHeight - 28 - 44;
  const double span = std::max(x1 - x0, y1 - y0);
  const double cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  const PlotFrame g{cx - span / 2, cx + span / 2, cy - span / 2, cy + span / 2, 64, 28, side, side};
  const double step = nice_step(span, 6);
  svg += axes(g, step, step, u_title, v_title);

  std::string line;
  for (const auto& [x, y] : points) line += px_text(g.px(x)) + "," + px_text(g.py(y)) + " ";
  if (!points.empty()) {
    svg +=
        "<polyline fill=\"none\" stroke=\"#1f5fa8\" stroke-width=\"1.5\" points=\"" + line + "\"/>";
    svg += "<circle cx=\"" + px_text(g.px(points.front().first)) + "\" cy=\"" +
           px_text(g.py(points.front().second)) +
           "\" r=\"4\" fill=\"white\" stroke=\"#1f5fa8\" stroke-width=\"1.5\"><title>start</title>"
           "</circle>";
    svg += "<circle cx=\"" + px_text(g.px(points.back().first)) + "\" cy=\"" +
           px_text(g.py(points.back().second)) +
           "\" r=\"4\" fill=\"#1f5fa8\"><title>end</title></circle>";
  }
  if (target) {
    const double tx = g.px(target->u), ty = g.py(target->v);
    svg += "<path d=\"M" + px_text(tx - 6) + " " + px_text(ty - 6) + "L" + px_text(tx + 6) + " " +
           px_text(ty + 6) + "M" + px_text(tx - 6) + " " + px_text(ty + 6) + "L" + px_text(tx + 6) +
           " " + px_text(ty - 6) + "\" stroke=\"#c62828\" stroke-width=\"2.5\"/>";
    svg += "<text x=\"" + px_text(tx + 9) + "\" y=\"" + px_text(ty - 8) + "\" fill=\"#c62828\">" +
           html_escape(target->name) + "</text>";
  }
  svg += "<text x=\"" + px_text(g.left + g.width + 12) + "\" y=\"" + px_text(g.top + 12) +
         "\">○ start</text><text x=\"" + px_text(g.left + g.width + 12) + "\" y=\"" +
         px_text(g.top + 28) + "\">● end</text><text x=\"" + px_text(g.left + g.width + 12) +
         "\" y=\"" + px_text(g.top + 44) + "\" fill=\"#c62828\">✕ target</text>";
  return svg + "</svg>\n";
}

// --- report.html ------------------------------------------------------------------------

std::string css_class(IsoClass c) {
  switch (c) {
    case IsoClass::Acceptable:
      return "ok";
    case IsoClass::Conditional:
      return "warn";
    case IsoClass::NotAcceptable:
      return "bad";
  }
  return "";
}

std::string zone_class(const std::string& zone) {
  return zone == "comfort" ? "ok" : zone == "at maximum" ? "bad" : "warn";
}

std::string yes_no_cell(bool good, const std::string& yes, const std::string& no) {
  return std::string("<td class=\"") + (good ? "ok" : "bad") + "\">" + (good ? yes : no) + "</td>";
}

// A rotational value in degrees, a translational one in metres.
std::string dof_value_text(const Dof& dof, double v) {
  return dof.kind == DofKind::Rotational ? degrees_text(v) : metres_text(v);
}

std::string range_text(const Dof& dof, double lower, double upper) {
  if (dof.continuous) return "none (continuous)";
  return dof_value_text(dof, lower) + " to " + dof_value_text(dof, upper);
}

// --- report.json ------------------------------------------------------------------------

// A DOF's value in the files' units (degrees for a rotation, metres otherwise) and the key
// suffix naming that unit.
double dof_file_value(const Dof& dof, double v) {
  return dof.kind == DofKind::Rotational ? v * kDegrees : v;
}
std::string dof_unit_suffix(const Dof& dof) {
  return dof.kind == DofKind::Rotational ? "_deg" : "_m";
}

// An actor's DOFs by name, the unit in the key: x_m, theta_deg, head_flexion_deg.
Json configuration_json(const Actor& actor, const std::vector<double>& q) {
  Json j = Json::object();
  for (std::size_t d = 0; d < actor.dofs.size(); ++d)
    j[actor.dofs[d].name + dof_unit_suffix(actor.dofs[d])] =
        json_number(dof_file_value(actor.dofs[d], q[d]));
  return j;
}

// Two names, or none.
Json name_pair(bool given, const std::string& a, const std::string& b) {
  return given ? Json::array({a, b}) : Json::array();
}

// The whole path's judgement (path_check.hpp), as report.json gives it.
Json path_json(const Scenario& scenario, const PathReport& p) {
  Json j;
  j["collision_free"] = p.collision_free();
  j["colliding_ticks"] = p.colliding_ticks;
  j["first_collision_tick"] = json_count(p.first_collision);
  j["last_collision_tick"] = json_count(p.last_collision);
  j["deepest_m"] = json_number(p.deepest);
  j["bodies"] = name_pair(p.first_collision.has_value(), p.deepest_body_a, p.deepest_body_b);
  j["min_clearance_m"] = json_number(p.min_clearance);
  j["min_clearance_tick"] = p.min_clearance ? Json(p.min_clearance_tick) : Json(nullptr);
  j["min_clearance_bodies"] =
      name_pair(p.min_clearance.has_value(), p.clearance_body_a, p.clearance_body_b);
  j["ticks_judged"] = p.ticks;
  j["evaluations"] = p.evaluations;
  j["resolution_m"] = json_number(p.resolution);
  j["jumps"] = p.jumps;
  j["allow_path_collisions"] = scenario.allow_path_collisions;
  if (scenario.supports.empty()) {
    j["support"] = nullptr;
  } else {
    Json& support = j["support"];
    support["supported"] = p.supported();
    support["unsupported_ticks"] = p.unsupported_ticks;
    support["first_unsupported_tick"] = json_count(p.first_unsupported);
    support["link"] = p.unsupported_link;
  }
  return j;
}

// The verdict table's rows about the whole path.
std::string path_rows(const Scenario& scenario, const SessionResult& result,
                      std::optional<double> collision_max) {
  const PathReport& p = result.path;
  std::string h =
      "<tr><td>path, every tick and between ticks</td>" +
      yes_no_cell(p.collision_free() || scenario.allow_path_collisions,
                  p.collision_free() ? "collision-free" : "collided (allowed)", "collided") +
      "<td>" + html_escape(path_text(p));
  if (collision_max && *collision_max > 0)
    h += "; largest collision-line length " + metres_text(*collision_max);
  if (scenario.allow_path_collisions && !p.collision_free())
    h += "; allow_path_collisions: the paper's criterion, collisions on the way do not count";
  h += "</td></tr>\n";
  if (!scenario.supports.empty())
    h += "<tr><td>stance on its supports</td>" +
         yes_no_cell(p.supported(), "supported", "on nothing") + "<td>" +
         html_escape(support_text(p)) + "</td></tr>\n";
  return h;
}

}  // namespace

std::string_view to_string(IsoClass c) {
  switch (c) {
    case IsoClass::Acceptable:
      return "acceptable";
    case IsoClass::Conditional:
      return "conditional";
    case IsoClass::NotAcceptable:
      return "not acceptable";
  }
  return "?";
}

// Non-finite first: a NaN angle must never read as acceptable.
IsoClass iso11226_head_inclination(double degrees) {
  if (!std::isfinite(degrees)) return IsoClass::NotAcceptable;
  if (degrees >= 0.0 && degrees <= 25.0) return IsoClass::Acceptable;
  if (degrees > 25.0 && degrees <= 85.0) return IsoClass::Conditional;  // by holding time
  return IsoClass::NotAcceptable;
}

IsoClass iso11226_neck_flexion(double degrees) {
  if (!std::isfinite(degrees)) return IsoClass::NotAcceptable;
  return degrees >= 0.0 && degrees <= 25.0 ? IsoClass::Acceptable : IsoClass::NotAcceptable;
}

IsoClass iso11226_lateral_tilt(double degrees) {
  if (!std::isfinite(degrees)) return IsoClass::NotAcceptable;
  return std::abs(degrees) <= 10.0 ? IsoClass::Acceptable : IsoClass::NotAcceptable;
}

// Flexion 0–10° scores 1, 10–20° 2, beyond 20° 3, extension 4 (band edges belong to the lower
// score); +1 once if the neck is twisted (|rotation| > 5°) or side-bent (|lateral| > 5°), the
// 5° being this project's reading of "twisted". A non-finite angle counts as the worst case.
int rula_neck_score(double flexion_degrees, double lateral_degrees, double rotation_degrees) {
  int score = 4;
  if (flexion_degrees >= 0.0 && flexion_degrees <= 10.0)
    score = 1;
  else if (flexion_degrees > 10.0 && flexion_degrees <= 20.0)
    score = 2;
  else if (flexion_degrees > 20.0 && std::isfinite(flexion_degrees))
    score = 3;
  const bool twisted = !(std::abs(rotation_degrees) <= kRulaTwistDegrees);
  const bool side_bent = !(std::abs(lateral_degrees) <= kRulaSideBendDegrees);
  return score + (twisted || side_bent ? 1 : 0);
}

namespace {

// The angle of the eye link's "up" axis against the world vertical, positive when it leans
// toward the actor's facing direction (its frame's y axis across the floor). "Up" is the
// direction of the eye frame that is vertical at q = 0 (for the manikin its z axis), taken
// from the model rather than assumed, so a URDF with a tilted eye frame is measured right.
// NaN when the actor has no such link.
double head_inclination_degrees(const Actor& actor, const std::string& eye,
                                const std::vector<double>& q) {
  if (!actor.kinematics) return std::numeric_limits<double>::quiet_NaN();
  const auto link = actor.kinematics->link_index(eye);
  if (!link) return std::numeric_limits<double>::quiet_NaN();
  std::vector<Eigen::Isometry3d> frames;
  frame_poses(actor, std::vector<double>(actor.dofs.size(), 0.0), frames);
  const Eigen::Vector3d up_in_eye = frames[*link].linear().transpose() * Eigen::Vector3d::UnitZ();
  frame_poses(actor, q, frames);
  const Eigen::Vector3d up = frames[*link].linear() * up_in_eye;
  // ISO 11226's head inclination is sagittal: the head's up axis in the plane of the actor's
  // facing direction and the vertical, so a side bend alone does not count as inclination.
  Eigen::Vector3d facing = root_pose(actor, q).linear().col(1);
  facing.z() = 0.0;
  if (facing.norm() == 0.0) return std::numeric_limits<double>::quiet_NaN();
  facing.normalize();
  return std::atan2(up.dot(facing), up.z()) * kDegrees;
}

std::string joint_zone(const Dof& dof, const ComfortRange& comfort, double v) {
  if (!dof.continuous && (v <= dof.lower + kAtLimit || v >= dof.upper - kAtLimit))
    return "at maximum";
  if (v >= comfort.lower && v <= comfort.upper) return "comfort";
  return "beyond comfort";  // NaN included
}

}  // namespace

ComfortFigures comfort_figures(const SceneModel& model, const VisibilityTask& task,
                               const Configuration& q) {
  const auto ai = model.actor_index(task.actor);
  if (!ai) throw std::invalid_argument("comfort figures: no actor '" + task.actor + "'");
  const Actor& actor = model.actors[*ai];
  if (q.size() != model.actors.size() || q[*ai].size() != actor.dofs.size())
    throw std::invalid_argument("comfort figures: the configuration does not fit actor '" +
                                task.actor + "'");
  const std::vector<double>& qa = q[*ai];
  auto joint_degrees = [&](const std::string& joint) {
    if (joint.empty()) return 0.0;
    const auto d = actor.dof_index(joint);
    return d ? qa[*d] * kDegrees : 0.0;
  };

  ComfortFigures f;
  f.head_inclination = head_inclination_degrees(actor, task.eye, qa);
  f.neck_flexion = joint_degrees(task.head.flexion);
  f.lateral_tilt = joint_degrees(task.head.lateral);
  f.axial_rotation = joint_degrees(task.head.rotation);
  f.inclination_class = iso11226_head_inclination(f.head_inclination);
  f.neck_class = iso11226_neck_flexion(f.neck_flexion);
  f.lateral_class = iso11226_lateral_tilt(f.lateral_tilt);
  f.rula_neck = rula_neck_score(f.neck_flexion, f.lateral_tilt, f.axial_rotation);
  for (const auto& range : task.comfort) {
    const auto d = actor.dof_index(range.joint);
    if (!d)
      throw std::invalid_argument("comfort figures: actor '" + task.actor + "' has no joint '" +
                                  range.joint + "'");
    const Dof& dof = actor.dofs[*d];
    f.joints.push_back(JointComfort{range.joint, qa[*d], range.lower, range.upper, dof.lower,
                                    dof.upper, joint_zone(dof, range, qa[*d])});
  }
  return f;
}

namespace {

std::string view_csv(const std::vector<ViewSample>& samples) {
  std::string csv =
      "tick,segment_free,cone_free,collision_free,in_view,cone_length,collision_length,"
      "gaze_angle_deg,eye_distance,cone_radius\n";
  csv.reserve(csv.size() + samples.size() * 96);
  for (const auto& s : samples) {
    csv += std::to_string(s.tick);
    for (bool b : {s.segment_free, s.cone_free, s.collision_free, s.in_view})
      csv += b ? ",1" : ",0";
    for (double v : {s.cone_length, s.collision_length, s.gaze_angle * kDegrees, s.eye_distance})
      csv += ',' + shortest(v);
    csv += ',';
    if (s.cone_radius) csv += shortest(*s.cone_radius);
    csv += '\n';
  }
  return csv;
}

// Every number's key names its unit: _m metres, _deg degrees; wall_seconds as in summary.yaml.

// The fields every report.json opens with: what ran and how it ended.
Json run_fields(const Scenario& scenario, const SessionResult& result, std::size_t samples) {
  Json j;
  j["scenario"] = scenario.name;
  j["result"] = result_text(result);
  j["exit_code"] = exit_code(scenario, result);
  j["success"] = succeeded(scenario, result);
  j["ticks"] = result.ticks;
  j["wall_seconds"] = json_number(result.wall_seconds);
  j["samples"] = samples;
  j["path"] = path_json(scenario, result.path);
  return j;
}

// [lower, upper], in the files' units.
Json range_json(double lower, double upper) {
  return Json::array({json_number(lower), json_number(upper)});
}

std::string report_json(const Scenario& scenario, const SessionResult& result,
                        const std::vector<ViewSample>& samples, const ComfortFigures& comfort,
                        const RunFigures& run) {
  const VisibilityTask& task = *scenario.visibility;
  const std::size_t ai = *scenario.model.actor_index(task.actor);
  const Actor& actor = scenario.model.actors[ai];
  Json j = run_fields(scenario, result, samples.size());

  Json& t = j["task"];
  t["actor"] = task.actor;
  t["target"] = task.target;
  t["eye"] = task.eye;
  t["cone_min_m"] = json_number(task.cone_min);
  t["field_of_view_deg"] = json_number(task.field_of_view * kDegrees);
  t["max_distance_m"] = json_number(task.max_distance);

  if (const auto& v = result.visibility) {
    Json& verdict = j["verdict"];
    verdict["visible"] = v->visible();
    verdict["segment_free"] = v->segment_free;
    verdict["cone_free"] = v->cone_free;
    verdict["collision_free"] = v->collision_free;
    verdict["in_view"] = v->in_view;
    verdict["within_reach"] = v->within_reach;
    verdict["blocked_by"] = v->blockers;
    verdict["gaze_angle_deg"] = json_number(v->gaze_angle * kDegrees);
    verdict["eye_distance_m"] = json_number(v->eye_distance);
    verdict["cone_length_m"] = json_number(v->cone_length);
    verdict["collision_length_m"] = json_number(v->collision_length);
    if (task.reach) {
      verdict["reached"] = v->reached;
      verdict["reach_link"] = task.reach->link;
      verdict["reach_position_error_m"] = json_number(v->reach_position_error);
      verdict["reach_orientation_error_deg"] = json_number(v->reach_orientation_error * kDegrees);
    }
    verdict["success"] = v->success();
  } else {
    j["verdict"] = nullptr;
  }

  j["final_configuration"] = configuration_json(actor, result.final_configuration[ai]);

  if (!task.has_head()) {
    j["comfort"] = nullptr;  // no head joints (a robot's camera): nothing to classify
  } else {
    Json& c = j["comfort"];
    c["head_inclination_deg"] = json_number(comfort.head_inclination);
    c["neck_flexion_deg"] = json_number(comfort.neck_flexion);
    c["lateral_tilt_deg"] = json_number(comfort.lateral_tilt);
    c["axial_rotation_deg"] = json_number(comfort.axial_rotation);
    c["iso11226"] = {{"head_inclination", std::string(to_string(comfort.inclination_class))},
                     {"neck_flexion", std::string(to_string(comfort.neck_class))},
                     {"lateral_tilt", std::string(to_string(comfort.lateral_class))}};
    c["rula_neck_score"] = comfort.rula_neck;
    c["rula_twist_threshold_deg"] = json_number(kRulaTwistDegrees);
    c["rula_side_bend_threshold_deg"] = json_number(kRulaSideBendDegrees);
    Json joints = Json::array();
    for (const auto& jc : comfort.joints) {
      const Dof& dof = actor.dofs[*actor.dof_index(jc.joint)];
      const bool rotational = dof.kind == DofKind::Rotational;
      const double unit = rotational ? kDegrees : 1.0;
      const std::string suffix = rotational ? "_deg" : "_m";
      Json joint;
      joint["joint"] = jc.joint;
      joint["value" + suffix] = json_number(jc.value * unit);
      joint["comfort" + suffix] = range_json(jc.comfort_lower * unit, jc.comfort_upper * unit);
      joint["maximum" + suffix] =
          dof.continuous ? Json(nullptr) : range_json(jc.lower * unit, jc.upper * unit);
      joint["zone"] = jc.zone;
      joints.push_back(std::move(joint));
    }
    c["joints"] = std::move(joints);
  }

  j["cone_width"] = {{"start_m", json_number(task.cone_min)},
                     {"reached_m", json_number(run.cone_radius_reached)},
                     {"max_m", json_number(run.cone_radius_max)}};
  j["collision_length"] = {{"max_m", json_number(run.collision_max)},
                           {"final_m", json_number(run.collision_final)}};
  j["cone_length"] = {{"max_m", json_number(run.cone_length_max)},
                      {"final_m", json_number(run.cone_length_final)}};
  return common::json_text(j);
}

constexpr const char* kStyle = R"(
body{font-family:system-ui,-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:24px auto;
max-width:980px;padding:0 16px;color:#1d1d1f;line-height:1.4}
h1{font-size:1.5em;margin-bottom:4px}h2{font-size:1.15em;margin-top:28px;border-bottom:1px solid #ddd}
.verdict{display:inline-block;padding:2px 10px;border-radius:4px;color:#fff}
.verdict.ok{background:#1a7f37}.verdict.bad{background:#c62828}.verdict.none{background:#777}
table{border-collapse:collapse;margin:8px 0}th,td{border:1px solid #ccc;padding:4px 10px;
text-align:left;vertical-align:top}th{background:#f3f3f3}
td.ok{background:#dff3e3;color:#0b5d22}td.warn{background:#fff1d6;color:#7a4a00}
td.bad{background:#fbe0e0;color:#8e1b1b}.note{color:#555;font-size:.92em}
svg{display:block;margin:10px 0;font-size:11px;font-family:inherit}
svg .grid{stroke:#e6e6e6;stroke-width:1}svg .frame{fill:none;stroke:#888}
svg .reference{stroke:#c62828;stroke-width:1.2;stroke-dasharray:6 4}
svg .reference-label{fill:#c62828}svg .plot-title{font-size:13px;font-weight:600}
)";

// From <!DOCTYPE html> to <body>: the page's title and its one inline style sheet.
std::string page_head(const std::string& scenario_name, const std::string& verdict_text) {
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  h += "<title>" + html_escape(scenario_name) + ": " + html_escape(verdict_text) + "</title>\n";
  h += "<style>" + std::string(kStyle) + "</style>\n</head>\n<body>\n";
  return h;
}

std::string report_html(const Scenario& scenario, const SessionResult& result,
                        const std::vector<ViewSample>& samples, const ComfortFigures& comfort,
                        const RunFigures& run) {
  const VisibilityTask& task = *scenario.visibility;
  const std::size_t ai = *scenario.model.actor_index(task.actor);
  const Actor& actor = scenario.model.actors[ai];
  const auto& q = result.final_configuration[ai];
  const auto& verdict = result.visibility;
  const bool path_valid = result.path.valid() || scenario.allow_path_collisions;
  const std::string verdict_text =
      (!verdict     ? "no verdict"
       : task.reach ? (verdict->success()   ? "target visible and reached"
                       : verdict->visible() ? "target visible, NOT reached"
                                            : "target NOT visible")
                    : (verdict->visible() ? "target visible" : "target NOT visible")) +
      std::string(verdict && verdict->success() && !path_valid
                      ? ", but NOT a success: the path is not valid"
                      : "");
  const std::string verdict_class = !verdict                           ? "none"
                                    : verdict->success() && path_valid ? "ok"
                                                                       : "bad";
  const auto target_index = scenario.model.target_index(task.target);
  const Target* target = target_index ? &scenario.model.targets[*target_index] : nullptr;

  std::string h = page_head(scenario.name, verdict_text);
  h += "<h1>Visibility check: " + html_escape(scenario.name) + " <span class=\"verdict " +
       verdict_class + "\">" + verdict_text + "</span></h1>\n";
  h += "<p>Actor <b>" + html_escape(task.actor) + "</b>, target <b>" + html_escape(task.target) +
       "</b>. Session: " + html_escape(result_text(result)) + " after " +
       std::to_string(result.ticks) + " ticks (exit code " +
       std::to_string(exit_code(scenario, result)) + ", " + fixed(result.wall_seconds, 2) +
       " s).</p>\n";

  // The verdict.
  h += "<h2>Verdict</h2>\n";
  if (!verdict) {
    h += "<p>The session gave no verdict.</p>\n";
  } else {
    const auto& v = *verdict;
    std::string blockers;
    for (std::size_t i = 0; i < v.blockers.size(); ++i)
      blockers += (i ? ", " : "") + html_escape(v.blockers[i]);
    h += "<table>\n<tr><th>criterion</th><th>result</th><th>detail</th></tr>\n";
    h += "<tr><td>segment eye → target</td>" + yes_no_cell(v.segment_free, "free", "blocked") +
         "<td></td></tr>\n";
    h += "<tr><td>cone of radius " + metres_text(task.cone_min) + "</td>" +
         yes_no_cell(v.cone_free, "free", "blocked") + "<td>collision-line length " +
         metres_text(v.cone_length) + "</td></tr>\n";
    h += "<tr><td>actor against the scene</td>" +
         yes_no_cell(v.collision_free, "no collision", "collides") + "<td>collision-line length " +
         metres_text(v.collision_length) + "</td></tr>\n";
    h += "<tr><td>field of view</td>" + yes_no_cell(v.in_view, "in view", "out of view") +
         "<td>gaze angle " + degrees_text(v.gaze_angle) + ", field of view ±" +
         degrees_text(task.field_of_view) + "</td></tr>\n";
    h += "<tr><td>distance across the floor</td>" +
         yes_no_cell(v.within_reach, "within reach", "too far") + "<td>eye distance " +
         metres_text(v.eye_distance) + ", " +
         (task.max_distance ? "at most " + metres_text(*task.max_distance) : "no limit") +
         "</td></tr>\n";
    h += "<tr><td>blocked by</td>" + yes_no_cell(v.blockers.empty(), "nothing", blockers) +
         "<td></td></tr>\n";
    h += path_rows(scenario, result, std::nullopt);
    if (task.reach)
      h += "<tr><td>" + html_escape(task.reach->link) + " at " + html_escape(task.reach->target) +
           "</td>" + yes_no_cell(v.reached, "reached", "not reached") + "<td>" +
           metres_text(v.reach_position_error) + " and " + degrees_text(v.reach_orientation_error) +
           " off (tolerance " + metres_text(task.reach->tolerance) + ", " +
           degrees_text(task.reach->orientation_tolerance) + ")</td></tr>\n";
    h += "</table>\n";
  }

  // Comfort per axis, for an actor with head joints.
  if (task.has_head()) {
    h += "<h2>Comfort of the final posture</h2>\n";
    h += "<table>\n<tr><th>axis</th><th>value</th><th>comfort range</th><th>maximum</th>"
         "<th>ISO 11226</th></tr>\n";
    auto joint_ranges = [&](const std::string& joint, const std::string& iso_comfort) {
      std::string comfort_text = iso_comfort, maximum_text = "—";
      if (const auto* r = comfort_range(task, joint)) {
        const Dof& dof = actor.dofs[*actor.dof_index(joint)];
        comfort_text = dof_value_text(dof, r->lower) + " to " + dof_value_text(dof, r->upper);
      }
      if (const auto d = joint.empty() ? std::nullopt : actor.dof_index(joint))
        maximum_text = range_text(actor.dofs[*d], actor.dofs[*d].lower, actor.dofs[*d].upper);
      return "<td>" + comfort_text + "</td><td>" + maximum_text + "</td>";
    };
    auto iso_cell = [](IsoClass c) {
      return "<td class=\"" + css_class(c) + "\">" + std::string(to_string(c)) + "</td>";
    };
    auto axis_name = [](const std::string& role, const std::string& joint) {
      return role + (joint.empty() ? " (no joint: 0)" : " (" + html_escape(joint) + ")");
    };
    h += "<tr><td>head inclination (against the vertical, + forward)</td><td>" +
         with_unit(comfort.head_inclination, 1, "°") +
         "</td><td>0° to 25°</td><td>85° (conditional " + "25–85°, by holding time)</td>" +
         iso_cell(comfort.inclination_class) + "</tr>\n";
    h += "<tr><td>" + axis_name("neck flexion", task.head.flexion) + "</td><td>" +
         with_unit(comfort.neck_flexion, 1, "°") + "</td>" +
         joint_ranges(task.head.flexion, "0° to 25°") + iso_cell(comfort.neck_class) + "</tr>\n";
    h += "<tr><td>" + axis_name("lateral tilt", task.head.lateral) + "</td><td>" +
         with_unit(comfort.lateral_tilt, 1, "°") + "</td>" +
         joint_ranges(task.head.lateral, "−10° to 10°") + iso_cell(comfort.lateral_class) +
         "</tr>\n";
    h += "<tr><td>" + axis_name("axial rotation", task.head.rotation) + "</td><td>" +
         with_unit(comfort.axial_rotation, 1, "°") + "</td>" +
         joint_ranges(task.head.rotation, "—") + "<td>no class</td></tr>\n</table>\n";
    const int rula = comfort.rula_neck;
    h += "<p><b>RULA neck score: " + std::to_string(rula) + "</b> (1 best … 5 worst). Flexion " +
         "0–10° scores 1, 10–20° 2, above 20° 3, extension 4; +1 when the neck is twisted " +
         "(|axial rotation| &gt; " + fixed(kRulaTwistDegrees, 0) +
         "°) or side-bent (|lateral tilt| " + "&gt; " + fixed(kRulaSideBendDegrees, 0) +
         "°). McAtamney &amp; Corlett 1993; the 5° " + "thresholds are this report's.</p>\n";
    if (!comfort.joints.empty()) {
      h += "<table>\n<tr><th>joint</th><th>value</th><th>comfort range</th><th>maximum (URDF "
           "limits)</th><th>zone</th></tr>\n";
      for (const auto& jc : comfort.joints) {
        const Dof& dof = actor.dofs[*actor.dof_index(jc.joint)];
        h += "<tr><td>" + html_escape(jc.joint) + "</td><td>" + dof_value_text(dof, jc.value) +
             "</td><td>" + dof_value_text(dof, jc.comfort_lower) + " to " +
             dof_value_text(dof, jc.comfort_upper) + "</td><td>" +
             range_text(dof, jc.lower, jc.upper) + "</td><td class=\"" + zone_class(jc.zone) +
             "\">" + jc.zone + "</td></tr>\n";
      }
      h += "</table>\n";
    }
  }

  // The run.
  h += "<h2>Over the run</h2>\n<p>";
  h += "Cone width ε<sub>c</sub>: start " + metres_text(task.cone_min) + ", reached " +
       (run.cone_radius_reached ? metres_text(*run.cone_radius_reached) : "not reported") +
       ", largest " + (run.cone_radius_max ? metres_text(*run.cone_radius_max) : "not reported") +
       ". Collision-line length of the actor: largest " +
       (run.collision_max ? metres_text(*run.collision_max) : "n/a") + ", final " +
       (run.collision_final ? metres_text(*run.collision_final) : "n/a") + ". " +
       std::to_string(samples.size()) + " samples";
  if (samples.size() > static_cast<std::size_t>(kPlotWidth))
    h += "; each plot draws the lowest and highest value per pixel column";
  h += ".</p>\n";
  h += line_plot(
      "Collision-line length of " + task.actor + " against the scene", "length (m)",
      tick_series(samples, [](const ViewSample& s) { return std::optional(s.collision_length); }),
      {}, kBlue);
  h += line_plot(
      "Collision-line length of the minimum view cone", "length (m)",
      tick_series(samples, [](const ViewSample& s) { return std::optional(s.cone_length); }), {},
      kBlue);
  h += line_plot("Cone width ε_c", "radius (m)",
                 tick_series(samples, [](const ViewSample& s) { return s.cone_radius; }),
                 {{task.cone_min, "minimum"}}, kBlue);
  h += line_plot(
      "Gaze angle between y_s and eye → target", "angle (°)",
      tick_series(samples,
                  [](const ViewSample& s) { return std::optional(s.gaze_angle * kDegrees); }),
      {{task.field_of_view * kDegrees, "field of view"}}, kBlue);
  std::vector<ReferenceLine> reach;
  if (task.max_distance) reach.push_back({*task.max_distance, "max distance"});
  h += line_plot(
      "Eye distance to the target across the floor", "distance (m)",
      tick_series(samples, [](const ViewSample& s) { return std::optional(s.eye_distance); }),
      reach, kBlue);
  std::optional<PlaneMark> target_mark;
  if (target) target_mark = PlaneMark{target->x, target->y, target->name};
  h += plane_view("Trajectory seen from above", "x (m)", "y (m)",
                  plane_path(
                      samples, [](const ViewSample& s) { return s.x; },
                      [](const ViewSample& s) { return s.y; }),
                  target_mark);

  // The final configuration, folded: an articulated actor has many joints.
  h += "<details><summary>Final configuration of " + html_escape(task.actor) +
       "</summary>\n<table>\n<tr><th>DOF</th><th>value</th></tr>\n";
  for (std::size_t d = 0; d < actor.dofs.size(); ++d)
    h += "<tr><td>" + html_escape(actor.dofs[d].name) + "</td><td>" +
         dof_value_text(actor.dofs[d], q[d]) + "</td></tr>\n";
  h += "</table>\n</details>\n";
  h += "<p class=\"note\">Files alongside: view.csv (one row per tick), report.json. ISO 11226 "
       "classes from ISO 11226:2000 as tabulated in J Occup Med Toxicol 2020 "
       "(s12995-020-00286-9), Table 2.</p>\n</body>\n</html>\n";
  return h;
}

}  // namespace

void write_visibility_report(const std::filesystem::path& dir, const Scenario& scenario,
                             const SessionResult& result, const std::vector<ViewSample>& samples) {
  if (!scenario.visibility)
    throw std::invalid_argument("visibility report: scenario '" + scenario.name +
                                "' has no visibility task");
  // Checked before any file is written, so a report is either whole or absent.
  const ComfortFigures comfort =
      comfort_figures(scenario.model, *scenario.visibility, result.final_configuration);
  const RunFigures run = run_figures(samples);

  write_report_files(dir, {{"view.csv", view_csv(samples)},
                           {"report.json", report_json(scenario, result, samples, comfort, run)},
                           {"report.html", report_html(scenario, result, samples, comfort, run)}});
}

// --- the goal report --------------------------------------------------------------------

namespace {

// Where a DOF's final value lies against its limits. The blackboard clamps to a limit exactly,
// so "at" a limit (within kAtLimit) is where a joint ends that wanted to go further, and
// "beyond" can only come from a start or a model that disagrees with the limits. A value that
// is no number is beyond any limit, continuous or not.
enum class LimitState { Within, AtLimit, Beyond, Free };

LimitState limit_state(const Dof& dof, double v) {
  if (!std::isfinite(v)) return LimitState::Beyond;
  if (dof.continuous) return LimitState::Free;
  if (v < dof.lower || v > dof.upper) return LimitState::Beyond;
  if (v <= dof.lower + kAtLimit || v >= dof.upper - kAtLimit) return LimitState::AtLimit;
  return LimitState::Within;
}

struct DofRef {
  std::size_t actor = 0, dof = 0;
};

// The figures both report.json and report.html give, worked out once.
struct GoalFigures {
  const Goal* goal = nullptr;
  const Actor* actor = nullptr;    // the goal's
  const Target* target = nullptr;  // null when the model has no such target
  bool reached = false;
  bool path_collision_free = false, path_supported = true;
  bool final_colliding = false;
  std::vector<DofRef> beyond_limits, at_limit;
  std::optional<double> distance_start, distance_min, collision_max;
};

GoalFigures goal_figures(const Scenario& scenario, const SessionResult& result,
                         const std::vector<GoalSample>& samples) {
  GoalFigures f;
  f.goal = &*scenario.goal;
  f.actor = &scenario.model.actors[*scenario.model.actor_index(f.goal->actor)];
  if (const auto t = scenario.model.target_index(f.goal->target))
    f.target = &scenario.model.targets[*t];
  f.reached = result.reason == StopReason::TargetReached;
  f.path_collision_free = result.path.collision_free();
  f.path_supported = result.path.supported();
  f.final_colliding =
      result.collision_length && (*result.collision_length > 0.0 || result.crossing_pairs > 0);
  for (std::size_t a = 0; a < scenario.model.actors.size(); ++a) {
    const Actor& actor = scenario.model.actors[a];
    for (std::size_t d = 0; d < actor.dofs.size(); ++d) {
      const LimitState state = limit_state(actor.dofs[d], result.final_configuration[a][d]);
      if (state == LimitState::Beyond) f.beyond_limits.push_back({a, d});
      if (state == LimitState::AtLimit) f.at_limit.push_back({a, d});
    }
  }
  for (const auto& s : samples) {
    if (!f.distance_start) f.distance_start = s.distance;
    if (std::isfinite(s.distance) && (!f.distance_min || s.distance < *f.distance_min))
      f.distance_min = s.distance;
    if (s.collision_length && std::isfinite(*s.collision_length) &&
        (!f.collision_max || *s.collision_length > *f.collision_max))
      f.collision_max = *s.collision_length;
  }
  return f;
}

std::string goal_csv(const std::vector<GoalSample>& samples) {
  std::string csv = "tick,distance,collision_length,x,y,z\n";
  csv.reserve(csv.size() + samples.size() * 64);
  for (const auto& s : samples) {
    csv += std::to_string(s.tick) + ',' + shortest(s.distance) + ',';
    if (s.collision_length) csv += shortest(*s.collision_length);
    for (double v : {s.x, s.y, s.z}) csv += ',' + shortest(v);
    csv += '\n';
  }
  return csv;
}

Json dof_refs_json(const SceneModel& model, const Configuration& q,
                   const std::vector<DofRef>& refs) {
  Json out = Json::array();
  for (const auto& r : refs) {
    const Actor& actor = model.actors[r.actor];
    const Dof& dof = actor.dofs[r.dof];
    const std::string suffix = dof_unit_suffix(dof);
    Json j;
    j["actor"] = actor.name;
    j["dof"] = dof.name;
    j["value" + suffix] = json_number(dof_file_value(dof, q[r.actor][r.dof]));
    j["limits" + suffix] =
        dof.continuous ? Json(nullptr)
                       : range_json(dof_file_value(dof, dof.lower), dof_file_value(dof, dof.upper));
    out.push_back(std::move(j));
  }
  return out;
}

std::string goal_json(const Scenario& scenario, const SessionResult& result,
                      const std::vector<GoalSample>& samples, const GoalFigures& f) {
  Json j = run_fields(scenario, result, samples.size());

  Json& goal = j["goal"];
  goal["actor"] = f.goal->actor;
  goal["target"] = f.goal->target;
  goal["tolerance_m"] = json_number(f.goal->tolerance);
  goal["distance_m"] = json_number(result.goal_distance);
  if (result.goal_orientation_error) {
    goal["orientation_tolerance_deg"] = json_number(f.goal->orientation_tolerance * kDegrees);
    goal["orientation_error_deg"] = json_number(*result.goal_orientation_error * kDegrees);
  }
  goal["reached"] = f.reached;
  goal["start_distance_m"] = json_number(f.distance_start);
  goal["closest_distance_m"] = json_number(f.distance_min);
  goal["max_collision_length_m"] = json_number(f.collision_max);

  // The goal actor against everything else at the end; null when it has no geometry.
  if (result.collision_length)
    j["final_collision"] = {{"actor", result.collision_actor},
                            {"colliding", f.final_colliding},
                            {"length_m", json_number(*result.collision_length)},
                            {"crossing_pairs", result.crossing_pairs}};
  else
    j["final_collision"] = nullptr;

  j["joints_within_limits"] = f.beyond_limits.empty();
  j["joints_beyond_limits"] =
      dof_refs_json(scenario.model, result.final_configuration, f.beyond_limits);
  j["joints_at_limit"] = dof_refs_json(scenario.model, result.final_configuration, f.at_limit);
  if (!scenario.aspect_guards.empty()) j["aspect_held_ticks"] = result.aspect_held_ticks;

  Json& configuration = j["final_configuration"];
  configuration = Json::object();
  for (std::size_t a = 0; a < scenario.model.actors.size(); ++a)
    configuration[scenario.model.actors[a].name] =
        configuration_json(scenario.model.actors[a], result.final_configuration[a]);
  return common::json_text(j);
}

std::string path_collision_text(const SessionResult& result) {
  std::string text;
  if (!result.path.collision_free()) text = "the path " + path_text(result.path);
  if (!result.path.supported())
    text += (text.empty() ? "" : "; ") + std::string("the stance ") + support_text(result.path);
  return text;
}

std::string dof_refs_text(const SceneModel& model, const std::vector<DofRef>& refs) {
  std::string text;
  for (const auto& r : refs)
    text += (text.empty() ? "" : ", ") + model.actors[r.actor].name + "." +
            model.actors[r.actor].dofs[r.dof].name;
  return text;
}

std::string goal_html(const Scenario& scenario, const SessionResult& result,
                      const std::vector<GoalSample>& samples, const GoalFigures& f) {
  const Goal& goal = *f.goal;
  const bool path_collided = !f.path_collision_free || !f.path_supported;
  const bool success = succeeded(scenario, result);
  std::string verdict_text;
  if (success)
    verdict_text =
        path_collided
            ? "target reached (allow_path_collisions: " + path_collision_text(result) + ")"
            : "target reached along a collision-free path";
  else if (!f.reached)
    verdict_text = "target NOT reached" + (path_collided ? "; " + path_collision_text(result) : "");
  else
    verdict_text = "target reached, but " + path_collision_text(result);

  std::string h = page_head(scenario.name, verdict_text);
  h += "<h1>Goal check: " + html_escape(scenario.name) + " <span class=\"verdict " +
       (success ? "ok" : "bad") + "\">" + html_escape(verdict_text) + "</span></h1>\n";
  h += "<p>Actor <b>" + html_escape(goal.actor) + "</b>, target <b>" + html_escape(goal.target) +
       "</b>. Session: " + html_escape(result_text(result)) + " after " +
       std::to_string(result.ticks) + " ticks (exit code " +
       std::to_string(exit_code(scenario, result)) + ", " + fixed(result.wall_seconds, 2) +
       " s).</p>\n";

  h += "<h2>Verdict</h2>\n";
  h += "<table>\n<tr><th>criterion</th><th>result</th><th>detail</th></tr>\n";
  h += "<tr><td>" + html_escape(goal.actor) + " at " + html_escape(goal.target) + "</td>" +
       yes_no_cell(f.reached, "reached", "not reached") + "<td>distance " +
       (result.goal_distance ? metres_text(*result.goal_distance) : "n/a") + ", tolerance " +
       metres_text(goal.tolerance) +
       (result.goal_orientation_error
            ? "; orientation " + degrees_text(*result.goal_orientation_error) + " off, tolerance " +
                  degrees_text(goal.orientation_tolerance)
            : std::string()) +
       "</td></tr>\n";
  h += path_rows(scenario, result, f.collision_max);
  h += "<tr><td>" + html_escape(goal.actor) + " against the scene at the end</td>";
  if (result.collision_length)
    h += yes_no_cell(!f.final_colliding, "no collision", "collides") +
         "<td>collision-line length " + metres_text(*result.collision_length) + ", " +
         std::to_string(result.crossing_pairs) + " crossing pairs</td></tr>\n";
  else
    h += "<td>not checked</td><td>the actor has no geometry</td></tr>\n";
  const std::string beyond = dof_refs_text(scenario.model, f.beyond_limits);
  const std::string at = dof_refs_text(scenario.model, f.at_limit);
  h += "<tr><td>joints within their limits</td>" +
       yes_no_cell(f.beyond_limits.empty(), "within limits",
                   std::to_string(f.beyond_limits.size()) + " beyond") +
       "<td>" + (beyond.empty() ? "" : "beyond: " + html_escape(beyond)) +
       (!beyond.empty() && !at.empty() ? "; " : "") +
       (at.empty() ? "" : "at a limit: " + html_escape(at)) + "</td></tr>\n";
  if (!scenario.aspect_guards.empty())
    h += "<tr><td>chains kept in their aspect</td><td>" + std::to_string(result.aspect_held_ticks) +
         " ticks held</td><td>ticks at which a summed update would have left a chain's aspect, "
         "so its joints stayed where they were</td></tr>\n";
  h += "</table>\n";

  // Every actor: a carried part and the manikin carrying it both matter.
  h += "<h2>Final configuration</h2>\n";
  for (std::size_t a = 0; a < scenario.model.actors.size(); ++a) {
    const Actor& actor = scenario.model.actors[a];
    const auto& q = result.final_configuration[a];
    h += "<table>\n<tr><th colspan=\"4\">" + html_escape(actor.name) +
         "</th></tr>\n<tr><th>DOF</th><th>value</th><th>limits</th><th>state</th></tr>\n";
    for (std::size_t d = 0; d < actor.dofs.size(); ++d) {
      const Dof& dof = actor.dofs[d];
      std::string state;
      switch (limit_state(dof, q[d])) {
        case LimitState::Within:
          state = "<td class=\"ok\">within</td>";
          break;
        case LimitState::AtLimit:
          state = "<td class=\"warn\">at a limit</td>";
          break;
        case LimitState::Beyond:
          state = "<td class=\"bad\">beyond a limit</td>";
          break;
        case LimitState::Free:
          state = "<td></td>";
          break;
      }
      h += "<tr><td>" + html_escape(dof.name) + "</td><td>" + dof_value_text(dof, q[d]) +
           "</td><td>" + range_text(dof, dof.lower, dof.upper) + "</td>" + state + "</tr>\n";
    }
    h += "</table>\n";
  }

  h += "<h2>Over the run</h2>\n<p>Distance to the target: start " +
       (f.distance_start ? metres_text(*f.distance_start) : "n/a") + ", closest " +
       (f.distance_min ? metres_text(*f.distance_min) : "n/a") + ", final " +
       (result.goal_distance ? metres_text(*result.goal_distance) : "n/a") + ". " +
       std::to_string(samples.size()) + " samples";
  if (samples.size() > static_cast<std::size_t>(kPlotWidth))
    h += "; each plot over ticks draws the lowest and highest value per pixel column";
  h += ".</p>\n";
  h +=
      line_plot("Distance of " + goal.actor + " to " + goal.target, "distance (m)",
                tick_series(samples, [](const GoalSample& s) { return std::optional(s.distance); }),
                {{goal.tolerance, "tolerance"}}, kBlue);
  const bool has_collision = std::any_of(samples.begin(), samples.end(),
                                         [](const GoalSample& s) { return s.collision_length; });
  if (has_collision)
    h += line_plot("Collision-line length of " + goal.actor + " against the scene", "length (m)",
                   tick_series(samples, [](const GoalSample& s) { return s.collision_length; }), {},
                   kBlue);

  std::optional<PlaneMark> above, side;
  if (f.target) above = PlaneMark{f.target->x, f.target->y, f.target->name};
  h += plane_view("Path seen from above", "x (m)", "y (m)",
                  plane_path(
                      samples, [](const GoalSample& s) { return s.x; },
                      [](const GoalSample& s) { return s.y; }),
                  above);
  // Seen along the horizontal axis it moved less along, so the view shows the more of the path.
  auto spread = [&](double GoalSample::*axis) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& s : samples)
      if (std::isfinite(s.*axis)) lo = std::min(lo, s.*axis), hi = std::max(hi, s.*axis);
    return hi > lo ? hi - lo : 0.0;
  };
  const bool along_x = spread(&GoalSample::x) > spread(&GoalSample::y);
  const double GoalSample::*horizontal = along_x ? &GoalSample::x : &GoalSample::y;
  if (f.target) side = PlaneMark{along_x ? f.target->x : f.target->y, f.target->z, f.target->name};
  h += plane_view(std::string("Path seen from the side (") + (along_x ? "x" : "y") + ", z)",
                  along_x ? "x (m)" : "y (m)", "z (m)",
                  plane_path(
                      samples, [&](const GoalSample& s) { return s.*horizontal; },
                      [](const GoalSample& s) { return s.z; }),
                  side);
  if (!f.actor->dof_index("z"))
    h += "<p class=\"note\">" + html_escape(goal.actor) +
         " has no DOF z: its height counts 0 and does not enter the distance.</p>\n";
  h += "<p class=\"note\">Files alongside: goal.csv (one row per tick), report.json.</p>\n"
       "</body>\n</html>\n";
  return h;
}

}  // namespace

void write_goal_report(const std::filesystem::path& dir, const Scenario& scenario,
                       const SessionResult& result, const std::vector<GoalSample>& samples) {
  if (!scenario.goal)
    throw std::invalid_argument("goal report: scenario '" + scenario.name + "' has no goal");
  if (!scenario.model.actor_index(scenario.goal->actor))
    throw std::invalid_argument("goal report: scenario '" + scenario.name + "' has no actor '" +
                                scenario.goal->actor + "'");
  // Checked before any file is written, so a report is either whole or absent.
  const auto& q = result.final_configuration;
  bool fits = q.size() == scenario.model.actors.size();
  for (std::size_t a = 0; fits && a < q.size(); ++a)
    fits = q[a].size() == scenario.model.actors[a].dofs.size();
  if (!fits)
    throw std::invalid_argument("goal report: the final configuration does not fit the model of '" +
                                scenario.name + "'");
  const GoalFigures figures = goal_figures(scenario, result, samples);

  write_report_files(dir, {{"goal.csv", goal_csv(samples)},
                           {"report.json", goal_json(scenario, result, samples, figures)},
                           {"report.html", goal_html(scenario, result, samples, figures)}});
}

void write_task_report(const std::filesystem::path& dir, const Scenario& scenario,
                       const SessionResult& result) {
  if (scenario.visibility)
    write_visibility_report(dir, scenario, result, result.view_samples);
  else if (scenario.goal)
    write_goal_report(dir, scenario, result, result.goal_samples);
}

}  // namespace dmu
