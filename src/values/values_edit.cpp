#include "values/values_edit.hpp"

#include <algorithm>

namespace topocoll::detail {

void ValuesEditAccess::begin_edit(Values& values) {
  values.editing_ = true;
  for (auto& w : values.merge_weights_) w.clear();
}

Index ValuesEditAccess::on_split(Values& values, int d, Index source) {
  FieldTable& t = values.table(d);
  const Index created = static_cast<Index>(t.rows());
  t.resize(t.rows() + 1);
  if (!values.merge_weights_[d].empty()) values.merge_weights_[d].resize(t.rows(), 1.0);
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
  if (!values.merge_weights_[d].empty()) values.merge_weights_[d].resize(t.rows(), 1.0);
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
  if (weights.empty()) weights.assign(t.rows(), 1.0);
  const double ws = weights[s], wa = weights[a];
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
  weights[s] = ws + wa;
  for (auto& hook : values.merge_hooks_[d]) hook(t, survivor, absorbed);
}

void ValuesEditAccess::finish_edit(Values& values, const Renumbering& new_to_old,
                                   const Renumbering& old_to_new) {
  for (int d = 0; d <= values.dimension_; ++d) values.tables_[d].gather(new_to_old[d]);
  for (int d = 0; d <= values.dimension_; ++d) {
    for (const auto& column : values.tables_[d].columns()) {
      if (column->type().kind() != FieldKind::cell) continue;
      const auto& map = old_to_new[column->type().cell_dim()];
      auto refs = column->values<std::int64_t>();
      for (std::size_t i = 0; i < refs.size(); ++i) {
        const std::int64_t r = refs[i];
        refs[i] =
            (r >= 0 && static_cast<std::size_t>(r) < map.size()) ? map[static_cast<std::size_t>(r)] : -1;
      }
    }
  }
  for (auto& w : values.merge_weights_) w.clear();
  values.editing_ = false;
}

void ValuesEditAccess::abort_edit(Values& values) {
  for (auto& w : values.merge_weights_) w.clear();
  values.editing_ = false;
}

void ValuesEditAccess::set_rows(Values& values, const Counts& rows) {
  for (int d = 0; d <= values.dimension_; ++d) values.tables_[d].resize(static_cast<std::size_t>(rows[d]));
}

}  // namespace topocoll::detail
