// The session journal (SQLite, WAL): every field read back bit for bit, exactly the committed
// ticks after a SIGKILL, refusals with messages a user can act on, reading while the writer
// writes, and the trajectory export.

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <thread>

#include "dmu/session/journal.hpp"

namespace dmu {
namespace {

namespace fs = std::filesystem;
using std::chrono::steady_clock;

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

// Same double, bit for bit (-0.0 is not 0.0 here).
#define EXPECT_SAME_DOUBLE(a, b) EXPECT_EQ(bits(a), bits(b)) << (a) << " vs " << (b)

class JournalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("dmu-journal-" + std::string(info->test_suite_name()) +
                                        "." + info->name() + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    file_ = dir_ / "session.journal";
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }

  // Two actors (a planar mobile and a two-joint arm), three agents in id order.
  static JournalSession session(const std::string& id = "s1") {
    JournalSession s;
    s.session_id = id;
    s.scenario_name = "journal-test";
    s.scenario_source = "/somewhere/journal-test.yaml";
    s.scenario_text = "name: journal-test\n# \"quotes\" and \\ and \xc3\xa9\n";
    s.scenario_base_dir = "/somewhere";
    s.mode = Mode::Realtime;
    s.tick_period = 0.001;
    s.hold_for_start = true;
    s.delta_pos = 0.01;
    s.delta_or = -0.0;  // not a valid Δ, but the journal keeps what it is given
    s.started =
        std::chrono::system_clock::time_point(std::chrono::nanoseconds(1'700'000'000'123'456'789));
    s.actors = {{"mobile", {"x", "y", "theta"}}, {"arm", {"shoulder", "elbow"}}};
    s.agents = {{"attraction", "attraction", "mobile"},
                {"operator", "operator", "arm"},
                {"repulsion", "repulsion", "mobile"}};
    return s;
  }

  static std::vector<AgentSpec> agents() {
    std::vector<AgentSpec> a(3);
    a[0].id = "attraction";
    a[1].id = "operator";
    a[2].id = "repulsion";
    a[2].rate = 2;
    return a;
  }

  static StateData state(std::uint64_t tick, const std::string& id = "s1") {
    StateData st;
    st.session_id = id;
    st.tick = tick;
    const double t = static_cast<double>(tick);
    st.q = {{0.1 * t, -0.0, 1.0 / 3.0}, {std::numeric_limits<double>::denorm_min(), -t}};
    st.delta_pos = 0.01;
    st.delta_or = 0.02;
    return st;
  }

