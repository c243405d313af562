#include "dmu/scenario/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "dmu/agents/registry.hpp"
#include "dmu/common/yaml_fields.hpp"
#include "dmu/geometry/geometry.hpp"
#include "dmu/model/kinematics.hpp"
#include "dmu/model/orientation.hpp"
#include "dmu/planning/planner.hpp"

namespace dmu {

std::string_view to_string(GuideWhen w) {
  switch (w) {
    case GuideWhen::Off:
      return "off";
    case GuideWhen::AtStart:
      return "at_start";
    case GuideWhen::OnStall:
      return "on_stall";
  }
  return "?";
}

SessionDescription describe(const Scenario& scenario, const std::string& session_id) {
  SessionDescription d;
  d.session_id = session_id;
  d.scenario = scenario.name;
  d.mode = scenario.mode;
  d.delta_pos = scenario.delta_pos;
  d.delta_or = scenario.delta_or;
  d.model = scenario.model;
  d.agents = scenario.agents;
  std::sort(d.agents.begin(), d.agents.end(),
            [](const AgentSpec& a, const AgentSpec& b) { return a.id < b.id; });
  d.goal = scenario.goal;
  return d;
}

namespace {

class Parser : public common::YamlFields {
 public:
  Parser(std::string source, std::filesystem::path base_dir,
         const std::map<std::string, std::string>* embedded = nullptr)
      : YamlFields(std::move(source)), base_dir_(std::move(base_dir)), embedded_(embedded) {}

  // Names and texts of a scenario end up in file names, CSV headers and log lines.
  std::string text(const YAML::Node& n, const std::string& what) const {
    return YamlFields::text(n, what, 128);
  }
  std::string identifier(const YAML::Node& n, const std::string& what) const {
    return YamlFields::identifier(n, what, 128);
  }

  Scenario parse(const std::string& yaml_text) {
    try {
      return parse_document(yaml_text);
    } catch (const common::YamlError& e) {
      throw ScenarioError(e.what());
    }
  }

