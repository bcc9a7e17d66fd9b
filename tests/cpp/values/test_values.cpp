#include <catch2/catch.hpp>

#include "topocoll/core/error.hpp"
#include "topocoll/values/values.hpp"
#include "values/values_edit.hpp"

using namespace topocoll;

TEST_CASE("cells fuse records, read them back and test their type") {
  Values values(3, {4, 0, 0, 2});
  const Symbol token = values.symbols().intern("token");
  const Symbol cell = values.symbols().intern("cell");
  REQUIRE(values.symbols().intern("token") == token);
  REQUIRE(values.symbols().name(cell) == "cell");
  CHECK_THROWS_AS(values.symbols().name(Symbol{7}), IndexError);

  values.fuse(0, 1, Record{{"px", 1.0}, {"py", 2.0}});
  values.fuse(0, 1, Record{{"m", 1.0}, {"px", 3.0}});  // init_0-style fusion
  REQUIRE(values.record(0, 1) == (Record{{"px", 3.0}, {"py", 2.0}, {"m", 1.0}}));
  REQUIRE(values.record(0, 0).empty());  // the added fields are absent elsewhere
  values.record_types().declare({"Vertex", {{"px", FieldType::float64()}, {"m", FieldType::float64()}}});
  REQUIRE(values.is_a(0, 1, "Vertex"));
  REQUIRE(!values.is_a(0, 0, "Vertex"));
  CHECK_THROWS_AS(values.is_a(0, 1, "Edge"), KeyError);

  values.fuse(3, 0, Record{{"value", token}});
  values.fuse(3, 1, Record{{"value", cell}});
  REQUIRE(std::get<Symbol>(values.get(3, 0, "value")) == token);
  values.replace(0, 1, Record{{"m", 2.0}});
  REQUIRE(values.record(0, 1) == Record{{"m", 2.0}});
}

TEST_CASE("values reject wrong types and bad ids without changing anything") {
  Values values(2, {3, 0, 0, 0});
  values.table(0).add("m", FieldType::float64());
  CHECK_THROWS_AS(values.set(0, 0, "m", std::int64_t{1}), TypeError);
  CHECK_THROWS_AS(values.fuse(0, 0, Record{{"n", 1.0}, {"m", true}}), TypeError);
  REQUIRE(!values.table(0).contains("n"));  // the bad record added nothing
  CHECK_THROWS_AS(values.set(0, 3, "m", 1.0), IndexError);
  CHECK_THROWS_AS(values.set(0, -1, "m", 1.0), IndexError);
  CHECK_THROWS_AS(values.set(0, 0, "mass", 1.0), KeyError);
  CHECK_THROWS_AS(values.table(3), IndexError);
  CHECK_THROWS_AS(values.set(0, 0, "m", Value{Symbol{0}}), TypeError);
  values.table(0).add("s", FieldType::symbol());
  CHECK_THROWS_AS(values.set(0, 0, "s", Symbol{5}), IndexError);  // not interned
  values.table(0).add("ref", FieldType::cell(0));
  CHECK_THROWS_AS(values.set(0, 0, "ref", CellRef{0, 3}), IndexError);
  values.table(0).add("flag", FieldType::boolean(), false);
  CHECK_THROWS_AS(values.get(0, 0, "flag"), KeyError);  // absent on that cell
}

