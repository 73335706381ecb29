// One HTTP connection. Internal to quell::http; see http_session.cpp.
#pragma once

#include <atomic>
#include <cstdint>

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/ssl/context.hpp>
#include <boost/asio/thread_pool.hpp>

#include "quell/http/server.hpp"

namespace quell::http {

/// Connections of one server, shown in /metrics.
struct ConnectionCounts {
  std::atomic<std::size_t> open{0};
  std::atomic<std::uint64_t> refused{0};  ///< answered 503 at max_connections
};

/// What every session of one server shares.
struct SessionContext {
  service::Service& service;
  const HttpLimits& limits;
  boost::asio::thread_pool& handlers;
  ConnectionCounts& connections;
  boost::asio::ssl::context* tls = nullptr;  ///< set: every connection speaks TLS (HTTPS)
};

/// Takes over an accepted socket (whose executor must be a strand) and serves it until it closes.
/// Beyond limits.max_connections it answers 503 and closes instead.
void start_session(boost::asio::ip::tcp::socket socket, SessionContext& context);

}  // namespace quell::http
