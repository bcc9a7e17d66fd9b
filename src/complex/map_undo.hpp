#pragma once
// The undo log of Complex::edit on a combinatorial map: instead of copying the map
// before an edit, each operation first saves the darts and attributes it may change
// (the star of the cell it works on: every cell that shares a dart with it, whose
// darts are the only ones CGAL's split, insert, remove and contract operations
// relink or reassign) and records the darts and attributes it creates. A failed
// edit puts the saved state back: new darts and attributes are erased, erased ones
// recreated, and every saved dart relinked as it was, so that the map equals the
// one before the edit up to the addresses of recreated darts.
//
// The log costs what the operations touch; it never walks the map.
#include <array>
#include <cstdint>
#include <tuple>
#include <type_traits>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "core/check.hpp"

namespace topocoll::detail {

template <class Map, int D>
class MapUndoLog {
 public:
  using Dart = typename Map::Dart_handle;
  template <int i>
  using Attr = typename Map::template Attribute_handle<i>::type;

  bool active() const { return active_; }
  void begin() {
    clear();
    active_ = true;
  }
  void clear() {
    active_ = false;
    darts_.clear();
    dart_index_.clear();
    created_darts_.clear();
    clear_attributes(std::make_integer_sequence<int, D + 1>{});
  }

  /// Saves every cell that shares a dart with the i-cell of x or with the darts
  /// before and after them around their 2-cells (its star, its boundary included):
  /// their darts, as they are now, and the attributes these darts carry.
  template <int i>
  void save_star(Map& m, Dart x) {
    if (!active_) return;
    std::vector<Dart> own;
    for (auto it = m.template darts_of_cell<i>(x).begin(); it != m.template darts_of_cell<i>(x).end(); ++it)
      own.push_back(it);
    clear_expanded(std::make_integer_sequence<int, D + 1>{});
    // A dart belongs to the vertex it starts at: the end vertex of a dart on the
    // boundary (no dart runs back) is reached through its neighbours in the loop.
    for (Dart y : own)
      for (Dart z : {y, m.template beta<1>(y), m.template beta<0>(y)})
        if (z != m.null_dart_handle) save_cells_of(m, z, std::make_integer_sequence<int, D + 1>{});
  }

  /// The darts an operation created (all of them new; an address may be one a
  /// removal freed earlier in the edit).
  void created(const std::vector<Dart>& darts) {
    if (!active_) return;
    for (Dart x : darts) created_darts_.insert(&*x);
  }
  template <int i>
  void created_attribute(Attr<i> a) {
    if (!active_) return;
    std::get<i>(attributes_).created.insert(&*a);
  }

  /// Puts the map back as it was when begin() was called, then clears the log.
  /// `recreated(std::integral_constant<int, i>, handle)` is called for each
  /// i-attribute that had to be made again (its old handle is gone).
  template <class Recreated>
  void rollback(Map& m, Recreated&& recreated);
  /// The ids of the saved i-attributes: the cells of the complex the operations
  /// touched, as they were.
  template <int i>
  std::vector<Index> saved_ids() const {
    std::vector<Index> out;
    for (const auto& s : std::get<i>(attributes_).saved) out.push_back(s.info);
    return out;
  }

 private:
  struct SavedDart {
    Dart handle;
    std::array<Dart, D + 1> beta{};
    std::array<const void*, D + 1> attribute{};
    Dart replacement;  // the dart recreated in its place, if it was erased
  };
  template <int i>
  struct SavedAttribute {
    using Type = typename Map::template Attribute_type<i>::type;
    Attr<i> handle;
    Index info = 0;
    typename Map::Point point{};
    Dart dart;
    std::size_t refs = 0;
    Attr<i> replacement;
    bool erased = false;  // found at rollback, before anything is allocated there
  };
  template <int i>
  struct AttributeLog {
    std::vector<SavedAttribute<i>> saved;
    std::unordered_map<const void*, std::size_t> index;  // saved attribute by address
    std::unordered_set<const void*> expanded;            // cells whose darts are saved
    std::unordered_set<const void*> created;
  };
  template <int... i>
  void clear_expanded(std::integer_sequence<int, i...>) {
    (std::get<i>(attributes_).expanded.clear(), ...);
  }
  template <int... i>
  void clear_attributes(std::integer_sequence<int, i...>) {
    ((std::get<i>(attributes_) = AttributeLog<i>{}), ...);
  }

