#include "dmu/dds/dds_bus.hpp"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <algorithm>
#include <array>
#include <condition_variable>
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
#include <iostream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "dmu/dds/convert.hpp"
#include "dmuPubSubTypes.h"

namespace dmu::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;

Transport parse_transport(const std::string& text) {
  if (text == "udp") return Transport::Udp;
  if (text == "shm") return Transport::SharedMemory;
  if (text == "builtin") return Transport::Builtin;
  throw std::invalid_argument("transport must be udp, shm or builtin, not '" + text + "'");
}

int default_domain(int fallback) {
  if (const char* env = std::getenv("DMU_DOMAIN")) {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (end != env && *end == '\0' && v >= 0 && v <= 232) return static_cast<int>(v);
    throw std::invalid_argument("DMU_DOMAIN must be a DDS domain id in 0..232, not '" +
                                std::string(env) + "'");
  }
  return fallback;
}

namespace {

// Topic names: see docs/architecture.md.
constexpr const char* kDescriptionTopic = "dmu/scene_description";
constexpr const char* kStateTopic = "dmu/scene_state";
constexpr const char* kContributionTopic = "dmu/contribution";
constexpr const char* kStatusTopic = "dmu/agent_status";
constexpr const char* kControlTopic = "dmu/control";
constexpr const char* kEventTopic = "dmu/events";
constexpr const char* kGeometryTopic = "dmu/geometry";
constexpr const char* kSessionStatusTopic = "dmu/session_status";
constexpr const char* kDisplayTopic = "dmu/agent_display";

// A dead process must be noticed in about a second (Fast DDS defaults: 20 s).
// The agent-status writer uses MANUAL_BY_TOPIC liveliness, asserted by a thread of the agent's
// bus: with AUTOMATIC, Fast DDS 2.9.1 lets any live writer of another participant keep every
// AUTOMATIC writer "alive" (upstream issue 4373, fixed after 2.9), so a killed agent was only
// noticed when its participant lease ran out.
const Duration_t kLivelinessLease{1, 0};
constexpr auto kLivelinessAssertPeriod = std::chrono::milliseconds(200);
constexpr int kMaxAgents = 1024;
const Duration_t kParticipantLease{3, 0};
const Duration_t kParticipantAnnouncement{0, 500'000'000};
// A lost packet on a reliable topic costs one heartbeat period (default 3 s).
const Duration_t kHeartbeat{0, 50'000'000};

using Key = std::array<unsigned char, 16>;
Key key_of(const fdds::InstanceHandle_t& h) {
  Key k{};
  std::memcpy(k.data(), static_cast<const eprosima::fastrtps::rtps::octet*>(h.value), k.size());
  return k;
}

// The sending participant: the GUID prefix (first 12 bytes) of the writer, as raw bytes
// (compared, never shown).
std::string origin_of(const fdds::InstanceHandle_t& h) {
  const Key k = key_of(h);
  return std::string(reinterpret_cast<const char*>(k.data()), 12);
}

// Owns a participant and everything created from it; deletes it all in the destructor.
class Node {
 public:
  explicit Node(const DdsOptions& o) {
    fdds::DomainParticipantQos qos;
    std::string profile = o.profile_file;
    if (profile.empty())
      if (const char* env = std::getenv("DMU_DDS_PROFILE")) profile = env;
    if (!profile.empty()) qos = profile_qos(profile);
    qos.name(o.participant_name);
    auto& disc = qos.wire_protocol().builtin.discovery_config;
    disc.leaseDuration = kParticipantLease;
    disc.leaseDuration_announcementperiod = kParticipantAnnouncement;
    if (profile.empty() && o.transport != Transport::Builtin) {
      qos.transport().use_builtin_transports = false;
      if (o.transport == Transport::SharedMemory) {
        qos.transport().user_transports.push_back(
            std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
      } else {
        qos.transport().user_transports.push_back(
            std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
      }
    }
    participant_ =
        fdds::DomainParticipantFactory::get_instance()->create_participant(o.domain, qos);
    if (!participant_)
      throw std::runtime_error("cannot create a DDS participant on domain " +
                               std::to_string(o.domain));
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    // Readers start disabled; see enable_readers().
    fdds::SubscriberQos subscriber_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
    subscriber_qos.entity_factory().autoenable_created_entities = false;
    subscriber_ = participant_->create_subscriber(subscriber_qos);
    if (!publisher_ || !subscriber_) throw std::runtime_error("cannot create DDS publisher");
  }

  ~Node() { close(); }

  // The participant QoS of the profile named "dmu" in a Fast DDS XML file (loaded once per
  // process: Fast DDS refuses a profile name it has already seen).
  static fdds::DomainParticipantQos profile_qos(const std::string& file) {
    static std::mutex mutex;
    static std::vector<std::string> loaded;
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    std::lock_guard lock(mutex);
    if (std::find(loaded.begin(), loaded.end(), file) == loaded.end()) {
      if (factory->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK)
        throw std::runtime_error("cannot load the DDS profiles file '" + file +
                                 "' (DMU_DDS_PROFILE): not a readable Fast DDS XML profiles file");
      loaded.push_back(file);
    }
    fdds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile("dmu", qos) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("the DDS profiles file '" + file +
                               "' has no <participant profile_name=\"dmu\">");
    return qos;
  }

  // Deletes every entity. Owners that are also listeners call it first in their destructor,
  // so that no callback runs on members already destroyed.
  void close() {
    if (participant_) {
      participant_->delete_contained_entities();
      fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
      participant_ = nullptr;
    }
  }

  template <class PubSubType>
  fdds::Topic* topic(const char* name) {
    fdds::TypeSupport type(new PubSubType());
    const std::string type_name = type.get_type_name();
    if (!participant_->find_type(type_name)) type.register_type(participant_);
    if (auto* t = participant_->find_topic(name, Duration_t{0, 0})) return t;
    auto* t = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error(std::string("cannot create DDS topic ") + name);
    return t;
  }

  fdds::DataWriter* writer(fdds::Topic* t, const fdds::DataWriterQos& qos) {
    auto* w = publisher_->create_datawriter(t, qos);
    if (!w) throw std::runtime_error("cannot create DDS writer for " + t->get_name());
    return w;
  }

  // A disabled reader: it matches no writer and calls no listener until enable_readers().
  fdds::DataReader* reader(fdds::Topic* t, const fdds::DataReaderQos& qos,
                           fdds::DataReaderListener* listener) {
    auto* r = subscriber_->create_datareader(t, qos, listener, fdds::StatusMask::all());
    if (!r) throw std::runtime_error("cannot create DDS reader for " + t->get_name());
    readers_.push_back(r);
    return r;
  }

  // Enables every reader made so far. Owners call it once they have stored all their reader
  // pointers, which their listener compares against. Created enabled, a reader matches the
  // writers its participant already knows inside create_datareader(), and a TRANSIENT_LOCAL
  // writer's history (the description and geometry for an agent that starts after the
  // blackboard, the agents' status for a restarted blackboard) could reach on_data_available
  // before create_datareader() had returned: the listener did not recognise the reader, left
  // the sample untaken, and as the description is written once, that agent never joined
  // ("waiting for a blackboard...": about 1 in 1000 agent starts beside others, more under
  // load). Enabled here, every callback finds its reader.
  void enable_readers() {
    for (auto* r : readers_)
      if (r->enable() != ReturnCode_t::RETCODE_OK)
        throw std::runtime_error("cannot enable the DDS reader for " +
                                 r->get_topicdescription()->get_name());
  }

 private:
  std::vector<fdds::DataReader*> readers_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
};

enum class Durability { Volatile, TransientLocal };

fdds::DataWriterQos writer_qos(Durability durability, int depth, bool liveliness = false) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = durability == Durability::TransientLocal
                            ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                            : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  q.reliable_writer_qos().times.heartbeatPeriod = kHeartbeat;
  if (liveliness) {
    q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
    q.liveliness().lease_duration = kLivelinessLease;
  }
  return q;
}

fdds::DataReaderQos reader_qos(Durability durability, int depth, bool liveliness = false) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = durability == Durability::TransientLocal
                            ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                            : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  // Keyed topics hold one instance per agent; Fast DDS's default of 10 would let only ten
  // agents join.
  q.resource_limits().max_instances = kMaxAgents;
  q.resource_limits().max_samples_per_instance = depth;
  q.resource_limits().max_samples = kMaxAgents * depth;
  if (liveliness) {
    q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
    q.liveliness().lease_duration = kLivelinessLease;
  }
  return q;
}

// Geometry: every chunk kept for late joiners, memory taken as samples come (they are large).
template <class Qos>
Qos keep_every_chunk(Qos q) {
  q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  q.resource_limits().max_samples = 200000;
  q.resource_limits().max_instances = 1;
  q.resource_limits().max_samples_per_instance = 200000;
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE;
  return q;
}
fdds::DataWriterQos geometry_writer_qos() {
  return keep_every_chunk(writer_qos(Durability::TransientLocal, 1));
}
fdds::DataReaderQos geometry_reader_qos() {
  return keep_every_chunk(reader_qos(Durability::TransientLocal, 1));
}

// Takes every valid sample from a reader and hands each to `f`.
template <class Msg, class F>
void take_all(fdds::DataReader* reader, F&& f) {
  Msg sample;
  fdds::SampleInfo info;
  while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK)
    if (info.valid_data) f(sample, info);
}

}  // namespace

