// Listener, I/O threads, handler pool and signal handling of `quell serve`.
#include "quell/http/server.hpp"

#include <csignal>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/ssl/context.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/thread_pool.hpp>

#include "http_session.hpp"
#include "quell/service/log.hpp"

namespace quell::http {
namespace {

namespace net = boost::asio;
using tcp = net::ip::tcp;

net::ip::address parse_host(const std::string& host) {
  if (host == "localhost") return net::ip::make_address("127.0.0.1");
  boost::system::error_code error;
  std::string bare = host;
  if (bare.size() > 2 && bare.front() == '[' && bare.back() == ']') {
    bare = bare.substr(1, bare.size() - 2);
  }
  const auto address = net::ip::make_address(bare, error);
  if (error) throw std::invalid_argument("'" + host + "' is not an IP address");
  return address;
}

}  // namespace

bool is_loopback_host(const std::string& host) {
  return parse_host(host).is_loopback();
}

struct Server::Impl {
  Impl(ServerOptions server_options, service::Service& served)
      : options(std::move(server_options)),
        service(served),
        io(std::max(1, options.io_threads)),
        acceptor(io),
        signals(io, SIGINT, SIGTERM),
        handlers(static_cast<std::size_t>(std::max(1, options.handler_threads))),
        connections(std::make_shared<ConnectionCounts>()),
        context{service, options.limits, handlers, *connections} {
    if (!options.tls_cert.empty() || !options.tls_key.empty()) {
      tls.emplace(net::ssl::context::tls_server);
      tls->set_options(net::ssl::context::default_workarounds | net::ssl::context::no_sslv2 |
                       net::ssl::context::no_sslv3 | net::ssl::context::no_tlsv1 |
                       net::ssl::context::no_tlsv1_1 | net::ssl::context::single_dh_use);
      boost::system::error_code error;
      tls->use_certificate_chain_file(options.tls_cert.string(), error);
      if (error) {
        throw std::runtime_error("--tls-cert " + options.tls_cert.string() + ": " +
                                 error.message());
      }
      tls->use_private_key_file(options.tls_key.string(), net::ssl::context::pem, error);
      if (error) {
        throw std::runtime_error("--tls-key " + options.tls_key.string() + ": " + error.message());
      }
      context.tls = &*tls;
    }
    // Weak: /metrics may be rendered after this server is gone (tests reuse the service).
    service.metrics().add_source(
        [weak = std::weak_ptr<ConnectionCounts>(connections),
         cap = options.limits.max_connections]() -> std::optional<std::string> {
          const auto counts = weak.lock();
          if (!counts) return std::nullopt;
          return "# HELP quell_http_connections Open HTTP connections.\n"
                 "# TYPE quell_http_connections gauge\nquell_http_connections " +
                 std::to_string(counts->open.load()) +
                 "\n# HELP quell_http_connections_max --max-connections.\n"
                 "# TYPE quell_http_connections_max gauge\nquell_http_connections_max " +
                 std::to_string(cap) +
                 "\n# HELP quell_http_connections_refused_total Connections answered 503 at "
                 "--max-connections.\n# TYPE quell_http_connections_refused_total counter\n"
                 "quell_http_connections_refused_total " +
                 std::to_string(counts->refused.load()) + "\n";
        });
    const tcp::endpoint endpoint(parse_host(options.host), options.port);
    boost::system::error_code error;
    acceptor.open(endpoint.protocol(), error);
    if (!error) acceptor.set_option(net::socket_base::reuse_address(true), error);
    if (!error) acceptor.bind(endpoint, error);
    if (!error) acceptor.listen(net::socket_base::max_listen_connections, error);
    if (error) {
      throw std::runtime_error("cannot listen on " + options.host + ":" +
                               std::to_string(options.port) + ": " + error.message());
    }
  }

  void accept() {
    // Each connection gets its own strand: its handlers never run concurrently.
    acceptor.async_accept(net::make_strand(io),
                          [this](boost::system::error_code error, tcp::socket socket) {
                            if (error) {
                              if (!acceptor.is_open()) return;  // closed by the shutdown
                            } else {
                              boost::system::error_code ignored;
                              // Without it a 64 KB response stalls ~40 ms (Nagle + delayed ACK).
                              socket.set_option(tcp::no_delay(true), ignored);
                              start_session(std::move(socket), context);
                            }
                            accept();
                          });
  }

  ServerOptions options;
  service::Service& service;
  net::io_context io;
  tcp::acceptor acceptor;
  // Registered before the "listening" line is printed: a SIGTERM right after it must drain,
  // not kill the process with the default action.
  net::signal_set signals;
  net::thread_pool handlers;
  std::optional<net::ssl::context> tls;
  std::shared_ptr<ConnectionCounts> connections;
  SessionContext context;
};

Server::Server(ServerOptions options, service::Service& service)
    : impl_(std::make_unique<Impl>(std::move(options), service)) {}

Server::~Server() {
  impl_->handlers.stop();
  impl_->handlers.join();
}

std::uint16_t Server::port() const {
  return impl_->acceptor.local_endpoint().port();
}

std::string Server::url() const {
  const auto address = impl_->acceptor.local_endpoint().address();
  const std::string host = address.is_v6() ? "[" + address.to_string() + "]" : address.to_string();
  return (impl_->tls ? "https://" : "http://") + host + ":" + std::to_string(port());
}

bool Server::run() {
  Impl& s = *impl_;
  bool drained = true;
  std::thread drainer;
  s.signals.async_wait([&](const boost::system::error_code& error, int signal_number) {
    if (error) return;
    service::log_line("info", {{"event", "shutdown"},
                               {"signal", signal_number == SIGTERM ? "SIGTERM" : "SIGINT"},
                               {"grace_ms", s.options.grace.count()}});
    boost::system::error_code ignored;
    s.acceptor.close(ignored);  // no new connections; open ones are still answered
    // Waiting for running jobs must not block an I/O thread: requests keep being answered
    // (new jobs get 503) while the workers finish.
    drainer = std::thread([&] {
      drained = s.service.drain(s.options.grace);
      s.io.stop();
    });
  });
  s.accept();
  std::vector<std::thread> threads;
  for (int i = 1; i < s.options.io_threads; ++i) threads.emplace_back([&] { s.io.run(); });
  s.io.run();
  for (std::thread& thread : threads) thread.join();
  if (drainer.joinable()) drainer.join();
  return drained;
}

}  // namespace quell::http
