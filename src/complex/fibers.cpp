#include "topocoll/complex/fibers.hpp"

namespace topocoll {

Fibers face_diagonals(const View& view) {
  Fibers out;
  if (view.dimension() < 2) return out;
  const Csr& loops = view.loops();
  for (std::size_t f = 0; f < loops.rows(); ++f) {
    auto v = loops.row(f);
    if (v.size() != 4) continue;
    out.ends.push_back({v[0], v[2]});
    out.ends.push_back({v[1], v[3]});
    out.face.push_back(static_cast<Index>(f));
    out.face.push_back(static_cast<Index>(f));
  }
  return out;
}

}  // namespace topocoll