// ---------------------------------------------------------------- server side

struct DdsServerBus::Impl : fdds::DataReaderListener {
  Node node;
  fdds::DataWriter* description_writer = nullptr;
  fdds::DataWriter* state_writer = nullptr;
  fdds::DataWriter* event_writer = nullptr;
  fdds::DataWriter* geometry_writer = nullptr;
  fdds::DataWriter* session_status_writer = nullptr;
  fdds::DataReader* contribution_reader = nullptr;
  fdds::DataReader* status_reader = nullptr;
  fdds::DataReader* control_reader = nullptr;
  fdds::DataReader* description_reader = nullptr;
  std::string own_session;                   // set when our description goes out
  eprosima::fastrtps::Time_t own_published;  // its source timestamp
  bool foreign_reported = false;
  std::string first_foreign;  // a foreign description seen before ours went out
  int domain = 0;

  // With the mutex held.
  void stop_for(const std::string& who) {
    std::cerr << "dmu-blackboard: " << who
              << " was there first; stopping. Give each session its own --domain.\n";
    ControlData stop;
    stop.issuer = who;
    stop.command = ControlCommand::Stop;
    inbox.push_back(stop);
    cv.notify_one();
  }

  std::mutex mutex;
  std::condition_variable cv;
  std::deque<ServerInput> inbox;
  msg::SceneState state_msg;  // reused tick after tick
  // Liveliness arrives per writer; map status writers to agents, and remember the writer of
  // each agent's current incarnation so that the loss of an old one is not taken as its death.
  std::map<Key, AgentStatusData> status_by_writer;
  std::map<std::string, Key> writer_by_agent;

