// Who may call the service: named tenants, each with a token (kept as its SHA-256) and scopes.
// With no tenant configured the service is open (every caller acts as admin).
//
// Tokens file (`quell serve --tokens FILE`):
//   {"tenants": [{"name": "cam", "token_sha256": "<64 hex digits>", "scopes": ["read"]},
//                {"name": "ops", "token": "<plain text>", "scopes": ["admin"]}]}
// Scopes: read (GET/HEAD), submit (POST, DELETE: create and cancel), admin (everything, and
// every tenant's jobs and plants). A tenant sees only what it created; admin sees all.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/service/http_message.hpp"

namespace quell::service {

enum class Scope : std::uint8_t { kRead = 1, kSubmit = 2, kAdmin = 4 };

struct Tenant {
  std::string name;          ///< [A-Za-z0-9_.-]{1,64}; stored as the owner of its jobs and plants
  std::string token_sha256;  ///< lower-case hex SHA-256 of the bearer token
  std::uint8_t scopes = 0;   ///< Scope bits
  bool has(Scope scope) const {
    return (scopes & static_cast<std::uint8_t>(Scope::kAdmin)) != 0 ||
           (scopes & static_cast<std::uint8_t>(scope)) != 0;
  }
};

/// The tenant behind a request. Jobs and plants record `tenant` as their owner; records
/// without an owner (open service, older builds, DDS) belong to admin only.
struct Caller {
  std::string tenant;  ///< "" when the service is open
  bool admin = true;   ///< sees and cancels everything
  bool sees(std::string_view owner) const { return admin || owner == tenant; }
};

/// Lower-case hex SHA-256 of `text` (OpenSSL).
std::string sha256_hex(std::string_view text);

/// The tenants of a tokens file; throws std::invalid_argument naming the entry and the
/// problem ("tenants[1].scopes[0]: unknown scope 'write' (read, submit, admin)").
std::vector<Tenant> tenants_from_json(const nlohmann::json& file);
std::vector<Tenant> load_tenants(const std::filesystem::path& path);

/// The old `--token-file`: one tenant named "admin" with the admin scope.
Tenant admin_tenant(std::string_view token);

/// Outcome of checking a request's headers (the body is never needed).
struct Authorization {
  std::optional<HttpResponse> refusal;  ///< 401 (no or unknown token) or 403 (scope)
  Caller caller;
};

/// What `method` `target` needs: nullopt for the open routes (health, the dashboard's files).
std::optional<Scope> required_scope(std::string_view method, std::string_view target);

/// Checks `Authorization: Bearer <token>` of `request` (only method, target and headers are
/// read) against `tenants`. Open (no refusal, admin caller) when `tenants` is empty.
Authorization authorize(const std::vector<Tenant>& tenants, const HttpRequest& request);

}  // namespace quell::service
