#include "quell/service/access.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <set>
#include <stdexcept>

#include "quell/service/target.hpp"

namespace quell::service {
namespace {

using nlohmann::json;

bool constant_time_equal(std::string_view a, std::string_view b) {
  // Touches every byte of the longer string whatever matches, so the time says nothing about
  // how much of a guess was right.
  const std::size_t n = std::max(a.size(), b.size());
  unsigned char difference = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    difference |= static_cast<unsigned char>(x ^ y);
  }
  return difference == 0;
}

bool is_hex64(const std::string& text) {
  return text.size() == 64 && std::all_of(text.begin(), text.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

bool is_tenant_name(const std::string& name) {
  return !name.empty() && name.size() <= 64 && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-' || c == '.';
  });
}

std::uint8_t scope_bit(const std::string& name) {
  if (name == "read") return static_cast<std::uint8_t>(Scope::kRead);
  if (name == "submit") return static_cast<std::uint8_t>(Scope::kSubmit);
  if (name == "admin") return static_cast<std::uint8_t>(Scope::kAdmin);
  return 0;
}

HttpResponse unauthorized(std::string message) {
  HttpResponse refused = error_response(401, "unauthorized", "", std::move(message));
  refused.headers.emplace_back("WWW-Authenticate", "Bearer");
  return refused;
}

}  // namespace

std::string sha256_hex(std::string_view text) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  if (EVP_Digest(text.data(), text.size(), digest.data(), &length, EVP_sha256(), nullptr) != 1) {
    throw std::runtime_error("SHA-256 failed (OpenSSL)");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

std::vector<Tenant> tenants_from_json(const json& file) {
  if (!file.is_object() || !file.contains("tenants") || !file["tenants"].is_array()) {
    throw std::invalid_argument("tenants: expected {\"tenants\": [...]}");
  }
  if (file["tenants"].empty()) throw std::invalid_argument("tenants: no tenant given");
  std::vector<Tenant> tenants;
  std::set<std::string> names;
  std::set<std::string> hashes;
  for (std::size_t i = 0; i < file["tenants"].size(); ++i) {
    const json& entry = file["tenants"][i];
    const std::string at = "tenants[" + std::to_string(i) + "]";
    if (!entry.is_object()) throw std::invalid_argument(at + ": expected an object");
    for (const auto& [key, value] : entry.items()) {
      if (key != "name" && key != "token" && key != "token_sha256" && key != "scopes") {
        throw std::invalid_argument(at + "." + key +
                                    ": unknown member (name, token or token_sha256, scopes)");
      }
    }
    Tenant tenant;
    if (!entry.contains("name") || !entry["name"].is_string() ||
        !is_tenant_name(entry["name"].get<std::string>())) {
      throw std::invalid_argument(at + ".name: expected 1-64 characters of [A-Za-z0-9_.-]");
    }
    tenant.name = entry["name"].get<std::string>();
    if (!names.insert(tenant.name).second) {
      throw std::invalid_argument(at + ".name: '" + tenant.name + "' is given twice");
    }
    const bool plain = entry.contains("token");
    const bool hashed = entry.contains("token_sha256");
    if (plain == hashed) {
      throw std::invalid_argument(at + ": give exactly one of token and token_sha256");
    }
    if (plain) {
      if (!entry["token"].is_string() || entry["token"].get<std::string>().size() < 16) {
        throw std::invalid_argument(at + ".token: expected a string of at least 16 characters");
      }
      tenant.token_sha256 = sha256_hex(entry["token"].get<std::string>());
    } else {
      if (!entry["token_sha256"].is_string() ||
          !is_hex64(entry["token_sha256"].get<std::string>())) {
        throw std::invalid_argument(at +
                                    ".token_sha256: expected 64 lower-case hex digits "
                                    "(printf %s TOKEN | sha256sum)");
      }
      tenant.token_sha256 = entry["token_sha256"].get<std::string>();
    }
    if (!hashes.insert(tenant.token_sha256).second) {
      throw std::invalid_argument(at + ": the same token as an earlier tenant");
    }
    if (!entry.contains("scopes") || !entry["scopes"].is_array() || entry["scopes"].empty()) {
      throw std::invalid_argument(at +
                                  ".scopes: expected a non-empty array of read, submit, admin");
    }
    for (std::size_t s = 0; s < entry["scopes"].size(); ++s) {
      const json& scope = entry["scopes"][s];
      const std::uint8_t bit = scope.is_string() ? scope_bit(scope.get<std::string>()) : 0;
      if (bit == 0) {
        throw std::invalid_argument(at + ".scopes[" + std::to_string(s) + "]: unknown scope " +
                                    scope.dump() + " (read, submit, admin)");
      }
      tenant.scopes |= bit;
    }
    tenants.push_back(std::move(tenant));
  }
  return tenants;
}

std::vector<Tenant> load_tenants(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw std::invalid_argument("cannot read tokens file " + path.string());
  const json parsed = json::parse(file, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded()) {
    throw std::invalid_argument("tokens file " + path.string() + " is not valid JSON");
  }
  try {
    return tenants_from_json(parsed);
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument("tokens file " + path.string() + ": " + error.what());
  }
}

Tenant admin_tenant(std::string_view token) {
  return {.name = "admin",
          .token_sha256 = sha256_hex(token),
          .scopes = static_cast<std::uint8_t>(Scope::kAdmin)};
}

std::optional<Scope> required_scope(std::string_view method, std::string_view target) {
  const Target parsed = parse_target(target);
  const std::vector<std::string>& s = parsed.segments;
  const bool api = !s.empty() && s[0] == "api";
  const bool health = (s.size() == 1 && s[0] == "health") ||
                      (s.size() == 3 && s[0] == "api" && s[1] == "v1" && s[2] == "health");
  // The dashboard's files are public (the page asks for the token); its data is not.
  const bool static_file = parsed.valid && !api && !(s.size() == 1 && s[0] == "metrics");
  if (health || static_file) return std::nullopt;
  if (method == "POST" || method == "DELETE" || method == "PUT" || method == "PATCH") {
    return Scope::kSubmit;
  }
  return Scope::kRead;
}

Authorization authorize(const std::vector<Tenant>& tenants, const HttpRequest& request) {
  Authorization result;
  if (tenants.empty()) return result;
  const std::optional<Scope> scope = required_scope(request.method, request.target);
  const auto header = request.header("authorization");
  const std::string_view prefix = "Bearer ";
  const Tenant* found = nullptr;
  if (header && header->starts_with(prefix) && header->size() > prefix.size()) {
    const std::string hash = sha256_hex(header->substr(prefix.size()));
    for (const Tenant& tenant : tenants) {
      if (constant_time_equal(hash, tenant.token_sha256)) found = &tenant;
    }
  }
  if (found == nullptr) {
    result.caller = {.tenant = "", .admin = false};
    if (scope) {
      result.refusal = unauthorized(header ? "the bearer token is not known"
                                           : "this route needs Authorization: Bearer <token>");
    }
    return result;
  }
  result.caller = {.tenant = found->name, .admin = found->has(Scope::kAdmin)};
  if (scope && !found->has(*scope)) {
    result.refusal =
        error_response(403, "forbidden", "",
                       "tenant '" + found->name + "' lacks the " +
                           (*scope == Scope::kRead ? "read" : "submit") + " scope for this route");
  }
  return result;
}

}  // namespace quell::service
