#include "topocoll/complex/complex.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

#include "complex/backend.hpp"
#include "complex/cell_handles.hpp"
#include "core/check.hpp"
#include "topocoll/complex/topology.hpp"
#include "values/values_edit.hpp"
#include "view/identified.hpp"

namespace topocoll {

namespace {
constexpr const char* position_names[3] = {"px", "py", "pz"};
}  // namespace

namespace detail {
/// Keeps the values in step with a topology edit, records which cell each merged
/// cell went into, and (for an edit that may fail half-way) saves each row of the
/// cells before the edit the first time the edit changes it.
class EditTracker final : public EditSink {
 public:
  EditTracker(Values& values, bool undoable) : values_(values), undoable_(undoable) {
    for (int d = 0; d <= values.dimension(); ++d)
      rows_before_[static_cast<std::size_t>(d)] = static_cast<CellId>(values.table(d).rows());
  }
  Index split(int d, Index source) override {
    save(d, source);
    return ValuesEditAccess::on_split(values_, d, source);
  }
  Index create(int d) override { return ValuesEditAccess::on_create(values_, d); }
  void merge(int d, Index survivor, Index absorbed) override {
    save(d, survivor);
    save(d, absorbed);
    ValuesEditAccess::on_merge(values_, d, survivor, absorbed);
    merged_into_[static_cast<std::size_t>(d)][absorbed] = survivor;
  }
  /// Puts the rows back as they were and drops the rows the edit added.
  void undo() {
    for (const auto& saved : saved_) ValuesEditAccess::restore_row(values_, saved);
    ValuesEditAccess::abort_edit(values_, rows_before_);
  }
  const Counts& rows_before() const { return rows_before_; }
  const std::array<std::unordered_map<Index, Index>, 4>& merged_into() const { return merged_into_; }

 private:
  void save(int d, Index row) {
    if (!undoable_ || row >= rows_before_[static_cast<std::size_t>(d)]) return;
    if (saved_rows_[static_cast<std::size_t>(d)].insert(row).second)
      saved_.push_back(ValuesEditAccess::save_row(values_, d, row));
  }

