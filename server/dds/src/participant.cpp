#include "quell/dds/participant.hpp"

#include <algorithm>
#include <array>
#include <mutex>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "quell/service/log.hpp"
#include "quellPubSubTypes.h"
#include "quellTypeObject.h"
#include "security.hpp"

#ifndef QUELL_SOURCE_DIR
#define QUELL_SOURCE_DIR ""
#endif
#ifndef QUELL_INSTALL_DATA_DIR
#define QUELL_INSTALL_DATA_DIR ""
#endif

namespace quell::dds {

namespace fdds = eprosima::fastdds::dds;
namespace fs = std::filesystem;

fs::path default_qos_file() {
  const fs::path source = fs::path(QUELL_SOURCE_DIR) / "proto" / "quell_qos.xml";
  std::error_code error;
  if (fs::exists(source, error)) return source;
  return fs::path(QUELL_INSTALL_DATA_DIR) / "quell_qos.xml";
}

const char* topic_name(Topic topic) {
  switch (topic) {
    case Topic::kPlants:
      return "quell/plants";
    case Topic::kRequests:
      return "quell/requests";
    case Topic::kResults:
      return "quell/results";
    case Topic::kTrajectory:
      return "quell/trajectory";
    case Topic::kCommands:
      return "quell/commands";
    case Topic::kMeasurements:
      return "quell/measurements";
    case Topic::kMeasurementStatus:
      return "quell/measurement_status";
  }
  return "";
}

namespace {

constexpr std::array kTopics{Topic::kPlants,           Topic::kRequests, Topic::kResults,
                             Topic::kTrajectory,       Topic::kCommands, Topic::kMeasurements,
                             Topic::kMeasurementStatus};

fdds::TypeSupport make_type(Topic topic);

// The types' objects are registered (Fast DDS's SQL content filter of a controller's reader
// reads field names from them) but not announced: discovery then
// matches by type name as before, also with clients whose generated code has no type objects
// or older ones.
fdds::TypeSupport type_of(Topic topic) {
  static std::once_flag registered;
  std::call_once(registered, [] { registerquellTypes(); });
  fdds::TypeSupport type = make_type(topic);
  type->auto_fill_type_object(false);
  type->auto_fill_type_information(false);
  return type;
}

fdds::TypeSupport make_type(Topic topic) {
  switch (topic) {
    case Topic::kPlants:
      return fdds::TypeSupport(new quell::dds::PlantModelPubSubType());
    case Topic::kRequests:
      return fdds::TypeSupport(new quell::dds::CompensationRequestPubSubType());
    case Topic::kResults:
      return fdds::TypeSupport(new quell::dds::CompensationResultPubSubType());
    case Topic::kTrajectory:
      return fdds::TypeSupport(new quell::dds::TrajectorySegmentPubSubType());
    case Topic::kCommands:
      return fdds::TypeSupport(new quell::dds::CommandSegmentPubSubType());
    case Topic::kMeasurements:
      return fdds::TypeSupport(new quell::dds::MeasurementSegmentPubSubType());
    case Topic::kMeasurementStatus:
      return fdds::TypeSupport(new quell::dds::MeasurementStatusPubSubType());
  }
  throw std::logic_error("unknown topic");
}

const char* profile_of(Topic topic) {
  return topic == Topic::kPlants ? "quell_plants" : "quell_keep_all";
}

}  // namespace

struct Participant::Impl {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  std::array<fdds::Topic*, kTopics.size()> topics{};
  std::array<fdds::ContentFilteredTopic*, kTopics.size()> filtered{};  ///< one per topic at most
};

Participant::Participant(const DdsConfig& config) : impl_(std::make_unique<Impl>()) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  const fs::path qos = config.qos_file.empty() ? default_qos_file() : config.qos_file;
  if (factory->load_XML_profiles_file(qos.string()) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot load the DDS QoS profiles from " + qos.string());
  }
  fdds::DomainParticipantQos participant_qos;
  if (factory->get_participant_qos_from_profile(config.participant_profile, participant_qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("no DDS participant profile '" + config.participant_profile + "' in " +
                             qos.string());
  }
  participant_qos.name(config.name);
  if (!config.security_dir.empty()) apply_security(config.security_dir, participant_qos);
  impl_->participant =
      factory->create_participant(static_cast<fdds::DomainId_t>(config.domain), participant_qos);
  if (!impl_->participant) {
    throw std::runtime_error("cannot create a DDS participant on domain " +
                             std::to_string(config.domain));
  }
  impl_->publisher = impl_->participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = impl_->participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  for (std::size_t i = 0; i < kTopics.size(); ++i) {
    fdds::TypeSupport type = type_of(kTopics[i]);
    type.register_type(impl_->participant);
    impl_->topics[i] = impl_->participant->create_topic(
        topic_name(kTopics[i]), type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  }
  if (!impl_->publisher || !impl_->subscriber ||
      std::find(impl_->topics.begin(), impl_->topics.end(), nullptr) != impl_->topics.end()) {
    impl_->participant->delete_contained_entities();
    factory->delete_participant(impl_->participant);
    throw std::runtime_error("cannot create the DDS topics on domain " +
                             std::to_string(config.domain));
  }
}

Participant::~Participant() {
  // Entities first (their listeners stop being called), then the participant.
  const bool entities = impl_->participant->delete_contained_entities() == ReturnCode_t::RETCODE_OK;
  const bool deleted = fdds::DomainParticipantFactory::get_instance()->delete_participant(
                           impl_->participant) == ReturnCode_t::RETCODE_OK;
  // Not deleted: its /dev/shm files stay behind (see proto/README.md).
  if (!entities || !deleted) service::log_line("error", {{"event", "dds_participant_not_deleted"}});
}

fdds::DataWriter* Participant::writer(Topic topic, fdds::DataWriterListener* listener) {
  fdds::Topic* t = impl_->topics[static_cast<std::size_t>(topic)];
  fdds::DataWriterQos qos;
  if (impl_->publisher->get_datawriter_qos_from_profile(profile_of(topic), qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(std::string("no DDS writer profile ") + profile_of(topic));
  }
  // No writer-side content filtering: with it, Fast DDS 2.9.1 delivered no fragmented sample
  // (a result of ~300 KB) to any reader once two filtered readers were matched
  // (tests/dds/content_filter_test.cpp); the readers filter on arrival instead.
  qos.writer_resource_limits().reader_filters_allocation =
      eprosima::fastrtps::ResourceLimitedContainerConfig::fixed_size_configuration(0);
  fdds::DataWriter* writer =
      impl_->publisher->create_datawriter(t, qos, listener, fdds::StatusMask::all());
  if (!writer) {
    throw std::runtime_error(std::string("cannot create a DDS writer on ") + topic_name(topic));
  }
  return writer;
}

fdds::DataReader* Participant::reader(Topic topic, fdds::DataReaderListener* listener) {
  fdds::Topic* t = impl_->topics[static_cast<std::size_t>(topic)];
  fdds::DataReader* reader = impl_->subscriber->create_datareader_with_profile(
      t, profile_of(topic), listener, fdds::StatusMask::all());
  if (!reader) {
    throw std::runtime_error(std::string("cannot create a DDS reader on ") + topic_name(topic));
  }
  return reader;
}

fdds::DataReader* Participant::filtered_reader(Topic topic, fdds::DataReaderListener* listener,
                                               const std::string& expression,
                                               const std::vector<std::string>& parameters) {
  const std::size_t index = static_cast<std::size_t>(topic);
  if (impl_->filtered[index]) {
    throw std::logic_error(std::string("a second filtered reader on ") + topic_name(topic));
  }
  const std::string name = std::string(topic_name(topic)) + "/filtered";
  impl_->filtered[index] = impl_->participant->create_contentfilteredtopic(
      name, impl_->topics[index], expression, parameters);
  if (!impl_->filtered[index]) {
    throw std::runtime_error("cannot create the content filter '" + expression + "' on " +
                             topic_name(topic));
  }
  fdds::DataReader* reader = impl_->subscriber->create_datareader_with_profile(
      impl_->filtered[index], profile_of(topic), listener, fdds::StatusMask::all());
  if (!reader) {
    throw std::runtime_error(std::string("cannot create a DDS reader on ") + name);
  }
  return reader;
}

eprosima::fastrtps::rtps::GuidPrefix_t Participant::guid_prefix() const {
  return impl_->participant->guid().guidPrefix;
}

}  // namespace quell::dds