  Scenario parse_document(const std::string& yaml_text) {
    const YAML::Node root = load(yaml_text);
    if (!root.IsMap()) fail(root, "a scenario must be a YAML mapping");
    only_keys(
        root,
        {"name", "mode", "angle_unit", "delta_pos", "delta_or", "tick_period", "agent_timeout",
         "startup_timeout", "stop", "actors", "targets", "goal", "agents", "environment", "task",
         "waypoints", "allow_path_collisions", "path_resolution", "guide"},
        "the scenario");
    Scenario s;
    s.source = source();
    s.name = identifier(require(root, "name", "the scenario"), "name");

    if (root["angle_unit"])
      angle_ = one_of(root["angle_unit"], "angle_unit", {"deg", "rad"}) == 0
                   ? std::numbers::pi / 180.0
                   : 1.0;
    if (root["mode"])
      s.mode = one_of(root["mode"], "mode", {"lockstep", "realtime"}) == 0 ? Mode::Lockstep
                                                                           : Mode::Realtime;
    s.delta_pos = positive(require(root, "delta_pos", "the scenario"), "delta_pos");
    s.delta_or = angle_ * positive(require(root, "delta_or", "the scenario"), "delta_or");
    if (root["tick_period"]) s.timing.tick_period = positive(root["tick_period"], "tick_period");
    if (root["agent_timeout"])
      s.timing.agent_timeout = positive(root["agent_timeout"], "agent_timeout");
    if (root["startup_timeout"])
      s.timing.startup_timeout = positive(root["startup_timeout"], "startup_timeout");
    if (root["allow_path_collisions"])
      s.allow_path_collisions = flag(root["allow_path_collisions"], "allow_path_collisions");
    s.path_resolution = root["path_resolution"]
                            ? positive(root["path_resolution"], "path_resolution")
                            : s.delta_pos / 4.0;
    if (const auto stop = root["stop"]) {
      only_keys(stop, {"max_ticks", "stall_ticks", "stall_epsilon"}, "stop");
      if (stop["max_ticks"]) s.stop.max_ticks = count(stop["max_ticks"], "stop.max_ticks", 1);
      if (stop["stall_ticks"])
        s.stop.stall_ticks = count(stop["stall_ticks"], "stop.stall_ticks", 1);
      if (stop["stall_epsilon"])
        s.stop.stall_epsilon = positive(stop["stall_epsilon"], "stop.stall_epsilon");
    }

    const auto actors = require(root, "actors", "the scenario");
    if (!actors.IsSequence() || actors.size() == 0) fail(actors, "actors must be a non-empty list");
    for (const auto& a : actors) parse_actor(a, s);

    if (const auto env = root["environment"]) {
      if (!env.IsSequence()) fail(env, "environment must be a list of bodies");
      for (const auto& b : env) s.model.bodies.push_back(parse_body(b, "", s.model));
    }

    if (const auto targets = root["targets"]) {
      if (!targets.IsSequence()) fail(targets, "targets must be a list");
      for (const auto& t : targets) {
        only_keys(t, {"name", "position", "body", "orientation"}, "a target");
        Target target;
        target.name = identifier(require(t, "name", "a target"), "target name");
        if (s.model.target_index(target.name)) fail(t, "two targets named '" + target.name + "'");
        const auto p = require(t, "position", "target '" + target.name + "'");
        if (!p.IsSequence() || p.size() < 2 || p.size() > 3)
          fail(p, "position of target '" + target.name + "' must be [x, y] or [x, y, z]");
        target.x = number(p[0], "target x");
        target.y = number(p[1], "target y");
        if (p.size() == 3) target.z = number(p[2], "target z");
        if (t["body"]) {
          target.body = text(t["body"], "target body");
          bool known = false;
          for (const auto& b : s.model.bodies)
            known = known || (b.actor.empty() && b.name == target.body);
          if (!known)
            fail(t["body"], "target '" + target.name + "' lies on '" + target.body +
                                "', which is no body of the environment (name one of its bodies)");
        }
        if (const auto o = t["orientation"]) {
          if (!o.IsSequence() || o.size() != 3)
            fail(o, "orientation of target '" + target.name + "' must be [roll, pitch, yaw]");
          const Rpy rpy{angle_ * number(o[0], "target roll"), angle_ * number(o[1], "target pitch"),
                        angle_ * number(o[2], "target yaw")};
          if (!valid_orientation(rpy))
            fail(o, "orientation of target '" + target.name +
                        "' must lie within one turn (360 deg) on each angle; check angle_unit");
          target.orientation = rpy;
        }
        s.model.targets.push_back(target);
      }
    }

    if (const auto t = root["task"]) {
      only_keys(t,
                {"kind", "actor", "target", "eye", "cone_min", "field_of_view", "max_distance",
                 "head", "comfort", "reach"},
                "task");
      const auto kind = text(require(t, "kind", "task"), "task kind");
      if (kind != "visibility")
        fail(t["kind"], "task kind must be 'visibility', not '" + kind + "'");
      VisibilityTask v;
      v.actor = text(require(t, "actor", "task"), "task actor");
      v.target = text(require(t, "target", "task"), "task target");
      if (t["eye"]) v.eye = text(t["eye"], "task eye");
      if (t["cone_min"]) v.cone_min = positive(t["cone_min"], "task cone_min");
      if (t["field_of_view"]) {
        v.field_of_view = angle_ * positive(t["field_of_view"], "task field_of_view");
        if (v.field_of_view > std::numbers::pi)
          fail(t["field_of_view"], "task field_of_view is a half-angle: at most 180 degrees");
      }
      if (t["max_distance"]) v.max_distance = positive(t["max_distance"], "task max_distance");
      const auto ai = s.model.actor_index(v.actor);
      if (!ai) fail(t, "task names unknown actor '" + v.actor + "'");
      if (!s.model.target_index(v.target)) fail(t, "task names unknown target '" + v.target + "'");
      const Actor& actor = s.model.actors[*ai];
      if (!actor.kinematics || !actor.kinematics->link_index(v.eye))
        fail(t,
             "task actor '" + v.actor + "' has no link '" + v.eye + "' (it needs a urdf with one)");
      auto has_dof = [&](const std::string& name) {
        for (const auto& dof : actor.dofs)
          if (dof.name == name) return true;
        return false;
      };
      if (const auto h = t["head"]) {
        if (!h.IsMap()) fail(h, "task head must map flexion, lateral and rotation to joints");
        only_keys(h, {"flexion", "lateral", "rotation"}, "task head");
        for (auto [key, field] :
             {std::pair{"flexion", &v.head.flexion}, std::pair{"lateral", &v.head.lateral},
              std::pair{"rotation", &v.head.rotation}}) {
          if (!h[key]) {
            field->clear();  // named roles only: the others are absent
            continue;
          }
          *field = text(h[key], std::string("task head ") + key);
          if (!has_dof(*field))
            fail(h[key], "task actor '" + v.actor + "' has no joint '" + *field + "'");
        }
      } else {
        // The defaults name the manikin's joints; an actor without them has no such role.
        for (auto* field : {&v.head.flexion, &v.head.lateral, &v.head.rotation})
          if (!has_dof(*field)) field->clear();
      }
      if (const auto r = t["reach"]) {
        only_keys(
            r,
            {"link", "point", "target", "axis", "direction", "tolerance", "orientation_tolerance"},
            "task reach");
        ReachTask rt;
        rt.target = v.target;
        if (r["link"]) rt.link = text(r["link"], "task reach link");
        if (!actor.kinematics->link_index(rt.link))
          fail(r, "task actor '" + v.actor + "' has no link '" + rt.link + "'");
        if (r["target"]) rt.target = text(r["target"], "task reach target");
        if (!s.model.target_index(rt.target))
          fail(r, "task reach names unknown target '" + rt.target + "'");
        auto unit = [&](const YAML::Node& n, const char* what) {
          const auto x = numbers(n, 3, what);
          const double len = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
          if (!(len > 0)) fail(n, std::string("task reach ") + what + " must not be zero");
          return std::array<double, 3>{x[0] / len, x[1] / len, x[2] / len};
        };
        if (r["point"]) {
          const auto x = numbers(r["point"], 3, "task reach point");
          rt.point = {x[0], x[1], x[2]};
        }
        if (r["axis"] || r["direction"]) {
          if (!(r["axis"] && r["direction"])) fail(r, "task reach: axis and direction go together");
          rt.axis = unit(r["axis"], "axis");
          rt.direction = unit(r["direction"], "direction");
        }
        if (r["tolerance"]) rt.tolerance = positive(r["tolerance"], "task reach tolerance");
        if (r["orientation_tolerance"])
          rt.orientation_tolerance =
              angle_ * positive(r["orientation_tolerance"], "task reach orientation_tolerance");
        v.reach = rt;
      }
      if (const auto c = t["comfort"]) {
        if (!c.IsMap()) fail(c, "task comfort must map joint names to [lower, upper]");
        unique_keys(c, "task comfort");
        for (const auto& kv : c) {
          ComfortRange r;
          r.joint = text(kv.first, "task comfort joint");
          if (!has_dof(r.joint))
            fail(kv.first, "task actor '" + v.actor + "' has no joint '" + r.joint + "'");
          const auto& range = kv.second;
          if (!range.IsSequence() || range.size() != 2)
            fail(range, "task comfort of '" + r.joint + "' must be [lower, upper]");
          r.lower = angle_ * number(range[0], "comfort lower");
          r.upper = angle_ * number(range[1], "comfort upper");
          if (!(r.lower <= r.upper))
            fail(range, "task comfort of '" + r.joint + "': lower > upper");
          v.comfort.push_back(r);
        }
      }
      if (root["goal"]) fail(t, "a scenario has a goal or a task, not both");
      s.visibility = v;
    }

    if (const auto g = root["goal"]) {
      if (g["collision_free_path"])
        fail(g["collision_free_path"],
             "goal collision_free_path is gone: every task's path is judged at every tick and "
             "between ticks; remove the key (allow_path_collisions: true at the top level keeps "
             "the paper's behaviour, for replaying its figures)");
      only_keys(g, {"actor", "target", "tolerance", "orientation_tolerance"}, "goal");
      Goal goal;
      goal.actor = text(require(g, "actor", "goal"), "goal actor");
      goal.target = text(require(g, "target", "goal"), "goal target");
      goal.tolerance = positive(require(g, "tolerance", "goal"), "goal tolerance");
      if (!s.model.actor_index(goal.actor))
        fail(g, "goal names unknown actor '" + goal.actor + "'");
      if (!s.model.target_index(goal.target))
        fail(g, "goal names unknown target '" + goal.target + "'");
      const Actor& actor = s.model.actors[*s.model.actor_index(goal.actor)];
      if (!actor.dof_index("x") && !actor.dof_index("y") && !actor.dof_index("z"))
        fail(g, "goal actor '" + goal.actor + "' has no position DOF named x, y or z");
      if (g["orientation_tolerance"]) {
        goal.orientation_tolerance =
            angle_ * positive(g["orientation_tolerance"], "goal orientation_tolerance");
        if (!valid_orientation_tolerance(goal.orientation_tolerance))
          fail(g["orientation_tolerance"], "goal orientation_tolerance must be at most 180 deg");
      }
      if (const auto& o = s.model.targets[*s.model.target_index(goal.target)].orientation)
        if (const std::string why = orientation_unreachable(actor, *o); !why.empty())
          fail(g, "goal target '" + goal.target +
                      "' has an orientation the goal actor cannot take: " + why);
      s.goal = goal;
    }

    if (const auto wps = root["waypoints"]) {
      if (!wps.IsSequence()) fail(wps, "waypoints must be a list of {actor, target, tolerance}");
      if (wps.size() > Limits{}.max_waypoints)
        fail(wps, "at most " + std::to_string(Limits{}.max_waypoints) +
                      " waypoints (the blackboard keeps no more)");
      for (const auto& w : wps) {
        only_keys(w, {"actor", "target", "tolerance", "orientation_tolerance"}, "a waypoint");
        Waypoint wp;
        wp.actor = text(require(w, "actor", "a waypoint"), "waypoint actor");
        wp.label = text(require(w, "target", "a waypoint"), "waypoint target");
        wp.tolerance = w["tolerance"] ? positive(w["tolerance"], "waypoint tolerance") : 0.05;
        const auto ai = s.model.actor_index(wp.actor);
        if (!ai) fail(w, "waypoint names unknown actor '" + wp.actor + "'");
        const Actor& actor = s.model.actors[*ai];
        if (!actor.dof_index("x") || !actor.dof_index("y"))
          fail(w, "waypoint actor '" + wp.actor + "' has no x and y DOFs");
        const auto ti = s.model.target_index(wp.label);
        if (!ti) fail(w, "waypoint names unknown target '" + wp.label + "'");
        wp.x = s.model.targets[*ti].x;
        wp.y = s.model.targets[*ti].y;
        wp.z = s.model.targets[*ti].z;
        wp.orientation = s.model.targets[*ti].orientation;
        if (w["orientation_tolerance"]) {
          wp.orientation_tolerance =
              angle_ * positive(w["orientation_tolerance"], "waypoint orientation_tolerance");
          if (!valid_orientation_tolerance(wp.orientation_tolerance))
            fail(w["orientation_tolerance"],
                 "waypoint orientation_tolerance must be at most 180 deg");
        }
        if (wp.orientation)
          if (const std::string why = orientation_unreachable(actor, *wp.orientation); !why.empty())
            fail(w, "waypoint target '" + wp.label +
                        "' has an orientation its actor cannot take: " + why);
        s.waypoints.push_back(wp);
      }
    }

    const auto agents = require(root, "agents", "the scenario");
    if (!agents.IsSequence() || agents.size() == 0) fail(agents, "agents must be a non-empty list");
    std::set<std::string> ids;
    for (const auto& a : agents) {
      only_keys(a, {"id", "kind", "actor", "dofs", "rate", "paused", "params"}, "an agent");
      AgentSpec spec;
      spec.id = identifier(require(a, "id", "an agent"), "agent id");
      if (!ids.insert(spec.id).second) fail(a, "two agents have the id '" + spec.id + "'");
      spec.kind = text(require(a, "kind", "agent '" + spec.id + "'"), "agent kind");
      spec.actor = text(require(a, "actor", "agent '" + spec.id + "'"), "agent actor");
      const auto ai = s.model.actor_index(spec.actor);
      if (!ai)
        fail(a["actor"], "agent '" + spec.id + "' drives unknown actor '" + spec.actor + "'");
      const Actor& actor = s.model.actors[*ai];
      const auto dofs = require(a, "dofs", "agent '" + spec.id + "'");
      if (!dofs.IsSequence() || dofs.size() == 0) fail(dofs, "dofs must be a non-empty list");
      for (const auto& d : dofs) {
        auto name = text(d, "DOF name");
        if (!actor.dof_index(name))
          fail(d, "agent '" + spec.id + "': actor '" + actor.name + "' has no DOF '" + name + "'");
        spec.dofs.push_back(std::move(name));
      }
      if (a["rate"]) {
        const auto r = count(a["rate"], "rate of agent '" + spec.id + "'", 1);
        if (r > 1000000) fail(a["rate"], "rate must be <= 1000000");
        spec.rate = static_cast<std::uint32_t>(r);
      }
      if (a["paused"]) spec.paused = flag(a["paused"], "paused");
      if (a["params"]) {
        if (!a["params"].IsMap()) fail(a["params"], "params must be a mapping");
        unique_keys(a["params"], "params of agent '" + spec.id + "'");
        YAML::Emitter out;
        out << YAML::Flow << a["params"];
        spec.params = out.c_str();
      } else {
        spec.params = "{}";
      }
      s.agents.push_back(std::move(spec));
    }
    // Each agent against its kind's schema (agents/registry.hpp), once the entries themselves
    // are known to be well formed.
    for (std::size_t i = 0; i < s.agents.size(); ++i) check_kind(agents[i], s.agents[i], s);
    parse_guide(root, agents, s);
    return s;
  }

