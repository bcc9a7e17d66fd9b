#pragma once
// topocoll::Complex — a topological collection: a cellular complex (a CGAL Linear
// Cell Complex over a combinatorial map, dimension 2 or 3; a plain graph for
// dimension 1) whose cells carry values (typed structure-of-arrays fields).
//
// Cell ids are dense per dimension (0..count(d)-1). A topology change keeps them
// dense at the cost of what it changed: new cells take the next ids, and the ids a
// change frees (removed cells, cells merged into others) are filled by moving the
// cells with the highest ids into them. Every other cell keeps its id. Each change
// returns a Renaming listing only the ids that changed (see docs/complex.md).
// Queries read a flat View that is derived again after a topology change. No CGAL
// header is part of this interface.
//
// Costs below: "the size of the complex" is its cells, their darts (a cell's darts
// are its vertex uses on the top cells around it) and its value rows.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "topocoll/complex/incidence.hpp"
#include "topocoll/core/error.hpp"
#include "topocoll/core/renaming.hpp"
#include "topocoll/core/types.hpp"
#include "topocoll/values/values.hpp"
#include "topocoll/view/view.hpp"

namespace topocoll {

namespace detail {
class Backend;
class CellHandles;
class EditTracker;
struct ComplexAccess;
}  // namespace detail

/// Two boundary (D-1)-cells to identify, vertex_a of a with vertex_b of b.
struct SewPair {
  CellId a = 0, b = 0, vertex_a = 0, vertex_b = 0;
};

/// A name for a cell that outlives topology changes (Complex::handle): it follows
/// its cell when an edit moves it to another id, and stops naming anything once the
/// cell is gone (Complex::id_of then raises IndexError). Handles of one complex are
/// valid in its copies too.
struct CellHandle {
  int dim = 0;
  std::uint64_t key = 0;
  /// The cell's id when the handle was taken, for messages.
  CellId taken_as = -1;
  friend bool operator==(const CellHandle& a, const CellHandle& b) {
    return a.dim == b.dim && a.key == b.key;
  }
};

/// A cell during an edit (see Complex::edit), valid until the edit ends.
struct EditCell {
  int dim = -1;
  std::int64_t slot = -1;
};

/// The local operations of an edit. Cells are named by EditCells: those of the
/// complex as it was when the edit began (cell()), and those operations return.
/// During the edit a cell's values are at row id(cell) of its dimension (new cells
/// have appended rows, initialised by the split policies or absent); ids are made
/// dense again when the edit ends (the Renaming edit() returns maps id(cell) of
/// new cells to their final ids too).
///
/// Cost: each operation costs the darts of the cells it changes (split_volume: the
/// darts of the 3-cell times the loop length), not the size of the complex; what
/// the whole edit costs is at Complex::edit.
class Editor {
 public:
  EditCell cell(int d, CellId id);
  /// Cells of every dimension the complex holds now, in the middle of the edit.
  CellId total_cells() const;
  CellId id(EditCell c) const;
  /// False once the cell was removed (or, for a vertex named through a dart of a
  /// contracted edge, merged away).
  bool alive(EditCell c) const;
  /// Inserts a vertex in the edge; returns it (and the edge's new half).
  EditCell split_edge(EditCell edge, EditCell* new_edge = nullptr);
  /// Inserts an edge from vertex a to vertex b across the 2-cell (both on its
  /// boundary, not adjacent); returns it (and the 2-cell's new part).
  EditCell split_face(EditCell face, EditCell a, EditCell b, EditCell* new_face = nullptr);
  /// Inserts a 2-cell into the 3-cell along the loop of its edges through the
  /// vertices `loop`; returns it (and the 3-cell's new part).
  EditCell split_volume(EditCell volume, std::span<const EditCell> loop, EditCell* new_volume = nullptr);
  /// Removes the cell (a top cell always; a lower cell where at most two cells of
  /// the next dimension meet, which then merge; a (D-1)-cell only between two
  /// D-cells: on the boundary it would leave its D-cell open).
  void remove(EditCell c);
  /// Contracts an edge: its two vertices become one (values merged by policy).
  void contract(EditCell edge);
  /// The vertices around a 2-cell, in loop order.
  std::vector<EditCell> vertices_of(EditCell face);
  /// Their ids (rows during the edit), without taking handles.
  std::vector<CellId> vertex_ids_of(EditCell face) const;
  Values& values() { return values_; }

