#pragma once
/// FNV-1a, 64 bits: the checksum of checkpoint files and the MDP fingerprint of run configs.
/// Not cryptographic; it catches corruption and mismatched configs, not tampering.

#include <cstddef>
#include <cstdint>

namespace buckrl::util {

/// The FNV-1a 64-bit hash of `n` bytes at `data`. O(n), no allocation, thread-safe.
inline std::uint64_t fnv1a64(const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::uint64_t h = 14695981039346656037ULL;  // offset basis
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ULL;  // FNV prime
  }
  return h;
}

}  // namespace buckrl::util
