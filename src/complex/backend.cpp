#include "complex/backend.hpp"

#include "core/check.hpp"

namespace topocoll::detail {

namespace {
[[noreturn]] void unsupported(const char* what) {
  TC_FAIL(TopologyError,
          "Complex::edit: " << what << " needs a combinatorial map (a complex of dimension 2 or 3)");
}
}  // namespace

void Backend::begin_ops(EditSink&) {
  unsupported("local operations");
}
std::unique_ptr<View> Backend::view_after_ops(std::shared_ptr<const View>, const Renaming&, std::uint64_t,
                                              double) const {
  return nullptr;
}
void Backend::end_ops() {}
void Backend::abort_ops() {}
void Backend::set_points_of(std::span<const Index>, std::span<const double>) {}
Backend::Slot Backend::cell_slot(int, Index) {
  unsupported("local operations");
}
Index Backend::slot_id(int, Slot) const {
  unsupported("local operations");
}
bool Backend::slot_alive(Slot) const {
  unsupported("local operations");
}
std::vector<CellId> Backend::face_vertex_ids(Slot) const {
  unsupported("local operations");
}
std::pair<Backend::Slot, Backend::Slot> Backend::split_edge(Slot) {
  unsupported("split_edge");
}
std::pair<Backend::Slot, Backend::Slot> Backend::split_face(Slot, Slot, Slot) {
  unsupported("split_face");
}
std::pair<Backend::Slot, Backend::Slot> Backend::split_volume(Slot, std::span<const Slot>) {
  unsupported("split_volume");
}
void Backend::remove(int, Slot) {
  unsupported("remove");
}
void Backend::contract_edge(Slot) {
  unsupported("contract_edge");
}
std::vector<Backend::Slot> Backend::face_vertices(Slot) {
  unsupported("face_vertices");
}

}  // namespace topocoll::detail