  fs::path dir_;
  fs::path file_;
};

// ---- Round trip ----------------------------------------------------------------------------

TEST_F(JournalTest, RoundTripsEveryField) {
  const JournalSession s = session();
  StateData st = state(0);
  st.q = {{-0.0, 0.1 + 0.2, std::numeric_limits<double>::max()},
          {std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::lowest()}};
  st.delta_pos = 0.1 + 0.2;
  st.delta_or = 1e-300;
  st.moves = 12;
  st.resets = std::numeric_limits<std::uint64_t>::max() >> 1;
  st.running = false;
  st.waypoints = {Waypoint{"mobile", -0.0, 1.0 / 3.0, -2.5, 0.05, "operator", false},
                  Waypoint{"arm", 1, 2, 3, 0.1, "via \"1\"\n", true}};
  st.waypoints[1].orientation = std::array<double, 3>{-0.0, 1.0 / 3.0, -3.1};
  st.waypoints[1].orientation_tolerance = 0.1 + 0.2;
  std::vector<AgentSpec> ag = agents();
  ag[0].rate = 7;
  ag[1].paused = true;
  SessionLoopState loop;
  loop.best = -0.0;
  loop.best_tick = 3;
  loop.unchanged_since = 4;
  loop.path_collision_ticks = 5;
  loop.first_path_collision = 6;
  loop.aspect_held_ticks = 7;
  loop.waypoints_reached = 8;
  loop.controls_applied = 9;
  loop.controls_refused = 10;
  loop.cone_radius = 0.1 + 0.7;

  Contribution c;
  c.agent_id = "operator";
  c.session_id = "s1";
  c.tick = 0;
  c.actor = "arm";
  c.deltas = {{"shoulder", -0.0}, {"elbow", 1e-310}};
  c.weight = 2.5;
  c.diagnostics = {{"weird \"name\" \\ \n\t\x01 \xc3\xa9", 0.1 + 0.2}, {"", -1.5}};
  c.origin = "pid 42 on host";
  c.waypoints = {Waypoint{"arm", -0.0, 2, 3, 0.2, "button", false}};
  c.waypoints[0].orientation = std::array<double, 3>{1e-300, 0, 6.25};
  Contribution empty;
  empty.agent_id = "attraction";
  empty.session_id = "s1";
  empty.actor = "mobile";

  ControlData ctl;
  ctl.issuer = "dmu-ctl@host";
  ctl.command_id = std::numeric_limits<std::uint64_t>::max();
  ctl.command = ControlCommand::MoveActor;
  ctl.agent_id = "operator";
  ctl.rate = 4'000'000'000u;
  ctl.delta_pos = std::numeric_limits<double>::quiet_NaN();  // refused, but journaled as sent
  ctl.delta_or = -0.0;
  ctl.actor = "mobile";
  ctl.target = "goal";
  ctl.dofs = {"x", "y,z"};
  ctl.values = {-0.0, std::numeric_limits<double>::quiet_NaN()};
  ctl.tolerance = std::numeric_limits<double>::infinity();
  ctl.index = -1;
  ctl.orientation = std::array<double, 3>{-0.0, 0.1 + 0.2, -1e-310};
  ctl.orientation_tolerance = 0.07;
  ControlData invalid;
  invalid.command = ControlCommand::Invalid;

  EventData e{"s1", 0, EventKind::ControlRefused, "operator", "why\nnot", -0.0, "dmu-ctl", 99};
  EventData e2{"s1", 0, EventKind::WaypointReached, "", "", 0.25, "", 0};

  {
    Journal j = Journal::create(file_, s);
    EXPECT_FALSE(j.last_committed_tick());
    j.record_contribution(c);
    j.record_contribution(empty);
    j.record_control(ctl, 0, false, "the value of 'y,z' is not finite");
    j.record_control(invalid, 0, false, "unknown control command");
    j.record_event(e);
    j.record_event(e2);
    j.commit_tick(st, ag, {1, 2}, loop);
    EXPECT_EQ(j.last_committed_tick(), 0u);
  }

  const JournalReader r(file_);
  const JournalSession& rs = r.session();
  EXPECT_EQ(rs.session_id, s.session_id);
  EXPECT_EQ(rs.scenario_name, s.scenario_name);
  EXPECT_EQ(rs.scenario_source, s.scenario_source);
  EXPECT_EQ(rs.scenario_text, s.scenario_text);
  EXPECT_EQ(rs.scenario_base_dir, s.scenario_base_dir);
  EXPECT_EQ(rs.mode, Mode::Realtime);
  EXPECT_SAME_DOUBLE(rs.tick_period, s.tick_period);
  EXPECT_TRUE(rs.hold_for_start);
  EXPECT_SAME_DOUBLE(rs.delta_pos, s.delta_pos);
  EXPECT_SAME_DOUBLE(rs.delta_or, s.delta_or);
  EXPECT_EQ(rs.started, s.started);
  ASSERT_EQ(rs.actors.size(), 2u);
  EXPECT_EQ(rs.actors[1].name, "arm");
  EXPECT_EQ(rs.actors[1].dofs, (std::vector<std::string>{"shoulder", "elbow"}));
  ASSERT_EQ(rs.agents.size(), 3u);
  EXPECT_EQ(rs.agents[2].id, "repulsion");
  EXPECT_EQ(rs.agents[1].kind, "operator");
  EXPECT_EQ(rs.agents[1].actor, "arm");
  EXPECT_FALSE(r.end());

  EXPECT_EQ(r.first_tick(), 0u);
  EXPECT_EQ(r.last_tick(), 0u);
  EXPECT_EQ(r.tick_count(), 1u);
  const auto t = r.state_at(0);
  ASSERT_TRUE(t);
  EXPECT_FALSE(r.state_at(1));
  ASSERT_EQ(t->q.size(), st.q.size());
  for (std::size_t a = 0; a < st.q.size(); ++a) {
    ASSERT_EQ(t->q[a].size(), st.q[a].size());
    for (std::size_t d = 0; d < st.q[a].size(); ++d) EXPECT_SAME_DOUBLE(t->q[a][d], st.q[a][d]);
  }
  EXPECT_SAME_DOUBLE(t->delta_pos, st.delta_pos);
  EXPECT_SAME_DOUBLE(t->delta_or, st.delta_or);
  EXPECT_EQ(t->moves, st.moves);
  EXPECT_EQ(t->resets, st.resets);
  EXPECT_FALSE(t->running);
  ASSERT_EQ(t->waypoints.size(), 2u);
  EXPECT_EQ(t->waypoints, st.waypoints);
  EXPECT_SAME_DOUBLE(t->waypoints[0].x, -0.0);
  EXPECT_FALSE(t->waypoints[0].orientation);
  ASSERT_TRUE(t->waypoints[1].orientation);
  EXPECT_SAME_DOUBLE((*t->waypoints[1].orientation)[0], -0.0);
  EXPECT_SAME_DOUBLE(t->waypoints[1].orientation_tolerance, 0.1 + 0.2);
  EXPECT_EQ(t->agents,
            (std::vector<AgentSetting>{
                {"attraction", 7, false}, {"operator", 1, true}, {"repulsion", 2, false}}));
  EXPECT_EQ(t->contributors, (std::vector<std::string>{"operator", "repulsion"}));
  EXPECT_EQ(t->loop, loop);
  ASSERT_TRUE(t->loop.best);
  EXPECT_SAME_DOUBLE(*t->loop.best, -0.0);
  EXPECT_SAME_DOUBLE(*t->loop.cone_radius, *loop.cone_radius);
  EXPECT_GT(t->committed, s.started);

  const auto cs = r.contributions(0, 0);
  ASSERT_EQ(cs.size(), 2u);
  EXPECT_EQ(cs[0].agent_id, c.agent_id);
  EXPECT_EQ(cs[0].session_id, "s1");
  EXPECT_EQ(cs[0].tick, 0u);
  EXPECT_EQ(cs[0].actor, c.actor);
  EXPECT_EQ(cs[0].origin, c.origin);
  ASSERT_EQ(cs[0].deltas.size(), 2u);
  EXPECT_EQ(cs[0].deltas[0].first, "shoulder");
  EXPECT_SAME_DOUBLE(cs[0].deltas[0].second, -0.0);
  EXPECT_SAME_DOUBLE(cs[0].deltas[1].second, 1e-310);
  EXPECT_EQ(cs[0].weight, 2.5);
  EXPECT_EQ(cs[1].weight, 1.0);
  ASSERT_EQ(cs[0].diagnostics.size(), 2u);
  EXPECT_EQ(cs[0].diagnostics[0].first, c.diagnostics[0].first);
  EXPECT_EQ(cs[0].diagnostics[1].first, "");
  EXPECT_SAME_DOUBLE(cs[0].diagnostics[0].second, 0.1 + 0.2);
  EXPECT_EQ(cs[0].waypoints, c.waypoints);
  EXPECT_SAME_DOUBLE(cs[0].waypoints[0].x, -0.0);
  EXPECT_EQ(cs[1].agent_id, "attraction");
  EXPECT_TRUE(cs[1].deltas.empty());
  EXPECT_TRUE(cs[1].diagnostics.empty());
  EXPECT_TRUE(cs[1].waypoints.empty());

  const auto ctls = r.controls(0, 0);
  ASSERT_EQ(ctls.size(), 2u);
  const ControlData& rc = ctls[0].control;
  EXPECT_EQ(ctls[0].tick, 0u);
  EXPECT_FALSE(ctls[0].applied);
  EXPECT_EQ(ctls[0].answer, "the value of 'y,z' is not finite");
  EXPECT_EQ(rc.issuer, ctl.issuer);
  EXPECT_EQ(rc.command_id, ctl.command_id);
  EXPECT_EQ(rc.command, ControlCommand::MoveActor);
  EXPECT_EQ(rc.agent_id, ctl.agent_id);
  EXPECT_EQ(rc.rate, ctl.rate);
  EXPECT_TRUE(std::isnan(rc.delta_pos));  // SQLite has no NaN: a quiet NaN comes back
  EXPECT_SAME_DOUBLE(rc.delta_or, -0.0);
  EXPECT_EQ(rc.actor, ctl.actor);
  EXPECT_EQ(rc.target, ctl.target);
  EXPECT_EQ(rc.dofs, ctl.dofs);
  ASSERT_EQ(rc.values.size(), 2u);
  EXPECT_SAME_DOUBLE(rc.values[0], -0.0);
  EXPECT_SAME_DOUBLE(rc.values[1], ctl.values[1]);  // in a blob, even a NaN keeps its bits
  EXPECT_EQ(rc.tolerance, std::numeric_limits<double>::infinity());
  EXPECT_EQ(rc.index, -1);
  ASSERT_TRUE(rc.orientation);
  EXPECT_SAME_DOUBLE((*rc.orientation)[0], -0.0);
  EXPECT_SAME_DOUBLE((*rc.orientation)[1], 0.1 + 0.2);
  EXPECT_SAME_DOUBLE((*rc.orientation)[2], -1e-310);
  EXPECT_SAME_DOUBLE(rc.orientation_tolerance, 0.07);
  EXPECT_EQ(ctls[1].control.command, ControlCommand::Invalid);
  EXPECT_FALSE(ctls[1].control.orientation);

  const auto es = r.events(0, 0);
  ASSERT_EQ(es.size(), 2u);
  EXPECT_EQ(es[0].session_id, "s1");
  EXPECT_EQ(es[0].kind, EventKind::ControlRefused);
  EXPECT_EQ(es[0].agent_id, "operator");
  EXPECT_EQ(es[0].text, "why\nnot");
  EXPECT_SAME_DOUBLE(es[0].value, -0.0);
  EXPECT_EQ(es[0].issuer, "dmu-ctl");
  EXPECT_EQ(es[0].command_id, 99u);
  EXPECT_EQ(es[1].kind, EventKind::WaypointReached);
  EXPECT_SAME_DOUBLE(es[1].value, 0.25);
}

TEST_F(JournalTest, KeepsLargeTickNumbersExactly) {
  // 2^53 + 1 is no double: ticks must never pass through one. 2^63 - 1 is the largest tick.
  constexpr std::uint64_t big = (std::uint64_t{1} << 53) + 1;
  constexpr std::uint64_t top = std::numeric_limits<std::int64_t>::max();
  {
    Journal j = Journal::create(file_, session());
    for (std::uint64_t k = big; k < big + 3; ++k) {
      EventData e{"s1", k, EventKind::AgentLate, "operator", "late", 0, "", k};
      j.record_event(e);
      SessionLoopState loop;
      loop.best_tick = k;
      loop.first_path_collision = k;
      j.commit_tick(state(k), agents(), {}, loop);
    }
  }
  {
    const JournalReader r(file_);
    EXPECT_EQ(r.first_tick(), big);
    EXPECT_EQ(r.last_tick(), big + 2);
    const auto t = r.state_at(big + 1);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->tick, big + 1);
    EXPECT_EQ(t->loop.best_tick, big + 1);
    EXPECT_EQ(t->loop.first_path_collision, big + 1);
    const auto es = r.events(big + 1, std::numeric_limits<std::uint64_t>::max());
    ASSERT_EQ(es.size(), 2u);
    EXPECT_EQ(es[0].tick, big + 1);
    EXPECT_EQ(es[0].command_id, big + 1);
  }
  fs::remove(file_);
  Journal j = Journal::create(file_, session());
  j.commit_tick(state(top - 1), agents(), {}, {});
  j.commit_tick(state(top), agents(), {}, {});
  EXPECT_THROW(j.commit_tick(state(top + 1), agents(), {}, {}), std::invalid_argument);
  const JournalReader r(file_);
  EXPECT_EQ(r.last_tick(), top);
  EXPECT_EQ(r.state_at(top)->tick, top);
  EXPECT_FALSE(r.state_at(top + 1));
}