 private:
  // The guide agent (GuideSettings): the one listed under agents:, or one made from the
  // `guide:` block (or from nothing: on_stall) for the task's actor.
  void parse_guide(const YAML::Node& root, const YAML::Node& agents, Scenario& s) const {
    constexpr std::string_view kind_name = "guide";
    const YAML::Node block = root["guide"];
    std::optional<std::size_t> listed;
    for (std::size_t i = 0; i < s.agents.size(); ++i) {
      if (s.agents[i].kind != kind_name) continue;
      if (listed)
        fail(agents[i], "a second guide agent ('" + s.agents[i].id + "' beside '" +
                            s.agents[*listed].id + "'): a session has one guide");
      listed = i;
    }
    YAML::Node params;
    if (listed) {
      // `guide: {when: off}` beside it: it runs, and the session never asks it.
      const bool off = block && block.IsMap() && block.size() == 1 && block["when"] &&
                       block["when"].IsScalar() && block["when"].Scalar() == "off";
      if (block && !off)
        fail(block, "the guide is agent '" + s.agents[*listed].id +
                        "' (under agents:): give its settings in its params, not in a guide: "
                        "block (which may only say {when: off})");
      params = agents[*listed]["params"];
      if (off) {
        s.guide.agent = s.agents[*listed].id;
        s.guide.when = GuideWhen::Off;
        return;
      }
    } else {
      if (block && !block.IsMap())
        fail(block, "guide must be a mapping such as {when: on_stall, budget: 30}");
      if (block) unique_keys(block, "guide");
      const bool off = block && block["when"] && text(block["when"], "guide when") == "off";
      if (off) {
        only_keys(block, {"when"}, "guide (when: off takes no other setting)");
        return;
      }
      const std::string actor_name = s.task_actor();
      if (actor_name.empty()) {
        if (block)
          fail(block,
               "a guide plans for the task's actor: give the scenario a goal: or a task:, "
               "or remove the guide: block");
        return;
      }
      if (!find_agent_kind(kind_name)) {
        if (block) fail(block, "this build has no guide agent kind (dmu-agent --list-kinds)");
        return;
      }
      const Actor& actor = s.model.actors[*s.model.actor_index(actor_name)];
      AgentSpec spec;
      spec.id = "guide";
      for (int k = 2; std::any_of(s.agents.begin(), s.agents.end(),
                                  [&](const AgentSpec& a) { return a.id == spec.id; });
           ++k)
        spec.id = "guide-" + std::to_string(k);
      spec.kind = kind_name;
      spec.actor = actor_name;
      if (block && block["dofs"]) {
        const auto dofs = block["dofs"];
        if (!dofs.IsSequence() || dofs.size() == 0)
          fail(dofs, "guide dofs must be a non-empty list");
        for (const auto& d : dofs) {
          auto name = text(d, "DOF name");
          if (!actor.dof_index(name))
            fail(d, "guide: actor '" + actor.name + "' has no DOF '" + name + "'");
          spec.dofs.push_back(std::move(name));
        }
      } else {
        spec.dofs = default_guide_dofs(s, actor);
        if (spec.dofs.empty()) {
          if (block)
            fail(block, "guide: actor '" + actor.name +
                            "' has no root DOF (x, y, z, roll, pitch, yaw) to plan; name its dofs");
          return;
        }
      }
      // The block's settings are the agent's params (checked against the kind's schema), the
      // task's target and region added where the block says nothing.
      YAML::Node p(YAML::NodeType::Map);
      if (block)
        for (const auto& kv : block) {
          const std::string key = kv.first.as<std::string>();
          if (key != "dofs") p[key] = kv.second;
        }
      if (!p["target"]) p["target"] = s.goal ? s.goal->target : s.visibility->target;
      // A manikin plans standing on its supports, as its path is judged.
      for (const auto& sup : s.supports)
        if (sup.actor == actor.name && !p["support"]) {
          for (const auto& l : sup.links) p["support"].push_back(l);
          p["support_tolerance"] = sup.tolerance;
        }
      if (!p["radius"]) {
        // A goal: its tolerance. A visibility task: well within its working distance, where
        // the local agents (the attraction's standoff, the head and the visibility agent) find
        // the view.
        p["radius"] = s.goal ? s.goal->tolerance : 0.6 * s.visibility->max_distance.value_or(1.0);
      }
      YAML::Emitter out;
      out.SetDoublePrecision(12);
      out << YAML::Flow << p;
      spec.params = out.c_str();
      s.agents.push_back(std::move(spec));
      listed = s.agents.size() - 1;
      params = p;
      check_kind(block ? block : root, s.agents.back(), s, &params);
    }
    GuideSettings& g = s.guide;
    g.agent = s.agents[*listed].id;
    g.when = GuideWhen::OnStall;
    if (params && params.IsMap()) {
      if (params["when"])
        g.when = std::array{
            GuideWhen::AtStart, GuideWhen::OnStall,
            GuideWhen::Off}[one_of(params["when"], "guide when", {"at_start", "on_stall", "off"})];
      if (params["budget"]) g.budget = positive(params["budget"], "guide budget");
      if (params["attempts"]) g.attempts = count(params["attempts"], "guide attempts", 1);
      if (const auto pl = params["planners"]) {
        if (pl.IsSequence())
          for (const auto& n : pl) g.planners.push_back(text(n, "planner name"));
        else
          g.planners.push_back(text(pl, "planner name"));
        try {
          check_planners(g.planners);
        } catch (const PlanError& e) {
          fail(pl, std::string("guide planners: ") + e.what());
        }
      }
    }
    // As the guide chooses them (agents/guide.cpp): one planner in lockstep, reproducible.
    if (g.planners.empty())
      g.planners = s.mode == Mode::Lockstep ? std::vector<std::string>{default_planners().front()}
                                            : default_planners();
  }

