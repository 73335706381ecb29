#include "quell/client/http_client.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>

namespace quell::client {
namespace {

std::string lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

std::string trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) {
    text.remove_suffix(1);
  }
  return std::string(text);
}

}  // namespace

std::optional<std::string> Response::header(std::string_view name) const {
  const std::string wanted = lower(std::string(name));
  for (const auto& [key, value] : headers) {
    if (key == wanted) return value;
  }
  return std::nullopt;
}

Connection::Connection(const std::string& host, std::uint16_t port,
                       std::chrono::milliseconds timeout) {
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  const std::string ip = host == "localhost" ? "127.0.0.1" : host;
  if (::inet_pton(AF_INET, ip.c_str(), &address.sin_addr) != 1) {
    throw HttpError("not an IPv4 address: " + host);
  }
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw HttpError(std::string("socket: ") + std::strerror(errno));
  timeval tv{};
  tv.tv_sec = static_cast<time_t>(timeout.count() / 1000);
  tv.tv_usec = static_cast<suseconds_t>((timeout.count() % 1000) * 1000);
  ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd_, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  const int one = 1;
  ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    const std::string reason = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    throw HttpError("cannot connect to " + host + ":" + std::to_string(port) + ": " + reason);
  }
}

Connection::~Connection() {
  if (fd_ >= 0) ::close(fd_);
}

Connection::Connection(Connection&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), buffer_(std::move(other.buffer_)) {}

void Connection::send_raw(std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t sent = ::send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    if (sent < 0) {
      if (errno == EINTR) continue;
      throw HttpError(std::string("send: ") + std::strerror(errno));
    }
    bytes.remove_prefix(static_cast<std::size_t>(sent));
  }
}

std::size_t Connection::fill() {
  char chunk[65536];
  for (;;) {
    const ssize_t got = ::recv(fd_, chunk, sizeof chunk, 0);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw HttpError(std::string("recv: ") + std::strerror(errno));
    }
    buffer_.append(chunk, static_cast<std::size_t>(got));
    return static_cast<std::size_t>(got);
  }
}

bool Connection::peer_closed() {
  if (!buffer_.empty()) return false;
  try {
    return fill() == 0;
  } catch (const HttpError&) {
    return true;  // reset counts as closed
  }
}

Response Connection::read_response(bool head_only) {
  std::size_t end = 0;
  while ((end = buffer_.find("\r\n\r\n")) == std::string::npos) {
    if (fill() == 0) throw HttpError("connection closed before a response header");
  }
  const std::string head = buffer_.substr(0, end);
  buffer_.erase(0, end + 4);
  Response response;
  std::size_t line_end = head.find("\r\n");
  const std::string status_line = head.substr(0, line_end);
  if (status_line.rfind("HTTP/1.", 0) != 0 || status_line.size() < 12) {
    throw HttpError("not an HTTP response: " + status_line);
  }
  response.status = std::stoi(status_line.substr(9, 3));
  while (line_end != std::string::npos) {
    const std::size_t start = line_end + 2;
    line_end = head.find("\r\n", start);
    const std::string line =
        head.substr(start, line_end == std::string::npos ? std::string::npos : line_end - start);
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    response.headers.emplace_back(lower(line.substr(0, colon)), trim(line.substr(colon + 1)));
  }
  if (response.status == 100) return read_response(head_only);  // interim; the real one follows
  const bool no_body = head_only || response.status == 204 || response.status == 304;
  if (const auto length = response.header("content-length"); length && !no_body) {
    const std::size_t size = std::stoul(*length);
    while (buffer_.size() < size) {
      if (fill() == 0) throw HttpError("connection closed inside a response body");
    }
    response.body = buffer_.substr(0, size);
    buffer_.erase(0, size);
  } else if (!no_body) {
    while (fill() > 0) {
    }
    response.body = std::move(buffer_);
    buffer_.clear();
  }
  return response;
}

Response Connection::request(const std::string& method, const std::string& target,
                             const std::string& body, const Headers& headers) {
  std::string text = method + " " + target + " HTTP/1.1\r\nHost: quell\r\n";
  bool has_type = false;
  for (const auto& [name, value] : headers) {
    text += name + ": " + value + "\r\n";
    if (lower(name) == "content-type") has_type = true;
  }
  if (!body.empty() || method == "POST") {
    if (!has_type) text += "Content-Type: application/json\r\n";
    text += "Content-Length: " + std::to_string(body.size()) + "\r\n";
  }
  text += "\r\n";
  send_raw(text);
  send_raw(body);
  return read_response(method == "HEAD");
}

Response request(const std::string& host, std::uint16_t port, const std::string& method,
                 const std::string& target, const std::string& body, const Headers& headers) {
  Connection connection(host, port);
  return connection.request(method, target, body, headers);
}

}  // namespace quell::client