TEST_F(JournalTest, StoresSettingsAndWaypointsWhereTheyChange) {
  std::vector<std::vector<AgentSpec>> settings;
  std::vector<std::vector<Waypoint>> waypoints;
  {
    Journal j = Journal::create(file_, session());
    std::vector<AgentSpec> ag = agents();
    std::vector<Waypoint> wps;
    for (std::uint64_t k = 0; k < 10; ++k) {
      if (k == 3) ag[1].paused = true;
      if (k == 6) ag[0].rate = 5;
      if (k == 7) ag[1].paused = false;
      if (k == 2) wps.push_back(Waypoint{"mobile", 1, 2, 0, 0.05, "a", true});
      if (k == 4) wps.push_back(Waypoint{"arm", 3, 4, 5, 0.05, "b", false});
      if (k == 5) wps[1].armed = true;  // the actor has left it
      if (k == 8) wps.erase(wps.begin());
      if (k == 9) wps.clear();
      StateData st = state(k);
      st.waypoints = wps;
      j.commit_tick(st, ag, {}, {});
      settings.push_back(ag);
      waypoints.push_back(wps);
    }
  }
  const JournalReader r(file_);
  for (std::uint64_t k = 0; k < 10; ++k) {
    const auto t = r.state_at(k);
    ASSERT_TRUE(t) << k;
    EXPECT_EQ(t->waypoints, waypoints[k]) << k;
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(t->agents[i].rate, settings[k][i].rate) << k;
      EXPECT_EQ(t->agents[i].paused, settings[k][i].paused) << k;
    }
  }
  // Only the changes are rows: settings at 0, 3, 6, 7; waypoints 1 + 2 + 2 + 1 rows.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(file_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  auto count = [&](const char* sql) {
    sqlite3_stmt* st = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &st, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
    EXPECT_EQ(sqlite3_step(st), SQLITE_ROW);
    const auto n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return n;
  };
  EXPECT_EQ(count("SELECT count(*) FROM agent_setting"), 4 * 3);
  EXPECT_EQ(count("SELECT count(*) FROM waypoint"), 6);
  sqlite3_close(db);
}

