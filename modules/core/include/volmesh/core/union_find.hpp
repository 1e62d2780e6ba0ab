// Disjoint sets over the indices 0..n-1 whose root is always the smallest index of its set: visiting the
// indices in order, an index is its set's root exactly when it is the first of the set seen, which numbers
// the sets by their first member (scan order, for the run-length components and the sparse oracle's
// boundary voxels).
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

namespace volmesh {

class SmallestRootSets {
 public:
  explicit SmallestRootSets(std::size_t n) : parent_(n) {
    for (std::size_t i = 0; i < n; ++i) parent_[i] = static_cast<std::uint32_t>(i);
  }
  // The root of i's set (its smallest index); compresses the path walked.
  std::uint32_t root(std::uint32_t i) {
    std::uint32_t r = i;
    while (parent_[r] != r) r = parent_[r];
    while (parent_[i] != r) i = std::exchange(parent_[i], r);
    return r;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = root(a);
    b = root(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::uint32_t> parent_;
};

}  // namespace volmesh
