#include "topocoll/complex/complex.hpp"

#include <cmath>

#include "complex/backend.hpp"
#include "core/check.hpp"
#include "topocoll/complex/topology.hpp"
#include "values/values_edit.hpp"
#include "view/identified.hpp"

namespace topocoll {

namespace {
constexpr const char* position_names[3] = {"px", "py", "pz"};
}  // namespace

namespace detail {
/// Keeps the values in step with a topology edit and records which cell each
/// merged cell went into, so that ids can be remapped afterwards.
class EditTracker final : public EditSink {
 public:
  explicit EditTracker(Values& values) : values_(values) {
    for (int d = 0; d <= values.dimension(); ++d) merged_into_[d].assign(values.table(d).rows(), -1);
  }
  Index split(int d, Index source) override {
    merged_into_[d].push_back(-1);
    return ValuesEditAccess::on_split(values_, d, source);
  }
  Index create(int d) override {
    merged_into_[d].push_back(-1);
    return ValuesEditAccess::on_create(values_, d);
  }
  void merge(int d, Index survivor, Index absorbed) override {
    ValuesEditAccess::on_merge(values_, d, survivor, absorbed);
    merged_into_[d][static_cast<std::size_t>(absorbed)] = survivor;
  }
  /// The row each merged row went into (-1: not merged), per dimension.
  const Renumbering& merged_into() const { return merged_into_; }

 private:
  Values& values_;
  Renumbering merged_into_;
};
}  // namespace detail

Complex::Complex(std::unique_ptr<detail::Backend> backend, Values values, int embedding_dim)
    : backend_(std::move(backend)), values_(std::move(values)), embedding_dim_(embedding_dim) {}

Complex::Complex(Complex&& other) noexcept
    : backend_(std::move(other.backend_)),
      values_(std::move(other.values_)),
      embedding_dim_(other.embedding_dim_),
      topology_version_(other.topology_version_),
      view_(std::move(other.view_)) {}

Complex& Complex::operator=(Complex&& other) noexcept {
  backend_ = std::move(other.backend_);
  values_ = std::move(other.values_);
  embedding_dim_ = other.embedding_dim_;
  topology_version_ = other.topology_version_;
  view_ = std::move(other.view_);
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

Renumbering Complex::sew(std::span<const SewPair> pairs) {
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
  if (pairs.empty()) {
    Renumbering identity;
    for (int d = 0; d <= D; ++d) {
      identity[d].resize(static_cast<std::size_t>(count(d)));
      for (std::size_t i = 0; i < identity[d].size(); ++i) identity[d][i] = static_cast<Index>(i);
    }
    return identity;
  }
  const std::shared_ptr<const View> before = cached_view();
  detail::ValuesEditAccess::begin_edit(values_);
  detail::EditTracker tracker(values_);
  try {
    backend_->sew(pairs, tracker);
  } catch (...) {
    // The backend checks the whole batch before it changes anything.
    detail::ValuesEditAccess::abort_edit(values_);
    throw;
  }
  auto old_to_new = finish_edit(tracker.merged_into());
  // Sewing only identifies cells: the new view follows from the old one by renaming
  // (O(cells) array work, no walk over the darts).
  if (before && !backend_->sew_reoriented())
    adopt_view(detail::view_after_identification(*before, old_to_new, counts(), topology_version_));
  return old_to_new;
}

Renumbering Complex::finish_edit(const Renumbering& merged_into) {
  const int D = dimension();
  // Renumber: live cells keep their order, merged ones point to their survivor.
  Counts rows{};
  for (int d = 0; d <= D; ++d) rows[d] = static_cast<CellId>(values_.table(d).rows());
  const auto use = backend_->id_use(rows);
  Renumbering new_to_old, old_to_new;
  for (int d = 0; d <= D; ++d) {
    old_to_new[d].assign(static_cast<std::size_t>(rows[d]), -1);
    for (std::size_t r = 0; r < use[d].size(); ++r) {
      if (use[d][r] > 1)
        TC_FAIL(std::logic_error,
                "internal error: id " << r << " of dimension " << d << " is used twice after an edit");
      if (use[d][r] == 1) {
        old_to_new[d][r] = static_cast<Index>(new_to_old[d].size());
        new_to_old[d].push_back(static_cast<Index>(r));
      }
    }
    for (std::size_t r = 0; r < use[d].size(); ++r) {
      if (use[d][r] == 1) continue;
      Index x = static_cast<Index>(r);
      while (x >= 0 && use[d][static_cast<std::size_t>(x)] == 0)
        x = merged_into[d][static_cast<std::size_t>(x)];
      old_to_new[d][r] = x >= 0 ? old_to_new[d][static_cast<std::size_t>(x)] : -1;
    }
  }
  detail::ValuesEditAccess::finish_edit(values_, new_to_old, old_to_new);
  backend_->renumber(old_to_new);
  topology_changed();
  sync_map_points();
  return old_to_new;
}

Renumbering Complex::edit(const std::function<void(Editor&)>& body) {
  TC_REQUIRE(static_cast<bool>(body), ValueError, "Complex::edit: an empty body");
  // Operations check their preconditions as they go; a later one failing must leave
  // nothing of the earlier ones, so the edit works on the state it can go back to.
  std::unique_ptr<detail::Backend> saved_backend = backend_->clone();
  Values saved_values = values_.clone();
  const std::shared_ptr<const View> before = cached_view();
  detail::ValuesEditAccess::begin_edit(values_);
  detail::EditTracker tracker(values_);
  try {
    backend_->begin_ops(tracker);
    Editor editor(*backend_, values_);
    body(editor);
    backend_->end_ops();
  } catch (...) {
    backend_ = std::move(saved_backend);
    values_ = std::move(saved_values);
    throw;
  }
  auto old_to_new = finish_edit(tracker.merged_into());
  // The cells the operations touched are read from the map again, the others only
  // renamed: no walk over every dart.
  if (before) adopt_view(backend_->view_after_ops(*before, old_to_new, topology_version_));
  return old_to_new;
}

EditCell Editor::checked(EditCell c, int dim, const char* what) const {
  TC_REQUIRE(c.slot >= 0, ValueError, "Complex::edit: " << what << ": an empty cell handle");
  TC_REQUIRE(dim < 0 || c.dim == dim, ValueError,
             "Complex::edit: " << what << ": needs a " << dim << "-cell, got a " << c.dim << "-cell");
  return c;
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
  const auto n0 = values_.table(0).rows();
  std::vector<double> xyz(3 * n0, 0.0);
  for (int k = 0; k < embedding_dim_; ++k) {
    const Column* column = values_.table(0).find(position_names[k]);
    if (!column || column->type() != FieldType::float64()) continue;
    auto p = column->values<double>();
    for (std::size_t v = 0; v < n0; ++v) xyz[3 * v + static_cast<std::size_t>(k)] = p[v];
  }
  backend_->set_points(xyz);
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