TEST_F(JournalTest, CommittingTheLastTickAgainReplacesIt) {
  // A held session republishes tick 0 after every control; the final state repeats a tick.
  Journal j = Journal::create(file_, session());
  std::vector<AgentSpec> ag = agents();
  StateData st = state(0);
  j.commit_tick(st, ag, {}, {});
  ag[2].rate = 9;
  st.waypoints = {Waypoint{"mobile", 1, 1, 0, 0.05, "held", true}};
  st.q[0][0] = 0.5;
  j.commit_tick(st, ag, {}, {});
  ag[2].rate = 2;  // back as it was: still the newest settings of tick 0
  st.waypoints.clear();
  j.commit_tick(st, ag, {}, {});
  st = state(1);
  j.commit_tick(st, ag, {0}, {});
  st.running = false;
  j.commit_tick(st, ag, {0}, {});
  const JournalReader r(file_);
  EXPECT_EQ(r.tick_count(), 2u);
  const auto t0 = r.state_at(0);
  EXPECT_EQ(t0->q[0][0], 0.5);
  EXPECT_EQ(t0->agents[2].rate, 2u);
  EXPECT_TRUE(t0->waypoints.empty());
  EXPECT_FALSE(r.state_at(1)->running);
  EXPECT_EQ(r.state_at(1)->contributors, (std::vector<std::string>{"attraction"}));
}

