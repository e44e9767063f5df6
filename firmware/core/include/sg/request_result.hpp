// The answer to one serial request, as the code that handles it gives it
// back: done (its reply went out) or a refusal that the SerialEndpoint sends
// as a nack. Handlers return it instead of setting shared fields, so a
// refusal travels with the request it belongs to.
#pragma once

#include <cstdint>

#include "sg/config.hpp"
#include "sg/proto/status.hpp"

namespace sg {

/// How a request was answered: ok (its reply went out) or the refusal that
/// the endpoint sends as a nack. reason is a static text ("" for the status name).
struct RequestResult {
  Status status = Status::ok;
  uint16_t detail = kNoDetail;
  const char* reason = "";

  static RequestResult done() { return {}; }
  static RequestResult refused(Status s, uint16_t detail = kNoDetail, const char* reason = "") {
    return {s, detail, reason};
  }
  bool ok() const { return status == Status::ok; }
};

}  // namespace sg
