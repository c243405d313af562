// dmu-bench-baseline: a bare Fast DDS ping-pong of the same shape as the blackboard's lockstep.
//
// One writer publishes a 23-DOF state per tick; N answerer processes (this binary in "answer"
// mode, fork/exec'd by the writer) reply to each state with a small answer; the writer waits
// for all N answers before it publishes the next tick. No arbitration, no session, no files.
//
// QoS and threading are those of dds/src/dds_bus.cpp, so that the blackboard can be compared
// with it: RELIABLE everywhere, the state TRANSIENT_LOCAL KEEP_LAST 1, answers keyed by
// answerer (TRANSIENT_LOCAL, writer depth 1, reader depth 4), writer heartbeat 50 ms,
// participant lease 3 s / announcements 0.5 s, a DataReaderListener::on_data_available that
// takes the samples and wakes the main thread through a std::condition_variable; the main
// thread does the publishing.

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "dmu/common/signals.hpp"
#include "pingpongPubSubTypes.h"

namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;
using Clock = std::chrono::steady_clock;

constexpr const char* kStateTopic = "dmubench/state";
constexpr const char* kAnswerTopic = "dmubench/answer";
constexpr std::size_t kDofs = 23;
constexpr std::uint64_t kWarmUpTick = 0;
constexpr std::uint64_t kStopTick = std::numeric_limits<std::uint64_t>::max();

// The values of dds/src/dds_bus.cpp.
const Duration_t kParticipantLease{3, 0};
const Duration_t kParticipantAnnouncement{0, 500'000'000};
const Duration_t kHeartbeat{0, 50'000'000};
constexpr int kMaxInstances = 256;  // more than --agents allows (see Node::reader)

enum class Transport { Default, SharedMemory, Udp };

struct Options {
  bool answer = false;
  unsigned index = 0;
  int agents = 1;
  std::uint64_t ticks = 2000;
  Transport transport = Transport::Default;
  std::string transport_name = "default";
  int domain = 0;
  double timeout = 2.0;           // seconds to wait for the answers of a tick (blackboard: 2 s)
  double startup_timeout = 30.0;  // seconds to wait for every answerer to answer the warm-up
  std::string summary;            // YAML file to write the figures to
};

void usage(std::ostream& os) {
  os << "dmu-bench-baseline: bare Fast DDS ping-pong of the blackboard's lockstep shape.\n"
        "One writer publishes a 23-DOF state per tick, N answerer processes answer it, the\n"
        "writer waits for all N answers before the next tick. Same QoS and threading as\n"
        "dds/src/dds_bus.cpp. Prints ticks/s and the round trip p50/p99 (publish of a state\n"
        "to the writer's main thread handling each answer).\n\n"
        "Usage: dmu-bench-baseline [options]\n"
        "  --agents N          answerer processes (default 1)\n"
        "  --ticks T           timed ticks (default 2000; one untimed warm-up tick first)\n"
        "  --transport T       shm, udp, or default (= builtin: Fast DDS's shared memory +\n"
        "                      UDP; the default)\n"
        "  --domain D          DDS domain id 0..232 (default 0)\n"
        "  --timeout S         seconds to wait for the answers of one tick (default 2)\n"
        "  --summary FILE      also write the figures as YAML to FILE\n"
        "  -h, --help          this help\n"
        "Internal: dmu-bench-baseline answer --index I --domain D --transport T\n";
}

