#include "topocoll/lang/source.hpp"

#include <algorithm>
#include <sstream>

namespace topocoll::lang {

Source::Source(std::string name, std::string text) : name_(std::move(name)), text_(std::move(text)) {
  line_starts_.push_back(0);
  for (std::size_t i = 0; i < text_.size(); ++i)
    if (text_[i] == '\n') line_starts_.push_back(static_cast<int>(i + 1));
}

std::pair<int, int> Source::line_column(int offset) const {
  offset = std::clamp(offset, 0, static_cast<int>(text_.size()));
  const auto after = std::upper_bound(line_starts_.begin(), line_starts_.end(), offset);
  const int line = static_cast<int>(after - line_starts_.begin());
  return {line, offset - line_starts_[static_cast<std::size_t>(line - 1)] + 1};
}

std::string_view Source::line(int line) const {
  if (line < 1 || line > static_cast<int>(line_starts_.size())) return {};
  const auto begin = static_cast<std::size_t>(line_starts_[static_cast<std::size_t>(line - 1)]);
  std::size_t end = text_.find('\n', begin);
  if (end == std::string::npos) end = text_.size();
  if (end > begin && text_[end - 1] == '\r') --end;
  return std::string_view(text_).substr(begin, end - begin);
}

std::string Source::render(Span span, std::string_view message) const {
  const auto [line_no, column] = line_column(span.begin);
  const std::string_view text = line(line_no);
  std::ostringstream out;
  out << name_ << ':' << line_no << ':' << column << ": error: " << message << '\n';
  const std::string number = std::to_string(line_no);
  out << ' ' << number << " | " << text << '\n';
  out << ' ' << std::string(number.size(), ' ') << " | ";
  // Tabs stay tabs under the caret so that it lines up however the terminal shows them.
  for (int i = 0; i + 1 < column && i < static_cast<int>(text.size()); ++i)
    out << (text[static_cast<std::size_t>(i)] == '\t' ? '\t' : ' ');
  const int on_line = static_cast<int>(text.size()) - (column - 1);
  const int width = std::clamp(span.end - span.begin, 1, std::max(1, on_line));
  out << '^' << std::string(static_cast<std::size_t>(width - 1), '~');
  return out.str();
}

SyntaxError::SyntaxError(const Source& source, Span span, std::string message)
    : ValueError(source.render(span, message)), file_(source.name()), message_(std::move(message)) {
  std::tie(line_, column_) = source.line_column(span.begin);
}

namespace {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string nearest_name(std::string_view name, const std::vector<std::string>& candidates) {
  const std::size_t limit = std::max<std::size_t>(1, (name.size() + 2) / 3);
  std::string best;
  std::size_t best_distance = limit + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(name, c);
    if (d > 0 && d < best_distance) best = c, best_distance = d;
  }
  return best;
}

std::string did_you_mean(std::string_view name, const std::vector<std::string>& candidates) {
  const std::string best = nearest_name(name, candidates);
  return best.empty() ? std::string() : " (did you mean '" + best + "'?)";
}

}  // namespace topocoll::lang
