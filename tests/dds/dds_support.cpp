#include "dds_support.hpp"

#include <fstream>

namespace quell::testing {

dds::DdsConfig controller_config(int domain) {
  return {.domain = domain, .qos_file = QUELL_QOS_FILE, .name = "quell-test-controller"};
}

std::vector<std::string> dds_serve_args(int domain, std::vector<std::string> args) {
  std::vector<std::string> all{"--dds-domain", std::to_string(domain), "--dds-qos", QUELL_QOS_FILE};
  all.insert(all.end(), args.begin(), args.end());
  return all;
}

nlohmann::json load_job(const std::string& name) {
  return nlohmann::json::parse(read_text(kSharedTestData / name));
}

std::vector<double> doubles(const nlohmann::json& array) {
  return array.get<std::vector<double>>();
}

std::vector<std::string> shm_entries() {
  std::vector<std::string> entries;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator("/dev/shm", error)) {
    const std::string name = entry.path().filename().string();
    if (name.find("fastrtps") != std::string::npos) entries.push_back(name);
  }
  return entries;
}

}  // namespace quell::testing