Options parse(int argc, char** argv) {
  Options o;
  int i = 1;
  if (argc > 1 && std::strcmp(argv[1], "answer") == 0) {
    o.answer = true;
    i = 2;
  }
  auto value = [&](const char* name) -> std::string {
    if (i + 1 >= argc) throw std::invalid_argument(std::string(name) + " needs a value");
    return argv[++i];
  };
  auto integer = [&](const char* name, long lo, long hi) {
    const std::string v = value(name);
    char* end = nullptr;
    const long n = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || n < lo || n > hi)
      throw std::invalid_argument(std::string(name) + " must be a whole number in " +
                                  std::to_string(lo) + ".." + std::to_string(hi) + ", not '" + v +
                                  "'");
    return n;
  };
  for (; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      usage(std::cout);
      std::exit(0);
    } else if (a == "--agents") {
      o.agents = static_cast<int>(integer("--agents", 1, 200));
    } else if (a == "--ticks") {
      o.ticks = static_cast<std::uint64_t>(integer("--ticks", 1, 100'000'000));
    } else if (a == "--domain") {
      o.domain = static_cast<int>(integer("--domain", 0, 232));
    } else if (a == "--index") {
      o.index = static_cast<unsigned>(integer("--index", 0, 1000));
    } else if (a == "--timeout") {
      o.timeout = static_cast<double>(integer("--timeout", 1, 3600));
    } else if (a == "--summary") {
      o.summary = value("--summary");
    } else if (a == "--transport") {
      o.transport_name = value("--transport");
      if (o.transport_name == "shm")
        o.transport = Transport::SharedMemory;
      else if (o.transport_name == "udp")
        o.transport = Transport::Udp;
      else if (o.transport_name == "default" || o.transport_name == "builtin")
        o.transport = Transport::Default;
      else
        throw std::invalid_argument("--transport must be shm, udp or default, not '" +
                                    o.transport_name + "'");
    } else {
      throw std::invalid_argument("unknown argument '" + a + "' (see --help)");
    }
  }
  return o;
}

// A participant with one publisher and one subscriber, as dds_bus.cpp's Node.
class Node {
 public:
  Node(const Options& o, const std::string& name) {
    fdds::DomainParticipantQos qos;
    qos.name(name);
    auto& disc = qos.wire_protocol().builtin.discovery_config;
    disc.leaseDuration = kParticipantLease;
    disc.leaseDuration_announcementperiod = kParticipantAnnouncement;
    if (o.transport != Transport::Default) {
      qos.transport().use_builtin_transports = false;
      if (o.transport == Transport::SharedMemory)
        qos.transport().user_transports.push_back(
            std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
      else
        qos.transport().user_transports.push_back(
            std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
    }
    participant_ =
        fdds::DomainParticipantFactory::get_instance()->create_participant(o.domain, qos);
    if (!participant_)
      throw std::runtime_error("cannot create a DDS participant on domain " +
                               std::to_string(o.domain));
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (!publisher_ || !subscriber_) throw std::runtime_error("cannot create DDS publisher");
  }
  Node(const Node&) = delete;
  Node& operator=(const Node&) = delete;

  ~Node() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  template <class PubSubType>
  fdds::Topic* topic(const char* name) {
    fdds::TypeSupport type(new PubSubType());
    type.register_type(participant_);
    auto* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error(std::string("cannot create DDS topic ") + name);
    return t;
  }

  fdds::DataWriter* writer(fdds::Topic* t, int depth) {
    fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
    q.reliable_writer_qos().times.heartbeatPeriod = kHeartbeat;
    auto* w = publisher_->create_datawriter(t, q);
    if (!w) throw std::runtime_error("cannot create DDS writer for " + t->get_name());
    return w;
  }

  fdds::DataReader* reader(fdds::Topic* t, int depth, fdds::DataReaderListener* listener) {
    fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
    q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
    // The one deliberate difference from dds_bus.cpp: Fast DDS 2.9 defaults to at most 10
    // instances per reader (ResourceLimitsQosPolicy::max_instances), so a keyed reader with
    // more than 10 answerers silently stops taking the 11th and later ones.
    q.resource_limits().max_instances = kMaxInstances;
    q.resource_limits().max_samples_per_instance = depth;
    q.resource_limits().max_samples = kMaxInstances * depth;
    auto* r = subscriber_->create_datareader(t, q, listener, fdds::StatusMask::all());
    if (!r) throw std::runtime_error("cannot create DDS reader for " + t->get_name());
    return r;
  }

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
};

// ------------------------------------------------------------------------- answerer

// As DdsAgentBus::Impl: the listener keeps the newest state and wakes the main thread.
struct StateSlot : fdds::DataReaderListener {
  std::mutex mutex;
  std::condition_variable cv;
  std::optional<dmubench::PingState> state;

  void on_data_available(fdds::DataReader* reader) override {
    dmubench::PingState sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) {
        std::lock_guard lock(mutex);
        state = sample;
      }
    cv.notify_all();
  }
};

int run_answerer(const Options& o, const std::atomic<bool>& stop) {
  // Go when the writer goes, however it ends.
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() == 1) return 1;
  StateSlot slot;
  Node node(o, "dmu-bench-answer " + std::to_string(o.index));
  auto* answer_writer = node.writer(node.topic<dmubench::PingAnswerPubSubType>(kAnswerTopic), 1);
  auto* state_reader =
      node.reader(node.topic<dmubench::PingStatePubSubType>(kStateTopic), 1, &slot);