  ~Impl() override {
    // Let the last state (running = false) and events reach the agents before leaving, so
    // that they stop with the session instead of waiting for a blackboard.
    const Duration_t grace{1, 0};
    state_writer->wait_for_acknowledgments(grace);
    event_writer->wait_for_acknowledgments(grace);
    session_status_writer->wait_for_acknowledgments(grace);
    node.close();
  }

  explicit Impl(const DdsOptions& o) : node(o) {
    description_writer = node.writer(node.topic<msg::SceneDescriptionPubSubType>(kDescriptionTopic),
                                     writer_qos(Durability::TransientLocal, 1));
    state_writer = node.writer(node.topic<msg::SceneStatePubSubType>(kStateTopic),
                               writer_qos(Durability::TransientLocal, 1));
    event_writer = node.writer(node.topic<msg::EventPubSubType>(kEventTopic),
                               writer_qos(Durability::Volatile, 256));
    geometry_writer = node.writer(node.topic<msg::GeometryChunkPubSubType>(kGeometryTopic),
                                  geometry_writer_qos());
    session_status_writer =
        node.writer(node.topic<msg::SessionStatusPubSubType>(kSessionStatusTopic),
                    writer_qos(Durability::TransientLocal, 1));
    contribution_reader = node.reader(node.topic<msg::ContributionPubSubType>(kContributionTopic),
                                      reader_qos(Durability::TransientLocal, 4), this);
    status_reader = node.reader(node.topic<msg::AgentStatusPubSubType>(kStatusTopic),
                                reader_qos(Durability::TransientLocal, 4, true), this);
    control_reader = node.reader(node.topic<msg::ControlPubSubType>(kControlTopic),
                                 reader_qos(Durability::Volatile, 64), this);
    // Another blackboard's description on this domain means two sessions would share every
    // topic; the newer of the two stops (see on_data_available).
    description_reader = node.reader(node.topic<msg::SceneDescriptionPubSubType>(kDescriptionTopic),
                                     reader_qos(Durability::TransientLocal, 1), this);
    domain = o.domain;
    node.enable_readers();  // only now that the listener can tell the readers apart
  }

  void push(ServerInput in) {
    {
      std::lock_guard lock(mutex);
      inbox.push_back(std::move(in));
    }
    cv.notify_one();
  }

