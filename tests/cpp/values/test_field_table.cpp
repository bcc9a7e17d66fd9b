#include <catch2/catch.hpp>

#include "topocoll/core/error.hpp"
#include "topocoll/values/field_table.hpp"

using namespace topocoll;

TEST_CASE("field types: names, parsing and layout") {
  REQUIRE(FieldType::parse("float64") == FieldType::float64());
  REQUIRE(FieldType::parse("float") == FieldType::float64());
  REQUIRE(FieldType::parse("int64") == FieldType::int64());
  REQUIRE(FieldType::parse("bool") == FieldType::boolean());
  REQUIRE(FieldType::parse("symbol") == FieldType::symbol());
  REQUIRE(FieldType::parse("cell2") == FieldType::cell(2));
  REQUIRE(FieldType::parse("vec3") == FieldType::vector(3));
  REQUIRE(FieldType::parse("vec:3") == FieldType::vector(3));
  for (const FieldType t : {FieldType::float64(), FieldType::int64(), FieldType::boolean(),
                            FieldType::symbol(), FieldType::cell(0), FieldType::vector(16)})
    REQUIRE(FieldType::parse(t.name()) == t);
  REQUIRE(FieldType::vector(3).row_size() == 24);
  REQUIRE(FieldType::symbol().row_size() == 4);
  REQUIRE(FieldType::boolean().row_size() == 1);
  CHECK_THROWS_AS(FieldType::parse("complex128"), ValueError);
  CHECK_THROWS_AS(FieldType::parse("vec1"), ValueError);
  CHECK_THROWS_AS(FieldType::parse("vec17"), ValueError);
  CHECK_THROWS_AS(FieldType::parse("cell4"), ValueError);
  CHECK_THROWS_AS(FieldType::parse("vecx"), ValueError);
}

TEST_CASE("a table adds, finds, types and removes columns") {
  FieldTable t(0, 5);
  REQUIRE(t.empty());
  Column& m = t.add("m", FieldType::float64());
  REQUIRE(m.rows() == 5);
  REQUIRE(m.all_present());
  for (double v : m.values<double>()) REQUIRE(v == 0.0);
  REQUIRE(&t.add("m", FieldType::float64()) == &m);  // idempotent with the same type
  CHECK_THROWS_AS(t.add("m", FieldType::int64()), ValueError);
  CHECK_THROWS_AS(t.add("2m", FieldType::int64()), ValueError);
  CHECK_THROWS_AS(t.add("", FieldType::int64()), ValueError);
  CHECK_THROWS_AS(t.get("mass"), KeyError);
  CHECK_THROWS_WITH(t.get("mass"), Catch::Contains("fields: m"));
  CHECK_THROWS_AS(t.get("m", FieldType::int64()), TypeError);
  CHECK_THROWS_AS(m.values<std::int64_t>(), TypeError);
  Column& v = t.add("v", FieldType::vector(3), false);
  REQUIRE(v.values<double>().size() == 15);
  REQUIRE(!v.all_present());
  REQUIRE(v.count_present() == 0);
  v.set_present(2, true);
  REQUIRE(v.present(2));
  REQUIRE(!v.present(1));
  REQUIRE(t.names() == std::vector<std::string>{"m", "v"});
  t.remove("m");
  REQUIRE(!t.contains("m"));
  CHECK_THROWS_AS(t.remove("m"), KeyError);
}

TEST_CASE("columns gather rows and keep old buffers alive for their viewers") {
  FieldTable t(1, 4);
  auto& x = t.add("x", FieldType::int64());
  auto values = x.values<std::int64_t>();
  for (std::size_t i = 0; i < 4; ++i) values[i] = static_cast<std::int64_t>(10 * i);
  std::shared_ptr<Buffer> old = x.data_buffer();
  const std::vector<Index> source{3, -1, 0};
  t.gather(source);
  REQUIRE(t.rows() == 3);
  auto now = x.values<std::int64_t>();
  REQUIRE(now[0] == 30);
  REQUIRE(now[2] == 0);
  REQUIRE(!x.present(1));
  REQUIRE(x.present(0));
  // The old buffer still holds the old values: a numpy view of it stays valid.
  REQUIRE(reinterpret_cast<const std::int64_t*>(old->data())[1] == 10);
  t.resize(5);
  REQUIRE(!x.present(4));
  REQUIRE(x.values<std::int64_t>()[0] == 30);
}
