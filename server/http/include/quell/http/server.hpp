// The listener of `quell serve`: async HTTP/1.1 with keep-alive and pipelining, one strand per
// connection, requests handed to the service on a handler pool (never solved on I/O threads).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "quell/service/service.hpp"

namespace quell::http {

/// Named limits of one connection.
struct HttpLimits {
  std::size_t max_body_bytes = 64u << 20;    ///< request body, bytes; 413 above
  std::size_t max_header_bytes = 16u << 10;  ///< request line + headers, bytes; 431 above
  std::chrono::seconds read_timeout{30};     ///< to read one request once it started
  std::chrono::seconds idle_timeout{75};     ///< between requests on a kept-alive connection
  std::chrono::seconds write_timeout{60};    ///< to write one response
  std::size_t pipeline_depth = 8;            ///< requests read ahead of their responses
  /// Open connections; one more is answered 503 and closed (each holds up to a body of
  /// max_body_bytes while it is read, so this bounds the memory of connections).
  std::size_t max_connections = 256;
};

struct ServerOptions {
  std::string host = "127.0.0.1";           ///< address to bind (IPv4, IPv6 or "localhost")
  std::uint16_t port = 8080;                ///< 0 picks a free port (see Server::port)
  int io_threads = 1;                       ///< threads running the sockets
  int handler_threads = 2;                  ///< threads routing requests (parsing, plots, files)
  std::chrono::milliseconds grace{30'000};  ///< how long SIGTERM waits for running jobs
  /// Both set: HTTPS only (PEM certificate chain and private key; TLS 1.2 and newer).
  std::filesystem::path tls_cert;
  std::filesystem::path tls_key;
  HttpLimits limits;
};

/// True for loopback addresses (127.0.0.0/8, ::1, "localhost"). Throws std::invalid_argument
/// for something that is not an IP address.
bool is_loopback_host(const std::string& host);

class Server {
 public:
  /// Binds and listens (throws std::runtime_error naming the address when it cannot).
  Server(ServerOptions options, service::Service& service);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// The bound port (the real one when options.port was 0).
  std::uint16_t port() const;
  /// "http://127.0.0.1:8080" ([...] for IPv6; https with TLS).
  std::string url() const;

  /// Serves until SIGINT or SIGTERM, then stops accepting connections, drains the service
  /// (running jobs finish within the grace period) and returns. True when the drain finished
  /// in time; false means jobs were still running (they are re-queued on the next start).
  bool run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quell::http