  void on_data_available(fdds::DataReader* reader) override {
    if (reader == contribution_reader) {
      take_all<msg::Contribution>(reader,
                                  [&](const msg::Contribution& m, const fdds::SampleInfo& info) {
                                    Contribution c = from_msg(m);
                                    c.origin = origin_of(info.publication_handle);
                                    push(std::move(c));
                                  });
    } else if (reader == status_reader) {
      take_all<msg::AgentStatus>(reader,
                                 [&](const msg::AgentStatus& m, const fdds::SampleInfo& info) {
                                   AgentStatusData st = from_msg(m);
                                   st.origin = origin_of(info.publication_handle);
                                   const Key k = key_of(info.publication_handle);
                                   {
                                     std::lock_guard lock(mutex);
                                     status_by_writer[k] = st;
                                     writer_by_agent[st.agent_id] = k;
                                   }
                                   push(AgentSeen{std::move(st)});
                                 });
    } else if (reader == control_reader) {
      take_all<msg::Control>(
          reader, [&](const msg::Control& m, const fdds::SampleInfo&) { push(from_msg(m)); });
    } else if (reader == description_reader) {
      take_all<msg::SceneDescription>(reader, [&](const msg::SceneDescription& m,
                                                  const fdds::SampleInfo& info) {
        std::lock_guard lock(mutex);
        if (m.session_id() == own_session || foreign_reported) return;
        const std::string who = "another blackboard (session " + m.session_id() + ", scenario '" +
                                m.scenario() + "') on DDS domain " + std::to_string(domain);
        if (own_session.empty()) {
          first_foreign = who;  // there before we published: we are the newer one
          return;
        }
        foreign_reported = true;
        if (info.source_timestamp < own_published) {
          stop_for(who);
        } else {
          std::cerr << "dmu-blackboard: warning: " << who
                    << " started after this one; it will stop.\n";
        }
      });
    }
  }

  // The agent whose current status writer is `h`, if any.
  std::optional<AgentStatusData> current_agent(const fdds::InstanceHandle_t& h) {
    std::lock_guard lock(mutex);
    const auto it = status_by_writer.find(key_of(h));
    if (it == status_by_writer.end()) return std::nullopt;
    const auto cur = writer_by_agent.find(it->second.agent_id);
    if (cur == writer_by_agent.end() || cur->second != it->first) return std::nullopt;
    return it->second;
  }

  void on_liveliness_changed(fdds::DataReader* reader,
                             const fdds::LivelinessChangedStatus& status) override {
    if (reader != status_reader) return;
    const auto agent = current_agent(status.last_publication_handle);
    if (!agent) return;
    if (status.not_alive_count_change > 0)
      push(AgentGone{agent->agent_id, "liveliness lost (no sign of life for 1 s)"});
    else if (status.alive_count_change > 0)
      push(AgentSeen{*agent});  // back after a partition
  }

  void on_subscription_matched(fdds::DataReader* reader,
                               const fdds::SubscriptionMatchedStatus& status) override {
    if (reader != status_reader || status.current_count_change >= 0) return;
    if (const auto agent = current_agent(status.last_publication_handle))
      push(AgentGone{agent->agent_id, "left the bus"});
  }
};

DdsServerBus::DdsServerBus(const DdsOptions& options) : impl_(std::make_unique<Impl>(options)) {}
DdsServerBus::~DdsServerBus() = default;

void DdsServerBus::publish_description(const SessionDescription& d) {
  // Geometry first: an agent that has the description waits for exactly these chunks.
  for (auto& chunk : geometry_chunks(d))
    if (!impl_->geometry_writer->write(&chunk))
      throw std::runtime_error("cannot publish the scene geometry");
  auto m = to_msg(d);
  {
    std::lock_guard lock(impl_->mutex);
    impl_->own_session = d.session_id;
    eprosima::fastrtps::Time_t::now(impl_->own_published);
    if (!impl_->first_foreign.empty() && !impl_->foreign_reported) {
      impl_->foreign_reported = true;
      impl_->stop_for(impl_->first_foreign);
    }
  }
  impl_->description_writer->write(&m);
}

void DdsServerBus::publish_state(const StateData& s) {
  fill_msg(s, impl_->state_msg);
  impl_->state_writer->write(&impl_->state_msg);
}

void DdsServerBus::publish_event(const EventData& e) {
  auto m = to_msg(e);
  impl_->event_writer->write(&m);
}

void DdsServerBus::publish_status(const SessionStatusData& s) {
  auto m = to_msg(s);
  impl_->session_status_writer->write(&m);
}