  template <int... i>
  void save_cells_of(Map& m, Dart y, std::integer_sequence<int, i...>) {
    (save_cell<i>(m, y), ...);
  }
  template <int i>
  void save_cell(Map& m, Dart y) {
    auto& log = std::get<i>(attributes_);
    // The cell's darts, once per call of save_star (a later operation may have
    // merged more darts into the cell, so each operation expands it again).
    const Attr<i> a = m.template attribute<i>(y);
    if (a == Map::null_handle || log.expanded.insert(&*a).second)
      for (auto it = m.template darts_of_cell<i>(y).begin(); it != m.template darts_of_cell<i>(y).end(); ++it)
        save_dart(m, it);
  }
  template <int i>
  bool created_attr(const void* a) const {
    return std::get<i>(attributes_).created.count(a) != 0;
  }

  void save_dart(Map& m, Dart x) {
    if (created_darts_.count(&*x)) return;  // new in this edit
    if (!dart_index_.try_emplace(&*x, darts_.size()).second) return;
    SavedDart s{x, {}, {}, Map::null_handle};
    for (int j = 0; j <= D; ++j) s.beta[static_cast<std::size_t>(j)] = m.beta(x, static_cast<unsigned>(j));
    save_attributes_of(m, s, std::make_integer_sequence<int, D + 1>{});
    darts_.push_back(s);
  }
  template <int... i>
  void save_attributes_of(Map& m, SavedDart& s, std::integer_sequence<int, i...>) {
    (save_attribute<i>(m, s), ...);
  }
  template <int i>
  void save_attribute(Map& m, SavedDart& s) {
    const Attr<i> a = m.template attribute<i>(s.handle);
    s.attribute[i] = a == Map::null_handle ? nullptr : &*a;
    if (a == Map::null_handle || created_attr<i>(&*a)) return;
    auto& log = std::get<i>(attributes_);
    if (!log.index.try_emplace(&*a, log.saved.size()).second) return;
    SavedAttribute<i> saved{a, a->info(), {}, a->dart(), m.template get_attribute_ref_counting<i>(a),
                            Map::null_handle};
    if constexpr (i == 0) saved.point = a->point();
    log.saved.push_back(saved);
  }

  // -- rollback, in its order ----------------------------------------------------
  template <int... i>
  void erase_created_attributes(Map& m, std::integer_sequence<int, i...>) {
    (erase_created<i>(m), ...);
  }
  template <int i>
  void erase_created(Map& m);
  template <int... i>
  void recreate_attributes(Map& m, std::integer_sequence<int, i...>) {
    (recreate<i>(m), ...);
  }
  template <int i>
  void recreate(Map& m);
  template <int... i>
  void find_erased_attributes(Map& m, std::integer_sequence<int, i...>) {
    (find_erased<i>(m), ...);
  }
  template <int i>
  void find_erased(Map& m);
  template <int... i>
  void restore_attributes(Map& m, std::integer_sequence<int, i...>) {
    (restore_attribute_state<i>(m), ...);
  }
  template <int i>
  void restore_attribute_state(Map& m);
  template <int... i>
  void relink_attributes(Map& m, const SavedDart& s, Dart target, std::integer_sequence<int, i...>) {
    (m.template raw_set_attribute<i>(target, attribute_now<i>(s.attribute[i])), ...);
  }
  template <class Recreated, int... i>
  void report_recreated(Recreated& recreated, std::integer_sequence<int, i...>) const {
    auto each = [&](auto dim) {
      for (const auto& s : std::get<decltype(dim)::value>(attributes_).saved)
        if (s.replacement != Map::null_handle) recreated(dim, s.replacement);
    };
    (each(std::integral_constant<int, i>{}), ...);
  }
  template <int i>
  Attr<i> attribute_now(const void* a) const {
    if (!a) return Map::null_handle;
    const auto& log = std::get<i>(attributes_);
    const auto it = log.index.find(a);
    TC_REQUIRE(it != log.index.end(), std::logic_error,
               "internal error: the undo log of an edit lost a " << i << "-attribute");
    const auto& saved = log.saved[it->second];
    return saved.replacement != Map::null_handle ? saved.replacement : saved.handle;
  }
  Dart dart_now(Dart x) const {
    const auto it = dart_index_.find(&*x);
    if (it == dart_index_.end()) return x;  // never changed
    const SavedDart& s = darts_[it->second];
    return s.replacement != Map::null_handle ? s.replacement : s.handle;
  }
  bool original_alive(Map& m, Dart x) const { return m.is_dart_used(x) && !created_darts_.count(&*x); }