TEST_F(JournalTest, RefusesStatesThatDoNotFit) {
  Journal j = Journal::create(file_, session());
  j.commit_tick(state(0), agents(), {}, {});
  EXPECT_THROW(j.commit_tick(state(2), agents(), {}, {}), std::logic_error);  // a tick lost
  j.commit_tick(state(1), agents(), {}, {});
  EXPECT_THROW(j.commit_tick(state(0), agents(), {}, {}), std::logic_error);  // going back
  StateData st = state(2);
  st.q[1].pop_back();
  EXPECT_THROW(j.commit_tick(st, agents(), {}, {}), std::invalid_argument);
  EXPECT_THROW(j.commit_tick(state(2, "other"), agents(), {}, {}), std::invalid_argument);
  auto ag = agents();
  std::swap(ag[0], ag[1]);
  EXPECT_THROW(j.commit_tick(state(2), ag, {}, {}), std::invalid_argument);
  EXPECT_THROW(j.commit_tick(state(2), agents(), {3}, {}), std::invalid_argument);
  EventData e{"other", 2, EventKind::AgentLate, "", "", 0, "", 0};
  EXPECT_THROW(j.record_event(e), std::invalid_argument);
  Contribution c;
  c.session_id = "other";
  EXPECT_THROW(j.record_contribution(c), std::invalid_argument);
  j.commit_tick(state(2), agents(), {}, {});  // nothing of the refused ones was kept
  const JournalReader r(file_);
  EXPECT_EQ(r.last_tick(), 2u);
  EXPECT_EQ(r.state_at(2)->q, state(2).q);
}

// ---- Crashes -------------------------------------------------------------------------------

// The child writes `committed` ticks, each with a contribution, a control and an event, then
// records far more than SQLite's page cache holds (so that uncommitted pages reach the WAL)
// and SIGKILLs itself before committing.
void write_then_die(const fs::path& file, const JournalSession& s, std::uint64_t committed) {
  Journal j = Journal::create(file, s);
  std::vector<AgentSpec> ag(3);
  ag[0].id = "attraction";
  ag[1].id = "operator";
  ag[2].id = "repulsion";
  for (std::uint64_t k = 0; k <= committed; ++k) {
    Contribution c;
    c.agent_id = "attraction";
    c.session_id = s.session_id;
    c.tick = k;
    c.actor = "mobile";
    c.deltas = {{"x", static_cast<double>(k)}};
    j.record_contribution(c);
    ControlData ctl;
    ctl.command = ControlCommand::SetRate;
    ctl.command_id = k;
    j.record_control(ctl, k, true, "rate");
    for (int n = 0; n < (k == committed ? 4000 : 1); ++n)
      j.record_event(EventData{s.session_id, k, EventKind::AgentLate, "operator",
                               std::string(1000, 'x'), static_cast<double>(k), "", 0});
    if (k == committed) ::kill(::getpid(), SIGKILL);
    StateData st;
    st.session_id = s.session_id;
    st.tick = k;
    st.q = {{static_cast<double>(k), -0.0, 0.5}, {1, 2}};
    j.commit_tick(st, ag, {0}, {});
  }
}

TEST_F(JournalTest, AfterASigkillExactlyTheCommittedTicksAreThere) {
  constexpr std::uint64_t committed = 50;
  const JournalSession s = session();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      write_then_die(file_, s, committed);
    } catch (...) {
    }
    ::_exit(3);  // not reached unless something failed
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << WEXITSTATUS(status);
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  EXPECT_TRUE(fs::exists(fs::path(file_.string() + "-wal")));  // no checkpoint, no clean close

  {
    const JournalReader r(file_, "s1");
    EXPECT_EQ(r.first_tick(), 0u);
    EXPECT_EQ(r.last_tick(), committed - 1);
    EXPECT_EQ(r.tick_count(), committed);
    for (std::uint64_t k = 0; k < committed; ++k)
      EXPECT_EQ(r.state_at(k)->q[0][0], static_cast<double>(k));
    EXPECT_EQ(r.contributions(0, committed + 1).size(), committed);
    EXPECT_EQ(r.controls(0, committed + 1).size(), committed);
    EXPECT_EQ(r.events(0, committed + 1).size(), committed);
    EXPECT_TRUE(r.events(committed, committed).empty());
    EXPECT_FALSE(r.end());
  }
  // The dead writer's lock went with it: the session goes on from its last committed tick.
  Journal j = Journal::resume(file_, "s1");
  EXPECT_EQ(j.last_committed_tick(), committed - 1);
  EXPECT_THROW(j.commit_tick(state(committed + 1), agents(), {}, {}), std::logic_error);
  j.commit_tick(state(committed), agents(), {}, {});
  j.end_session("target reached", 0);
  const JournalReader r(file_);
  EXPECT_EQ(r.last_tick(), committed);
  ASSERT_TRUE(r.end());
  EXPECT_EQ(r.end()->result, "target reached");
  EXPECT_EQ(r.end()->exit_code, 0);
  EXPECT_EQ(r.end()->last_tick, committed);
}

