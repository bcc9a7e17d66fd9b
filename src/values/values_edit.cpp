#include "values/values_edit.hpp"

#include <algorithm>
#include <cstring>
#include <limits>

namespace topocoll::detail {

void ValuesEditAccess::begin_edit(Values& values) {
  values.editing_ = true;
  // Rows move in place during the edit: numpy views taken before it keep theirs.
  for (int d = 0; d <= values.dimension_; ++d)
    for (const auto& column : values.tables_[d].columns()) column->unshare();
  for (auto& w : values.merge_weights_) w.clear();
}

Index ValuesEditAccess::on_split(Values& values, int d, Index source) {
  FieldTable& t = values.table(d);
  const Index created = static_cast<Index>(t.rows());
  t.resize(t.rows() + 1);
  for (const auto& column : t.columns()) {
    const FieldPolicy p = values.policy(d, *column);
    if (p.split == SplitRule::absent) continue;
    column->copy_row(static_cast<std::size_t>(source), static_cast<std::size_t>(created));
    if (p.split == SplitRule::divide && column->present(static_cast<std::size_t>(source))) {
      auto v = column->values<double>();
      const std::size_t w = static_cast<std::size_t>(column->type().width());
      for (std::size_t k = 0; k < w; ++k) {
        v[static_cast<std::size_t>(source) * w + k] *= 0.5;
        v[static_cast<std::size_t>(created) * w + k] *= 0.5;
      }
    }
  }
  for (auto& hook : values.split_hooks_[d]) hook(t, source, created);
  return created;
}

Index ValuesEditAccess::on_create(Values& values, int d) {
  FieldTable& t = values.table(d);
  const Index created = static_cast<Index>(t.rows());
  t.resize(t.rows() + 1);
  return created;
}

namespace {
template <class T>
void combine(T* s, const T* a, std::size_t n, MergeRule rule, double ws, double wa) {
  for (std::size_t k = 0; k < n; ++k) {
    switch (rule) {
      case MergeRule::average:
        s[k] = static_cast<T>((ws * s[k] + wa * a[k]) / (ws + wa));
        break;
      case MergeRule::sum:
        s[k] = static_cast<T>(s[k] + a[k]);
        break;
      case MergeRule::min:
        s[k] = std::min(s[k], a[k]);
        break;
      case MergeRule::max:
        s[k] = std::max(s[k], a[k]);
        break;
      case MergeRule::keep:
        break;
    }
  }
}
}  // namespace

void ValuesEditAccess::on_merge(Values& values, int d, Index survivor, Index absorbed) {
  FieldTable& t = values.table(d);
  const auto s = static_cast<std::size_t>(survivor), a = static_cast<std::size_t>(absorbed);
  auto& weights = values.merge_weights_[d];
  const auto weight = [&](Index row) {
    const auto it = weights.find(row);
    return it == weights.end() ? 1.0 : it->second;
  };
  const double ws = weight(survivor), wa = weight(absorbed);
  for (const auto& column : t.columns()) {
    if (!column->present(a)) continue;
    if (!column->present(s)) {
      column->copy_row(a, s);
      continue;
    }
    const FieldPolicy p = values.policy(d, *column);
    const std::size_t w = static_cast<std::size_t>(column->type().width());
    switch (column->type().kind()) {
      case FieldKind::float64:
      case FieldKind::vector: {
        auto v = column->values<double>();
        combine(&v[s * w], &v[a * w], w, p.merge, ws, wa);
        break;
      }
      case FieldKind::int64: {
        auto v = column->values<std::int64_t>();
        combine(&v[s], &v[a], 1, p.merge, ws, wa);
        break;
      }
      case FieldKind::boolean: {
        auto v = column->values<std::uint8_t>();
        combine(&v[s], &v[a], 1, p.merge, ws, wa);
        break;
      }
      case FieldKind::symbol:
      case FieldKind::cell:
        break;  // keep
    }
  }
  weights[survivor] = ws + wa;
  for (auto& hook : values.merge_hooks_[d]) hook(t, survivor, absorbed);
}

void ValuesEditAccess::finish_edit(Values& values,
                                   const std::array<std::vector<std::pair<Index, Index>>, 4>& moves,
                                   const Counts& counts, const Renaming& renaming) {
  for (int d = 0; d <= values.dimension_; ++d) {
    FieldTable& t = values.tables_[d];
    for (const auto& [from, to] : moves[static_cast<std::size_t>(d)])
      t.copy_row(static_cast<std::size_t>(from), static_cast<std::size_t>(to));
    t.resize(static_cast<std::size_t>(counts[d]));
  }
  for (int d = 0; d <= values.dimension_; ++d) {
    for (const auto& column : values.tables_[d].columns()) {
      if (column->type().kind() != FieldKind::cell) continue;
      const int target = column->type().cell_dim();
      if (renaming.changes(target).empty() && renaming.before()[target] == renaming.after()[target]) continue;
      auto refs = column->values<std::int64_t>();
      for (std::int64_t& r : refs)
        r = r >= 0 && r < std::numeric_limits<Index>::max() ? renaming(target, static_cast<Index>(r)) : -1;
    }
  }
  for (auto& w : values.merge_weights_) w.clear();
  values.editing_ = false;
}

void ValuesEditAccess::abort_edit(Values& values, const Counts& rows) {
  for (int d = 0; d <= values.dimension_; ++d) values.tables_[d].resize(static_cast<std::size_t>(rows[d]));
  for (auto& w : values.merge_weights_) w.clear();
  values.editing_ = false;
}

ValuesEditAccess::SavedRow ValuesEditAccess::save_row(const Values& values, int d, Index row) {
  SavedRow saved{d, row, {}, {}};
  const auto r = static_cast<std::size_t>(row);
  for (const auto& column : values.table(d).columns()) {
    const std::byte* bytes = column->row_bytes(r);
    saved.bytes.insert(saved.bytes.end(), bytes, bytes + column->type().row_size());
    saved.present.push_back(column->present(r) ? 1 : 0);
  }
  return saved;
}

void ValuesEditAccess::restore_row(Values& values, const SavedRow& saved) {
  const auto r = static_cast<std::size_t>(saved.row);
  std::size_t offset = 0, k = 0;
  for (const auto& column : values.table(saved.dim).columns()) {
    const std::size_t size = column->type().row_size();
    std::memcpy(column->row_bytes(r), saved.bytes.data() + offset, size);
    column->set_present(r, saved.present[k++] != 0);
    offset += size;
  }
}

void ValuesEditAccess::set_rows(Values& values, const Counts& rows) {
  for (int d = 0; d <= values.dimension_; ++d) values.tables_[d].resize(static_cast<std::size_t>(rows[d]));
}

}  // namespace topocoll::detail
