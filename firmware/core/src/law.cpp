// The per-tick law. The inner loop is two multiply-adds per edge over rows
// sorted by destination; nothing in it branches on data.
#include "sg/law.hpp"

#include "sg/fast_math.hpp"

namespace sg {

uint16_t to_comparator(float value, uint16_t base) {
  if (!is_finite(value)) return base > kTop ? kTop : base;
  if (!(value > 0.0f)) return 0;
  if (value >= static_cast<float>(kTop)) return kTop;
  return static_cast<uint16_t>(value + 0.5f);
}

void compute_law(const GraphTable& table, const PhaseVectors& phase, const ExtraEdge* extra, size_t extra_count,
                 const uint8_t* hold_base, uint16_t* cmp_out) {
  const size_t nodes = table.nodes();
  const uint16_t* row = table.row_begin();
  const uint8_t* src = table.src();
  const float* w = table.weight();
  const float* sv = phase.sin_v;
  const float* cv = phase.cos_v;
  float acc_s[kMaxNodes];
  float acc_c[kMaxNodes];
  for (size_t i = 0; i < nodes; ++i) {
    const RowSums r = row_sums(src, w, row[i], row[i + 1], sv, cv);
    acc_s[i] = r.a;
    acc_c[i] = r.b;
  }
  // Learned links come after the table's edges, in their own fixed order.
  for (size_t k = 0; k < extra_count; ++k) {
    const ExtraEdge& x = extra[k];
    if (x.src >= nodes || x.dst >= nodes) continue;
    acc_s[x.dst] += x.weight * sv[x.src];
    acc_c[x.dst] += x.weight * cv[x.src];
  }
  for (size_t i = 0; i < nodes; ++i) {
    const uint16_t base = table.base(i);
    if (hold_base != nullptr && hold_base[i] != 0) {
      cmp_out[i] = base;
      continue;
    }
    cmp_out[i] = row_comparator(base, sv[i], cv[i], RowSums{acc_s[i], acc_c[i]});
  }
}

}  // namespace sg