TEST_F(JournalTest, AKillAtAnyMomentLeavesWholeTicksOnly) {
  // Killed from outside at no particular point: whatever the last committed tick is, the ticks
  // before it are all there and each has all its records, and nothing comes after it.
  const JournalSession s = session();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      Journal j = Journal::create(file_, s);
      std::vector<AgentSpec> ag = agents();
      for (std::uint64_t k = 0;; ++k) {
        for (int n = 0; n < 3; ++n)
          j.record_event(EventData{s.session_id, k, EventKind::AgentLate, "", "", 0, "", 0});
        j.commit_tick(state(k), ag, {}, {});
      }
    } catch (...) {
    }
    ::_exit(3);
  }
  const auto deadline = steady_clock::now() + std::chrono::seconds(20);
  std::uint64_t seen = 0;
  while (seen < 300 && steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    try {
      const JournalReader r(file_);
      seen = r.last_tick().value_or(0);
    } catch (const JournalError&) {
      // not created yet
    }
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << WEXITSTATUS(status);
  ASSERT_GE(seen, 300u) << "the writer was too slow to test";

  const JournalReader r(file_);
  const std::uint64_t last = *r.last_tick();
  EXPECT_GE(last, seen);
  EXPECT_EQ(r.first_tick(), 0u);
  EXPECT_EQ(r.tick_count(), last + 1);
  EXPECT_EQ(r.events(0, last).size(), 3 * (last + 1));
  EXPECT_TRUE(r.events(last + 1, last + 1).empty());
  EXPECT_EQ(r.state_at(last)->q, state(last).q);
}

// ---- Refusals ------------------------------------------------------------------------------

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const JournalError& e) {
    return e.what();
  }
  return "(no JournalError)";
}