  // What the guide plans when its DOFs are not named: the root DOFs the actor's attraction
  // agents drive (the local agents must be able to follow its targets), else every root DOF.
  static std::vector<std::string> default_guide_dofs(const Scenario& s, const Actor& actor) {
    std::vector<std::string> out;
    for (std::size_t d = 0; d < actor.root_dof_count(); ++d) {
      const std::string& name = actor.dofs[d].name;
      for (const auto& a : s.agents)
        if (a.actor == actor.name && a.kind == "attraction" &&
            std::find(a.dofs.begin(), a.dofs.end(), name) != a.dofs.end()) {
          out.push_back(name);
          break;
        }
    }
    if (out.empty())
      for (std::size_t d = 0; d < actor.root_dof_count(); ++d) out.push_back(actor.dofs[d].name);
    return out;
  }

  // `a` is the agent's entry; `params`, when given, its params (else a["params"]).
  void check_kind(const YAML::Node& a, const AgentSpec& spec, const Scenario& s,
                  const YAML::Node* params = nullptr) const {
    const AgentKind* kind = find_agent_kind(spec.kind);
    if (!kind) {
      std::vector<std::string> names;
      for (const auto& k : agent_registry()) names.push_back(k.name);
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      fail(a["kind"], "agent '" + spec.id + "': unknown kind '" + spec.kind + "'" +
                          did_you_mean(spec.kind, names) + " (kinds: " + list + ")");
    }
    const Actor& actor = s.model.actors[*s.model.actor_index(spec.actor)];
    for (std::size_t k = 0; k < spec.dofs.size(); ++k) {
      const std::size_t di = *actor.dof_index(spec.dofs[k]);
      if (kind->dofs == DofUse::Root && di >= actor.root_dof_count())
        fail(a["dofs"] ? a["dofs"][k] : a, "agent '" + spec.id + "' (" + spec.kind +
                                               ") drives root DOFs only; '" + spec.dofs[k] +
                                               "' is a joint of '" + actor.name + "'");
      if (kind->dofs != DofUse::Any && kind->dofs != DofUse::Root && di < actor.root_dof_count())
        fail(a["dofs"] ? a["dofs"][k] : a, "agent '" + spec.id + "' (" + spec.kind +
                                               ") drives joints only; '" + spec.dofs[k] +
                                               "' is a root DOF of '" + actor.name + "'");
      if (kind->dofs == DofUse::RevoluteJoints && actor.dofs[di].kind != DofKind::Rotational)
        fail(a["dofs"] ? a["dofs"][k] : a, "agent '" + spec.id + "' (" + spec.kind +
                                               ") drives revolute joints only; '" + spec.dofs[k] +
                                               "' is not one");
    }
    if (const auto problem = check_params(*kind, params ? *params : a["params"]))
      fail(problem->node.IsDefined() ? problem->node : a,
           "agent '" + spec.id + "' (" + spec.kind + "): " + problem->message);
  }