TEST_CASE("merge and split policies") {
  Values values(3, {3, 0, 0, 0});
  auto& t = values.table(0);
  t.add("p", FieldType::vector(2));
  t.add("m", FieldType::float64());
  t.add("count", FieldType::int64());
  t.add("alive", FieldType::boolean());
  for (CellId c = 0; c < 3; ++c) {
    values.set(0, c, "p", std::vector<double>{double(c), 10.0 * double(c)});
    values.set(0, c, "m", 1.0 + double(c));
    values.set(0, c, "count", std::int64_t{c + 1});
    values.set(0, c, "alive", c != 1);
  }
  values.set_policy(0, "m", {MergeRule::sum, SplitRule::divide});
  values.set_policy(0, "count", {MergeRule::max, SplitRule::copy});
  values.set_policy(0, "alive", {MergeRule::min, SplitRule::absent});
  CHECK_THROWS_AS(values.set_policy(0, "count", {MergeRule::average, SplitRule::copy}), ValueError);
  CHECK_THROWS_AS(values.set_policy(0, "count", {MergeRule::keep, SplitRule::divide}), ValueError);

  using Edit = detail::ValuesEditAccess;
  Edit::begin_edit(values);
  Edit::on_merge(values, 0, 0, 1);
  Edit::on_merge(values, 0, 0, 2);  // a chain: the average weighs cell 0 twice now
  REQUIRE(std::get<std::vector<double>>(values.get(0, 0, "p")) == std::vector<double>{1.0, 10.0});
  REQUIRE(std::get<double>(values.get(0, 0, "m")) == 6.0);
  REQUIRE(std::get<std::int64_t>(values.get(0, 0, "count")) == 3);
  REQUIRE(std::get<bool>(values.get(0, 0, "alive")) == false);
  const Index created = Edit::on_split(values, 0, 0);
  REQUIRE(created == 3);
  REQUIRE(std::get<double>(values.get(0, 0, "m")) == 3.0);
  REQUIRE(std::get<double>(values.get(0, 3, "m")) == 3.0);
  REQUIRE(!t.get("alive").present(3));
  // Compact: 1 and 2 merged into 0; the new cell 3 moves into the freed id 1.
  const Renaming renaming({3, 0, 0, 0}, {2, 0, 0, 0},
                          {std::vector<Renaming::Change>{{1, 0}, {2, 0}, {3, 1}}});
  Edit::finish_edit(values, {std::vector<std::pair<Index, Index>>{{3, 1}}, {}, {}, {}}, {2, 0, 0, 0},
                    renaming);
  REQUIRE(t.rows() == 2);
  REQUIRE(std::get<std::int64_t>(values.get(0, 1, "count")) == 3);
}

TEST_CASE("raw writes the types cannot hold are found, on the cells that have the field") {
  Values values(2, {3, 2, 1, 0});
  REQUIRE(values.invalid_stored_value().empty());
  Column& state = values.table(2).add("state", FieldType::symbol());  // id 0, no symbol yet
  REQUIRE(values.invalid_stored_value() ==
          "field 'state' of dimension 2, cell 0: symbol id 0 is not in the "
          "symbol table (0 symbols)");
  values.symbols().intern("cell");
  REQUIRE(values.invalid_stored_value().empty());
  state.values<std::int32_t>()[0] = 5;  // a raw write, as through a numpy view
  REQUIRE(values.invalid_stored_value().find("symbol id 5") != std::string::npos);
  state.set_present(0, false);  // what an absent cell holds is not read
  REQUIRE(values.invalid_stored_value().empty());

  Column& ref = values.table(0).add("e", FieldType::cell(1));
  ref.values<std::int64_t>()[2] = 2;  // the complex has two edges: 0 and 1
  REQUIRE(values.invalid_stored_value() ==
          "field 'e' of dimension 0, cell 2: cell reference 2 is out of range for dimension 1 (-1 or 0..1)");
  ref.values<std::int64_t>()[2] = -1;  // no cell
  REQUIRE(values.invalid_stored_value().empty());

  Column& flag = values.table(1).add("on", FieldType::boolean(), false);
  reinterpret_cast<std::uint8_t*>(flag.bytes())[1] = 7;  // the loader reads every bool row
  REQUIRE(values.invalid_stored_value().find("cell 1: bool byte 7") != std::string::npos);
}

TEST_CASE("fuse and replace check every value before writing: a bad one changes nothing") {
  Values values(2, {3, 2, 0, 0});
  values.fuse(0, 1, Record{{"m", 2.0}});
  // The reference is checked with the types: before, the new field 'e' was added and
  // 'm' written before the reference failed, and replace cleared the cell first.
  CHECK_THROWS_AS(values.fuse(0, 1, Record{{"m", 5.0}, {"e", CellRef{1, 7}}}), IndexError);
  CHECK_THROWS_AS(values.replace(0, 1, Record{{"s", Symbol{3}}}), IndexError);
  CHECK_THROWS_AS(values.replace(0, 1, Record{{"w", std::vector<double>{}}}), ValueError);  // no vec0
  REQUIRE(!values.table(0).contains("e"));
  REQUIRE(!values.table(0).contains("s"));
  REQUIRE(values.record(0, 1) == Record{{"m", 2.0}});
}
