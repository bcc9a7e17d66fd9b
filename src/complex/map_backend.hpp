#pragma once
// The CGAL backend: a Linear_cell_complex_for_combinatorial_map<D, 3> whose cells
// of every dimension carry an attribute holding the cell's dense id.
//
// This header declares the class and the map-reading vocabulary its jobs share; the
// jobs are defined in one header each (map_build, map_snapshot, map_sew, map_edit,
// map_ids), included by exactly one translation unit per dimension
// (map_backend_2.cpp, map_backend_3.cpp): instantiating the map is what makes CGAL
// code slow to compile, so no other file includes them.
//
// Worker threads never touch the map: CGAL iterators and marks are map-wide state.
// Everything here runs on the calling thread, and the parallel layers read Views.
#include <CGAL/Linear_cell_complex_for_combinatorial_map.h>

#include <array>
#include <cstdint>
#include <tuple>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "complex/backend.hpp"
#include "complex/map_undo.hpp"
#include "core/check.hpp"
#include "core/union_find.hpp"

namespace topocoll::detail {

struct TopCellDarts;

template <int D>
struct MapItems {
  template <class Refs>
  struct Dart_wrapper {
    using Vertex = CGAL::Cell_attribute_with_point<Refs, Index>;
    using Cell = CGAL::Cell_attribute<Refs, Index>;
    using Attributes =
        std::conditional_t<D == 3, std::tuple<Vertex, Cell, Cell, Cell>, std::tuple<Vertex, Cell, Cell>>;
  };
};

template <int D>
using Lcc =
    CGAL::Linear_cell_complex_for_combinatorial_map<D, 3, CGAL::Linear_cell_complex_traits<3>, MapItems<D>>;

/// The map with the low-level writes the undo log of an edit needs (CGAL keeps them
/// protected: they can leave the map inconsistent until every saved dart is back).
template <int D>
class EditableLcc : public Lcc<D> {
 public:
  using Dart_handle = typename Lcc<D>::Dart_handle;
  using Lcc<D>::Lcc;

  void raw_link_beta(Dart_handle a, Dart_handle b, unsigned i) { this->dart_link_beta(a, b, i); }
  void raw_unlink_beta(Dart_handle a, unsigned i) { this->dart_unlink_beta(a, i); }
  template <int i>
  void raw_set_attribute(Dart_handle a, typename Lcc<D>::template Attribute_handle<i>::type h) {
    this->template basic_set_dart_attribute<i>(a, h);
  }
  void raw_set_automatic_attributes_management(bool on) { this->automatic_attributes_management = on; }
};

template <int D>
class MapBackend final : public Backend {
 public:
  using Map = EditableLcc<D>;
  using Dart = typename Map::Dart_handle;
  using Point = typename Map::Point;
  template <int i>
  using Handle = typename Map::template Attribute_handle<i>::type;

  MapBackend() = default;
  MapBackend(const MapBackend& other) : map_(other.map_) {
    index_cells();
    keep_cell_darts(other);
  }

  // map_build.hpp
  void build(const IncidenceData& in, std::span<const double> xyz);

  // map_snapshot.hpp
  std::unique_ptr<View> snapshot(std::uint64_t version) const override;
  std::unique_ptr<View> view_after_ops(std::shared_ptr<const View> old, const Renaming& renaming,
                                       std::uint64_t version, double snapshot_above) const override;

  // map_sew.hpp
  bool sew_reoriented() const override { return reoriented_; }
  void sew(std::span<const SewPair> pairs, EditSink& sink) override;

  // map_edit.hpp
  void begin_ops(EditSink& sink) override;
  void end_ops() override;
  void abort_ops() override;
  Slot cell_slot(int d, Index id) override;
  Index slot_id(int d, Slot s) const override { return cell_id(d, dart(s)); }
  bool slot_alive(Slot s) const override;
  std::pair<Slot, Slot> split_edge(Slot edge) override;
  std::pair<Slot, Slot> split_face(Slot face, Slot a, Slot b) override;
  std::pair<Slot, Slot> split_volume(Slot volume, std::span<const Slot> loop) override;
  void remove(int d, Slot cell) override;
  void contract_edge(Slot edge) override;
  std::vector<CellId> face_vertex_ids(Slot face) const override;
  std::vector<Slot> face_vertices(Slot face) override;

  // map_ids.hpp
  int dimension() const override { return D; }
  Counts counts() const override;
  std::string validate() const override;
  std::vector<std::array<Index, 5>> cell_darts() const override;
  std::unique_ptr<Backend> clone() const override { return std::make_unique<MapBackend>(*this); }
  std::size_t memory_bytes() const override;
  bool id_alive(int d, Index id) const override;
  std::array<std::vector<Index>, 4> touched_ids() const override;
  void move_ids(int d, std::span<const std::pair<Index, Index>> moves, CellId count) override;
  void set_points_of(std::span<const Index> vertices, std::span<const double> xyz) override;