  bool active_ = false;
  std::vector<SavedDart> darts_;
  std::unordered_map<const void*, std::size_t> dart_index_;
  std::unordered_set<const void*> created_darts_;
  // One log per attribute dimension.
  template <int... i>
  static auto attribute_logs(std::integer_sequence<int, i...>) -> std::tuple<AttributeLog<i>...>;
  decltype(attribute_logs(std::make_integer_sequence<int, D + 1>{})) attributes_;
};

template <class Map, int D>
template <int i>
void MapUndoLog<Map, D>::erase_created(Map& m) {
  auto& log = std::get<i>(attributes_);
  auto& container = m.template attributes<i>();
  for (const void* address : log.created) {
    // Still in use: an attribute the edit made (an address the edit freed reads as
    // unused and was erased already).
    auto* object = const_cast<typename SavedAttribute<i>::Type*>(
        static_cast<const typename SavedAttribute<i>::Type*>(address));
    const Attr<i> a = container.iterator_to(*object);
    if (m.template is_attribute_used<i>(a)) m.template erase_attribute<i>(a);
  }
}

template <class Map, int D>
template <int i>
void MapUndoLog<Map, D>::find_erased(Map& m) {
  for (auto& s : std::get<i>(attributes_).saved)
    s.erased = created_attr<i>(&*s.handle) || !m.template is_attribute_used<i>(s.handle);
}

template <class Map, int D>
template <int i>
void MapUndoLog<Map, D>::recreate(Map& m) {
  for (auto& s : std::get<i>(attributes_).saved) {
    if (!s.erased) continue;
    if constexpr (i == 0)
      s.replacement = m.template create_attribute<0>(s.point);
    else
      s.replacement = m.template create_attribute<i>();
  }
}

template <class Map, int D>
template <int i>
void MapUndoLog<Map, D>::restore_attribute_state(Map& m) {
  for (auto& s : std::get<i>(attributes_).saved) {
    const Attr<i> a = s.replacement != Map::null_handle ? s.replacement : s.handle;
    a->info() = s.info;
    if constexpr (i == 0) a->point() = s.point;
    m.template set_dart_of_attribute<i>(a, dart_now(s.dart));
    m.template init_attribute_ref_counting<i>(a);
    for (std::size_t k = 0; k < s.refs; ++k) m.template inc_attribute_ref_counting<i>(a);
  }
}

template <class Map, int D>
template <class Recreated>
void MapUndoLog<Map, D>::rollback(Map& m, Recreated&& recreated) {
  // Which saved darts and attributes the operations erased, before anything is
  // freed or allocated (a new element may take a freed address).
  std::vector<std::uint8_t> erased(darts_.size());
  for (std::size_t k = 0; k < darts_.size(); ++k) erased[k] = !original_alive(m, darts_[k].handle);
  find_erased_attributes(m, std::make_integer_sequence<int, D + 1>{});
  // Attribute counts are restored from the log below; erasing must not free any.
  const bool automatic = m.are_attributes_automatically_managed();
  m.raw_set_automatic_attributes_management(false);
  for (const void* address : created_darts_) {
    auto* object = const_cast<typename Map::Dart*>(static_cast<const typename Map::Dart*>(address));
    const Dart x = m.darts().iterator_to(*object);
    if (m.is_dart_used(x)) m.erase_dart(x);
  }
  erase_created_attributes(m, std::make_integer_sequence<int, D + 1>{});
  recreate_attributes(m, std::make_integer_sequence<int, D + 1>{});
  for (std::size_t k = 0; k < darts_.size(); ++k)
    if (erased[k]) darts_[k].replacement = m.create_dart();
  for (const SavedDart& s : darts_) {
    const Dart target = s.replacement != Map::null_handle ? s.replacement : s.handle;
    for (int j = 0; j <= D; ++j) {
      const Dart b = s.beta[static_cast<std::size_t>(j)];
      if (b == m.null_dart_handle)
        m.raw_unlink_beta(target, static_cast<unsigned>(j));
      else
        m.raw_link_beta(target, dart_now(b), static_cast<unsigned>(j));
    }
    relink_attributes(m, s, target, std::make_integer_sequence<int, D + 1>{});
  }
  restore_attributes(m, std::make_integer_sequence<int, D + 1>{});
  m.raw_set_automatic_attributes_management(automatic);
  report_recreated(recreated, std::make_integer_sequence<int, D + 1>{});
  clear();
}

}  // namespace topocoll::detail