TEST_F(JournalTest, RefusesWhatIsNotAJournal) {
  const fs::path text = dir_ / "notes.txt";
  std::ofstream(text) << "tick,mobile.x\n0,1\n";
  std::string m = message_of([&] { JournalReader r(text); });
  EXPECT_NE(m.find("notes.txt' is not a dmu journal: it is not an SQLite database"),
            std::string::npos)
      << m;
  m = message_of([&] { Journal::resume(text, "s1"); });
  EXPECT_NE(m.find("is not a dmu journal"), std::string::npos) << m;

  const fs::path other = dir_ / "other.db";
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(other.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(
      sqlite3_exec(db, "CREATE TABLE t (a); INSERT INTO t VALUES (1)", nullptr, nullptr, nullptr),
      SQLITE_OK);
  sqlite3_close(db);
  m = message_of([&] { JournalReader r(other); });
  EXPECT_NE(m.find("not a dmu journal: an SQLite database of another application"),
            std::string::npos)
      << m;

  const fs::path empty = dir_ / "empty";
  std::ofstream{empty};
  m = message_of([&] { JournalReader r(empty); });
  EXPECT_NE(m.find("not a dmu journal: an empty SQLite database"), std::string::npos) << m;

  m = message_of([&] { JournalReader r(dir_ / "missing.journal"); });
  EXPECT_NE(m.find("no journal at"), std::string::npos) << m;
  m = message_of([&] { JournalReader r(dir_); });
  EXPECT_NE(m.find("is a directory"), std::string::npos) << m;
}

TEST_F(JournalTest, RefusesANewerSchemaVersion) {
  Journal::create(file_, session()).commit_tick(state(0), agents(), {}, {});
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file_.c_str(), &db), SQLITE_OK);
  const std::string newer = std::to_string(kJournalSchemaVersion + 1);
  ASSERT_EQ(sqlite3_exec(db, ("PRAGMA user_version = " + newer).c_str(), nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  std::string m = message_of([&] { JournalReader r(file_); });
  EXPECT_NE(m.find("has schema version " + newer + "; this build reads version " +
                   std::to_string(kJournalSchemaVersion) +
                   ": use the dmu-agents that wrote it, or a newer one"),
            std::string::npos)
      << m;
  m = message_of([&] { Journal::resume(file_, "s1"); });
  EXPECT_NE(m.find("has schema version " + newer), std::string::npos) << m;
}

TEST_F(JournalTest, RefusesAnotherSessionsJournalAndAnEndedOne) {
  {
    Journal j = Journal::create(file_, session("a1b2c3d4"));
    j.commit_tick(state(0, "a1b2c3d4"), agents(), {}, {});
    // One writer per journal: a second blackboard would interleave its ticks.
    const std::string m = message_of([&] { Journal::resume(file_, "a1b2c3d4"); });
    EXPECT_NE(m.find("is being written by another process"), std::string::npos) << m;
  }
  std::string m = message_of([&] { Journal::resume(file_, "ffff0000"); });
  EXPECT_NE(m.find("is of session a1b2c3d4 (scenario journal-test), not of session ffff0000: "
                   "resume with --session-id a1b2c3d4"),
            std::string::npos)
      << m;
  m = message_of([&] { JournalReader r(file_, "ffff0000"); });
  EXPECT_NE(m.find("is of session a1b2c3d4"), std::string::npos) << m;
  m = message_of([&] { Journal::create(file_, session()); });
  EXPECT_NE(m.find("exists already; a journal is never overwritten"), std::string::npos) << m;

  Journal::resume(file_, "a1b2c3d4").end_session("stopped", 5);
  m = message_of([&] { Journal::resume(file_, "a1b2c3d4"); });
  EXPECT_NE(m.find("has ended (stopped); there is nothing to resume"), std::string::npos) << m;
}

TEST_F(JournalTest, CreatesNothingForASessionItCannotTake) {
  JournalSession s = session();
  std::swap(s.agents[0], s.agents[2]);  // not in id order: indices would not match the state's
  EXPECT_THROW(Journal::create(file_, s), std::invalid_argument);
  EXPECT_FALSE(fs::exists(file_));
  const std::string m =
      message_of([&] { Journal::create(dir_ / "no-such-folder" / "j.journal", session()); });
  EXPECT_NE(m.find("there is no folder"), std::string::npos) << m;
}

// ---- Reading while writing -----------------------------------------------------------------

TEST_F(JournalTest, ReadsCommittedTicksWhileTheWriterWrites) {
  // A reader in another process too, forked before any connection exists (SQLite's state must
  // not cross a fork); it reads when told to, while tick 4 is being written.
  int go[2];
  ASSERT_EQ(::pipe(go), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(go[1]);
    char byte = 0;
    int code = 1;
    if (::read(go[0], &byte, 1) == 1) try {
        const JournalReader other(file_);
        code = other.last_tick() == 3u && other.events(3, 3).size() == 1 &&
                       other.events(4, 4).empty() && other.state_at(3)
                   ? 0
                   : 2;
      } catch (...) {
      }
    ::_exit(code);
  }
  ::close(go[0]);

  Journal j = Journal::create(file_, session());
  for (std::uint64_t k = 0; k < 3; ++k) j.commit_tick(state(k), agents(), {}, {});
  const JournalReader r(file_);
  EXPECT_EQ(r.last_tick(), 2u);
  // Tick 3 under way: its records are in an open transaction, invisible.
  j.record_event(EventData{"s1", 3, EventKind::AgentJoined, "operator", "joined", 0, "", 0});
  Contribution c;
  c.session_id = "s1";
  c.tick = 3;
  c.agent_id = "operator";
  j.record_contribution(c);
  EXPECT_EQ(r.last_tick(), 2u);
  EXPECT_TRUE(r.events(0, 10).empty());
  EXPECT_TRUE(r.contributions(0, 10).empty());
  EXPECT_FALSE(r.state_at(3));
  std::ostringstream csv;
  r.export_trajectory(csv);
  const std::string rows = csv.str();
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 4);  // header + 3 rows
  j.commit_tick(state(3), agents(), {1}, {});
  EXPECT_EQ(r.last_tick(), 3u);
  EXPECT_EQ(r.events(3, 3).size(), 1u);
  EXPECT_EQ(r.contributions(3, 3).size(), 1u);
  EXPECT_EQ(r.state_at(3)->contributors, (std::vector<std::string>{"operator"}));

  j.record_event(EventData{"s1", 4, EventKind::AgentLost, "operator", "lost", 0, "", 0});
  ASSERT_EQ(::write(go[1], "x", 1), 1);
  ::close(go[1]);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "the other process's reader saw something else (exit " << WEXITSTATUS(status) << ")";
}

// ---- Export --------------------------------------------------------------------------------

TEST_F(JournalTest, ExportsTheTrajectoryAsTrajectoryCsv) {
  {
    Journal j = Journal::create(file_, session());
    StateData st = state(0);
    st.q = {{0, 0, 0}, {0.5, -0.0}};
    j.commit_tick(st, agents(), {}, {});
    st.tick = 1;
    st.q = {{0.1, 1e-20, -3.141592653589793}, {0.5, 2}};
    j.commit_tick(st, agents(), {0, 2}, {});
    st.tick = 2;
    st.q = {{0.30000000000000004, 123456789.125, 1.0 / 3.0}, {0.5, 2}};
    j.commit_tick(st, agents(), {1}, {});
  }
  std::ostringstream csv;
  JournalReader(file_).export_trajectory(csv);
  EXPECT_EQ(csv.str(),
            "tick,mobile.x,mobile.y,mobile.theta,arm.shoulder,arm.elbow,contributors\n"
            "0,0,0,0,0.5,-0,\n"
            "1,0.1,1e-20,-3.141592653589793,0.5,2,attraction;repulsion\n"
            "2,0.30000000000000004,123456789.125,0.3333333333333333,0.5,2,operator\n");
}

