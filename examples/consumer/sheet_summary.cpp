// The README's C++ sample: build the flagship sheet, query it, close it into a
// tube, save it. Linked against an installed topocoll via find_package.
#include <topocoll/topocoll.hpp>

#include <iostream>

int main(int argc, char** argv) {
  using namespace topocoll;
  Complex s = sheet(20, 2);  // 20 x 2 cubes: x folds, y is the tube axis
  std::cout << "counts " << s.count(0) << " " << s.count(1) << " " << s.count(2) << " " << s.count(3) << "\n";
  std::cout << "diagonals " << face_diagonals(*s.view()).ends.size() << "\n";
  std::cout << "2-neighbours of volume 0:";
  for (Index v : s.neighbors(3, 0, 2)) std::cout << " " << v;
  s.values().table(3).add("state", FieldType::symbol());  // one symbol per cube
  Complex tube = closed_ring_of_cubes(20, 2);
  const auto b = tube.betti();
  std::cout << "\ntube betti " << b[0] << " " << b[1] << " " << b[2] << " " << b[3] << "\n";
  save(tube, argc > 1 ? argv[1] : "tube.h5");
  return s.is_valid() && tube.is_valid() ? 0 : 1;
}
