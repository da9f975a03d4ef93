// Hash of an integer 3D cell index, shared by the voxel grid and the outlier
// removal's neighbour grid (open addressing with a power-of-two mask).
#pragma once

#include <cstdint>

namespace robobim {
namespace filtering {

inline std::uint64_t hashTriple(std::int64_t x, std::int64_t y, std::int64_t z) {
  std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull;
  h ^= static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full;
  h ^= static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ull;
  h ^= h >> 31;
  h *= 0xD6E8FEB86659FD93ull;
  return h ^ (h >> 32);
}

}  // namespace filtering
}  // namespace robobim
