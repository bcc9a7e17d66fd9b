#include <catch2/catch.hpp>

#include "topocoll/core/error.hpp"
#include "topocoll/values/record.hpp"

using namespace topocoll;

TEST_CASE("asymmetric fusion r + r' keeps r and lets r' add or override") {
  const Record v{{"px", 1.0}, {"py", 2.0}};
  const Record init{{"m", 1.0}, {"vx", 0.0}, {"px", 5.0}};
  const Record r = v + init;
  REQUIRE(r.size() == 4);
  REQUIRE(std::get<double>(r.at("px")) == 5.0);
  REQUIRE(std::get<double>(r.at("py")) == 2.0);
  REQUIRE(std::get<double>(r.at("m")) == 1.0);
  const Record l = init + v;
  REQUIRE(std::get<double>(l.at("px")) == 1.0);
  REQUIRE(!(r == v));
  REQUIRE(Record{{"a", 1.0}, {"b", true}} == Record{{"b", true}, {"a", 1.0}});
  CHECK_THROWS_AS(r.at("pz"), KeyError);
}

TEST_CASE("record types are structural") {
  RecordTypes types;
  const RecordType& vertex = types.declare(
      {"Vertex", {{"px", FieldType::float64()}, {"py", FieldType::float64()}, {"m", FieldType::float64()}}});
  REQUIRE(vertex.matches(Record{{"px", 0.0}, {"py", 0.0}, {"m", 1.0}, {"extra", std::int64_t{3}}}));
  REQUIRE(!vertex.matches(Record{{"px", 0.0}, {"py", 0.0}}));
  REQUIRE(!vertex.matches(Record{{"px", 0.0}, {"py", 0.0}, {"m", std::int64_t{1}}}));
  REQUIRE(&types.get("Vertex") == &vertex);
  REQUIRE(&types.declare(vertex) == &vertex);
  CHECK_THROWS_AS(types.declare({"Vertex", {{"px", FieldType::float64()}}}), ValueError);
  CHECK_THROWS_AS(types.declare({"Bad", {{"a", FieldType::float64()}, {"a", FieldType::int64()}}}),
                  ValueError);
  CHECK_THROWS_AS(types.get("Edge"), KeyError);
}

TEST_CASE("the type of a value") {
  REQUIRE(type_of(Value{1.0}) == FieldType::float64());
  REQUIRE(type_of(Value{std::int64_t{1}}) == FieldType::int64());
  REQUIRE(type_of(Value{true}) == FieldType::boolean());
  REQUIRE(type_of(Value{Symbol{0}}) == FieldType::symbol());
  REQUIRE(type_of(Value{CellRef{1, 4}}) == FieldType::cell(1));
  REQUIRE(type_of(Value{std::vector<double>{1, 2, 3}}) == FieldType::vector(3));
  CHECK_THROWS_AS(type_of(Value{std::vector<double>{1}}), ValueError);
}
