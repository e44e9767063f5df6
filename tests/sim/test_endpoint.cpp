// The TCP endpoint on 127.0.0.1: one client served, a second one told why it
// is refused, the next one served after the first leaves; a bad address named.
#include <doctest/doctest.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "sg/proto/messages.hpp"
#include "sg/serial_frame.hpp"
#include "sg/sim/endpoint.hpp"

using namespace sg::sim;

namespace {

int connect_to(const std::string& bound) {
  const size_t colon = bound.rfind(':');
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<uint16_t>(std::stoi(bound.substr(colon + 1))));
  REQUIRE(inet_pton(AF_INET, bound.substr(0, colon).c_str(), &sa.sin_addr) == 1);
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  REQUIRE(fd >= 0);
  REQUIRE(connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0);
  return fd;
}

// Everything the peer sends until it closes (or 2 s pass).
std::vector<uint8_t> read_to_eof(int fd) {
  std::vector<uint8_t> got;
  for (int i = 0; i < 200; ++i) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 10) <= 0) continue;
    uint8_t buf[512];
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n <= 0) return got;
    got.insert(got.end(), buf, buf + n);
  }
  return got;
}

}  // namespace

TEST_CASE("a second TCP client gets a log frame saying why, and the first keeps its place") {
  FdSerialLink link;
  Endpoint ep(link);
  std::string bound, err;
  REQUIRE(ep.open_tcp("127.0.0.1", 0, &bound, &err));
  CHECK(bound.rfind("127.0.0.1:", 0) == 0);
  CHECK(ep.accepts_new_clients());

  const int first = connect_to(bound);
  for (int i = 0; i < 100 && !ep.connected(); ++i) ep.service(10);
  REQUIRE(ep.connected());

  const int second = connect_to(bound);
  for (int i = 0; i < 300 && ep.refused_clients() == 0; ++i) ep.service(10);  // after the grace
  CHECK(ep.refused_clients() == 1);
  const std::vector<uint8_t> said = read_to_eof(second);
  close(second);
  sg::SerialDecoder dec;
  bool got_log = false;
  for (const uint8_t b : said) {
    sg::SerialDecoder::Frame f{};
    if (dec.push(b, &f) != sg::Status::ok) continue;
    got_log = f.msg_id == sg::proto::Log::kId;
    sg::proto::Log lg;
    REQUIRE(sg::proto::decode(f.payload, f.len, &lg) == sg::Status::ok);
    CHECK(lg.level == sg::proto::LogLevel::error);
    CHECK(std::string(lg.text.data, lg.text.size).find("another client") != std::string::npos);
  }
  CHECK(got_log);
  CHECK(ep.connected());  // the first client was not disturbed

  close(first);
  for (int i = 0; i < 100 && !ep.input_ended(); ++i) ep.service(10);
  CHECK(ep.input_ended());
  ep.drop_client();
  CHECK_FALSE(ep.connected());
  const int third = connect_to(bound);
  for (int i = 0; i < 100 && !ep.connected(); ++i) ep.service(10);
  CHECK(ep.connected());
  CHECK(ep.refused_clients() == 1);
  close(third);
}

TEST_CASE("a host that reconnects before its old connection's end was read is served, not refused") {
  FdSerialLink link;
  Endpoint ep(link);
  std::string bound, err;
  REQUIRE(ep.open_tcp("127.0.0.1", 0, &bound, &err));
  const int first = connect_to(bound);
  for (int i = 0; i < 100 && !ep.connected(); ++i) ep.service(10);
  REQUIRE(ep.connected());
  close(first);
  const int again = connect_to(bound);  // at once, before the emulator has looked
  bool dropped = false;
  for (int i = 0; i < 100 && !(dropped && ep.connected()); ++i) {
    ep.service(10);
    if (ep.connected() && ep.input_ended()) {
      ep.drop_client();  // what the scheduler does when its host has gone
      dropped = true;
    }
  }
  CHECK(dropped);
  CHECK(ep.connected());
  CHECK_FALSE(ep.input_ended());
  CHECK(ep.refused_clients() == 0);
  close(again);
}

TEST_CASE("an address that is not IPv4 is refused with a message naming --bind") {
  FdSerialLink link;
  Endpoint ep(link);
  std::string bound, err;
  CHECK_FALSE(ep.open_tcp("localhost:80", 0, &bound, &err));
  CHECK(err.find("--bind") != std::string::npos);
  CHECK(err.find("localhost:80") != std::string::npos);
}
