// Complex::edit rolls back through an undo log: random sequences of local
// operations that end in an error leave the complex exactly as it was (the same
// incidence, values, validity and the darts its cells name), and it then edits as
// a twin that never saw the failed edit.
#include <catch2/catch.hpp>

#include <cstring>
#include <functional>
#include <random>
#include <stdexcept>

#include "check_complex.hpp"
#include "complex/complex_access.hpp"
#include "topocoll/complex/builders.hpp"

using namespace topocoll;

namespace {

struct Abandon : std::runtime_error {
  Abandon() : std::runtime_error("abandoned on purpose") {}
};

void require_same_values(const Complex& a, const Complex& b) {
  for (int d = 0; d <= a.dimension(); ++d) {
    const FieldTable& ta = a.fields(d);
    const FieldTable& tb = b.fields(d);
    REQUIRE(ta.rows() == tb.rows());
    REQUIRE(ta.names() == tb.names());
    for (const auto& name : ta.names()) {
      const Column& ca = ta.get(name);
      const Column& cb = tb.get(name);
      INFO("field " << name << " of dimension " << d);
      REQUIRE(std::memcmp(ca.bytes(), cb.bytes(), ca.rows() * ca.type().row_size()) == 0);
      for (std::size_t r = 0; r < ca.rows(); ++r) REQUIRE(ca.present(r) == cb.present(r));
    }
  }
}

void require_same(const Complex& a, const Complex& b) {
  INFO("validation: " << a.validation_report());
  REQUIRE(a.is_valid());
  REQUIRE(a.counts() == b.counts());
  const auto va = a.copy().view(), vb = b.view();
  for (int d = 1; d <= a.dimension(); ++d) REQUIRE(va->faces(d) == vb->faces(d));
  REQUIRE(va->loops() == vb->loops());
  const auto sa = va->top_orientation(), sb = vb->top_orientation();
  REQUIRE(std::equal(sa.begin(), sa.end(), sb.begin(), sb.end()));
  require_same_values(a, b);
  // The darts the cells' attributes name decide which part of a split keeps its id.
  const auto da = detail::ComplexAccess::backend(a).cell_darts();
  const auto db = detail::ComplexAccess::backend(b).cell_darts();
  for (std::size_t k = 0; k < da.size() && k < db.size(); ++k) {
    INFO("cell entry " << k << ": " << da[k][0] << " " << da[k][1] << " " << da[k][2] << " " << da[k][3]
                       << " " << da[k][4] << " vs " << db[k][0] << " " << db[k][1] << " " << db[k][2] << " "
                       << db[k][3] << " " << db[k][4]);
    REQUIRE(da[k] == db[k]);
  }
}

/// A few operations on cells drawn by `rng` (any of them may be refused: the
/// refusal is then the error that rolls the edit back).
void random_operations(Editor& ed, const Complex& c, std::mt19937& rng, int count) {
  auto pick = [&](int d) { return static_cast<CellId>(rng() % static_cast<std::uint32_t>(c.count(d))); };
  const int D = c.dimension();
  for (int k = 0; k < count; ++k) {
    switch (rng() % 5) {
      case 0:
        ed.remove(ed.cell(D, pick(D)));
        break;
      case 1:
        ed.split_edge(ed.cell(1, pick(1)));
        break;
      case 2: {
        const EditCell f = ed.cell(2, pick(2));
        const auto vs = ed.vertices_of(f);
        ed.split_face(f, vs[0], vs[2]);
        break;
      }
      case 3:
        ed.remove(ed.cell(D - 1, pick(D - 1)));
        break;
      default:
        ed.contract(ed.cell(1, pick(1)));
        break;
    }
  }
}

Complex with_values(Complex c) {
  c.fields(0).add("mass", FieldType::float64());
  c.fields(0).add("tag", FieldType::int64());
  c.fields(c.dimension()).add("partner", FieldType::cell(0));
  c.values().set_policy(0, "mass", {MergeRule::sum, SplitRule::divide});
  for (CellId v = 0; v < c.count(0); ++v) {
    c.values().set(0, v, "mass", 1.0 + double(v));
    c.values().set(0, v, "tag", std::int64_t{v});
  }
  for (CellId t = 0; t < c.count(c.dimension()); ++t)
    c.values().set(c.dimension(), t, "partner", CellRef{0, t % c.count(0)});
  return c;
}

/// The same complex twice: built alike, then the same successful edit on both (some
/// trials, so that the undone edit starts from moved ids and new cells). A copy()
/// would not do: which part of a split cell keeps its id depends on the dart each
/// cell's attribute points to, which a copy of the map does not keep.
void make_twins(const std::function<Complex()>& make, int trial, std::uint32_t seed, Complex& a, Complex& b) {
  a = make();
  b = make();
  if (trial % 2 == 0) return;
  for (Complex* x : {&a, &b}) {
    std::mt19937 first(seed + static_cast<std::uint32_t>(trial));
    try {
      x->edit([&](Editor& ed) { random_operations(ed, *x, first, 2); });
    } catch (const std::exception&) {
    }
  }
}

void run_rollbacks(const std::function<Complex()>& make, std::uint32_t seed) {
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 40; ++trial) {
    Complex c = make(), twin = make();
    make_twins(make, trial, seed, c, twin);
    c.view();
    const int ops = 1 + static_cast<int>(rng() % 5);
    INFO("trial " << trial << ", " << ops << " operations");
    REQUIRE_THROWS(c.edit([&](Editor& ed) {
      random_operations(ed, c, rng, ops);
      throw Abandon();
    }));
    {
      INFO("right after the failed edit");
      require_same(c, twin);
    }
    // The restored complex behaves as its twin: the same edit gives the same result.
    const std::uint32_t next = rng();
    auto edit = [&](Complex& x) {
      std::mt19937 same(next);
      try {
        x.edit([&](Editor& ed) { random_operations(ed, x, same, 3); });
        return true;
      } catch (const std::exception&) {
        return false;
      }
    };
    REQUIRE(edit(c) == edit(twin));
    // Not the same ids: the undo recreated erased darts at other addresses, and
    // where CGAL's choices follow the layout of its containers (as they do for a
    // copy) the ids of the result may differ; the complex is the same up to them.
    INFO("after the same edit on both");
    INFO("validation: " << c.validation_report());
    REQUIRE(c.is_valid());
    REQUIRE(c.counts() == twin.counts());
    REQUIRE(c.betti() == twin.betti());
  }
}

}  // namespace

TEST_CASE("undo: failed edits of a 3D sheet leave it exactly as it was") {
  run_rollbacks([] { return with_values(sheet(3, 2)); }, 7);
}

TEST_CASE("undo: failed edits of a 2D grid leave it exactly as it was") {
  run_rollbacks([] { return with_values(grid(4, 3)); }, 11);
}

TEST_CASE("undo: a failed edit of the ring of cubes (no boundary) is undone") {
  run_rollbacks([] { return with_values(closed_ring_of_cubes(4, 1)); }, 3);
}