TEST_F(JournalTest, DescribesAScenarioSession) {
  Scenario sc = builtin_scenario("planar-mobile");
  std::reverse(sc.agents.begin(), sc.agents.end());
  const JournalSession s = journal_session(sc, "abc");
  EXPECT_EQ(s.session_id, "abc");
  EXPECT_EQ(s.scenario_name, sc.name);
  EXPECT_EQ(s.mode, sc.mode);
  ASSERT_EQ(s.agents.size(), 3u);           // its two and the guide it gets
  EXPECT_EQ(s.agents[0].id, "attraction");  // id order, as the blackboard sums
  EXPECT_EQ(s.agents[2].id, "guide");
  ASSERT_EQ(s.actors.size(), sc.model.actors.size());
  EXPECT_EQ(s.actors[0].dofs.size(), sc.model.actors[0].dofs.size());
  // The journal takes the blackboard's own agent list.
  Blackboard bb(sc.model, sc.start, sc.agents, {});
  Journal j = Journal::create(file_, s);
  StateData st;
  st.session_id = "abc";
  st.q = bb.configuration();
  j.commit_tick(st, bb.agents(), {}, {});
  EXPECT_EQ(JournalReader(file_).state_at(0)->q, sc.start);
}

// ---- Cost ----------------------------------------------------------------------------------

// Not a pass/fail criterion: prints what a tick costs with a load like trap-visibility's
// (about 40 DOFs, four contributions with deltas and diagnostics, an event now and then).
TEST_F(JournalTest, CostPerTick) {
  JournalSession s = session();
  s.actors = {{"manikin", {}}};
  for (int d = 0; d < 40; ++d) s.actors[0].dofs.push_back("joint_" + std::to_string(d));
  std::vector<AgentSpec> ag(4);
  s.agents.clear();
  for (int i = 0; i < 4; ++i) {
    ag[static_cast<std::size_t>(i)].id = "agent" + std::to_string(i);
    s.agents.push_back({ag[static_cast<std::size_t>(i)].id, "kind", "manikin"});
  }
  Journal j = Journal::create(file_, s);
  StateData st;
  st.session_id = s.session_id;
  st.q = {std::vector<double>(40, 0.25)};
  Contribution c;
  c.session_id = s.session_id;
  c.actor = "manikin";
  for (int d = 0; d < 12; ++d) c.deltas.emplace_back("joint_" + std::to_string(d), 0.01 * d);
  for (int d = 0; d < 4; ++d) c.diagnostics.emplace_back("diag_" + std::to_string(d), 1.5 * d);
  constexpr int ticks = 6000;
  std::vector<double> us(ticks);
  const auto t0 = steady_clock::now();
  for (int k = 0; k < ticks; ++k) {
    const auto start = steady_clock::now();
    for (int i = 0; i < 4; ++i) {
      c.agent_id = ag[static_cast<std::size_t>(i)].id;
      c.tick = static_cast<std::uint64_t>(k);
      j.record_contribution(c);
    }
    if (k % 50 == 0)
      j.record_event(EventData{s.session_id, static_cast<std::uint64_t>(k), EventKind::AgentLate,
                               "agent1", "agent 'agent1' did not answer", 0, "", 0});
    st.tick = static_cast<std::uint64_t>(k);
    st.q[0][static_cast<std::size_t>(k % 40)] += 1e-3;
    j.commit_tick(st, ag, {0, 1, 2, 3}, {});
    us[static_cast<std::size_t>(k)] =
        std::chrono::duration<double, std::micro>(steady_clock::now() - start).count();
  }
  const double mean =
      std::chrono::duration<double, std::micro>(steady_clock::now() - t0).count() / ticks;
  std::sort(us.begin(), us.end());
  // WAL checkpoints (every 1000 pages, with an fsync) are the spikes.
  std::printf(
      "[ journal ] per tick (4 contributions of 12 deltas, 40 DOFs): mean %.1f us, "
      "p50 %.1f, p99 %.1f, max %.0f us; %.0f bytes per tick in %s\n",
      mean, us[ticks / 2], us[ticks * 99 / 100], us.back(),
      static_cast<double>(fs::file_size(file_) + fs::file_size(fs::path(file_.string() + "-wal"))) /
          ticks,
      dir_.parent_path().c_str());
  EXPECT_EQ(JournalReader(file_).tick_count(), static_cast<std::uint64_t>(ticks));
}

}  // namespace
}  // namespace dmu