void DdsServerBus::receive(std::vector<ServerInput>& out, Clock::time_point deadline) {
  std::unique_lock lock(impl_->mutex);
  impl_->cv.wait_until(lock, deadline, [&] { return !impl_->inbox.empty(); });
  while (!impl_->inbox.empty()) {
    out.push_back(std::move(impl_->inbox.front()));
    impl_->inbox.pop_front();
  }
}

// ---------------------------------------------------------------- agent side

// The description and its geometry chunks, as they arrive (in any order): complete() gives
// the description, meshes included, once every chunk of its session is here.
class DescriptionAssembler {
 public:
  void on_description(const msg::SceneDescription& m) {
    pending_ = m;
    std::erase_if(chunks_,
                  [&](const msg::GeometryChunk& c) { return c.session_id() != m.session_id(); });
  }
  // A listener's share: when `reader` is the description's or the geometry's, takes its
  // samples (each under `mutex`) and puts the description in `complete_into` once it is whole.
  // False for any other reader.
  bool take(fdds::DataReader* reader, fdds::DataReader* descriptions, fdds::DataReader* chunks,
            std::mutex& mutex, std::optional<SessionDescription>& complete_into) {
    auto settle = [&] {
      if (auto d = complete()) complete_into = std::move(d);
    };
    if (reader == descriptions) {
      take_all<msg::SceneDescription>(reader,
                                      [&](const msg::SceneDescription& m, const fdds::SampleInfo&) {
                                        std::lock_guard lock(mutex);
                                        on_description(m);
                                        settle();
                                      });
      return true;
    }
    if (reader == chunks) {
      take_all<msg::GeometryChunk>(reader,
                                   [&](const msg::GeometryChunk& c, const fdds::SampleInfo&) {
                                     std::lock_guard lock(mutex);
                                     on_chunk(c);
                                     settle();
                                   });
      return true;
    }
    return false;
  }

  void on_chunk(const msg::GeometryChunk& c) {
    if (pending_ && c.session_id() != pending_->session_id()) return;  // another session's
    chunks_.push_back(c);
  }
  // The complete description, once; nothing while chunks are missing or they do not add up
  // (the reason is printed once).
  std::optional<SessionDescription> complete() {
    if (!pending_) return std::nullopt;
    std::size_t mine = 0;
    for (const auto& c : chunks_) mine += c.session_id() == pending_->session_id();
    if (mine < pending_->geometry_chunks()) return std::nullopt;
    SessionDescription d;
    std::string why;
    try {
      d = from_msg(*pending_);
    } catch (const std::invalid_argument& e) {
      why = e.what();
    }
    if (!why.empty() || !assemble_geometry(*pending_, chunks_, d, why)) {
      if (why != error_) std::cerr << "dmu: scene geometry refused: " << why << std::endl;
      error_ = why;
      return std::nullopt;
    }
    pending_.reset();
    chunks_.clear();
    chunks_.shrink_to_fit();
    return d;
  }

 private:
  std::optional<msg::SceneDescription> pending_;
  std::vector<msg::GeometryChunk> chunks_;
  std::string error_;
};

// Displays: the newest matters, a lost one is replaced by the next.
fdds::DataWriterQos display_writer_qos() {
  fdds::DataWriterQos q = writer_qos(Durability::Volatile, 1);
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE;
  return q;
}
fdds::DataReaderQos display_reader_qos() {
  fdds::DataReaderQos q = reader_qos(Durability::Volatile, 1);
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE;
  return q;
}

struct DdsAgentBus::Impl : fdds::DataReaderListener {
  Node node;
  fdds::DataWriter* contribution_writer = nullptr;
  fdds::DataWriter* status_writer = nullptr;
  fdds::DataWriter* display_writer = nullptr;
  fdds::DataReader* description_reader = nullptr;
  fdds::DataReader* state_reader = nullptr;
  fdds::DataReader* geometry_reader = nullptr;

  std::mutex mutex;
  std::condition_variable cv;
  std::optional<SessionDescription> description;
  DescriptionAssembler assembler;
  std::optional<StateData> state;
  // The liveliness thread sleeps on its own condition variable: sharing `cv` would wake it on
  // every state, one context switch per agent per tick.
  std::condition_variable heartbeat_cv;
  bool closing = false;
  std::thread heartbeat;

  ~Impl() override {
    {
      std::lock_guard lock(mutex);
      closing = true;
    }
    heartbeat_cv.notify_all();
    if (heartbeat.joinable()) heartbeat.join();
    node.close();
  }