  Map& map() { return map_; }
  const Map& map() const { return map_; }

 private:
  // -- The shared vocabulary: reading ids and loops off darts ----------------------

  // CGAL's const overloads hand out const handles that its own non-const calls do
  // not take; reading through a non-const reference keeps one handle type.
  Map& m() const { return const_cast<Map&>(map_); }

  Index vertex_id(Dart d) const { return m().template attribute<0>(d)->info(); }
  Index edge_id(Dart d) const { return m().template attribute<1>(d)->info(); }
  Index face_id(Dart d) const { return m().template attribute<2>(d)->info(); }
  Index volume_id(Dart d) const { return m().template attribute<D>(d)->info(); }
  Index cell_id(int d, Dart x) const {
    switch (d) {
      case 0:
        return vertex_id(x);
      case 1:
        return edge_id(x);
      case 2:
        return face_id(x);
      default:
        return volume_id(x);
    }
  }

  /// The side of d's 2-cell seen from the lower-id top cell (d itself in 2D).
  Dart canonical_side(Dart d) const {
    if constexpr (D == 3) {
      if (!m().template is_free<3>(d)) {
        const Dart o = m().template beta<3>(d);
        if (volume_id(o) < volume_id(d)) return o;
      }
    }
    return d;
  }

  /// The darts around d's 2-cell, from d.
  std::vector<Dart> loop(Dart d) const {
    std::vector<Dart> out;
    Dart x = d;
    do {
      out.push_back(x);
      x = m().template beta<1>(x);
    } while (x != d);
    return out;
  }

  /// The dart of the loop through d with the smallest edge id: a 2-cell's canonical start.
  Dart smallest_edge_dart(Dart d) const {
    Dart best = d, x = d;
    do {
      if (edge_id(x) < edge_id(best)) best = x;
      x = m().template beta<1>(x);
    } while (x != d);
    return best;
  }

  /// The i-attribute of each cell id, kept up to date by every change (the id
  /// table: no walk over the map to find a cell).
  template <int i>
  std::vector<Handle<i>>& cells() {
    return std::get<i>(cells_);
  }
  template <int i>
  const std::vector<Handle<i>>& cells() const {
    return std::get<i>(cells_);
  }
  /// Calls f(std::integral_constant<int, i>) for every cell dimension i = 0..D.
  template <class F>
  static void for_each_dim(F&& f) {
    [&]<int... i>(std::integer_sequence<int, i...>) {
      (f(std::integral_constant<int, i>{}), ...);
    }(std::make_integer_sequence<int, D + 1>{});
  }
  /// f(std::integral_constant<int, d>) for a dimension known at run time (0..D).
  template <class F>
  static decltype(auto) on_dim(int d, F&& f) {
    switch (d) {
      case 0:
        return f(std::integral_constant<int, 0>{});
      case 1:
        return f(std::integral_constant<int, 1>{});
      case 2:
        return f(std::integral_constant<int, 2>{});
      default:
        return f(std::integral_constant<int, D>{});
    }
  }
  Dart dart_of_cell(int d, Index id) const {
    return on_dim(d, [&](auto i) { return cells<i>()[static_cast<std::size_t>(id)]->dart(); });
  }
  template <int i>
  bool cell_alive(Index id) const {
    const auto& table = cells<i>();
    if (id < 0 || static_cast<std::size_t>(id) >= table.size()) return false;
    const Handle<i> h = table[static_cast<std::size_t>(id)];
    return m().template is_attribute_used<i>(h) && h->info() == id;
  }
  /// A cell made during an edit: its attribute takes the next id of its dimension.
  template <int i>
  void register_cell(Handle<i> h) {
    TC_REQUIRE(
        static_cast<std::size_t>(h->info()) == cells<i>().size(), std::logic_error,
        "internal error: a new " << i << "-cell got id " << h->info() << ", expected " << cells<i>().size());
    cells<i>().push_back(h);
    undo_.template created_attribute<i>(h);
  }
  /// Builds the id table from the attributes (after a build or a copy).
  void index_cells();
  /// After a copy: gives every cell the copy of the dart it has in `other`. CGAL's
  /// copy gives each cell the first of its darts that a hash map keyed by addresses
  /// yields, and edits start from a cell's dart: without this, a copy (and a copy of
  /// it) edits differently from the original, by the memory layout.
  void keep_cell_darts(const MapBackend& other);

  /// One dart of each i-cell, by id.
  template <int i>
  std::vector<Dart> darts_by_id(CellId count) const {
    std::vector<Dart> out(static_cast<std::size_t>(count), Map::null_handle);
    const auto& table = cells<i>();
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = table[k]->dart();
    return out;
  }