 private:
  friend class Complex;
  Editor(detail::Backend& backend, Values& values) : backend_(backend), values_(values) {}
  EditCell checked(EditCell c, int dim, const char* what) const;
  detail::Backend& backend_;
  Values& values_;
};

/// Connected components: a label per vertex (0..count-1, numbered by smallest vertex).
struct Components {
  CellId count = 0;
  std::vector<Index> vertex_label;
};

class Complex {
 public:
  /// Builds a complex from its incidence (see IncidenceData) and vertex positions:
  /// `positions` is vertices x embedding_dim, row-major, stored as the float64
  /// fields px, py (, pz) of dimension 0. embedding_dim may be 0 (no positions).
  /// Throws ValueError/TopologyError naming the offending cell.
  /// Cost: O(darts + cells) time (a union-find orients the top cells, then darts are
  /// created and linked top cell by top cell); no per-dart table beyond the map.
  static Complex from_incidence(const IncidenceData& incidence, std::span<const double> positions,
                                int embedding_dim);

  Complex(Complex&&) noexcept;
  Complex& operator=(Complex&&) noexcept;
  ~Complex();
  /// Copies are explicit: a complex can hold gigabytes.
  Complex(const Complex&) = delete;
  Complex& operator=(const Complex&) = delete;
  /// Cost: O(size of the complex): the map and every value column are copied.
  Complex copy() const;

  int dimension() const;
  /// Number of position fields (px, py, pz) the builders gave the vertices.
  int embedding_dimension() const { return embedding_dim_; }
  CellId count(int d) const;
  Counts counts() const;

  // -- Cells named across edits -------------------------------------------------
  /// A handle on cell (d, c) (IndexError when out of range). Ids are positions,
  /// renamed by edits; a handle is the name to keep. Cost: O(1) expected; the
  /// complex then lists the cell, and every edit that changes its id updates it.
  CellHandle handle(int d, CellId c) const;
  /// The id of the handle's cell now. IndexError, naming the handle, once an edit
  /// removed the cell or merged it into another (the Renaming of that edit says
  /// which), or for a handle of another complex. Cost: O(1) expected.
  CellId id_of(const CellHandle& h) const;
  /// False where id_of would raise.
  bool alive(const CellHandle& h) const;

  // -- Incidence queries (ids are checked; IndexError when out of range) --------
  // Each reads the current View: O(1) per call once it exists, but the first query
  // after a topology change may build it (see view()).
  /// The (d-1)-cells on the boundary of cell (d, c), in the View's canonical order.
  std::span<const Index> faces(int d, CellId c) const;
  /// The (d+1)-cells that have (d, c) as a face.
  std::span<const Index> cofaces(int d, CellId c) const;
  /// The cells of dimension `target` incident to (d, c), sorted. The first call for
  /// a pair (d, target) builds that relation for every cell (View::incident).
  std::span<const Index> incident(int d, CellId c, int target) const;
  /// The p-neighbours of the n-cell c (see View::neighbors). The first call for a
  /// pair (n, p) builds the relation for every n-cell (View::neighbors).
  std::span<const Index> neighbors(int n, CellId c, int p) const;
  /// The d-cells on the boundary of the complex: the (D-1)-cells with a single
  /// D-cell side, the cells on their boundary, and (d = D) the D-cells that have one.
  /// Cost: O(cells) per call (not cached).
  std::vector<CellId> boundary(int d) const;
  /// Cost: O(vertices + edges) per call (a union-find over the 1-skeleton; not cached).
  Components components() const;
  /// Cost: O(1) once the view exists.
  CellId euler_characteristic() const;
  /// Betti numbers over GF(2), b_0..b_D, from the ranks of the boundary matrices.
  /// Cost per call (not cached): near-linear for the ranks of the edges and the top
  /// cells (union-find); the middle ranks (3D: 2-cells onto edges) come from sparse
  /// column reduction, whose fill-in makes it superlinear in the worst case,
  /// O(F^2 E) for F 2-cells and E edges.
  std::vector<CellId> betti() const;

  /// Checks the map (CGAL's is_valid), the attributes of every dart and the
  /// density of the ids. Cost: O(darts + cells), a full walk of the map.
  bool is_valid() const;
  /// Why the complex is invalid, or an empty string.
  std::string validation_report() const;

  /// The current snapshot; shared so that readers keep it alive across edits.
  /// Cost: O(1) while the topology is unchanged (the view is cached). After a
  /// change it is rebuilt once, on the first call: O(darts + cells) walking the map;
  /// after a sew or an edit that found a view in place, it was already derived from
  /// the old one there (O(cells) array work, no walk over the darts).
  std::shared_ptr<const View> view() const;
  /// Incremented by every topology change.
  std::uint64_t topology_version() const { return topology_version_; }

