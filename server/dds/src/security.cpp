#include "security.hpp"

#include <stdexcept>
#include <string>

namespace quell::dds {

namespace fs = std::filesystem;

void apply_security(const fs::path& dir, eprosima::fastdds::dds::DomainParticipantQos& qos) {
  std::error_code error;
  const auto file = [&](const char* name) {
    const fs::path path = fs::absolute(dir / name, error);
    // Checked here: Fast DDS only logs a missing file and then fails without saying which.
    if (error || !fs::is_regular_file(path, error)) {
      throw std::runtime_error("DDS security: no " + (dir / name).string());
    }
    return "file://" + path.string();  // Fast DDS: "file://" then the path
  };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  auto& properties = qos.properties().properties();
  properties.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  properties.emplace_back(auth + "identity_ca", file("identity_ca.pem"));
  properties.emplace_back(auth + "identity_certificate", file("identity.pem"));
  properties.emplace_back(auth + "private_key", file("identity_key.pem"));
  properties.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  properties.emplace_back(access + "permissions_ca", file("permissions_ca.pem"));
  properties.emplace_back(access + "governance", file("governance.p7s"));
  properties.emplace_back(access + "permissions", file("permissions.p7s"));
  properties.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

}  // namespace quell::dds
