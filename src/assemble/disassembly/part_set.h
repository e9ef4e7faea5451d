#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace assemble::disassembly {

/// A set of part indices (at most 64 parts), the state of the disassembly search: the parts still
/// present.
using PartSet = std::uint64_t;
inline constexpr std::size_t kMaxParts = 64;

inline PartSet Bit(std::size_t part) { return PartSet{1} << part; }
inline bool Contains(PartSet set, std::size_t part) { return (set >> part) & 1u; }
inline int Count(PartSet set) { return std::popcount(set); }
inline bool IsSubset(PartSet a, PartSet b) { return (a & ~b) == 0; }  ///< a ⊆ b
inline PartSet FullSet(std::size_t n) { return n >= 64 ? ~PartSet{0} : (PartSet{1} << n) - 1; }
inline std::vector<std::size_t> Members(PartSet set) {
  std::vector<std::size_t> members;
  for (std::size_t i = 0; set != 0; ++i, set >>= 1) {
    if (set & 1u) members.push_back(i);
  }
  return members;
}

}  // namespace assemble::disassembly
