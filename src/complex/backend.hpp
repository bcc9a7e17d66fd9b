#pragma once
// The topology store behind a Complex. Two kinds: a CGAL combinatorial map
// (dimension 2 or 3) and a plain graph (dimension 1, which a CGAL 1-map cannot hold:
// it has no dart for the last vertex of an open sequence).
//
// Every cell carries its dense id. During a topology edit the backend reports what
// happens to cells (splits, merges) to an EditSink, which keeps the values in step;
// afterwards Complex moves the last ids into the freed ones (move_ids) so that ids
// are dense again at the cost of the cells that changed.
#include <array>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "topocoll/complex/incidence.hpp"
#include "topocoll/core/renaming.hpp"
#include "topocoll/view/view.hpp"

namespace topocoll {
struct SewPair;
}

namespace topocoll::detail {

class EditSink {
 public:
  virtual ~EditSink() = default;
  /// A cell was split off `source`; returns the provisional id of the new cell.
  virtual Index split(int d, Index source) = 0;
  /// A cell was created from nothing; returns its provisional id.
  virtual Index create(int d) = 0;
  /// Cell `absorbed` was merged into `survivor` (and will disappear).
  virtual void merge(int d, Index survivor, Index absorbed) = 0;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual int dimension() const = 0;
  virtual Counts counts() const = 0;
  /// A flat snapshot of the incidence in canonical order (see View).
  virtual std::unique_ptr<View> snapshot(std::uint64_t version) const = 0;
  /// Empty if valid, else why not.
  virtual std::string validate() const = 0;
  /// For white-box tests: where each cell's own dart (the one its attribute names)
  /// sits, as ids, so that two backends with the same cells can be compared.
  virtual std::vector<std::array<Index, 5>> cell_darts() const { return {}; }
  virtual std::unique_ptr<Backend> clone() const = 0;
  virtual std::size_t memory_bytes() const = 0;

  /// See Complex::sew. Ids refer to the complex before the batch. Checks every
  /// precondition of the whole batch before changing anything.
  virtual void sew(std::span<const SewPair> pairs, EditSink& sink) = 0;
  /// Whether the last sew turned a connected component over (2D, joining two).
  virtual bool sew_reoriented() const { return false; }
  // -- Local operations (Complex::edit) ------------------------------------------
  // A slot names a dart kept for the edit; it stands for the cell of each dimension
  // that contains the dart. Slots of cells that an operation removes are dead.
  using Slot = std::int64_t;
  /// Starts a batch of operations reporting to `sink`; ends with end_ops().
  virtual void begin_ops(EditSink& sink);
  virtual void end_ops();
  /// The view after the last local operations (begin_ops .. end_ops, then
  /// move_ids), derived from `old`, the view before them: the rows the operations
  /// changed are read from the map, every other block of rows is shared with `old`.
  /// Null where the backend cannot (the caller then snapshots). An edit that changed
  /// more than `snapshot_above` of all rows is snapshot instead: one pass over the
  /// map then costs less than the sets of changed rows.
  /// When `old` is its last reference, the new view takes its blocks instead of
  /// sharing them (`old` is gutted: it has no other reader).
  virtual std::unique_ptr<View> view_after_ops(std::shared_ptr<const View> old, const Renaming& renaming,
                                               std::uint64_t version, double snapshot_above = 0.25) const;
  /// A slot for cell (d, id) of the complex as it was when the batch began.
  virtual Slot cell_slot(int d, Index id);
  /// The (provisional) id of the d-cell containing the slot's dart.
  virtual Index slot_id(int d, Slot s) const;
  /// False once the operations removed every dart the slot could name.
  virtual bool slot_alive(Slot s) const;
  virtual std::vector<CellId> face_vertex_ids(Slot face) const;
  /// Inserts a vertex in the edge: returns (the new vertex, the edge's new half).
  virtual std::pair<Slot, Slot> split_edge(Slot edge);
  /// Inserts an edge from vertex a to vertex b across the 2-cell (both on its
  /// boundary, not adjacent): returns (the new edge, the 2-cell's new part).
  virtual std::pair<Slot, Slot> split_face(Slot face, Slot a, Slot b);
  /// Inserts a 2-cell into the 3-cell along the closed path of its edges through
  /// `loop` (vertices, consecutive ones joined by an edge of the 3-cell): returns
  /// (the new 2-cell, the 3-cell's new part).
  virtual std::pair<Slot, Slot> split_volume(Slot volume, std::span<const Slot> loop);
  /// Removes a d-cell (CGAL's remove_cell: a D-cell always; a lower cell where at
  /// most two (d+1)-cells meet, which then merge).
  virtual void remove(int d, Slot cell);
  /// Contracts an edge: its two vertices become one.
  virtual void contract_edge(Slot edge);
  /// The vertices around a 2-cell, in its loop order from the slot's dart.
  virtual std::vector<Slot> face_vertices(Slot face);

  /// Puts the map back as it was at begin_ops (the operations so far undone), then
  /// ends the batch. Costs what the operations touched.
  virtual void abort_ops();

  // -- Ids after a change (Complex compacts them: see Complex::edit) -----------------
  /// Whether (provisional) id `id` of dimension d names a cell after the operations.
  virtual bool id_alive(int d, Index id) const = 0;
  /// The ids of the cells the last local operations touched, as they were: with
  /// the new and merged cells, the only ones an edit can have removed.
  virtual std::array<std::vector<Index>, 4> touched_ids() const { return {}; }
  /// Gives each cell `from` of dimension d the id `to` (one no cell holds), after
  /// which the d-cells hold the ids 0..count-1.
  virtual void move_ids(int d, std::span<const std::pair<Index, Index>> moves, CellId count) = 0;
  /// Sets the embedding of the listed vertices (xyz: 3 per listed vertex).
  virtual void set_points_of(std::span<const Index> vertices, std::span<const double> xyz);
};

std::unique_ptr<Backend> make_graph_backend(const IncidenceData& incidence);
std::unique_ptr<Backend> make_map_backend_2(const IncidenceData& incidence, std::span<const double> xyz);
std::unique_ptr<Backend> make_map_backend_3(const IncidenceData& incidence, std::span<const double> xyz);

}  // namespace topocoll::detail
