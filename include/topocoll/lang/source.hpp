#pragma once
// MGS program text and the errors found in it. Every error names the file, line and
// column, shows the line with a caret under the culprit and says what was expected:
//   neurulation.mgs:12:9: error: unknown field 'kk' of Edge (did you mean 'k'?)
//      12 |   e + { kk = 1.0 }
//         |         ^~
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "topocoll/core/error.hpp"

namespace topocoll::lang {

/// A half-open range of byte offsets into a source text.
struct Span {
  int begin = 0, end = 0;
  static Span cover(Span a, Span b) {
    return {a.begin < b.begin ? a.begin : b.begin, a.end > b.end ? a.end : b.end};
  }
};

/// One program text with its name (a path, or "<string>"), shared by the spans of
/// everything compiled from it.
class Source {
 public:
  Source(std::string name, std::string text);
  const std::string& name() const { return name_; }
  const std::string& text() const { return text_; }
  /// 1-based line and column of a byte offset.
  std::pair<int, int> line_column(int offset) const;
  /// The line `line` (1-based) without its end of line.
  std::string_view line(int line) const;
  /// "file:line:col: error: message", the line, and a caret under `span`.
  std::string render(Span span, std::string_view message) const;

 private:
  std::string name_, text_;
  std::vector<int> line_starts_;
};

/// An error in a program (lexical, syntax, name, type, lowering). A ValueError, so
/// every binding that maps ValueError shows it; `message()` is the bare message,
/// what() the rendered one with file, line, column and caret.
class SyntaxError : public ValueError {
 public:
  SyntaxError(const Source& source, Span span, std::string message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_, message_;
  int line_ = 0, column_ = 0;
};

/// The candidate nearest to `name` by edit distance, if near enough to be a likely
/// typo (at most a third of the name's length, at least one edit); "" otherwise.
std::string nearest_name(std::string_view name, const std::vector<std::string>& candidates);
/// " (did you mean 'x'?)" when nearest_name finds one, "" otherwise.
std::string did_you_mean(std::string_view name, const std::vector<std::string>& candidates);

}  // namespace topocoll::lang