  Values& values_;
  bool undoable_;
  Counts rows_before_{};
  std::array<std::unordered_map<Index, Index>, 4> merged_into_;
  std::array<std::unordered_set<Index>, 4> saved_rows_;
  std::vector<ValuesEditAccess::SavedRow> saved_;
};
}  // namespace detail

Complex::Complex(std::unique_ptr<detail::Backend> backend, Values values, int embedding_dim)
    : backend_(std::move(backend)), values_(std::move(values)), embedding_dim_(embedding_dim) {}

Complex::Complex(Complex&& other) noexcept
    : backend_(std::move(other.backend_)),
      values_(std::move(other.values_)),
      embedding_dim_(other.embedding_dim_),
      topology_version_(other.topology_version_),
      view_(std::move(other.view_)),
      handles_(std::move(other.handles_)) {}

Complex& Complex::operator=(Complex&& other) noexcept {
  backend_ = std::move(other.backend_);
  values_ = std::move(other.values_);
  embedding_dim_ = other.embedding_dim_;
  topology_version_ = other.topology_version_;
  view_ = std::move(other.view_);
  handles_ = std::move(other.handles_);
  return *this;
}

Complex::~Complex() = default;

Complex Complex::from_incidence(const IncidenceData& incidence, std::span<const double> positions,
                                int embedding_dim) {
  const int D = incidence.dimension;
  TC_REQUIRE(D >= 1 && D <= max_dimension, ValueError,
             "from_incidence: dimension " << D << " is not 1, 2 or 3");
  TC_REQUIRE(embedding_dim >= 0 && embedding_dim <= 3, ValueError,
             "from_incidence: embedding dimension " << embedding_dim << " is not in 0..3");
  TC_REQUIRE(incidence.vertices >= 0, ValueError,
             "from_incidence: negative vertex count " << incidence.vertices);
  const auto n0 = static_cast<std::size_t>(incidence.vertices);
  TC_REQUIRE(positions.size() == n0 * static_cast<std::size_t>(embedding_dim), ValueError,
             "from_incidence: " << positions.size() << " position values for " << n0
                                << " vertices in dimension " << embedding_dim << " (expected "
                                << n0 * static_cast<std::size_t>(embedding_dim) << ")");
  for (std::size_t i = 0; i < positions.size(); ++i)
    TC_REQUIRE(std::isfinite(positions[i]), ValueError,
               "from_incidence: position " << position_names[i % static_cast<std::size_t>(embedding_dim)]
                                           << " of vertex " << i / static_cast<std::size_t>(embedding_dim)
                                           << " is not finite (" << positions[i] << ")");
  for (int d = D + 1; d <= max_dimension; ++d)
    TC_REQUIRE(
        incidence.faces[d].indices.empty(), ValueError,
        "from_incidence: a " << D << "-complex has no " << d << "-cells, but faces[" << d << "] lists some");

  std::unique_ptr<detail::Backend> backend;
  if (D == 1) {
    backend = detail::make_graph_backend(incidence);
  } else {
    // The map's points are 3D; positions of fewer dimensions are padded with zeros.
    std::vector<double> padded;
    std::span<const double> xyz = positions;
    if (embedding_dim != 3) {
      padded.assign(3 * n0, 0.0);
      for (std::size_t v = 0; v < n0; ++v)
        for (int k = 0; k < embedding_dim; ++k)
          padded[3 * v + static_cast<std::size_t>(k)] =
              positions[v * static_cast<std::size_t>(embedding_dim) + static_cast<std::size_t>(k)];
      xyz = padded;
    }
    backend =
        D == 2 ? detail::make_map_backend_2(incidence, xyz) : detail::make_map_backend_3(incidence, xyz);
  }
  Values values(D, backend->counts());
  for (int k = 0; k < embedding_dim; ++k) {
    auto column = values.table(0).add(position_names[k], FieldType::float64(), true).values<double>();
    for (std::size_t v = 0; v < n0; ++v)
      column[v] = positions[v * static_cast<std::size_t>(embedding_dim) + static_cast<std::size_t>(k)];
  }
  return Complex(std::move(backend), std::move(values), embedding_dim);
}

Complex Complex::copy() const {
  Complex out(backend_->clone(), values_.clone(), embedding_dim_);
  out.topology_version_ = topology_version_;
  if (handles_) out.handles_ = handles_->clone();
  return out;
}

int Complex::dimension() const {
  return backend_->dimension();
}

CellId Complex::count(int d) const {
  TC_REQUIRE(d >= 0 && d <= dimension(), IndexError,
             "Complex::count: dimension " << d << " is not in 0.." << dimension());
  return backend_->counts()[static_cast<std::size_t>(d)];
}

Counts Complex::counts() const {
  return backend_->counts();
}

std::shared_ptr<const View> Complex::view() const {
  std::lock_guard lock(view_mutex_);
  if (!view_) view_ = backend_->snapshot(topology_version_);
  return view_;
}

detail::CellHandles& Complex::handles() const {
  const std::lock_guard lock(handles_mutex_);
  if (!handles_) handles_ = std::make_unique<detail::CellHandles>();
  return *handles_;
}

CellHandle Complex::handle(int d, CellId c) const {
  check_cell(d, c, "Complex::handle");
  return {d, handles().key(d, static_cast<Index>(c)), c};
}

std::optional<Index> Complex::find(const CellHandle& h) const {
  if (h.dim < 0 || h.dim > dimension()) return std::nullopt;
  return handles().find(h.dim, h.key);
}

bool Complex::alive(const CellHandle& h) const {
  return find(h).has_value();
}

CellId Complex::id_of(const CellHandle& h) const {
  const std::optional<Index> id = find(h);
  TC_REQUIRE(id, IndexError,
             "Complex::id_of: the handle on "
                 << h.dim << "-cell " << h.taken_as
                 << " names no cell of this complex: an edit removed the cell or "
                    "merged it into another (that edit's Renaming says which), "
                    "or the handle is another complex's");
  return *id;
}

void Complex::check_cell(int d, CellId c, const char* where) const {
  const int D = dimension();
  TC_REQUIRE(d >= 0 && d <= D, IndexError, where << ": dimension " << d << " is not in 0.." << D);
  const CellId n = count(d);
  TC_REQUIRE(c >= 0 && c < n, IndexError,
             where << ": " << d << "-cell id " << c << " is out of range (the complex has " << n << " " << d
                   << "-cells; ids change when the topology does)");
}

std::span<const Index> Complex::faces(int d, CellId c) const {
  check_cell(d, c, "Complex::faces");
  TC_REQUIRE(d >= 1, ValueError, "Complex::faces: a vertex has no faces");
  return view()->faces(d).row(static_cast<std::size_t>(c));
}

std::span<const Index> Complex::cofaces(int d, CellId c) const {
  check_cell(d, c, "Complex::cofaces");
  TC_REQUIRE(d < dimension(), ValueError,
             "Complex::cofaces: a " << d << "-cell of a " << dimension() << "-complex has no cofaces");
  return view()->cofaces(d).row(static_cast<std::size_t>(c));
}

std::span<const Index> Complex::incident(int d, CellId c, int target) const {
  check_cell(d, c, "Complex::incident");
  TC_REQUIRE(target >= 0 && target <= dimension() && target != d, ValueError,
             "Complex::incident: target dimension " << target << " must be in 0.." << dimension()
                                                    << " and differ from " << d);
  return view()->incident(d, target).row(static_cast<std::size_t>(c));
}

std::span<const Index> Complex::neighbors(int n, CellId c, int p) const {
  check_cell(n, c, "Complex::neighbors");
  TC_REQUIRE(p >= 0 && p <= dimension() && p != n, ValueError,
             "Complex::neighbors: neighbourhood p = " << p << " is invalid for n = " << n << " in a "
                                                      << dimension() << "-complex (p must be in 0.."
                                                      << dimension() << " and differ from n)");
  return view()->neighbors(n, p).row(static_cast<std::size_t>(c));
}

std::vector<CellId> Complex::boundary(int d) const {
  return boundary_cells(*view(), d);
}
Components Complex::components() const {
  return connected_components(*view());
}
CellId Complex::euler_characteristic() const {
  return topocoll::euler_characteristic(*view());
}
std::vector<CellId> Complex::betti() const {
  return betti_numbers(*view());
}

std::string Complex::validation_report() const {
  std::string problem = backend_->validate();
  if (!problem.empty()) return problem;
  const Counts n = backend_->counts();
  for (int d = 0; d <= dimension(); ++d)
    if (values_.table(d).rows() != static_cast<std::size_t>(n[d]))
      return "the values of dimension " + std::to_string(d) + " have " +
             std::to_string(values_.table(d).rows()) + " rows for " + std::to_string(n[d]) + " cells";
  return {};
}

bool Complex::is_valid() const {
  return validation_report().empty();
}

std::shared_ptr<const View> Complex::cached_view() const {
  std::lock_guard lock(view_mutex_);
  return view_;
}

void Complex::adopt_view(std::shared_ptr<const View> view) {
  std::lock_guard lock(view_mutex_);
  view_ = std::move(view);
}

void Complex::topology_changed() {
  ++topology_version_;
  std::lock_guard lock(view_mutex_);
  view_.reset();
}

void Complex::sew(CellId a, CellId b, CellId vertex_a, CellId vertex_b) {
  const SewPair pair{a, b, vertex_a, vertex_b};
  sew(std::span<const SewPair>(&pair, 1));
}

Renaming Complex::sew(std::span<const SewPair> pairs) {
  const int D = dimension();
  const CellId n = count(D - 1), nv = count(0);
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const SewPair& p = pairs[i];
    TC_REQUIRE(p.a >= 0 && p.a < n && p.b >= 0 && p.b < n, IndexError,
               "Complex::sew: pair " << i << ": " << D - 1 << "-cell ids " << p.a << ", " << p.b
                                     << " are not both in 0.." << n);
    TC_REQUIRE(p.vertex_a >= 0 && p.vertex_a < nv && p.vertex_b >= 0 && p.vertex_b < nv, IndexError,
               "Complex::sew: pair " << i << ": vertex ids " << p.vertex_a << ", " << p.vertex_b
                                     << " are not both in 0.." << nv);
  }
  if (pairs.empty()) return Renaming(counts());
  const std::shared_ptr<const View> before = cached_view();
  detail::ValuesEditAccess::begin_edit(values_);
  detail::EditTracker tracker(values_, false);
  try {
    backend_->sew(pairs, tracker);
  } catch (...) {
    // The backend checks the whole batch before it changes anything.
    tracker.undo();
    throw;
  }
  const Renaming renaming = finish_edit(tracker, {});
  // Sewing only identifies cells: the new view follows from the old one by renaming
  // (O(cells) array work, no walk over the darts).
  if (before && !backend_->sew_reoriented())
    adopt_view(detail::view_after_identification(*before, renaming.tables(), counts(), topology_version_));
  return renaming;
}