  Impl(const DdsOptions& o) : node(o) {
    contribution_writer = node.writer(node.topic<msg::ContributionPubSubType>(kContributionTopic),
                                      writer_qos(Durability::TransientLocal, 1));
    status_writer = node.writer(node.topic<msg::AgentStatusPubSubType>(kStatusTopic),
                                writer_qos(Durability::TransientLocal, 1, true));
    display_writer =
        node.writer(node.topic<msg::AgentDisplayPubSubType>(kDisplayTopic), display_writer_qos());
    description_reader = node.reader(node.topic<msg::SceneDescriptionPubSubType>(kDescriptionTopic),
                                     reader_qos(Durability::TransientLocal, 1), this);
    state_reader = node.reader(node.topic<msg::SceneStatePubSubType>(kStateTopic),
                               reader_qos(Durability::TransientLocal, 1), this);
    geometry_reader = node.reader(node.topic<msg::GeometryChunkPubSubType>(kGeometryTopic),
                                  geometry_reader_qos(), this);
    node.enable_readers();  // only now that the listener can tell the readers apart
    heartbeat = std::thread([this] {
      std::unique_lock lock(mutex);
      while (!heartbeat_cv.wait_for(lock, kLivelinessAssertPeriod, [this] { return closing; })) {
        lock.unlock();
        status_writer->assert_liveliness();
        lock.lock();
      }
    });
  }

  void on_data_available(fdds::DataReader* reader) override {
    if (assembler.take(reader, description_reader, geometry_reader, mutex, description)) {
      // the description and its geometry, taken
    } else if (reader == state_reader) {
      take_all<msg::SceneState>(reader, [&](const msg::SceneState& m, const fdds::SampleInfo&) {
        auto s = from_msg(m);
        std::lock_guard lock(mutex);
        state = std::move(s);
      });
    }
    cv.notify_all();
  }
};

DdsAgentBus::DdsAgentBus(const DdsOptions& options, const std::string& agent_id) {
  DdsOptions o = options;
  o.participant_name = "dmu-agent " + agent_id;
  impl_ = std::make_unique<Impl>(o);
}
DdsAgentBus::~DdsAgentBus() = default;

void DdsAgentBus::announce(const AgentStatusData& s) {
  auto m = to_msg(s);
  impl_->status_writer->write(&m);
}

void DdsAgentBus::publish(const Contribution& c) {
  auto m = to_msg(c);
  impl_->contribution_writer->write(&m);
}

bool DdsAgentBus::display_wanted() {
  fdds::PublicationMatchedStatus matched;
  impl_->display_writer->get_publication_matched_status(matched);
  return matched.current_count > 0;
}

void DdsAgentBus::publish_display(const AgentDisplayData& d) {
  auto m = to_msg(d);
  impl_->display_writer->write(&m);
}

std::optional<SessionDescription> DdsAgentBus::description(Clock::time_point deadline) {
  std::unique_lock lock(impl_->mutex);
  impl_->cv.wait_until(lock, deadline, [&] { return impl_->description.has_value(); });
  return impl_->description;
}

std::optional<StateData> DdsAgentBus::next_state(const std::optional<StateData>& after,
                                                 Clock::time_point deadline) {
  std::unique_lock lock(impl_->mutex);
  auto newer = [&] {
    const auto& s = impl_->state;
    // A session stopped between two ticks publishes its last tick again, with running false;
    // a held session publishes tick 0 with nobody due, then again with the agents due.
    return s && (!after || s->session_id != after->session_id || s->tick > after->tick ||
                 s->running != after->running || s->incarnation != after->incarnation ||
                 (s->tick == after->tick && s->due != after->due));
  };
  if (!impl_->cv.wait_until(lock, deadline, newer)) return std::nullopt;
  return impl_->state;
}

// ---------------------------------------------------------------- control side

