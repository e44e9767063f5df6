// Fixed-capacity single-producer/single-consumer queue of frames. The ESP-NOW
// callbacks (Wi-Fi task) produce, the control task consumes; neither side
// blocks or allocates, and a full queue rejects the new frame.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace sg::esp {

template <size_t Slots, size_t MaxLen>
class FrameRing {
  static_assert(Slots >= 2 && (Slots & (Slots - 1)) == 0, "Slots must be a power of two");

 public:
  static constexpr size_t kSlots = Slots;
  static constexpr size_t kMaxLen = MaxLen;

  /// Producer side. False if the frame is too long or the queue is full.
  bool push(const uint8_t* data, size_t len) {
    if (len > MaxLen) return false;
    const uint32_t head = head_.load(std::memory_order_relaxed);
    const uint32_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail >= Slots) return false;
    Slot& slot = slots_[head & (Slots - 1)];
    if (len > 0) std::memcpy(slot.data, data, len);
    slot.len = static_cast<uint16_t>(len);
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side: the oldest frame, or nullptr when empty. Valid until pop().
  const uint8_t* front(size_t* len) const {
    const uint32_t tail = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) == tail) return nullptr;
    const Slot& slot = slots_[tail & (Slots - 1)];
    *len = slot.len;
    return slot.data;
  }

  void pop() {
    const uint32_t tail = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) != tail) tail_.store(tail + 1, std::memory_order_release);
  }

  size_t size() const { return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire); }

 private:
  struct Slot {
    uint16_t len = 0;
    uint8_t data[MaxLen];
  };
  Slot slots_[Slots]{};
  std::atomic<uint32_t> head_{0};
  std::atomic<uint32_t> tail_{0};
};

}  // namespace sg::esp