namespace {

/// The ids of dimension d an edit may have removed, sorted: those it touched, the
/// merged ones, and the ones it created.
std::vector<Index> candidates(const std::vector<Index>& touched,
                              const std::unordered_map<Index, Index>& merged, CellId before, CellId rows) {
  std::vector<Index> out(touched);
  for (const auto& [absorbed, survivor] : merged) out.push_back(absorbed);
  for (CellId x = before; x < rows; ++x) out.push_back(static_cast<Index>(x));
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

Renaming Complex::finish_edit(const detail::EditTracker& tracker,
                              const std::array<std::vector<Index>, 4>& touched) {
  const int D = dimension();
  std::array<std::vector<std::pair<Index, Index>>, 4> moves;
  std::array<std::vector<Renaming::Change>, 4> changes;
  Counts after{};
  std::vector<Index> synced_vertices;
  for (int d = 0; d <= D; ++d) {
    const auto k = static_cast<std::size_t>(d);
    const auto rows = static_cast<CellId>(values_.table(d).rows());
    const std::vector<Index> maybe_gone =
        candidates(touched[k], tracker.merged_into()[k], tracker.rows_before()[k], rows);
    std::vector<Index> dead;
    for (Index x : maybe_gone)
      if (!backend_->id_alive(d, x)) dead.push_back(x);
    after[k] = rows - static_cast<CellId>(dead.size());
    // Dense again at the cost of the change: the live ids at or above the new count
    // move into the freed ids below it, both in increasing order.
    const auto below =
        static_cast<std::size_t>(std::lower_bound(dead.begin(), dead.end(), after[k]) - dead.begin());
    std::size_t next_dead = below, hole = 0;
    for (auto x = static_cast<Index>(after[k]); x < rows && hole < below; ++x) {
      if (next_dead < dead.size() && dead[next_dead] == x) {
        ++next_dead;
        continue;
      }
      moves[k].push_back({x, dead[hole++]});
    }
    // What each removed id became: its merge survivor's final id, or nothing.
    std::unordered_map<Index, Index> moved_to;
    for (const auto& [from, to] : moves[k]) moved_to[from] = to;
    const auto final_id = [&](Index x) {
      const auto& merged = tracker.merged_into()[k];
      for (auto it = merged.find(x); it != merged.end() && !backend_->id_alive(d, x); it = merged.find(x))
        x = it->second;
      if (!backend_->id_alive(d, x)) return Index{-1};
      const auto m = moved_to.find(x);
      return m == moved_to.end() ? x : m->second;
    };
    for (Index x : dead) changes[k].push_back({x, final_id(x)});
    if (handles_) handles_->follow(d, dead, moves[k]);
    for (const auto& [from, to] : moves[k]) changes[k].push_back({from, to});
    std::sort(changes[k].begin(), changes[k].end(),
              [](const Renaming::Change& a, const Renaming::Change& b) { return a.from < b.from; });
    if (d == 0 && embedding_dim_ > 0)
      for (Index x : maybe_gone)
        if (const Index now = final_id(x); now >= 0) synced_vertices.push_back(now);
  }
  Renaming renaming(tracker.rows_before(), after, std::move(changes));
  detail::ValuesEditAccess::finish_edit(values_, moves, after, renaming);
  for (int d = 0; d <= D; ++d)
    backend_->move_ids(d, moves[static_cast<std::size_t>(d)], after[static_cast<std::size_t>(d)]);
  topology_changed();
  sync_points_of(synced_vertices);
  return renaming;
}

Renaming Complex::edit(const std::function<void(Editor&)>& body) {
  TC_REQUIRE(static_cast<bool>(body), ValueError, "Complex::edit: an empty body");
  // Operations check their preconditions as they go; a later one failing must leave
  // nothing of the earlier ones: the backend keeps an undo log of what they changed
  // and the tracker the value rows, both the size of the change.
  std::shared_ptr<const View> before = cached_view();
  detail::ValuesEditAccess::begin_edit(values_);
  detail::EditTracker tracker(values_, true);
  try {
    backend_->begin_ops(tracker);
    Editor editor(*backend_, values_);
    body(editor);
    backend_->end_ops();
  } catch (...) {
    backend_->abort_ops();
    tracker.undo();
    throw;
  }
  const Renaming renaming = finish_edit(tracker, backend_->touched_ids());
  // The rows the operations changed are read from the map again; the view shares
  // every other block of rows with the one before: no walk over every dart.
  // finish_edit dropped the complex's own reference: a view no reader holds gives
  // its blocks to the next one.
  if (before) adopt_view(backend_->view_after_ops(std::move(before), renaming, topology_version_));
  return renaming;
}

EditCell Editor::checked(EditCell c, int dim, const char* what) const {
  TC_REQUIRE(c.slot >= 0, ValueError, "Complex::edit: " << what << ": an empty cell handle");
  TC_REQUIRE(dim < 0 || c.dim == dim, ValueError,
             "Complex::edit: " << what << ": needs a " << dim << "-cell, got a " << c.dim << "-cell");
  return c;
}

CellId Editor::total_cells() const {
  const Counts n = backend_.counts();
  CellId total = 0;
  for (CellId x : n) total += x;
  return total;
}

EditCell Editor::cell(int d, CellId id) {
  return {d, backend_.cell_slot(d, static_cast<Index>(id))};
}

bool Editor::alive(EditCell c) const {
  return c.slot >= 0 && backend_.slot_alive(c.slot);
}

CellId Editor::id(EditCell c) const {
  return backend_.slot_id(checked(c, -1, "id").dim, c.slot);
}

EditCell Editor::split_edge(EditCell edge, EditCell* new_edge) {
  const auto [v, half] = backend_.split_edge(checked(edge, 1, "split_edge").slot);
  if (new_edge) *new_edge = {1, half};
  return {0, v};
}

EditCell Editor::split_face(EditCell face, EditCell a, EditCell b, EditCell* new_face) {
  const auto [e, part] =
      backend_.split_face(checked(face, 2, "split_face").slot, checked(a, 0, "split_face").slot,
                          checked(b, 0, "split_face").slot);
  if (new_face) *new_face = {2, part};
  return {1, e};
}

EditCell Editor::split_volume(EditCell volume, std::span<const EditCell> loop, EditCell* new_volume) {
  std::vector<detail::Backend::Slot> slots;
  for (const EditCell& v : loop) slots.push_back(checked(v, 0, "split_volume").slot);
  const auto [f, part] = backend_.split_volume(checked(volume, 3, "split_volume").slot, slots);
  if (new_volume) *new_volume = {3, part};
  return {2, f};
}

void Editor::remove(EditCell c) {
  backend_.remove(checked(c, -1, "remove").dim, c.slot);
}

void Editor::contract(EditCell edge) {
  backend_.contract_edge(checked(edge, 1, "contract").slot);
}

std::vector<CellId> Editor::vertex_ids_of(EditCell face) const {
  return backend_.face_vertex_ids(checked(face, 2, "vertex_ids_of").slot);
}

std::vector<EditCell> Editor::vertices_of(EditCell face) {
  std::vector<EditCell> out;
  for (detail::Backend::Slot s : backend_.face_vertices(checked(face, 2, "vertices_of").slot))
    out.push_back({0, s});
  return out;
}

void Complex::sync_map_points() {
  if (dimension() == 1) return;
  std::vector<Index> all(values_.table(0).rows());
  for (std::size_t v = 0; v < all.size(); ++v) all[v] = static_cast<Index>(v);
  sync_points_of(all);
}

void Complex::sync_points_of(std::span<const Index> vertices) {
  if (dimension() == 1 || vertices.empty()) return;
  std::vector<double> xyz(3 * vertices.size(), 0.0);
  for (int k = 0; k < embedding_dim_; ++k) {
    const Column* column = values_.table(0).find(position_names[k]);
    if (!column || column->type() != FieldType::float64()) continue;
    auto p = column->values<double>();
    for (std::size_t i = 0; i < vertices.size(); ++i)
      xyz[3 * i + static_cast<std::size_t>(k)] = p[static_cast<std::size_t>(vertices[i])];
  }
  backend_->set_points_of(vertices, xyz);
}

std::size_t Complex::memory_bytes() const {
  std::size_t total = backend_->memory_bytes();
  for (int d = 0; d <= dimension(); ++d)
    for (const auto& column : values_.table(d).columns()) {
      total += column->data_buffer()->size();
      if (!column->all_present()) total += column->rows();
    }
  return total;
}

}  // namespace topocoll