  int segments(const YAML::Node& shape, const std::string& what) const {
    if (!shape["segments"]) return 32;
    return static_cast<int>(count(shape["segments"], what + " segments", 3));
  }

  // One body: a primitive or a mesh file, posed and checked. For an actor's body the pose is
  // in the actor's frame.
  Body parse_body(const YAML::Node& b, const std::string& actor, const SceneModel& model) const {
    only_keys(b,
              {"name", "box", "sphere", "cylinder", "capsule", "mesh", "pose", "allow_non_manifold",
               "may_touch"},
              "a body");
    Body body;
    body.actor = actor;
    if (b["name"])
      body.name = identifier(b["name"], "body name");
    else
      body.name = (actor.empty() ? "body" : actor) + "-" + std::to_string(model.bodies.size());
    for (const auto& other : model.bodies)
      if (other.name == body.name) fail(b, "two bodies named '" + body.name + "'");
    if (b["allow_non_manifold"])
      body.allow_non_manifold = flag(b["allow_non_manifold"], "allow_non_manifold");
    if (const auto t = b["may_touch"]) {
      if (!t.IsSequence()) fail(t, "may_touch must be a list of body or actor names");
      for (const auto& n : t) body.may_touch.push_back(text(n, "may_touch name"));
    }
    const std::string where = "body '" + body.name + "'";
    int shapes = 0;
    for (const char* k : {"box", "sphere", "cylinder", "capsule", "mesh"}) shapes += b[k] ? 1 : 0;
    if (shapes != 1) fail(b, where + " needs exactly one of box, sphere, cylinder, capsule, mesh");
    Mesh mesh;
    std::string source = this->source() + ": " + where;
    try {
      if (const YAML::Node n = b["box"]) {
        only_keys(n, {"size"}, where + " box");
        const auto v = numbers(require(n, "size", where + " box"), 3, "box size");
        mesh = make_box(Eigen::Vector3d(v[0], v[1], v[2]));
      } else if (const YAML::Node n = b["sphere"]) {
        only_keys(n, {"radius", "segments"}, where + " sphere");
        mesh = make_sphere(positive(require(n, "radius", where), "radius"), segments(n, where));
      } else if (const YAML::Node n = b["cylinder"]) {
        only_keys(n, {"radius", "length", "segments"}, where + " cylinder");
        mesh = make_cylinder(positive(require(n, "radius", where), "radius"),
                             positive(require(n, "length", where), "length"), segments(n, where));
      } else if (const YAML::Node n = b["capsule"]) {
        only_keys(n, {"radius", "length", "segments"}, where + " capsule");
        mesh = make_capsule(positive(require(n, "radius", where), "radius"),
                            positive(require(n, "length", where), "length"), segments(n, where));
      } else {
        const YAML::Node mn = b["mesh"];
        only_keys(mn, {"file", "unit", "scale"}, where + " mesh");
        const std::filesystem::path file = text(require(mn, "file", where + " mesh"), "mesh file");
        if (embedded_) fail(mn, "a built-in scenario cannot name mesh files");
        const std::filesystem::path path = file.is_absolute() ? file : base_dir_ / file;
        double scale = mn["scale"] ? positive(mn["scale"], "mesh scale") : 1.0;
        if (mn["unit"]) {
          try {
            scale *= unit_scale(text(mn["unit"], "mesh unit"));
          } catch (const std::invalid_argument& e) {
            fail(mn["unit"], e.what());
          }
        }
        source = path.string();
        mesh = load_mesh_file(path);
        transform(mesh, Eigen::Isometry3d::Identity(), scale);
      }
    } catch (const GeometryError& e) {
      fail(b, e.what());
    }
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    if (const auto p = b["pose"]) {
      only_keys(p, {"xyz", "rpy"}, where + " pose");
      if (p["xyz"]) {
        const auto t = numbers(p["xyz"], 3, "pose xyz");
        pose.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
      }
      if (p["rpy"]) {
        const auto r = numbers(p["rpy"], 3, "pose rpy");
        pose.linear() = rotation_rpy(angle_ * r[0], angle_ * r[1], angle_ * r[2]);
      }
    }
    transform(mesh, pose);
    try {
      validate_mesh(mesh, source, body.allow_non_manifold);
    } catch (const GeometryError& e) {
      fail(b, e.what());
    }
    body.mesh = std::make_shared<const Mesh>(std::move(mesh));
    return body;
  }

