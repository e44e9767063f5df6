// The emulator's serial endpoints: stdin/stdout, a pseudo-terminal, or a TCP
// socket. Each is the scheduler's HostPort over one FdSerialLink.
//
// stdio has one host for the emulator's life. A pty stays open between the
// programs that use it; one that stops reading has its pending output
// discarded and the pty serves the next.
//
// TCP serves one client at a time. A client that connects while another is
// served waits up to kWaitingGraceUs (a host that reconnects at once may
// arrive before its old connection's end has been read); if the served
// client is still there then, the newcomer is refused: it receives one
// protocol `log` frame (level error) saying the emulator is busy, and the
// connection is closed. Anyone arriving while one already waits is refused
// at once. The listening socket binds to 127.0.0.1 unless told otherwise.
#pragma once

#include <cstdint>
#include <string>

#include "sg/sim/fd_serial.hpp"
#include "sg/sim/scheduler.hpp"

namespace sg::sim {

class Endpoint final : public HostPort {
 public:
  explicit Endpoint(FdSerialLink& link) : link_(link) {}
  ~Endpoint() override;
  Endpoint(const Endpoint&) = delete;
  Endpoint& operator=(const Endpoint&) = delete;

  /// The protocol on this process's stdin/stdout.
  void open_stdio();
  /// Opens a pseudo-terminal; *name is the path a client opens. False with errno set on failure.
  bool open_pty(std::string* name);
  /// Listens on addr:port (port 0 = any free one); *bound is "ADDR:PORT".
  /// False with *error naming what failed.
  bool open_tcp(const std::string& addr, int port, std::string* bound, std::string* error);

  bool connected() const override { return link_.attached(); }
  bool input_ended() const override { return link_.input_ended(); }
  bool output_failed() const override { return link_.output_failed(); }
  bool has_request() const override { return link_.has_frame(); }
  bool output_congested() const override { return link_.output_congested(); }
  void service(int timeout_ms) override;
  void drop_client() override;
  /// TCP, and a pty (another program may open it after this one).
  bool accepts_new_clients() const override { return listen_ >= 0 || master_ >= 0; }

  /// Clients turned away because another one was being served.
  uint64_t refused_clients() const { return refused_; }

  /// How long a client arriving while another is served may wait for it to leave.
  static constexpr uint64_t kWaitingGraceUs = 500000;
  /// Text of the log frame a refused client receives.
  static constexpr const char* kBusyText = "syncgraph-emu is serving another client; connect again when it has left";

 private:
  void accept_waiting(int timeout_ms);
  void serve(int fd);
  void refuse(int fd);
  void settle_waiting();

  FdSerialLink& link_;
  int master_ = -1;  // pty master
  int slave_ = -1;   // kept open so the master never sees a hang-up between clients
  int listen_ = -1;  // tcp
  int client_ = -1;
  int waiting_ = -1;              // tcp: the next client, accepted but not served yet
  uint64_t waiting_since_us_ = 0;
  uint64_t refused_ = 0;
};

}  // namespace sg::sim
