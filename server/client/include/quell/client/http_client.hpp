// A blocking HTTP/1.1 client for tests and benchmarks: keep-alive connections, Content-Length
// bodies, raw byte access for malformed-request tests. Not a general-purpose client.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace quell::client {

using Headers = std::vector<std::pair<std::string, std::string>>;

struct Response {
  int status = 0;
  Headers headers;  ///< names in lower case
  std::string body;

  std::optional<std::string> header(std::string_view name) const;
};

/// Connection refused, reset, timed out, or a response that is not HTTP.
class HttpError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Connection {
 public:
  /// Connects to host:port (IPv4 literal or "localhost"). Throws HttpError.
  Connection(const std::string& host, std::uint16_t port,
             std::chrono::milliseconds timeout = std::chrono::seconds(30));
  ~Connection();
  Connection(Connection&& other) noexcept;
  Connection& operator=(Connection&&) = delete;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// Sends one request (Content-Length set when a body is given) and reads its response.
  Response request(const std::string& method, const std::string& target,
                   const std::string& body = {}, const Headers& headers = {});

  /// The raw side, for pipelining and malformed requests.
  void send_raw(std::string_view bytes);
  /// Reads one response; `head_only` for responses without a body (HEAD).
  Response read_response(bool head_only = false);
  /// True when the server has closed the connection (a read returns end of stream).
  bool peer_closed();

 private:
  std::size_t fill();  // reads more bytes into buffer_; 0 at end of stream

  int fd_ = -1;
  std::string buffer_;
};

/// One request on a fresh connection.
Response request(const std::string& host, std::uint16_t port, const std::string& method,
                 const std::string& target, const std::string& body = {},
                 const Headers& headers = {});

}  // namespace quell::client
