#include <thread>

#include "binding.hpp"

namespace topocoll::python {

namespace {

py::array ids(std::span<const Index> s) {
  py::array_t<std::int64_t> out(static_cast<py::ssize_t>(s.size()));
  auto w = out.mutable_unchecked<1>();
  for (std::size_t i = 0; i < s.size(); ++i) w(static_cast<py::ssize_t>(i)) = s[i];
  return out;
}

py::array ids(const std::vector<CellId>& s) {
  return py::array_t<std::int64_t>(static_cast<py::ssize_t>(s.size()), s.data());
}

/// A CSR relation as two read-only numpy views (offsets int64, indices int32)
/// that keep the view snapshot alive.
py::typing::Tuple<py::array_t<std::int64_t>, py::array_t<std::int32_t>> csr_views(
    std::shared_ptr<const View> view, const Csr& csr) {
  auto offsets = share(py::dtype::of<std::int64_t>(), {static_cast<py::ssize_t>(csr.offsets.size())},
                       csr.offsets.data(), view, false);
  auto indices = share(py::dtype::of<std::int32_t>(), {static_cast<py::ssize_t>(csr.indices.size())},
                       csr.indices.data(), view, false);
  return py::make_tuple(offsets, indices);
}

std::vector<double> flat_points(const py::array_t<double, py::array::c_style | py::array::forcecast>& points,
                                int& dim) {
  if (points.ndim() != 2)
    throw ValueError("points must be a 2-D array (n, 1..3), not " + std::to_string(points.ndim()) + "-D");
  dim = static_cast<int>(points.shape(1));
  return std::vector<double>(points.data(), points.data() + points.size());
}

bool is_position(const Complex& x, const std::string& name) {
  const std::array<const char*, 3> names{"px", "py", "pz"};
  for (int k = 0; k < x.embedding_dimension() && k < 3; ++k)
    if (name == names[static_cast<std::size_t>(k)]) return true;
  return false;
}

Record to_record(Values& values, const Dict& d) {
  Record r;
  for (auto [k, v] : d) {
    const std::string name = py::str(k);
    r.set(name, to_value(values, v, name));
  }
  return r;
}

/// Counts, incidence, relations as CSR views, invariants.
void bind_topology(py::class_<Complex>& c) {
  c.def_property_readonly("dimension", &Complex::dimension)
      .def_property_readonly("embedding_dimension", &Complex::embedding_dimension)
      .def_property_readonly("topology_version", &Complex::topology_version)
      .def("count", &Complex::count, py::arg("dim"))
      .def("counts",
           [](const Complex& x) {
             const Counts n = x.counts();
             return std::vector<CellId>(n.begin(), n.begin() + x.dimension() + 1);
           })
      .def(
          "faces", [](const Complex& x, int d, CellId i) { return ids(x.faces(d, i)); }, py::arg("dim"),
          py::arg("cell"))
      .def(
          "cofaces", [](const Complex& x, int d, CellId i) { return ids(x.cofaces(d, i)); }, py::arg("dim"),
          py::arg("cell"))
      .def(
          "incident", [](const Complex& x, int d, CellId i, int t) { return ids(x.incident(d, i, t)); },
          py::arg("dim"), py::arg("cell"), py::arg("target"))
      .def(
          "neighbors", [](const Complex& x, int n, CellId i, int p) { return ids(x.neighbors(n, i, p)); },
          py::arg("dim"), py::arg("cell"), py::arg("p"))
      .def(
          "boundary", [](const Complex& x, int d) { return ids(x.boundary(d)); }, py::arg("dim"))
      .def("components",
           [](const Complex& x) {
             Components k = x.components();
             return py::make_tuple(k.count,
                                   py::array_t<std::int32_t>(static_cast<py::ssize_t>(k.vertex_label.size()),
                                                             k.vertex_label.data()));
           })
      .def("euler_characteristic", &Complex::euler_characteristic)
      .def("betti", &Complex::betti, py::call_guard<py::gil_scoped_release>())
      .def("is_valid", &Complex::is_valid, py::call_guard<py::gil_scoped_release>())
      .def("validation_report", &Complex::validation_report)
      .def("memory_bytes", &Complex::memory_bytes)
      .def("copy", &Complex::copy)
      .def(
          "csr",
          [](const Complex& x, const std::string& relation, int d, int target) {
            auto view = x.view();
            if (relation == "faces") return csr_views(view, view->faces(d));
            if (relation == "cofaces") return csr_views(view, view->cofaces(d));
            if (relation == "loops") return csr_views(view, view->loops());
            if (relation == "incident") return csr_views(view, view->incident(d, target));
            if (relation == "neighbors") return csr_views(view, view->neighbors(d, target));
            throw ValueError("unknown relation '" + relation +
                             "' (faces, cofaces, loops, incident, neighbors)");
          },
          py::arg("relation"), py::arg("dim"), py::arg("target") = -1)
      .def("top_orientation",
           [](const Complex& x) {
             auto view = x.view();
             auto s = view->top_orientation();
             return share(py::dtype::of<std::int8_t>(), {static_cast<py::ssize_t>(s.size())}, s.data(), view,
                          false);
           })
      .def("face_diagonals", [](const Complex& x) {
        const Fibers f = face_diagonals(*x.view());
        py::array_t<std::int64_t> ends({static_cast<py::ssize_t>(f.ends.size()), py::ssize_t{2}});
        auto w = ends.mutable_unchecked<2>();
        for (std::size_t i = 0; i < f.ends.size(); ++i) {
          w(static_cast<py::ssize_t>(i), 0) = f.ends[i][0];
          w(static_cast<py::ssize_t>(i), 1) = f.ends[i][1];
        }
        return py::make_tuple(ends, py::array_t<std::int64_t>(
                                        py::cast(std::vector<std::int64_t>(f.face.begin(), f.face.end()))));
      });
}

/// Fields: numpy views of the columns and their presence masks.
void bind_fields(py::class_<Complex>& c) {
  c.def(
       "field", [](Complex& x, int d, const std::string& name) { return column_view(x.field(d, name)); },
       py::arg("dim"), py::arg("name"))
      .def(
          "present",
          [](Complex& x, int d, const std::string& name) {
            Column& col = x.field(d, name);
            return share(py::dtype::of<bool>(), {static_cast<py::ssize_t>(col.rows())},
                         col.mask_buffer()->data(), col.mask_buffer());
          },
          py::arg("dim"), py::arg("name"))
      .def(
          "field_names", [](const Complex& x, int d) { return x.fields(d).names(); }, py::arg("dim"))
      .def(
          "field_type",
          [](const Complex& x, int d, const std::string& n) { return x.field(d, n).type().name(); },
          py::arg("dim"), py::arg("name"))
      .def(
          "add_field",
          [](Complex& x, int d, const std::string& name, const std::string& type, bool present) {
            return column_view(x.fields(d).add(name, FieldType::parse(type), present));
          },
          py::arg("dim"), py::arg("name"), py::arg("type"), py::arg("present") = true)
      .def(
          "remove_field",
          [](Complex& x, int d, const std::string& name) {
            // The positions are the complex's embedding: without one, what it saved would
            // not load (the loader builds the complex from them).
            if (d == 0 && is_position(x, name))
              throw ValueError("remove_field: '" + name +
                               "' is a position of the vertices (embedding_dimension " +
                               std::to_string(x.embedding_dimension()) + "), which a complex keeps");
            x.fields(d).remove(name);
          },
          py::arg("dim"), py::arg("name"))
      .def(
          "set_all_present",
          [](Complex& x, int d, const std::string& name) { x.field(d, name).set_all_present(); },
          py::arg("dim"), py::arg("name"));
}

/// Records of one cell: read, fused, replaced, one field at a time.
void bind_records(py::class_<Complex>& c) {
  c.def(
       "record",
       [](const Complex& x, int d, CellId i) {
         Dict out;
         for (const auto& [k, v] : x.values().record(d, i)) out[py::str(k)] = from_value(x.values(), v);
         return out;
       },
       py::arg("dim"), py::arg("cell"))
      .def(
          "fuse",
          [](Complex& x, int d, CellId i, const Dict& r) { x.values().fuse(d, i, to_record(x.values(), r)); },
          py::arg("dim"), py::arg("cell"), py::arg("record"))
      .def(
          "replace",
          [](Complex& x, int d, CellId i, const Dict& r) {
            x.values().replace(d, i, to_record(x.values(), r));
          },
          py::arg("dim"), py::arg("cell"), py::arg("record"))
      .def(
          "set_value",
          [](Complex& x, int d, CellId i, const std::string& name, py::handle v) {
            x.values().set(d, i, name, to_value(x.values(), v, name));
          },
          py::arg("dim"), py::arg("cell"), py::arg("name"), py::arg("value"))
      .def(
          "get_value",
          [](const Complex& x, int d, CellId i, const std::string& name) {
            return from_value(x.values(), x.values().get(d, i, name));
          },
          py::arg("dim"), py::arg("cell"), py::arg("name"));
}

/// Interned symbols, record types, merge and split policies.
void bind_symbols(py::class_<Complex>& c) {
  c.def(
       "symbol", [](Complex& x, const std::string& name) { return x.values().symbols().intern(name).id; },
       py::arg("name"))
      .def(
          "symbol_name",
          [](const Complex& x, std::int32_t id) { return x.values().symbols().name(Symbol{id}); },
          py::arg("id"))
      .def("symbols", [](const Complex& x) { return x.values().symbols().names(); })
      .def(
          "declare_record",
          [](Complex& x, const std::string& name,
             const std::vector<std::pair<std::string, std::string>>& fields) {
            RecordType t{name, {}};
            for (const auto& [f, type] : fields) t.fields.emplace_back(f, FieldType::parse(type));
            x.values().record_types().declare(std::move(t));
          },
          py::arg("name"), py::arg("fields"))
      .def("record_types",
           [](const Complex& x) {
             Dict out;
             for (const RecordType& t : x.values().record_types().all()) {
               py::list fields;
               for (const auto& [f, type] : t.fields) fields.append(py::make_tuple(f, type.name()));
               out[py::str(t.name)] = fields;
             }
             return out;
           })
      .def(
          "is_a",
          [](const Complex& x, int d, CellId i, const std::string& type) {
            return x.values().is_a(d, i, type);
          },
          py::arg("dim"), py::arg("cell"), py::arg("type"))
      .def(
          "set_policy",
          [](Complex& x, int d, const std::string& name, const std::string& merge, const std::string& split) {
            x.values().set_policy(d, name, {parse_merge_rule(merge), parse_split_rule(split)});
          },
          py::arg("dim"), py::arg("name"), py::arg("merge"), py::arg("split"))
      .def(
          "policy",
          [](const Complex& x, int d, const std::string& name) {
            const FieldPolicy p = x.values().policy(d, x.field(d, name));
            return py::make_tuple(std::string(topocoll::name(p.merge)), std::string(topocoll::name(p.split)));
          },
          py::arg("dim"), py::arg("name"));
}

void bind_edits(py::class_<Complex>& c) {
  c.def(
       "sew",
       [](Complex& x, const std::vector<std::array<CellId, 4>>& pairs) {
         std::vector<SewPair> p;
         for (const auto& q : pairs) p.push_back({q[0], q[1], q[2], q[3]});
         return renumbering_arrays(x.sew(p));
       },
       py::arg("pairs"))
      .def("sync_map_points", &Complex::sync_map_points);
}

void bind_handles(py::module_& m, py::class_<Complex>& c) {
  py::class_<CellHandle>(m, "CellHandle", "A cell named across topology changes (Complex.handle).")
      .def_readonly("dim", &CellHandle::dim)
      .def_readonly("key", &CellHandle::key)
      .def_readonly("taken_as", &CellHandle::taken_as)
      .def("__eq__",
           [](const CellHandle& a, py::handle b) {
             return py::isinstance<CellHandle>(b) && a == b.cast<const CellHandle&>();
           })
      .def("__hash__", [](const CellHandle& h) { return py::hash(py::make_tuple(h.dim, h.key)); });
  c.def("handle", &Complex::handle, py::arg("dim"), py::arg("cell"))
      .def("id_of", &Complex::id_of, py::arg("handle"))
      .def("alive", &Complex::alive, py::arg("handle"));
}

void bind_builders(py::module_& m) {
  m.def("sheet", &sheet, py::arg("nx"), py::arg("ny"), py::arg("a") = 1.0,
        py::call_guard<py::gil_scoped_release>());
  m.def("closed_ring_of_cubes", &closed_ring_of_cubes, py::arg("n"), py::arg("ny"), py::arg("a") = 1.0,
        py::call_guard<py::gil_scoped_release>());
  m.def("grid", &grid, py::arg("nx"), py::arg("ny"), py::arg("a") = 1.0,
        py::call_guard<py::gil_scoped_release>());
  m.def("ring", &ring, py::arg("n"), py::arg("a") = 1.0, py::call_guard<py::gil_scoped_release>());
  m.def("line", &line, py::arg("n"), py::arg("a") = 1.0, py::call_guard<py::gil_scoped_release>());
  m.def("icosahedron", &icosahedron, py::call_guard<py::gil_scoped_release>());
  m.def("cube_surface", &cube_surface, py::arg("a") = 1.0, py::call_guard<py::gil_scoped_release>());
  m.def("triangle", &triangle, py::arg("a") = 1.0, py::call_guard<py::gil_scoped_release>());
  m.def(
      "from_arrays",
      [](const py::array_t<double, py::array::c_style | py::array::forcecast>& points,
         const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& cells) {
        int dim = 0;
        const std::vector<double> p = flat_points(points, dim);
        if (cells.ndim() != 2) throw ValueError("cells must be a 2-D array (m, 3 | 4 | 8)");
        const auto k = cells.shape(1);
        if (k != 3 && k != 4 && k != 8)
          throw ValueError("cells must have 3 (triangles), 4 (quads) or 8 (hexahedra) vertices, not " +
                           std::to_string(k));
        const std::vector<CellId> c(cells.data(), cells.data() + cells.size());
        py::gil_scoped_release release;
        return from_arrays(p, dim, c, static_cast<CellShape>(k));
      },
      py::arg("points"), py::arg("cells"));
  m.def(
      "from_polygons",
      [](const py::array_t<double, py::array::c_style | py::array::forcecast>& points,
         const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& offsets,
         const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& vertices) {
        int dim = 0;
        const std::vector<double> p = flat_points(points, dim);
        const std::vector<std::int64_t> o(offsets.data(), offsets.data() + offsets.size());
        const std::vector<CellId> v(vertices.data(), vertices.data() + vertices.size());
        py::gil_scoped_release release;
        return from_polygons(p, dim, o, v);
      },
      py::arg("points"), py::arg("offsets"), py::arg("vertices"));
}

/// A Python `with` block that holds a complex's caller lock across several calls.
class HeldComplex {
 public:
  explicit HeldComplex(const Complex& complex) : complex_(complex) {}
  void enter() {
    if (lock_) throw ValueError("this lock of the complex is already held (use a new complex.lock())");
    lock_ = std::make_unique<CallerLock>(caller_mutexes(complex_));
    owner_ = std::this_thread::get_id();
  }
  void exit() {
    if (!lock_) return;
    if (owner_ != std::this_thread::get_id())
      throw ValueError("a complex's lock is released by the thread that took it");
    lock_.reset();
  }

