// Capacities and compile-time facts of the firmware core, in one place.
//
// Values that the schema defines are taken from the generated codec so that
// the wire and the core can never disagree; the rest are the core's own.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sg/capacity.hpp"
#include "sg/proto/messages.hpp"

namespace sg {

inline constexpr size_t kMaxModules = proto::kMaxModules;
inline constexpr size_t kMaxNodes = proto::kMaxNodes;
/// Edges this build holds: the protocol's maximum, or less on a small chip.
inline constexpr size_t kMaxEdges = capacity::kActive.max_edges;
inline constexpr uint16_t kTop = proto::kTop;
inline constexpr size_t kMaxCandidates = proto::kMaxCandidates;
inline constexpr size_t kKeyBytes = proto::kKeyBytes;
inline constexpr uint8_t kCoordinatorId = proto::kCoordinatorId;
inline constexpr uint8_t kBroadcastId = proto::kBroadcastId;

/// NACK detail meaning "no particular item".
inline constexpr uint16_t kNoDetail = 0xFFFF;

/// Number of counters in the stats reply: the schema counts the `stat` enum.
inline constexpr size_t kStatCount = proto::kStatCount;

/// Graph-table blob layout ([blob.graph_table] in the schema).
inline constexpr size_t kTableHeaderBytes = proto::GraphTableHeader::kSize;
inline constexpr size_t kTableEdgeBytes = proto::GraphTableEdge::kSize;
/// Largest blob this device accepts: full header, 128 bases, kMaxEdges edges.
inline constexpr size_t kMaxTableBlob = kTableHeaderBytes + 2 * kMaxNodes + kTableEdgeBytes * kMaxEdges;

}  // namespace sg