  std::optional<std::uint64_t> last;
  dmubench::PingAnswer answer;
  answer.answerer(o.index);
  while (!stop.load()) {
    dmubench::PingState s;
    {
      std::unique_lock lock(slot.mutex);
      auto newer = [&] { return slot.state && (!last || slot.state->tick() > *last); };
      if (!slot.cv.wait_until(lock, Clock::now() + std::chrono::milliseconds(100), newer)) continue;
      s = *slot.state;
    }
    last = s.tick();
    if (s.tick() == kStopTick) break;
    answer.tick(s.tick());
    answer.a(s.q().size() > 0 ? s.q()[0] : 0.0);
    answer.b(s.q().size() > 1 ? s.q()[1] : 0.0);
    answer.c(static_cast<double>(s.q().size()));
    answer_writer->write(&answer);
  }
  // Detach the listener before the slot goes (the node is destroyed first anyway).
  state_reader->set_listener(nullptr);
  return 0;
}

// --------------------------------------------------------------------------- writer

// As DdsServerBus::Impl: the listener queues every answer and wakes the main thread.
struct AnswerInbox : fdds::DataReaderListener {
  std::mutex mutex;
  std::condition_variable cv;
  std::deque<dmubench::PingAnswer> inbox;

  void on_data_available(fdds::DataReader* reader) override {
    dmubench::PingAnswer sample;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) {
        {
          std::lock_guard lock(mutex);
          inbox.push_back(sample);
        }
        cv.notify_one();
      }
  }

  void receive(std::vector<dmubench::PingAnswer>& out, Clock::time_point deadline) {
    std::unique_lock lock(mutex);
    cv.wait_until(lock, deadline, [&] { return !inbox.empty(); });
    while (!inbox.empty()) {
      out.push_back(std::move(inbox.front()));
      inbox.pop_front();
    }
  }
};

std::vector<pid_t> spawn_answerers(const Options& o) {
  // The real path, not /proc/self/exe, so that ps and perf show the answerers by name.
  char self[4096] = {};
  const ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
  if (len <= 0)
    throw std::runtime_error(std::string("readlink /proc/self/exe: ") + std::strerror(errno));
  std::vector<pid_t> pids;
  for (int i = 0; i < o.agents; ++i) {
    const std::string index = std::to_string(i);
    const std::string domain = std::to_string(o.domain);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    if (pid == 0) {
      const char* args[] = {"dmu-bench-baseline",
                            "answer",
                            "--index",
                            index.c_str(),
                            "--domain",
                            domain.c_str(),
                            "--transport",
                            o.transport_name.c_str(),
                            nullptr};
      execv(self, const_cast<char* const*>(args));
      std::fprintf(stderr, "dmu-bench-baseline: exec: %s\n", std::strerror(errno));
      _exit(127);
    }
    pids.push_back(pid);
  }
  return pids;
}

