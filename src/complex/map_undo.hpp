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
#include <algorithm>
#include <array>
#include <cstdint>
#include <tuple>
#include <type_traits>
#include <unordered_map>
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
  /// Starts the log of an edit of a map whose cells of dimension d hold the ids
  /// 0..ids_before[d]-1.
  void begin(Map& m, const Counts& ids_before) {
    clear();
    active_ = true;
    for_each_dim([&](auto i) { log<i>().ids_before = static_cast<Index>(ids_before[i]); });
    // Two marks on the calling thread tell saved and created darts apart without
    // a lookup (an address may be freed and taken again within one edit).
    saved_mark_ = m.get_new_mark();
    created_mark_ = m.get_new_mark();
  }
  /// Gives the marks back (after the edit succeeded or was undone); the saved ids
  /// stay readable until the next begin().
  void release_marks(Map& m) {
    if (!active_) return;
    for (const SavedDart& s : darts_)
      if (m.is_dart_used(s.handle) && m.is_marked(s.handle, saved_mark_)) m.unmark(s.handle, saved_mark_);
    for (Dart x : created_darts_)
      if (m.is_dart_used(x) && m.is_marked(x, created_mark_)) m.unmark(x, created_mark_);
    m.free_mark(saved_mark_);
    m.free_mark(created_mark_);
    active_ = false;
  }
  void clear() {
    active_ = false;
    darts_.clear();
    created_darts_.clear();
    for_each_dim([&](auto i) {
      auto& l = log<i>();
      for (const auto& s : l.saved) l.position_of_id[static_cast<std::size_t>(s.info)] = -1;
      l.saved.clear();
      l.index.clear();
      l.expanded.clear();
      l.created.clear();
    });
  }

  /// Saves every cell that shares a dart with the i-cell of x or with the darts
  /// before and after them around their 2-cells (its star, its boundary included):
  /// their darts, as they are now, and the attributes these darts carry. (Fewer
  /// cells do not do: CGAL's operations relink and reassign darts across the star.)
  template <int i>
  void save_star(Map& m, Dart x) {
    if (!active_) return;
    std::vector<Dart> own;
    for (auto it = m.template darts_of_cell<i>(x).begin(); it != m.template darts_of_cell<i>(x).end(); ++it)
      own.push_back(it);
    for_each_dim([&](auto j) { log<j>().expanded.clear(); });
    // A dart belongs to the vertex it starts at: the end vertex of a dart on the
    // boundary (no dart runs back) is reached through its neighbours in the loop.
    for (Dart y : own)
      for (Dart z : {y, m.template beta<1>(y), m.template beta<0>(y)})
        if (z != m.null_dart_handle) for_each_dim([&](auto j) { save_cell<j>(m, z); });
  }

  /// The darts an operation created (all of them new; an address may be one a
  /// removal freed earlier in the edit).
  void created(Map& m, const std::vector<Dart>& darts) {
    if (!active_) return;
    for (Dart x : darts) {
      m.mark(x, created_mark_);
      created_darts_.push_back(x);
    }
  }
  template <int i>
  void created_attribute(Attr<i> a) {
    if (!active_) return;
    log<i>().created.push_back(a);
  }

  /// Puts the map back as it was when begin() was called, then gives the marks
  /// back and clears the log.
  /// `recreated(std::integral_constant<int, i>, handle)` is called for each
  /// i-attribute that had to be made again (its old handle is gone).
  template <class Recreated>
  void rollback(Map& m, Recreated&& recreated);
  /// The ids of the saved i-attributes: the cells of the complex the operations
  /// touched, as they were.
  template <int i>
  std::vector<Index> saved_ids() const {
    std::vector<Index> out;
    for (const auto& s : log<i>().saved) out.push_back(s.info);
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
    // The position in `saved` of each saved cell id (-1: not saved). Kept across
    // edits and reset entry by entry, so that an edit never clears a whole table.
    std::vector<std::int32_t> position_of_id;
    std::unordered_map<const void*, std::size_t> index;  // by address, built by rollback
    std::vector<const void*> expanded;                   // cells whose darts this call saved
    std::vector<Attr<i>> created;
    Index ids_before = 0;  // ids from here on are cells of this edit
  };
  /// Calls f(std::integral_constant<int, i>) for every cell dimension i = 0..D.
  template <class F>
  static void for_each_dim(F&& f) {
    [&]<int... i>(std::integer_sequence<int, i...>) {
      (f(std::integral_constant<int, i>{}), ...);
    }(std::make_integer_sequence<int, D + 1>{});
  }
  template <int i>
  AttributeLog<i>& log() {
    return std::get<i>(attributes_);
  }
  template <int i>
  const AttributeLog<i>& log() const {
    return std::get<i>(attributes_);
  }

  template <int i>
  void save_cell(Map& m, Dart y) {
    auto& l = log<i>();
    // The cell's darts, once per call of save_star (a later operation may have
    // merged more darts into the cell, so each operation expands it again).
    const Attr<i> a = m.template attribute<i>(y);
    if (a != Map::null_handle) {
      // A star has a few dozen cells: a scan beats a hash set here.
      if (std::find(l.expanded.begin(), l.expanded.end(), &*a) != l.expanded.end()) return;
      l.expanded.push_back(&*a);
    }
    for (auto it = m.template darts_of_cell<i>(y).begin(); it != m.template darts_of_cell<i>(y).end(); ++it)
      save_dart(m, it);
  }
  /// Cells this edit made hold the ids from the count before it on.
  template <int i>
  bool created_attr(Attr<i> a) const {
    return a->info() >= log<i>().ids_before;
  }

  void save_dart(Map& m, Dart x) {
    // New in this edit (erased on rollback), or saved already.
    if (m.is_marked(x, created_mark_) || m.is_marked(x, saved_mark_)) return;
    m.mark(x, saved_mark_);
    SavedDart s{x, {}, {}, Map::null_handle};
    for (int j = 0; j <= D; ++j) s.beta[static_cast<std::size_t>(j)] = m.beta(x, static_cast<unsigned>(j));
    for_each_dim([&](auto i) { save_attribute<i>(m, s); });
    darts_.push_back(s);
  }
  template <int i>
  void save_attribute(Map& m, SavedDart& s) {
    const Attr<i> a = m.template attribute<i>(s.handle);
    s.attribute[i] = a == Map::null_handle ? nullptr : &*a;
    if (a == Map::null_handle || created_attr<i>(a)) return;
    auto& l = log<i>();
    const auto id = static_cast<std::size_t>(a->info());
    if (id >= l.position_of_id.size())
      l.position_of_id.resize(std::max(id + 1, 2 * l.position_of_id.size()), -1);
    if (l.position_of_id[id] >= 0) return;
    l.position_of_id[id] = static_cast<std::int32_t>(l.saved.size());
    SavedAttribute<i> saved{
        a, a->info(), {}, a->dart(), m.template get_attribute_ref_counting<i>(a), Map::null_handle};
    if constexpr (i == 0) saved.point = a->point();
    l.saved.push_back(saved);
  }

  // -- rollback, in its order ----------------------------------------------------
  template <int i>
  void erase_created(Map& m);
  template <int i>
  void find_erased(Map& m);
  template <int i>
  void recreate(Map& m);
  template <int i>
  void restore_attribute_state(Map& m);

  template <int i>
  Attr<i> attribute_now(const void* a) const {
    if (!a) return Map::null_handle;
    const auto& l = log<i>();
    const auto it = l.index.find(a);
    TC_REQUIRE(it != l.index.end(), std::logic_error,
               "internal error: the undo log of an edit lost a " << i << "-attribute");
    const auto& saved = l.saved[it->second];
    return saved.replacement != Map::null_handle ? saved.replacement : saved.handle;
  }
  Dart dart_now(Dart x) const {
    const auto it = dart_index_.find(&*x);
    if (it == dart_index_.end()) return x;  // never changed (dart_index_ is built by rollback)
    const SavedDart& s = darts_[it->second];
    return s.replacement != Map::null_handle ? s.replacement : s.handle;
  }
  bool original_alive(Map& m, Dart x) const { return m.is_dart_used(x) && !m.is_marked(x, created_mark_); }

  bool active_ = false;
  std::vector<SavedDart> darts_;
  std::unordered_map<const void*, std::size_t> dart_index_;
  std::vector<Dart> created_darts_;
  typename Map::size_type saved_mark_ = 0, created_mark_ = 0;
  // One log per attribute dimension.
  template <int... i>
  static auto attribute_logs(std::integer_sequence<int, i...>) -> std::tuple<AttributeLog<i>...>;
  decltype(attribute_logs(std::make_integer_sequence<int, D + 1>{})) attributes_;
};

