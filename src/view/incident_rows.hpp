#pragma once
// One row of View::incident(from, to), read from the view's blocks of rows. The view
// composes the whole relation on the first call for a pair of dimensions, for every
// cell, and a new view after an edit starts with none: a reader that looks at a few
// cells (a patch tried on a region, the boundary of a complex) reads their rows alone.
#include <algorithm>
#include <vector>

#include "topocoll/view/view.hpp"

namespace topocoll::detail {

/// Fills `out` with the to-cells incident to from-cell `cell`, distinct and sorted:
/// the row View::incident(from, to) holds. `scratch` is working space, reused.
inline void incident_row(const View& view, int from, int to, std::size_t cell, std::vector<Index>& out,
                         std::vector<Index>& scratch) {
  out.assign(1, static_cast<Index>(cell));
  const int step = to < from ? -1 : 1;
  for (int d = from; d != to; d += step) {
    scratch.clear();
    for (Index x : out) {
      const auto row = step < 0 ? view.faces_of(d, static_cast<std::size_t>(x))
                                : view.cofaces_of(d, static_cast<std::size_t>(x));
      scratch.insert(scratch.end(), row.begin(), row.end());
    }
    std::sort(scratch.begin(), scratch.end());
    scratch.erase(std::unique(scratch.begin(), scratch.end()), scratch.end());
    out.swap(scratch);
  }
}

}  // namespace topocoll::detail