void reap(std::vector<pid_t>& pids, Clock::duration grace) {
  const auto deadline = Clock::now() + grace;
  while (!pids.empty()) {
    std::erase_if(pids, [](pid_t p) { return waitpid(p, nullptr, WNOHANG) == p; });
    if (pids.empty()) break;
    if (Clock::now() >= deadline) {
      for (pid_t p : pids) kill(p, SIGKILL);
      for (pid_t p : pids) waitpid(p, nullptr, 0);
      pids.clear();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

double percentile(std::vector<float>& v, double p) {
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return static_cast<double>(v[k]);
}

int run_writer(const Options& o, const std::atomic<bool>& stop) {
  std::vector<pid_t> children = spawn_answerers(o);
  int code = 0;
  try {
    AnswerInbox inbox;
    Node node(o, "dmu-bench-writer");
    auto* state_writer = node.writer(node.topic<dmubench::PingStatePubSubType>(kStateTopic), 1);
    auto* answer_reader =
        node.reader(node.topic<dmubench::PingAnswerPubSubType>(kAnswerTopic), 4, &inbox);

    const auto n = static_cast<std::size_t>(o.agents);
    dmubench::PingState state;
    state.q(std::vector<double>(kDofs, 0.0));
    std::vector<char> answered(n, 0);
    std::vector<dmubench::PingAnswer> inputs;
    std::vector<float> latencies_us;
    latencies_us.reserve(static_cast<std::size_t>(o.ticks) * n);
    Clock::time_point published;
    std::uint64_t late_ticks = 0;

    // Publishes `tick` and waits until every answerer has answered it or `timeout` passes.
    // Returns the number of answers that did not come.
    auto tick_once = [&](std::uint64_t tick, double timeout, bool record) {
      state.tick(tick);
      std::fill(answered.begin(), answered.end(), 0);
      std::size_t missing = n;
      published = Clock::now();
      state_writer->write(&state);
      const auto deadline = published + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(timeout));
      while (missing > 0 && !stop.load()) {
        const auto now = Clock::now();
        if (now >= deadline) break;
        inputs.clear();
        inbox.receive(inputs, std::min(deadline, now + std::chrono::milliseconds(100)));
        for (const auto& a : inputs) {
          if (a.tick() != tick || a.answerer() >= n || answered[a.answerer()]) continue;
          answered[a.answerer()] = 1;
          --missing;
          if (record)
            latencies_us.push_back(static_cast<float>(
                std::chrono::duration<double, std::micro>(Clock::now() - published).count()));
        }
      }
      return missing;
    };

    const auto t0 = Clock::now();
    if (const auto missing = tick_once(kWarmUpTick, o.startup_timeout, false)) {
      std::cerr << "dmu-bench-baseline: " << missing << " of " << n
                << " answerers did not answer within " << o.startup_timeout << " s\n";
      code = 1;
    }
    const double startup_s = std::chrono::duration<double>(Clock::now() - t0).count();

    const auto first = Clock::now();
    std::uint64_t done = 0;
    for (std::uint64_t t = 1; code == 0 && t <= o.ticks && !stop.load(); ++t) {
      for (auto& v : state.q()) v += 1e-3;
      if (tick_once(t, o.timeout, true) > 0) ++late_ticks;
      done = t;
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - first).count();

    state.tick(kStopTick);
    state_writer->write(&state);
    state_writer->wait_for_acknowledgments(Duration_t{2, 0});
    answer_reader->set_listener(nullptr);

    if (code == 0) {
      const double tps = seconds > 0 ? static_cast<double>(done) / seconds : 0.0;
      const double p50 = percentile(latencies_us, 0.50);
      const double p99 = percentile(latencies_us, 0.99);
      std::printf(
          "baseline: transport %s, %d answerers, %llu ticks in %.3f s: %.0f ticks/s; "
          "round trip p50 %.0f us, p99 %.0f us; late ticks %llu; start-up %.2f s\n",
          o.transport_name.c_str(), o.agents, static_cast<unsigned long long>(done), seconds, tps,
          p50, p99, static_cast<unsigned long long>(late_ticks), startup_s);
      if (!o.summary.empty()) {
        std::ofstream out(o.summary, std::ios::trunc);
        out << "transport: " << o.transport_name << "\n"
            << "agents: " << o.agents << "\n"
            << "ticks: " << done << "\n"
            << "tick_seconds: " << seconds << "\n"
            << "ticks_per_second: " << tps << "\n"
            << "latency_p50_us: " << p50 << "\n"
            << "latency_p99_us: " << p99 << "\n"
            << "late_ticks: " << late_ticks << "\n"
            << "startup_seconds: " << startup_s << "\n";
        if (!out) throw std::runtime_error("cannot write " + o.summary);
      }
      if (late_ticks > 0) code = 2;
    }
  } catch (...) {
    for (pid_t p : children) kill(p, SIGTERM);
    reap(children, std::chrono::seconds(3));
    throw;
  }
  reap(children, std::chrono::seconds(5));
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  const std::atomic<bool>& stop = dmu::common::stop_on_signals();
  try {
    const Options o = parse(argc, argv);
    return o.answer ? run_answerer(o, stop) : run_writer(o, stop);
  } catch (const std::exception& e) {
    std::cerr << "dmu-bench-baseline: " << e.what() << "\n";
    return 1;
  }
}
