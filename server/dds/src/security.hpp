// DDS Security (Fast DDS 2.9 builtin plugins) for a participant: authentication
// (builtin.PKI-DH), access control (builtin.Access-Permissions) and the cryptography they need
// (builtin.AES-GCM-GMAC), from the files of one identity (proto/security/make_identities.sh).
#pragma once

#include <filesystem>

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

namespace quell::dds {

/// Adds the security properties for the identity in `dir` (identity_ca.pem, identity.pem,
/// identity_key.pem, permissions_ca.pem, governance.p7s, permissions.p7s). Throws
/// std::runtime_error naming a missing file.
void apply_security(const std::filesystem::path& dir,
                    eprosima::fastdds::dds::DomainParticipantQos& qos);

}  // namespace quell::dds