  // An articulated actor: the URDF's movable joints become DOFs after the root ones, its links'
  // collision shapes become bodies hanging from those links.
  void add_urdf(const YAML::Node& n, Actor& actor, std::vector<Body>& bodies) const {
    const std::filesystem::path file = text(n, "urdf");
    std::filesystem::path path = file.is_absolute() ? file : base_dir_ / file;
    std::ostringstream xml;
    if (embedded_) {
      // A built-in scenario carries its files.
      const auto it = embedded_->find(file.generic_string());
      if (it == embedded_->end()) fail(n, "the built-in scenario has no file " + file.string());
      xml << it->second;
      path = "<built-in>/" + file.generic_string();
    } else {
      std::ifstream in(path);
      if (!in) fail(n, "cannot open the URDF file " + path.string());
      xml << in.rdbuf();
    }
    std::shared_ptr<const KinematicModel> kin;
    try {
      kin = std::make_shared<const KinematicModel>(
          KinematicModel::from_urdf(xml.str(), path.string()));
    } catch (const std::invalid_argument& e) {
      fail(n, e.what());
    }
    for (std::size_t d = 0; d < kin->dof_count(); ++d) {
      const KinematicJoint& j = kin->dof_joint(d);
      if (actor.dof_index(j.name))
        fail(n, "URDF joint '" + j.name + "' has the name of a root DOF of '" + actor.name + "'");
      for (char ch : j.name)
        if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.'))
          fail(n, "URDF joint '" + j.name +
                      "': DOF names may hold only letters, digits, '_', '-' and '.'");
      Dof dof;
      dof.name = j.name;
      dof.kind = j.type == JointType::Prismatic ? DofKind::Translational : DofKind::Rotational;
      dof.continuous = j.type == JointType::Continuous;
      dof.lower = dof.continuous ? -std::numbers::pi : j.lower;
      dof.upper = dof.continuous ? std::numbers::pi : j.upper;
      if (!dof.continuous && !(dof.lower < dof.upper))
        fail(n, "URDF joint '" + j.name + "' has an empty range [lower, upper]");
      actor.dofs.push_back(std::move(dof));
    }
    for (const auto& link : kin->links()) {
      for (std::size_t k = 0; k < link.collision.size(); ++k) {
        const LinkShape& shape = link.collision[k];
        Mesh mesh;
        const std::string where = path.string() + ": link '" + link.name + "'";
        try {
          switch (shape.kind) {
            case LinkShape::Kind::Box:
              mesh = make_box(shape.size);
              break;
            case LinkShape::Kind::Sphere:
              mesh = make_sphere(shape.size.x(), 24);
              break;
            case LinkShape::Kind::Cylinder:
              mesh = make_cylinder(shape.size.x(), shape.size.y(), 24);
              break;
            case LinkShape::Kind::Mesh: {
              const std::filesystem::path mf = shape.mesh_file;
              mesh = load_mesh_file(mf.is_absolute() ? mf : path.parent_path() / mf);
              for (auto& v : mesh.vertices) v = v.cwiseProduct(shape.mesh_scale);
              break;
            }
          }
          transform(mesh, shape.origin);
          validate_mesh(mesh, where);
        } catch (const GeometryError& e) {
          fail(n, where + ": " + e.what());
        }
        Body b;
        b.name = actor.name + "." + link.name + (k ? "." + std::to_string(k) : "");
        b.actor = actor.name;
        b.link = link.name;
        b.mesh = std::make_shared<const Mesh>(std::move(mesh));
        bodies.push_back(std::move(b));
      }
    }
    actor.kinematics = std::move(kin);
    actor.urdf = xml.str();
  }