template <class Map, int D>
template <int i>
void MapUndoLog<Map, D>::erase_created(Map& m) {
  // Still in use with an id of this edit: an attribute the edit made (an address
  // freed again reads as unused, or holds another new cell, erased once).
  for (const Attr<i> a : log<i>().created)
    if (m.template is_attribute_used<i>(a) && created_attr<i>(a)) m.template erase_attribute<i>(a);
}

template <class Map, int D>
template <int i>
void MapUndoLog<Map, D>::find_erased(Map& m) {
  for (auto& s : log<i>().saved)
    s.erased = !m.template is_attribute_used<i>(s.handle) || s.handle->info() != s.info;
}

template <class Map, int D>
template <int i>
void MapUndoLog<Map, D>::recreate(Map& m) {
  for (auto& s : log<i>().saved) {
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
  for (auto& s : log<i>().saved) {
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
  dart_index_.clear();
  for (std::size_t k = 0; k < darts_.size(); ++k) dart_index_.emplace(&*darts_[k].handle, k);
  for_each_dim([&](auto i) {
    find_erased<i>(m);
    auto& l = log<i>();
    l.index.clear();
    for (std::size_t k = 0; k < l.saved.size(); ++k) l.index.emplace(&*l.saved[k].handle, k);
  });
  // Attribute counts are restored from the log below; erasing must not free any.
  const bool automatic = m.are_attributes_automatically_managed();
  m.raw_set_automatic_attributes_management(false);
  // Saved darts give their mark back before new darts go (an erased dart takes
  // its mark's count with it; the recreated ones start unmarked).
  for (std::size_t k = 0; k < darts_.size(); ++k)
    if (!erased[k] && m.is_marked(darts_[k].handle, saved_mark_)) m.unmark(darts_[k].handle, saved_mark_);
  for (Dart x : created_darts_)
    if (m.is_dart_used(x) && m.is_marked(x, created_mark_)) m.erase_dart(x);
  m.free_mark(saved_mark_);
  m.free_mark(created_mark_);
  for_each_dim([&](auto i) {
    erase_created<i>(m);
    recreate<i>(m);
  });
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
    for_each_dim([&](auto i) { m.template raw_set_attribute<i>(target, attribute_now<i>(s.attribute[i])); });
  }
  for_each_dim([&](auto i) { restore_attribute_state<i>(m); });
  m.raw_set_automatic_attributes_management(automatic);
  for_each_dim([&](auto i) {
    for (const auto& s : log<i>().saved)
      if (s.replacement != Map::null_handle) recreated(i, s.replacement);
  });
  active_ = false;
  clear();
}

}  // namespace topocoll::detail