  Values& values() { return values_; }
  const Values& values() const { return values_; }
  FieldTable& fields(int d) { return values_.table(d); }
  const FieldTable& fields(int d) const { return values_.table(d); }
  Column& field(int d, std::string_view name) { return values_.table(d).get(name); }
  const Column& field(int d, std::string_view name) const { return values_.table(d).get(name); }

  // -- Topology edits ------------------------------------------------------------
  /// Identifies two boundary (D-1)-cells (faces in 3D, edges in 2D, vertices in 1D),
  /// pairing vertex_a of a with vertex_b of b; the other vertices follow around the
  /// two cells in opposite turning directions, as the orientation requires. Merged
  /// cells combine their values by the merge policies; the absorbed cells' ids are
  /// freed (and filled by the last cells, see above).
  /// Throws TopologyError, with the complex unchanged, if a cell is not on the
  /// boundary, the two differ in size, the pairing would fold an edge onto another
  /// edge of the same cells, or it would make the complex non-orientable.
  /// Cost: O(pairs x k^2) for k-edge cells (the checks and the fold check) plus the
  /// merged cells' rows; a view held by the complex is derived again by renaming,
  /// O(cells) array work. A 2D pair that turns a component over also walks that
  /// component's darts. (A 1-complex's sew walks its edges.)
  void sew(CellId a, CellId b, CellId vertex_a, CellId vertex_b);
  /// Several sews as one edit: all ids refer to the complex before the batch, and
  /// the whole batch is checked before anything changes. Returns the ids that
  /// changed (merged cells: their survivor's id).
  Renaming sew(std::span<const SewPair> pairs);

  /// Local operations (splits, removals, contractions) made as one edit: `body`
  /// calls the Editor's operations; ids are made dense once at the end. If `body`
  /// or an operation throws, the complex and its values are left as they were
  /// (an undo log, not a copy: each operation first saves the cells around the one
  /// it changes). Returns the ids that changed, Editor::id of new cells included.
  /// Cost: what the operations touch (the cells around each changed cell, their
  /// darts and value rows), not the size of the complex. A view held by the complex
  /// is derived again: the touched rows re-read from the map, the others renamed,
  /// O(cells) array work (no walk over the darts).
  Renaming edit(const std::function<void(Editor&)>& body);

  /// Writes the position fields into the map's vertex points (the map embedding),
  /// for code that uses CGAL geometry on the map directly (edits keep the points of
  /// the vertices they change in step). Cost: O(vertices).
  void sync_map_points();

  /// The lock of callers that share this complex between threads. A complex is not
  /// thread-safe (a View snapshot is, for reading) and its methods do not take this
  /// lock: callers that share one take it around each call, as the Python binding
  /// does for every call that reads or writes a complex. A moved complex gets a new lock.
  std::mutex& caller_mutex() const { return caller_mutex_; }

  /// Bytes held by the map and the values (not counting the view cache).
  /// Cost: O(dimensions + fields), from the capacities.
  std::size_t memory_bytes() const;

 private:
  // The backend is the library's own (detail::ComplexAccess, in src/complex/).
  friend struct detail::ComplexAccess;
  Complex(std::unique_ptr<detail::Backend> backend, Values values, int embedding_dim);
  void check_cell(int d, CellId c, const char* where) const;
  void topology_changed();
  /// The view if one is built (none is built here).
  std::shared_ptr<const View> cached_view() const;
  /// Installs a view derived after an edit (null: the next view() snapshots).
  void adopt_view(std::shared_ptr<const View> view);
  /// Makes ids dense after an edit: the ids the tracker saw created and merged and
  /// the backend's touched ids are the only ones checked.
  Renaming finish_edit(const detail::EditTracker& tracker, const std::array<std::vector<Index>, 4>& touched);
  void sync_points_of(std::span<const Index> vertices);
  detail::CellHandles& handles() const;
  std::optional<Index> find(const CellHandle& h) const;

  std::unique_ptr<detail::Backend> backend_;
  Values values_;
  int embedding_dim_ = 0;
  std::uint64_t topology_version_ = 0;
  mutable std::shared_ptr<const View> view_;
  mutable std::mutex view_mutex_;
  // Made on the first handle(): most complexes never name a cell this way.
  mutable std::unique_ptr<detail::CellHandles> handles_;
  mutable std::mutex handles_mutex_;
  mutable std::mutex caller_mutex_;
};

}  // namespace topocoll