  template <int i>
  std::vector<Dart> darts_of(Dart x) {
    std::vector<Dart> out;
    for (auto it = map_.template darts_of_cell<i>(x).begin(); it != map_.template darts_of_cell<i>(x).end();
         ++it)
      out.push_back(it);
    return out;
  }

  // -- map_build.hpp -------------------------------------------------------------
  struct CellHandles;
  struct FirstSides;
  template <int i>
  std::vector<Handle<i>> create_cells(CellId count);
  void create_darts(const TopCellDarts& t, const CellHandles& cells, std::vector<Dart>& local);
  void link_3_cell(const TopCellDarts& t, const std::vector<Dart>& local, FirstSides& first);
  void link_2_cell(const TopCellDarts& t, const std::vector<Dart>& local, FirstSides& first);
  std::vector<Handle<0>> create_vertices(CellId count, std::span<const double> xyz);
  template <int i>
  void check_one_orbit_per_cell();

  // -- map_snapshot.hpp ----------------------------------------------------------
  struct OpsDerivation;
  void snapshot_edges(const std::vector<Dart>& edge_darts, Csr& edges) const;
  void snapshot_loops(const std::vector<Dart>& face_darts, Csr& loops, Csr& loop_vertices) const;
  void snapshot_volumes(const std::vector<Dart>& face_darts, CellId volumes, Csr& vols,
                        std::vector<std::int8_t>& sign) const;
  struct OpsRows;
  bool read_dirty_rows(int d, const std::vector<Index>& ids, OpsRows& out) const;
  using Replacement = BlockedRows<Index>::Replacement;
  std::vector<Replacement> changed_cofaces(const OpsDerivation& from, int d,
                                           const std::vector<Replacement>& up) const;
  bool read_volume_row(Dart x, std::vector<std::pair<Index, std::int8_t>>& row,
                       std::vector<Dart>& seen) const;

  // -- map_sew.hpp ---------------------------------------------------------------
  struct SewPairCheck;
  template <int i>
  Dart find_dart(Index id);
  bool connected(Dart from, Dart to) const;
  std::pair<Dart, Dart> plan_sew_pair(const SewPairCheck& c, std::vector<std::uint8_t>& used,
                                      UnionFind& vertices, UnionFind& edges);
  void pair_2_cell_darts(const SewPairCheck& c, Dart da, Dart db, std::vector<Dart>& xs,
                         std::vector<Dart>& ys) const;
  void pair_edge_darts(const SewPairCheck& c, Dart da, Dart& db, std::vector<Dart>& xs,
                       std::vector<Dart>& ys);
  void simulate_identification(const SewPairCheck& c, const std::vector<Dart>& xs,
                               const std::vector<Dart>& ys, UnionFind& vertices, UnionFind& edges) const;
  void install_merge_hooks(EditSink& sink);
  void remove_merge_hooks();

  // -- map_edit.hpp --------------------------------------------------------------
  template <int i>
  void touch(Dart x);
  /// Ends a batch: the touched darts' mark, the hooks, the slots.
  void release_ops();
  Dart dart(Slot s) const {
    TC_REQUIRE(slot_alive(s), TopologyError,
               "Complex::edit: a cell handle that an earlier operation removed");
    return slots_[static_cast<std::size_t>(s)];
  }
  Slot keep(Dart d);
  bool removable(int d, Dart x);
  template <int i>
  void remove_cell_at(Dart x);
  void name_new_cells(Dart d);
  void kill_slots_of(const std::vector<Dart>& going);
  void install_split_hooks(EditSink& sink);
  void remove_split_hooks();

  // -- map_ids.hpp ---------------------------------------------------------------
  template <int i>
  void index_cells_of();
  template <int i>
  void check_ids(CellId count, std::string& problem) const;
  template <int i>
  void check_references(std::string& problem) const;
  template <int i>
  void move_ids_of(std::span<const std::pair<Index, Index>> moves, CellId count);

  Map map_;
  std::conditional_t<D == 3,
                     std::tuple<std::vector<Handle<0>>, std::vector<Handle<1>>, std::vector<Handle<2>>,
                                std::vector<Handle<D>>>,
                     std::tuple<std::vector<Handle<0>>, std::vector<Handle<1>>, std::vector<Handle<2>>>>
      cells_;
  MapUndoLog<Map, D> undo_;
  EditSink* sink_ = nullptr;
  Counts counts_before_ops_{};
  bool reoriented_ = false;
  std::vector<Dart> touched_;  // darts of the cells the local operations changed (and of their other sides)
  typename Map::size_type touched_mark_ = 0;
  std::vector<Dart> slots_;
  std::unordered_map<const void*, Slot> slot_of_dart_;  // the slot of each dart, by its address
};

}  // namespace topocoll::detail