  void parse_actor(const YAML::Node& a, Scenario& s) const {
    only_keys(a, {"name", "dofs", "start", "geometry", "urdf", "keep_aspect", "support"},
              "an actor");
    Actor actor;
    actor.name = identifier(require(a, "name", "an actor"), "actor name");
    if (s.model.actor_index(actor.name)) fail(a, "two actors named '" + actor.name + "'");
    const auto dofs = require(a, "dofs", "actor '" + actor.name + "'");
    if (!dofs.IsSequence() || dofs.size() == 0) fail(dofs, "dofs must be a non-empty list");
    for (const auto& d : dofs) {
      only_keys(d, {"name", "type", "lower", "upper", "continuous"}, "a DOF");
      Dof dof;
      dof.name = identifier(require(d, "name", "a DOF"), "DOF name");
      if (actor.dof_index(dof.name)) fail(d, "two DOFs named '" + dof.name + "'");
      dof.kind = one_of(require(d, "type", "DOF '" + dof.name + "'"), "DOF type",
                        {"translational", "rotational"}) == 0
                     ? DofKind::Translational
                     : DofKind::Rotational;
      const double unit = dof.kind == DofKind::Rotational ? angle_ : 1.0;
      if (d["continuous"]) dof.continuous = flag(d["continuous"], "continuous");
      if (dof.continuous) {
        if (dof.kind != DofKind::Rotational)
          fail(d, "DOF '" + dof.name + "': only a rotational DOF can be continuous");
        if (d["lower"] || d["upper"])
          fail(d, "DOF '" + dof.name + "' is continuous and so has no lower/upper");
        dof.lower = -std::numbers::pi;
        dof.upper = std::numbers::pi;
      } else {
        dof.lower = unit * number(require(d, "lower", "DOF '" + dof.name + "'"), "lower");
        dof.upper = unit * number(require(d, "upper", "DOF '" + dof.name + "'"), "upper");
        if (!(dof.lower < dof.upper)) fail(d, "DOF '" + dof.name + "': lower must be < upper");
      }
      actor.dofs.push_back(std::move(dof));
    }
    std::vector<Body> link_bodies;
    if (a["urdf"]) add_urdf(a["urdf"], actor, link_bodies);
    std::vector<double> q(actor.dofs.size(), 0.0);
    for (std::size_t i = 0; i < actor.dofs.size(); ++i) {
      const Dof& dof = actor.dofs[i];
      if (!dof.continuous && (0.0 < dof.lower || 0.0 > dof.upper))
        q[i] = 0.5 * (dof.lower + dof.upper);  // default start: zero, or mid-range
    }
    if (const auto start = a["start"]) {
      if (!start.IsMap()) fail(start, "start must map DOF names to values");
      unique_keys(start, "start of actor '" + actor.name + "'");
      for (const auto& kv : start) {
        const auto name = kv.first.as<std::string>();
        const auto di = actor.dof_index(name);
        if (!di) fail(kv.first, "start names unknown DOF '" + name + "' of '" + actor.name + "'");
        const Dof& dof = actor.dofs[*di];
        const double unit = dof.kind == DofKind::Rotational ? angle_ : 1.0;
        const double v = unit * number(kv.second, "start value of '" + name + "'");
        if (dof.continuous)
          q[*di] = wrap_angle(v);
        else if (v < dof.lower || v > dof.upper)
          fail(kv.second, "start value of '" + name + "' is outside its limits");
        else
          q[*di] = v;
      }
    }
    for (auto& b : link_bodies) s.model.bodies.push_back(std::move(b));
    if (const auto g = a["geometry"]) {
      if (!g.IsSequence())
        fail(g, "geometry of actor '" + actor.name + "' must be a list of bodies");
      for (const auto& b : g) s.model.bodies.push_back(parse_body(b, actor.name, s.model));
    }
    if (const auto k = a["keep_aspect"]) {
      only_keys(k, {"link", "point", "axis", "dofs"}, "keep_aspect");
      if (!actor.kinematics) fail(k, "keep_aspect needs an actor with a urdf");
      AspectGuard guard;
      guard.actor = s.model.actors.size();
      const std::string link = text(require(k, "link", "keep_aspect"), "keep_aspect link");
      const auto li = actor.kinematics->link_index(link);
      if (!li) fail(k["link"], "actor '" + actor.name + "' has no link '" + link + "'");
      guard.chain.link = *li;
      if (k["point"]) {
        const auto x = numbers(k["point"], 3, "keep_aspect point");
        guard.chain.point = Eigen::Vector3d(x[0], x[1], x[2]);
      }
      if (k["axis"]) {
        const auto x = numbers(k["axis"], 3, "keep_aspect axis");
        const Eigen::Vector3d axis(x[0], x[1], x[2]);
        if (!(axis.norm() > 0)) fail(k["axis"], "keep_aspect axis must not be zero");
        guard.chain.link_axis = axis.normalized();
      }
      const YAML::Node dofs = require(k, "dofs", "keep_aspect");
      if (!dofs.IsSequence()) fail(dofs, "keep_aspect dofs must be a list of joints");
      for (const auto& dn : dofs) {
        const std::string name = text(dn, "keep_aspect dof");
        const auto di = actor.dof_index(name);
        if (!di || *di < actor.root_dof_count())
          fail(dn, "keep_aspect: '" + name + "' is not a joint of actor '" + actor.name + "'");
        guard.dofs.push_back(*di);
      }
      s.aspect_guards.push_back(std::move(guard));
    }
    if (const auto sp = a["support"]) {
      only_keys(sp, {"links", "tolerance"}, "support");
      if (!actor.kinematics) fail(sp, "support needs an actor with a urdf (links to stand on)");
      SupportSpec spec;
      spec.actor = actor.name;
      const YAML::Node links = require(sp, "links", "support");
      if (!links.IsSequence() || links.size() == 0)
        fail(links, "support links must be a non-empty list of links (the feet, or the knees)");
      for (const auto& ln : links) {
        const std::string link = text(ln, "support link");
        if (!actor.kinematics->link_index(link))
          fail(ln, "support: actor '" + actor.name + "' has no link '" + link + "'");
        bool has_body = false;
        for (const auto& b : s.model.bodies)
          has_body = has_body || (b.actor == actor.name && b.link == link);
        if (!has_body)
          fail(ln, "support: link '" + link + "' of actor '" + actor.name +
                       "' has no collision shape to stand on");
        spec.links.push_back(link);
      }
      if (sp["tolerance"]) spec.tolerance = positive(sp["tolerance"], "support tolerance");
      s.supports.push_back(std::move(spec));
    }
    s.model.actors.push_back(std::move(actor));
    s.start.push_back(std::move(q));
  }

  std::filesystem::path base_dir_;
  const std::map<std::string, std::string>* embedded_;  // the files of a built-in scenario
  double angle_ = std::numbers::pi / 180.0;             // scenario angles are in degrees by default
};

}  // namespace

Scenario parse_scenario(const std::string& yaml_text, const std::string& source,
                        const std::filesystem::path& base_dir) {
  return Parser(source, base_dir).parse(yaml_text);
}

Scenario builtin_scenario(std::string_view name) {
  const auto& all = builtin_scenarios();
  const auto it = all.find(std::string(name));
  if (it == all.end()) {
    std::string names;
    for (const auto& [n, text] : all) names += (names.empty() ? "" : ", ") + n;
    throw ScenarioError("no built-in scenario '" + std::string(name) + "' (there are: " + names +
                        ")");
  }
  return Parser("<built-in " + it->first + ">", ".", &builtin_files()).parse(it->second);
}

Scenario load_scenario(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScenarioError(file.string() + ": cannot open the scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scenario(text.str(), file.string(), file.parent_path());
}

}  // namespace dmu
