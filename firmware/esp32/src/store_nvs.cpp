#include "sg_esp/store_nvs.hpp"

#include <cstdio>
#include <cstring>
#include <new>

#include "nvs.h"
#include "sg_esp/esp_status.hpp"

namespace sg::esp {
namespace {

const char* const kTag = "sg_store";

constexpr uint32_t kMagic = 0x31524753;  // "SGR1" little-endian

void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
void put_u16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 | static_cast<uint32_t>(p[2]) << 16 |
         static_cast<uint32_t>(p[3]) << 24;
}
uint16_t get_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | p[1] << 8); }

// Layout: magic u32 | seq u32 | len u16 | reserved u16 | crc u32 | data.
// The CRC covers seq, len, reserved and data.
uint32_t record_crc(const uint8_t* record, size_t len) {
  return store_crc32c(record + kStoreHeaderBytes, len, store_crc32c(record + 4, 8));
}

struct SlotState {
  bool present = false;  // a blob exists under the key
  bool valid = false;    // and it passed every check
  uint32_t seq = 0;
  size_t len = 0;
};

// Sequence numbers compare modulo 2^32, so wrapping after 4e9 saves is harmless.
bool newer(uint32_t a, uint32_t b) { return static_cast<int32_t>(a - b) > 0; }

}  // namespace

uint32_t store_crc32c(const uint8_t* data, size_t len, uint32_t crc) {
  crc = ~crc;
  for (size_t i = 0; i < len; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0x82F63B78u & (0u - (crc & 1u)));
  }
  return ~crc;
}

struct NvsStore final : Store {
  nvs_handle_t nvs = 0;
  uint8_t scratch[kStoreHeaderBytes + kStoreMaxRecord];

  static void key_name(StoreKey key, int slot, char* out) {
    std::snprintf(out, NVS_KEY_NAME_MAX_SIZE, "r%u%c", static_cast<unsigned>(key), slot == 0 ? 'a' : 'b');
  }

  // Reads one slot into scratch and validates it.
  SlotState read_slot(StoreKey key, int slot) {
    SlotState state;
    char name[NVS_KEY_NAME_MAX_SIZE];
    key_name(key, slot, name);
    size_t size = sizeof scratch;
    const esp_err_t err = nvs_get_blob(nvs, name, scratch, &size);
    if (err == ESP_ERR_NVS_NOT_FOUND) return state;  // an empty slot is normal
    (void)log_if_failed(kTag, "nvs_get_blob(nvs, name, scratch, &size)", err);
    state.present = true;
    if (err != ESP_OK || size < kStoreHeaderBytes) return state;
    const size_t len = get_u16(scratch + 8);
    if (get_u32(scratch) != kMagic || size != kStoreHeaderBytes + len || len > kStoreMaxRecord) return state;
    if (get_u32(scratch + 12) != record_crc(scratch, len)) return state;
    state.valid = true;
    state.seq = get_u32(scratch + 4);
    state.len = len;
    return state;
  }

  // Which slot holds the current value (-1: none valid).
  int newest(StoreKey key, SlotState* a, SlotState* b) {
    *a = read_slot(key, 0);
    *b = read_slot(key, 1);
    if (a->valid && (!b->valid || newer(a->seq, b->seq))) return 0;
    if (b->valid) return 1;
    return -1;
  }

  Status load(StoreKey key, uint8_t* buf, size_t cap, size_t* len) override {
    if (len == nullptr || (buf == nullptr && cap > 0)) return Status::bad_field;
    SlotState a;
    SlotState b;
    const int slot = newest(key, &a, &b);
    if (slot < 0) return (a.present || b.present) ? Status::store_error : Status::not_found;
    // scratch holds slot b after newest(); re-read a if a won.
    const SlotState winner = slot == 0 ? read_slot(key, 0) : b;
    if (!winner.valid) return Status::store_error;
    if (winner.len > cap) return Status::buffer_too_small;
    if (winner.len > 0) std::memcpy(buf, scratch + kStoreHeaderBytes, winner.len);
    *len = winner.len;
    return Status::ok;
  }

  Status save(StoreKey key, const uint8_t* data, size_t len) override {
    if (len > kStoreMaxRecord) return Status::bad_length;
    if (data == nullptr && len > 0) return Status::bad_field;
    SlotState a;
    SlotState b;
    const int current = newest(key, &a, &b);
    const int target = current == 0 ? 1 : 0;
    const uint32_t seq = current < 0 ? 1u : (current == 0 ? a.seq : b.seq) + 1u;

    put_u32(scratch, kMagic);
    put_u32(scratch + 4, seq);
    put_u16(scratch + 8, static_cast<uint16_t>(len));
    put_u16(scratch + 10, 0);
    if (len > 0) std::memcpy(scratch + kStoreHeaderBytes, data, len);
    put_u32(scratch + 12, record_crc(scratch, len));

    char name[NVS_KEY_NAME_MAX_SIZE];
    key_name(key, target, name);
    if (SG_ESP_CHECKED(kTag, nvs_set_blob(nvs, name, scratch, kStoreHeaderBytes + len)) != ESP_OK) {
      return Status::store_error;
    }
    if (SG_ESP_CHECKED(kTag, nvs_commit(nvs)) != ESP_OK) return Status::store_error;
    return Status::ok;
  }
};

esp_err_t store_create(const StoreConfig& config, StoreHandle* ret) {
  if (ret == nullptr || config.nvs_namespace == nullptr) return ESP_ERR_INVALID_ARG;
  auto* store = new (std::nothrow) NvsStore();
  if (store == nullptr) return ESP_ERR_NO_MEM;
  const esp_err_t err = SG_ESP_CHECKED(kTag, nvs_open(config.nvs_namespace, NVS_READWRITE, &store->nvs));
  if (err != ESP_OK) {
    delete store;
    return err;
  }
  *ret = store;
  return ESP_OK;
}

esp_err_t store_delete(StoreHandle store) {
  if (store == nullptr) return ESP_ERR_INVALID_ARG;
  nvs_close(store->nvs);
  delete store;
  return ESP_OK;
}

Store& store_interface(StoreHandle store) { return *store; }

}  // namespace sg::esp