 private:
  const Complex& complex_;
  std::unique_ptr<CallerLock> lock_;
  std::thread::id owner_;
};

void bind_lock(py::module_& m, py::class_<Complex>& c) {
  py::class_<HeldComplex>(m, "ComplexLock", "Holds a complex's caller lock in a with block (Complex.lock).")
      .def("__enter__", &HeldComplex::enter)
      .def(
          "__exit__",
          [](HeldComplex& h, const py::object&, const py::object&, const py::object&) { h.exit(); },
          py::arg("type"), py::arg("value"), py::arg("traceback"));
  c.def("lock", [](const Complex& x) { return std::make_unique<HeldComplex>(x); }, py::keep_alive<0, 1>());
}

}  // namespace

Renumbered renumbering_arrays(const Renaming& renaming) {
  py::tuple out(max_dimension + 1);
  for (int d = 0; d <= max_dimension; ++d) out[static_cast<std::size_t>(d)] = ids(renaming.table(d));
  return out;
}

void bind_complex(py::module_& m) {
  py::class_<Complex> c(m, "Complex");
  bind_topology(c);
  bind_fields(c);
  bind_records(c);
  bind_symbols(c);
  bind_edits(c);
  bind_handles(m, c);
  bind_lock(m, c);
  bind_builders(m);
}

}  // namespace topocoll::python
