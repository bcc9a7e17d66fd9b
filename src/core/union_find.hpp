#pragma once
// The one union-find: the identifications a sew simulates, the connected components
// of a view, the orientation constraints of a dart plan.
//
// The smaller root survives every union, so each set's root is its smallest element
// and results depend on the partition only (not on the order of the unions).
// Each element also carries a parity relative to its root, for constraints of the
// form "a and b run the same way / opposite ways"; unite(a, b) means parity 0.
#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include "topocoll/core/types.hpp"

namespace topocoll::detail {

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n), parity_(n, 0) {
    std::iota(parent_.begin(), parent_.end(), Index{0});
  }

  Index find(Index a) { return find_with_parity(a).first; }

  /// The root of a, and the parity of a relative to it.
  std::pair<Index, std::uint8_t> find_with_parity(Index a) {
    std::uint8_t p = 0;
    Index r = a;
    while (parent_[at(r)] != r) {
      p ^= parity_[at(r)];
      r = parent_[at(r)];
    }
    // Path compression, keeping each node's parity relative to the root.
    std::uint8_t q = p;
    for (Index x = a; parent_[at(x)] != r;) {
      const Index next = parent_[at(x)];
      const std::uint8_t px = parity_[at(x)];
      parent_[at(x)] = r;
      parity_[at(x)] = q;
      q ^= px;
      x = next;
    }
    return {r, p};
  }

  /// Joins the sets of a and b; false if they were one already.
  bool unite(Index a, Index b) {
    const Index ra = find(a), rb = find(b);
    if (ra == rb) return false;
    link(ra, rb, 0);
    return true;
  }

  /// Requires parity(a) xor parity(b) == p; false on a contradiction.
  bool unite_with_parity(Index a, Index b, std::uint8_t p) {
    const auto [ra, pa] = find_with_parity(a);
    const auto [rb, pb] = find_with_parity(b);
    if (ra == rb) return (pa ^ pb) == p;
    link(ra, rb, static_cast<std::uint8_t>(pa ^ pb ^ p));
    return true;
  }

 private:
  static std::size_t at(Index a) { return static_cast<std::size_t>(a); }
  void link(Index ra, Index rb, std::uint8_t parity) {
    if (ra > rb) std::swap(ra, rb);
    parent_[at(rb)] = ra;
    parity_[at(rb)] = parity;
  }

  std::vector<Index> parent_;
  std::vector<std::uint8_t> parity_;
};

}  // namespace topocoll::detail