namespace {

// The control end dmu-ctl and the viewer share (their Impl: node, control_writer,
// session_status_reader, event_reader, mutex, status): the command writer, and the readers of
// the session status and of the events that answer the commands.
template <class Impl>
void open_control_end(Impl& impl, fdds::DataReaderListener* listener) {
  impl.control_writer =
      impl.node.writer(impl.node.template topic<msg::ControlPubSubType>(kControlTopic),
                       writer_qos(Durability::Volatile, 64));
  impl.session_status_reader =
      impl.node.reader(impl.node.template topic<msg::SessionStatusPubSubType>(kSessionStatusTopic),
                       reader_qos(Durability::TransientLocal, 1), listener);
  impl.event_reader = impl.node.reader(impl.node.template topic<msg::EventPubSubType>(kEventTopic),
                                       reader_qos(Durability::Volatile, 256), listener);
}

// The latest session status into impl.status; true when one came.
template <class Impl>
bool take_status(Impl& impl, fdds::DataReader* reader) {
  bool taken = false;
  take_all<msg::SessionStatus>(reader, [&](const msg::SessionStatus& m, const fdds::SampleInfo&) {
    auto st = from_msg(m);
    std::lock_guard lock(impl.mutex);
    impl.status = std::move(st);
    taken = true;
  });
  return taken;
}

template <class Impl>
std::optional<SessionStatusData> wait_status(Impl& impl, Clock::time_point deadline) {
  std::unique_lock lock(impl.mutex);
  impl.cv.wait_until(lock, deadline, [&] { return impl.status.has_value(); });
  return impl.status;
}

// Control is VOLATILE: a command written before the blackboard's reader has matched is lost.
// The session status (TRANSIENT_LOCAL) says a blackboard is there; the match says it hears us.
// The answer comes as an event (VOLATILE too): the event reader must have matched as well.
template <class Impl>
bool control_connected(Impl& impl, Clock::time_point deadline) {
  while (true) {
    fdds::PublicationMatchedStatus matched;
    impl.control_writer->get_publication_matched_status(matched);
    fdds::SubscriptionMatchedStatus hearing;
    impl.event_reader->get_subscription_matched_status(hearing);
    {
      std::lock_guard lock(impl.mutex);
      if (matched.current_count > 0 && hearing.current_count > 0 && impl.status) return true;
    }
    if (Clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

template <class Impl>
void send_control(Impl& impl, const ControlData& c) {
  auto m = to_msg(c);
  if (!impl.control_writer->write(&m))
    throw std::runtime_error("cannot publish the control command");
}

}  // namespace

struct DdsControlBus::Impl : fdds::DataReaderListener {
  Node node;
  fdds::DataWriter* control_writer = nullptr;
  fdds::DataReader* session_status_reader = nullptr;
  fdds::DataReader* event_reader = nullptr;

  std::mutex mutex;
  std::condition_variable cv;
  std::optional<SessionStatusData> status;
  std::deque<EventData> events;

  ~Impl() override { node.close(); }

  explicit Impl(const DdsOptions& o) : node(o) {
    open_control_end(*this, this);
    node.enable_readers();
  }

  void on_data_available(fdds::DataReader* reader) override {
    if (reader == session_status_reader) {
      take_status(*this, reader);
    } else if (reader == event_reader) {
      take_all<msg::Event>(reader, [&](const msg::Event& m, const fdds::SampleInfo&) {
        auto e = from_msg(m);
        std::lock_guard lock(mutex);
        events.push_back(std::move(e));
        if (events.size() > 4096) events.pop_front();  // nobody reading: keep the newest
      });
    }
    cv.notify_all();
  }
};

DdsControlBus::DdsControlBus(const DdsOptions& options) {
  DdsOptions o = options;
  if (o.participant_name == "dmu") o.participant_name = "dmu-ctl";
  impl_ = std::make_unique<Impl>(o);
}
DdsControlBus::~DdsControlBus() = default;

bool DdsControlBus::connected(Clock::time_point deadline) {
  return control_connected(*impl_, deadline);
}

void DdsControlBus::send(const ControlData& c) {
  send_control(*impl_, c);
}

std::optional<SessionStatusData> DdsControlBus::status(Clock::time_point deadline) {
  return wait_status(*impl_, deadline);
}

std::optional<EventData> DdsControlBus::next_event(Clock::time_point deadline) {
  std::unique_lock lock(impl_->mutex);
  if (!impl_->cv.wait_until(lock, deadline, [&] { return !impl_->events.empty(); }))
    return std::nullopt;
  EventData e = std::move(impl_->events.front());
  impl_->events.pop_front();
  return e;
}

// ---------------------------------------------------------------- viewer side

struct DdsViewerBus::Impl : fdds::DataReaderListener {
  Node node;
  fdds::DataWriter* control_writer = nullptr;
  fdds::DataReader* description_reader = nullptr;
  fdds::DataReader* geometry_reader = nullptr;
  fdds::DataReader* state_reader = nullptr;
  fdds::DataReader* session_status_reader = nullptr;
  fdds::DataReader* event_reader = nullptr;
  fdds::DataReader* display_reader = nullptr;

  std::mutex mutex;
  std::condition_variable cv;
  DescriptionAssembler assembler;
  ViewerUpdate pending;                     // what arrived since the last take()
  std::optional<SessionStatusData> status;  // the latest, for status()
  std::size_t events_for_next = 0;          // of pending.events, those next_event() has not seen

  ~Impl() override { node.close(); }

  explicit Impl(const DdsOptions& o) : node(o) {
    open_control_end(*this, this);
    description_reader = node.reader(node.topic<msg::SceneDescriptionPubSubType>(kDescriptionTopic),
                                     reader_qos(Durability::TransientLocal, 1), this);
    geometry_reader = node.reader(node.topic<msg::GeometryChunkPubSubType>(kGeometryTopic),
                                  geometry_reader_qos(), this);
    state_reader = node.reader(node.topic<msg::SceneStatePubSubType>(kStateTopic),
                               reader_qos(Durability::TransientLocal, 1), this);
    display_reader = node.reader(node.topic<msg::AgentDisplayPubSubType>(kDisplayTopic),
                                 display_reader_qos(), this);
    node.enable_readers();
  }

  void on_data_available(fdds::DataReader* reader) override {
    if (assembler.take(reader, description_reader, geometry_reader, mutex, pending.description)) {
      // the description and its geometry, taken
    } else if (reader == state_reader) {
      take_all<msg::SceneState>(reader, [&](const msg::SceneState& m, const fdds::SampleInfo&) {
        auto st = from_msg(m);
        std::lock_guard lock(mutex);
        pending.state = std::move(st);
      });
    } else if (reader == session_status_reader) {
      if (take_status(*this, reader)) {
        std::lock_guard lock(mutex);
        pending.status = status;
      }
    } else if (reader == event_reader) {
      take_all<msg::Event>(reader, [&](const msg::Event& m, const fdds::SampleInfo&) {
        auto e = from_msg(m);
        std::lock_guard lock(mutex);
        pending.events.push_back(std::move(e));
        if (pending.events.size() > 4096) {  // nobody taking: keep the newest
          pending.events.erase(pending.events.begin());
          if (events_for_next > 0) --events_for_next;
        }
      });
    } else if (reader == display_reader) {
      take_all<msg::AgentDisplay>(reader, [&](const msg::AgentDisplay& m, const fdds::SampleInfo&) {
        auto d = from_msg(m);
        std::lock_guard lock(mutex);
        auto& displays = pending.displays;
        auto same = std::find_if(displays.begin(), displays.end(), [&](const AgentDisplayData& o) {
          return o.agent_id == d.agent_id;
        });
        if (same != displays.end())
          *same = std::move(d);
        else if (displays.size() < static_cast<std::size_t>(kMaxAgents))
          displays.push_back(std::move(d));
      });
    }
    cv.notify_all();
  }
};

DdsViewerBus::DdsViewerBus(const DdsOptions& options) {
  DdsOptions o = options;
  if (o.participant_name == "dmu") o.participant_name = "dmu-viewer";
  impl_ = std::make_unique<Impl>(o);
}
DdsViewerBus::~DdsViewerBus() = default;

bool DdsViewerBus::connected(Clock::time_point deadline) {
  return control_connected(*impl_, deadline);
}

void DdsViewerBus::send(const ControlData& c) {
  send_control(*impl_, c);
}

std::optional<SessionStatusData> DdsViewerBus::status(Clock::time_point deadline) {
  return wait_status(*impl_, deadline);
}

// Events go to take(); next_event() sees the ones take() has not moved out yet.
std::optional<EventData> DdsViewerBus::next_event(Clock::time_point deadline) {
  std::unique_lock lock(impl_->mutex);
  auto& i = *impl_;
  if (!i.cv.wait_until(lock, deadline, [&] { return i.pending.events.size() > i.events_for_next; }))
    return std::nullopt;
  return i.pending.events[i.events_for_next++];
}

bool DdsViewerBus::take(ViewerUpdate& out, Clock::time_point deadline) {
  out = ViewerUpdate{};
  std::unique_lock lock(impl_->mutex);
  auto& p = impl_->pending;
  auto any = [&] {
    return p.description || p.state || p.status || !p.events.empty() || !p.displays.empty();
  };
  if (!impl_->cv.wait_until(lock, deadline, any)) return false;
  std::swap(out, p);
  impl_->events_for_next = 0;
  return true;
}

}  // namespace dmu::dds
