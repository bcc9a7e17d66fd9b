#include <topocoll/topocoll.hpp>

#include <iostream>

int main(int argc, char** argv) {
  using namespace topocoll;
  Complex s = sheet(20, 2);  // 20 x 2 cubes: x folds, y is the tube axis
  const Counts n = s.counts();
  std::cout << "counts " << n[0] << " " << n[1] << " " << n[2] << " " << n[3] << "\n";
  std::cout << "diagonals " << face_diagonals(*s.view()).ends.size() << "\n";
  for (Index v : s.neighbors(3, 0, 2)) std::cout << "volume 0 shares a face with " << v << "\n";
  s.fields(3).add("state", FieldType::symbol(), false);  // a symbol per cube
  s.values().set(3, 0, "state", s.values().symbols().intern("token"));
  Complex tube = closed_ring_of_cubes(20, 2);  // the sheet closed by sewing
  const auto b = tube.betti();
  std::cout << "tube betti " << b[0] << " " << b[1] << " " << b[2] << " " << b[3] << "\n";
  save(tube, argc > 1 ? argv[1] : "tube.h5");  // HDF5, docs/format.md
  return s.is_valid() && tube.is_valid() ? 0 : 1;
}
