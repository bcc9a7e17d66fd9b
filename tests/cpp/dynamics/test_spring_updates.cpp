// update_springs: after random local edits, the network updated in place equals a
// fresh compile spring for spring, and the kernels give the same forces and energy
// bit for bit, for 1 and 2 threads; a small edit rebuilds a few blocks, not all.
#include <catch2/catch.hpp>

#include <cstring>
#include <functional>
#include <random>
#include <tuple>

#include "dynamics/forces.hpp"
#include "topocoll/complex/builders.hpp"
#include "topocoll/dynamics/mechanics.hpp"

using namespace topocoll;

namespace {

using SpringRow = std::tuple<Index, Index, double, double, Index>;

std::vector<SpringRow> springs_of(const SpringNetwork::Class& cls) {
  std::vector<SpringRow> out;
  cls.for_each_spring(
      [&](Index a, Index b, double s, double e, Index src) { out.emplace_back(a, b, s, e, src); });
  return out;
}

void require_same_springs(const SpringNetwork& updated, const SpringNetwork& fresh) {
  REQUIRE(updated.vertices == fresh.vertices);
  REQUIRE(updated.topology_version == fresh.topology_version);
  for (std::size_t k = 0; k < 2; ++k) {
    INFO("class " << k);
    REQUIRE(updated.classes[k].springs == fresh.classes[k].springs);
    REQUIRE(updated.classes[k].blocks.size() == fresh.classes[k].blocks.size());
    REQUIRE(springs_of(updated.classes[k]) == springs_of(fresh.classes[k]));
    // The layout is canonical: the same rows, incoming lists and slots as a compile.
    for (std::size_t b = 0; b < fresh.classes[k].blocks.size(); ++b) {
      INFO("block " << b);
      const auto& u = updated.classes[k].blocks[b];
      const auto& f = fresh.classes[k].blocks[b];
      REQUIRE(u.begin == f.begin);
      REQUIRE(u.in_begin == f.in_begin);
      REQUIRE(u.in_owner == f.in_owner);
      REQUIRE(u.in_slot == f.in_slot);
    }
  }
}

/// Positions shaken off the grid and random velocities, so that every spring pulls.
detail::StateRef shaken_state(Complex& c, std::uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  detail::StateRef s;
  s.dim = c.embedding_dimension();
  s.n = static_cast<std::size_t>(c.count(0));
  const char* p[3] = {"px", "py", "pz"};
  const char* v[3] = {"vx", "vy", "vz"};
  for (int k = 0; k < s.dim; ++k) {
    const auto x = static_cast<std::size_t>(k);
    if (!c.fields(0).contains(v[k])) c.fields(0).add(v[k], FieldType::float64(), true);
    for (double& q : c.field(0, p[k]).values<double>()) q += u(random);
    for (double& q : c.field(0, v[k]).values<double>()) q = u(random);
    s.p[x] = c.field(0, p[k]).values<double>().data();
    s.v[x] = c.field(0, v[k]).values<double>().data();
  }
  return s;
}

std::vector<double> accelerations(const SpringNetwork& net, const SpringModel& model,
                                  const detail::StateRef& s, int threads) {
  std::vector<double> a(static_cast<std::size_t>(s.dim) * s.n);
  detail::VectorRef out;
  for (int k = 0; k < s.dim; ++k)
    out.x[static_cast<std::size_t>(k)] = a.data() + static_cast<std::size_t>(k) * s.n;
  REQUIRE(detail::accelerations(net, model, s, 0.5, detail::MassRef{}, out, threads) == -1);
  return a;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

void require_same_kernels(Complex& c, const SpringNetwork& updated, const SpringNetwork& fresh,
                          const SpringModel& model, std::uint32_t seed) {
  const detail::StateRef s = shaken_state(c, seed);
  const auto reference = accelerations(fresh, model, s, 1);
  REQUIRE(same_bits(accelerations(updated, model, s, 1), reference));
  REQUIRE(same_bits(accelerations(updated, model, s, 2), reference));
  const double e = detail::potential_energy(fresh, model, s, 0.5, 1);
  REQUIRE(detail::potential_energy(updated, model, s, 0.5, 2) == e);
  // The implicit operator reads the springs from both ends (incoming, then owned).
  detail::ImplicitOperator op{&fresh, &model, s, detail::MassRef{}, 0.01, 0.5, true, 1};
  std::vector<double> x(static_cast<std::size_t>(s.dim) * s.n), y1(x.size()), y2(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(static_cast<double>(i));
  op.apply(x.data(), y1.data());
  op.net = &updated;
  op.threads = 2;
  op.apply(x.data(), y2.data());
  REQUIRE(same_bits(y1, y2));
  // The blocks prepared once per step give the same products as recomputing them.
  detail::ImplicitGeometry geometry;
  op.geometry = &geometry;
  op.prepare();
  std::vector<double> y3(x.size());
  op.apply(x.data(), y3.data());
  REQUIRE(same_bits(y1, y3));
  op.threads = 1;
  op.prepare();
  op.apply(x.data(), y3.data());
  REQUIRE(same_bits(y1, y3));
}

/// Rest lengths for the edges that have none (new ones), from their ids: moved edges keep theirs.
void fill_rest_lengths(Complex& c, const std::string& field) {
  Column& col =
      c.fields(1).contains(field) ? c.fields(1).get(field) : c.fields(1).add(field, FieldType::float64());
  auto r = col.values<double>();
  for (std::size_t e = 0; e < r.size(); ++e)
    if (!col.present(e)) {
      r[e] = 1.0 + 0.05 * static_cast<double>(e % 11);
      col.set_present(e, true);
    }
}

/// One random local edit: a split edge, a chord across a 2-cell or the removal of a top cell.
void random_edit(Complex& c, std::mt19937& random) {
  const int D = c.dimension();
  auto pick = [&](int d) { return static_cast<CellId>(random() % static_cast<std::uint32_t>(c.count(d))); };
  switch (random() % 3) {
    case 0: {
      const CellId e = pick(1);
      c.edit([&](Editor& ed) { ed.split_edge(ed.cell(1, e)); });
      break;
    }
    case 1: {
      CellId f = pick(2);
      while (c.faces(2, f).size() < 4) f = pick(2);
      c.edit([&](Editor& ed) {
        const auto vs = ed.vertices_of(ed.cell(2, f));
        ed.split_face(ed.cell(2, f), vs[0], vs[2]);
      });
      break;
    }
    default: {
      const CellId top = pick(D);
      c.edit([&](Editor& ed) { ed.remove(ed.cell(D, top)); });
    }
  }
}

void follow_random_edits(Complex c, const SpringModel& model, int edits, std::uint32_t seed) {
  std::mt19937 random(seed);
  const bool fields = !model.rest_start_field.empty();
  if (fields) fill_rest_lengths(c, model.rest_start_field);
  if (!model.rest_end_field.empty()) fill_rest_lengths(c, model.rest_end_field);
  SpringNetwork net = compile_springs(c, model);
  std::int64_t rebuilt_blocks = 0, edits_done = 0;
  for (int k = 0; k < edits && c.count(c.dimension()) > 1; ++k) {
    INFO("edit " << k);
    random_edit(c, random);
    REQUIRE(c.is_valid());
    if (fields) fill_rest_lengths(c, model.rest_start_field);
    if (!model.rest_end_field.empty()) fill_rest_lengths(c, model.rest_end_field);
    const SpringUpdate u = update_springs(c, model, net);
    REQUIRE_FALSE(u.recompiled);
    // A local edit rebuilds the blocks around a few vertices (moved ones included).
    REQUIRE(u.vertices <= 40);
    rebuilt_blocks += u.blocks;
    ++edits_done;
    const SpringNetwork fresh = compile_springs(c, model);
    require_same_springs(net, fresh);
    if (k % 5 == 0) require_same_kernels(c, net, fresh, model, static_cast<std::uint32_t>(k));
  }
  // Fewer blocks than a recompile would build (2 classes x all blocks) per edit.
  REQUIRE(rebuilt_blocks < edits_done * static_cast<std::int64_t>(2 * net.classes[0].blocks.size()));
}

SpringModel rest_from_fields() {
  SpringModel m;
  m.rest_start_field = "L0";
  m.rest_end_field = "L1";
  m.ramp_time = 1.0;
  return m;
}

}  // namespace

TEST_CASE("update_springs equals a fresh compile after random edits") {
  const SpringModel uniform;
  const SpringModel fields = rest_from_fields();
  SECTION("2D grid of 60 x 40 squares, uniform rest lengths") {
    follow_random_edits(grid(60, 40), uniform, 60, 3);
  }
  SECTION("2D grid, rest lengths from fields with a ramp") {
    follow_random_edits(grid(60, 40), fields, 60, 4);
  }
  SECTION("sheet of 30 x 20 cubes, uniform") {
    follow_random_edits(sheet(30, 20), uniform, 40, 5);
  }
  SECTION("sheet of 30 x 20 cubes, fields") {
    follow_random_edits(sheet(30, 20), fields, 40, 6);
  }
  SECTION("sides only") {
    SpringModel sides;
    sides.with_diagonals = false;
    follow_random_edits(grid(60, 40), sides, 30, 8);
  }
}

TEST_CASE("update_springs: nothing to do, a recompile after a large change, bad rest lengths") {
  Complex c = grid(40, 30);
  SpringModel model;
  model.rest_start_field = "L0";
  fill_rest_lengths(c, "L0");
  SpringNetwork net = compile_springs(c, model);
  // An unchanged topology: nothing to do.
  REQUIRE(update_springs(c, model, net).vertices == 0);
  c.edit([](Editor& ed) { ed.remove(ed.cell(2, 0)); });
  const SpringUpdate small = update_springs(c, model, net);
  REQUIRE_FALSE(small.recompiled);
  REQUIRE(small.blocks >= 2);  // the block of the corner and of the moved last vertices, per class
  require_same_springs(net, compile_springs(c, model));
  // Every edge split at once: more than a quarter of the vertices change.
  c.edit([&](Editor& ed) {
    for (CellId e = 0; e < 600; ++e) ed.split_edge(ed.cell(1, e));
  });
  fill_rest_lengths(c, "L0");
  REQUIRE(update_springs(c, model, net).recompiled);
  require_same_springs(net, compile_springs(c, model));
  // A negative rest length on a new edge: ValueError, the network as it was.
  c.edit([](Editor& ed) { ed.split_edge(ed.cell(1, 3)); });
  fill_rest_lengths(c, "L0");
  c.field(1, "L0").values<double>()[static_cast<std::size_t>(c.count(1) - 1)] = -1.0;
  const auto before = springs_of(net.classes[0]);
  REQUIRE_THROWS_AS(update_springs(c, model, net), ValueError);
  REQUIRE(springs_of(net.classes[0]) == before);
}

TEST_CASE("mechanics after an edit steps as a mechanics built on the edited complex") {
  Complex a = sheet(30, 20);
  set_rest_lengths_to_current(a, "L0");
  MechanicsOptions o;
  o.springs.rest_start_field = "L0";
  o.integrator.integrator = Integrator::symplectic_euler;
  o.integrator.set_dt(0.01);
  o.threads = 2;
  Mechanics m(a, o);
  for (int s = 0; s < 5; ++s) m.step();
  a.edit([](Editor& ed) { ed.remove(ed.cell(3, 20)); });
  a.edit([](Editor& ed) { ed.split_edge(ed.cell(1, 7)); });
  fill_rest_lengths(a, "L0");
  Complex b = a.copy();
  m.step();
  REQUIRE_FALSE(m.last_spring_update().recompiled);
  Mechanics fresh(b, o);
  fresh.step();
  for (const char* f : {"px", "py", "pz", "vx", "vy", "vz"}) {
    const auto x = a.field(0, f).values<const double>(), y = b.field(0, f).values<const double>();
    REQUIRE(std::memcmp(x.data(), y.data(), x.size() * sizeof(double)) == 0);
  }
}

TEST_CASE("mechanics: rest lengths reloaded after an edit reach the springs the update kept") {
  Complex c = grid(40, 30);
  fill_rest_lengths(c, "L0");
  MechanicsOptions o;
  o.springs.rest_start_field = "L0";
  o.springs.varying_rest_lengths = true;
  o.integrator.set_dt(0.01);
  Mechanics m(c, o);
  m.step();
  c.edit([](Editor& ed) { ed.split_edge(ed.cell(1, 5)); });
  fill_rest_lengths(c, "L0");
  for (double& r : c.field(1, "L0").values<double>()) r *= 1.5;  // every cell grew
  m.reload_rest_lengths();
  REQUIRE_FALSE(m.last_spring_update().recompiled);
  SpringModel fresh_model = o.springs;
  const SpringNetwork fresh = compile_springs(c, fresh_model);
  require_same_springs(m.network(), fresh);
}
