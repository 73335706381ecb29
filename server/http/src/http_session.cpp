// One connection: read (header, then body), hand the request to the handler pool, write the
// responses in request order. Everything on the session's strand, so its state needs no lock.
#include "http_session.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/ssl.hpp>

namespace quell::http {
namespace {

namespace beast = boost::beast;
namespace bhttp = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;
using StringResponse = bhttp::response<bhttp::string_body>;
// A stored result streamed from its file (Beast reads it in 4 KB pieces as the socket drains).
using FileResponse = bhttp::response<bhttp::file_body>;
using Response = std::variant<StringResponse, FileResponse>;

std::string lower(std::string_view text) {
  std::string out(text);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

template <class Message>
void set_head(Message& message, const service::HttpResponse& from, bool keep_alive) {
  message.set(bhttp::field::server, "quell");
  if (!from.content_type.empty()) message.set(bhttp::field::content_type, from.content_type);
  for (const auto& [name, value] : from.headers) message.set(name, value);
  message.keep_alive(keep_alive);
}

std::shared_ptr<Response> to_beast(service::HttpResponse&& from, bool keep_alive,
                                   unsigned version) {
  const auto status = static_cast<bhttp::status>(from.status);
  if (!from.file.empty()) {
    beast::error_code error;
    bhttp::file_body::value_type file;
    file.open(from.file.c_str(), beast::file_mode::scan, error);
    if (error) {
      from = service::error_response(500, "internal", "", "the stored file could not be opened");
    } else if (from.head_only) {
      StringResponse head(status, version);
      set_head(head, from, keep_alive);
      head.content_length(file.size());
      return std::make_shared<Response>(std::move(head));
    } else {
      FileResponse response(status, version);
      set_head(response, from, keep_alive);
      response.body() = std::move(file);
      response.prepare_payload();
      return std::make_shared<Response>(std::move(response));
    }
  }
  StringResponse response(status, version);
  set_head(response, from, keep_alive);
  if (from.head_only) {
    response.content_length(from.body.size());  // what GET would send; no body follows
  } else {
    response.body() = std::move(from.body);
    response.prepare_payload();
  }
  return std::make_shared<Response>(std::move(response));
}

// Method, target and headers: all that authorization looks at.
service::HttpRequest head_of(const bhttp::request_header<>& header) {
  service::HttpRequest request;
  request.method = std::string(header.method_string());
  request.target = std::string(header.target());
  for (const auto& field : header) {
    const auto name = field.name_string();
    request.headers.emplace_back(lower({name.data(), name.size()}), std::string(field.value()));
  }
  return request;
}

// Bounds what closing after a refusal reads and drops (a client already sending its body).
constexpr std::size_t kMaxDiscardBytes = 1u << 20;
constexpr std::chrono::seconds kDiscardTimeout{2};

// Stream: beast::tcp_stream, or beast::ssl_stream<beast::tcp_stream> for --tls-cert.
template <class Stream>
class HttpSession : public std::enable_shared_from_this<HttpSession<Stream>> {
  static constexpr bool kTls = !std::is_same_v<Stream, beast::tcp_stream>;

 public:
  /// `stream_args`: the accepted socket (and the TLS context).
  template <class... StreamArgs>
  explicit HttpSession(SessionContext& context, StreamArgs&&... stream_args)
      : stream_(std::forward<StreamArgs>(stream_args)...), context_(context) {
    ++context_.connections.open;
    beast::error_code ignored;
    const auto endpoint = lowest().socket().remote_endpoint(ignored);
    if (!ignored) remote_ = endpoint.address().to_string() + ":" + std::to_string(endpoint.port());
  }
  ~HttpSession() { --context_.connections.open; }
  HttpSession(const HttpSession&) = delete;
  HttpSession& operator=(const HttpSession&) = delete;

  void start() {
    if constexpr (kTls) {
      net::dispatch(stream_.get_executor(), [self = this->shared_from_this()] {
        self->lowest().expires_after(self->context_.limits.read_timeout);
        self->stream_.async_handshake(net::ssl::stream_base::server,
                                      [self](beast::error_code error) {
                                        if (error) return self->close();  // not TLS, or refused
                                        self->read_header();
                                      });
      });
    } else {
      net::dispatch(stream_.get_executor(),
                    beast::bind_front_handler(&HttpSession::read_header, this->shared_from_this()));
    }
  }

 private:
  // A request read and not yet answered; the response arrives from the handler pool.
  struct Pending {
    std::uint64_t sequence = 0;
    std::shared_ptr<Response> response;
  };

  void read_header() {
    if (reading_ || closing_ || pending_.size() >= context_.limits.pipeline_depth) return;
    reading_ = true;
    parser_.emplace();
    parser_->body_limit(context_.limits.max_body_bytes);
    parser_->header_limit(static_cast<std::uint32_t>(context_.limits.max_header_bytes));
    lowest().expires_after(context_.limits.idle_timeout);
    bhttp::async_read_header(
        stream_, buffer_, *parser_,
        beast::bind_front_handler(&HttpSession::on_header, this->shared_from_this()));
  }

  void on_header(beast::error_code error, std::size_t) {
    if (error) return on_read_error(error);
    request_start_ = Clock::now();
    lowest().expires_after(context_.limits.read_timeout);
    // A body follows: refuse an unauthorized request now, before reading (or asking for) it.
    // Requests without a body are refused by the service as usual.
    if (!parser_->is_done()) {
      const service::HttpRequest head = head_of(parser_->get());
      service::Authorization access;
      try {
        access = context_.service.authorize(head);
      } catch (const std::exception&) {
        access.refusal = service::error_response(500, "internal", "", "internal error");
      }
      if (access.refusal) return refuse_unread(std::move(*access.refusal), head);
    }
    // curl and others wait for "100 Continue" before sending a large body.
    const auto expect = parser_->get()[bhttp::field::expect];
    if (beast::iequals(expect, "100-continue")) {
      auto interim =
          std::make_shared<bhttp::response<bhttp::empty_body>>(bhttp::status::continue_, 11);
      bhttp::async_write(
          stream_, *interim,
          [self = this->shared_from_this(), interim](beast::error_code write_error, std::size_t) {
            if (write_error) return self->close();
            self->read_body();
          });
      return;
    }
    read_body();
  }

  void read_body() {
    bhttp::async_read(stream_, buffer_, *parser_,
                      beast::bind_front_handler(&HttpSession::on_read, this->shared_from_this()));
  }

  void on_read_error(beast::error_code error) {
    reading_ = false;
    if (error == bhttp::error::end_of_stream || error == beast::error::timeout ||
        error == net::error::operation_aborted || error == net::error::connection_reset ||
        error == net::error::eof || error == net::ssl::error::stream_truncated) {
      peer_done_ = true;
      if (pending_.empty()) close();
      return;
    }
    // The request cannot be read to its end, so the connection cannot continue after it.
    int status = 400;
    std::string code = "bad_request";
    std::string message = "malformed HTTP request: " + error.message();
    if (error == bhttp::error::body_limit) {
      status = 413;
      code = "too_large";
      message = "the body exceeds " + std::to_string(context_.limits.max_body_bytes) + " bytes";
    } else if (error == bhttp::error::header_limit) {
      status = 431;
      code = "header_too_large";
      message = "the request header exceeds " + std::to_string(context_.limits.max_header_bytes) +
                " bytes";
    }
    service::HttpResponse refusal = service::error_response(status, code, "", message);
    refusal.route = "http";
    const auto& partial = parser_->get();
    context_.service.record(std::string(partial.method_string()), std::string(partial.target()),
                            remote_, refusal, seconds_since(request_start_));
    closing_ = true;
    pending_.push_back({next_sequence_++, to_beast(std::move(refusal), false, 11)});
    write_next();
  }

  // Answers `refusal` to a request whose body was not read, then closes the connection (the
  // unread body cannot be skipped reliably).
  void refuse_unread(service::HttpResponse refusal, const service::HttpRequest& head) {
    reading_ = false;
    refusal.route = "unauthorized";
    context_.service.record(head.method, head.target, remote_, refusal,
                            seconds_since(request_start_));
    closing_ = true;
    discard_on_close_ = true;
    pending_.push_back(
        {next_sequence_++, to_beast(std::move(refusal), false, parser_->get().version())});
    write_next();
  }

  void on_read(beast::error_code error, std::size_t) {
    if (error) return on_read_error(error);
    reading_ = false;
    bhttp::request<bhttp::string_body> raw = parser_->release();
    const bool keep_alive = raw.keep_alive();
    const unsigned version = raw.version();
    service::HttpRequest request = head_of(raw.base());
    request.body = std::move(raw.body());

    const std::uint64_t sequence = next_sequence_++;
    pending_.push_back({sequence, nullptr});
    if (service::Service::is_quick(request)) {
      complete(sequence, answer(request, keep_alive, version, request_start_));
    } else {
      // Off the I/O thread; the response comes back through this connection's strand.
      net::post(context_.handlers, [self = this->shared_from_this(), request = std::move(request),
                                    sequence, keep_alive, version, start = request_start_] {
        auto response = self->answer(request, keep_alive, version, start);
        net::post(self->stream_.get_executor(),
                  [self, sequence, response] { self->complete(sequence, response); });
      });
    }
    if (keep_alive) {
      read_header();  // pipelining: read the next request while this one is handled
    } else {
      peer_done_ = true;
    }
  }

  std::shared_ptr<Response> answer(const service::HttpRequest& request, bool keep_alive,
                                   unsigned version, Clock::time_point start) {
    service::HttpResponse response = context_.service.handle(request);
    context_.service.record(request.method, request.target, remote_, response,
                            seconds_since(start));
    return to_beast(std::move(response), keep_alive, version);
  }

  void complete(std::uint64_t sequence, std::shared_ptr<Response> response) {
    for (Pending& pending : pending_) {
      if (pending.sequence == sequence) pending.response = std::move(response);
    }
    write_next();
  }

  void write_next() {
    if (writing_ || pending_.empty() || !pending_.front().response) return;
    writing_ = true;
    lowest().expires_after(context_.limits.write_timeout);
    // The response stays alive in pending_ (a shared_ptr) until the write completes.
    const std::shared_ptr<Response> response = pending_.front().response;
    std::visit(
        [&](auto& message) {
          bhttp::async_write(stream_, message,
                             [self = this->shared_from_this(), response, &message](
                                 beast::error_code error, std::size_t) {
                               self->on_write(error, message.need_eof());
                             });
        },
        *response);
  }

  void on_write(beast::error_code error, bool need_eof) {
    writing_ = false;
    pending_.pop_front();
    if (error || need_eof) return close();
    if (pending_.empty() && peer_done_) return close();
    write_next();
    read_header();
  }

  void close() {
    if (closed_) return;
    closed_ = true;
    closing_ = true;
    beast::error_code ignored;
    lowest().socket().shutdown(tcp::socket::shutdown_send, ignored);
    // Closing with unread data sends a reset, which can destroy the refusal before the client
    // reads it: read and drop what is still coming, up to a bound, first.
    if (discard_on_close_) return discard();
    lowest().socket().close(ignored);
  }

  void discard() {
    if (discarded_ > kMaxDiscardBytes) {
      beast::error_code ignored;
      lowest().socket().close(ignored);
      return;
    }
    lowest().expires_after(kDiscardTimeout);
    stream_.async_read_some(
        net::buffer(discard_buffer_),
        [self = this->shared_from_this()](beast::error_code error, std::size_t bytes) {
          self->discarded_ += bytes;
          if (error) {
            beast::error_code ignored;
            self->lowest().socket().close(ignored);
            return;
          }
          self->discard();
        });
  }

  beast::tcp_stream& lowest() { return beast::get_lowest_layer(stream_); }

  static double seconds_since(Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
  }

  Stream stream_;
  SessionContext& context_;
  beast::flat_buffer buffer_;
  std::optional<bhttp::request_parser<bhttp::string_body>> parser_;
  std::deque<Pending> pending_;
  std::uint64_t next_sequence_ = 0;
  std::string remote_ = "?";
  Clock::time_point request_start_ = Clock::now();
  bool reading_ = false;
  bool writing_ = false;
  bool peer_done_ = false;  ///< no more requests will come (EOF, timeout, Connection: close)
  bool closing_ = false;    ///< no more requests will be read
  bool closed_ = false;
  bool discard_on_close_ = false;  ///< a refused request's body may still be arriving
  std::size_t discarded_ = 0;
  std::array<char, 16384> discard_buffer_{};
};

// Past max_connections: a fixed 503, then close (the session was never created).
void refuse_connection(tcp::socket socket, SessionContext& context) {
  ++context.connections.refused;
  if (context.tls != nullptr) {  // a TLS client cannot read a plain answer
    beast::error_code ignored;
    socket.close(ignored);
    return;
  }
  static const std::string kResponse = [] {
    const std::string body =
        "{\"error\":{\"code\":\"too_many_connections\",\"field\":\"\","
        "\"message\":\"too many open connections; retry later\"}}\n";
    return "HTTP/1.1 503 Service Unavailable\r\nServer: quell\r\n"
           "Content-Type: application/json\r\nRetry-After: 1\r\nConnection: close\r\n"
           "Content-Length: " +
           std::to_string(body.size()) + "\r\n\r\n" + body;
  }();
  auto stream = std::make_shared<beast::tcp_stream>(std::move(socket));
  stream->expires_after(std::chrono::seconds(5));
  net::async_write(*stream, net::buffer(kResponse), [stream](beast::error_code, std::size_t) {
    beast::error_code ignored;
    stream->socket().shutdown(tcp::socket::shutdown_send, ignored);
    stream->socket().close(ignored);
  });
}

}  // namespace

void start_session(tcp::socket socket, SessionContext& context) {
  if (context.connections.open.load() >= context.limits.max_connections) {
    return refuse_connection(std::move(socket), context);
  }
  if (context.tls != nullptr) {
    using TlsSession = HttpSession<beast::ssl_stream<beast::tcp_stream>>;
    std::make_shared<TlsSession>(context, std::move(socket), *context.tls)->start();
  } else {
    std::make_shared<HttpSession<beast::tcp_stream>>(context, std::move(socket))->start();
  }
}

}  // namespace quell::http
