// One Fast DDS participant with Quell's seven topics, created from the XML profiles of
// proto/quell_qos.xml. Deleting it deletes every entity (no /dev/shm leftovers).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fastdds/rtps/common/Guid.h>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>

namespace quell::dds {

struct DdsConfig {
  int domain = 0;
  std::filesystem::path qos_file;  ///< empty: default_qos_file()
  std::string participant_profile = "quell_loopback";
  std::string name = "quell";  ///< participant name, seen by DDS tools
  /// DDS Security: the identity's files (src/security.hpp); empty: none.
  std::filesystem::path security_dir;
};

/// proto/quell_qos.xml of the source tree, else the installed copy.
std::filesystem::path default_qos_file();

enum class Topic {
  kPlants,
  kRequests,
  kResults,
  kTrajectory,
  kCommands,
  kMeasurements,
  kMeasurementStatus
};

/// "quell/plants", ...
const char* topic_name(Topic topic);

class Participant {
 public:
  /// Loads the QoS file and creates the participant, its publisher, subscriber and topics.
  /// Throws std::runtime_error naming what failed (file, profile, domain).
  explicit Participant(const DdsConfig& config);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// A writer / reader with the topic's QoS profile (quell_plants or quell_keep_all).
  /// Owned by the participant. The listener must outlive the participant.
  eprosima::fastdds::dds::DataWriter* writer(Topic topic,
                                             eprosima::fastdds::dds::DataWriterListener* listener);
  eprosima::fastdds::dds::DataReader* reader(Topic topic,
                                             eprosima::fastdds::dds::DataReaderListener* listener);
  /// A reader of the topic's samples that pass a DDS SQL filter, e.g. "requester = %0" with
  /// parameters {"'0a1b...'"} (string parameters in single quotes).
  eprosima::fastdds::dds::DataReader* filtered_reader(
      Topic topic, eprosima::fastdds::dds::DataReaderListener* listener,
      const std::string& expression, const std::vector<std::string>& parameters);

  /// This participant's GUID prefix (what the service writes in an answer's `requester`).
  eprosima::fastrtps::rtps::GuidPrefix_t guid_prefix() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quell::dds
