#include "lang/lexer.hpp"

#include <array>
#include <cctype>

namespace topocoll::lang {

namespace {

bool ident_start(char c) {
  return std::isalpha(static_cast<unsigned char>(c)) || c == '_';
}
bool ident_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
}
bool digit(char c) {
  return std::isdigit(static_cast<unsigned char>(c)) != 0;
}

// Longest first, so that "=>" is not read as "=" then ">".
constexpr std::array<std::string_view, 31> operators{
    ";;", ":=", "=>", "==", "!=", "<=", ">=", "&&", "||", "->", "::", ";", ":", ",", ".", "(",
    ")",  "{",  "}",  "[",  "]",  "+",  "-",  "*",  "/",  "<",  ">",  "=", "@", "~", "\\"};
constexpr std::array<std::string_view, 3> single_more{"!", "|", "?"};

class Lexer {
 public:
  explicit Lexer(const Source& source) : source_(source), text_(source.text()) {}

  std::vector<Token> run() {
    std::vector<Token> tokens;
    for (;;) {
      skip_blank_and_comments();
      if (at_ >= size()) break;
      tokens.push_back(next());
    }
    tokens.push_back({Tok::end, "", {size(), size()}});
    return tokens;
  }

 private:
  int size() const { return static_cast<int>(text_.size()); }
  char peek(int ahead = 0) const {
    return at_ + ahead < size() ? text_[static_cast<std::size_t>(at_ + ahead)] : '\0';
  }
  bool starts(std::string_view s) const {
    return std::string_view(text_).substr(static_cast<std::size_t>(at_)).starts_with(s);
  }
  [[noreturn]] void fail(Span span, const std::string& message) const {
    throw SyntaxError(source_, span, message);
  }

  void skip_blank_and_comments() {
    for (;;) {
      while (at_ < size() && std::isspace(static_cast<unsigned char>(peek()))) ++at_;
      if (starts("//")) {
        while (at_ < size() && peek() != '\n') ++at_;
      } else if (starts("(*")) {
        skip_block_comment();
      } else {
        return;
      }
    }
  }

  void skip_block_comment() {
    const int start = at_;
    int depth = 0;
    while (at_ < size()) {
      if (starts("(*")) {
        ++depth, at_ += 2;
      } else if (starts("*)")) {
        at_ += 2;
        if (--depth == 0) return;
      } else {
        ++at_;
      }
    }
    fail({start, start + 2}, "unterminated comment: this (* has no closing *)");
  }

  Token next() {
    const int start = at_;
    const char c = peek();
    if (ident_start(c)) return word(start);
    if (digit(c)) return number(start);
    if (c == '"') return string(start);
    if ((c == '`' || c == '\'') && ident_start(peek(1))) return symbol(start);
    if (starts("<undef>")) return take(Tok::undef, start, 7);
    if (starts("...")) return take(Tok::ellipsis, start, 3);
    for (std::string_view op : operators)
      if (starts(op)) return take(Tok::punct, start, static_cast<int>(op.size()));
    for (std::string_view op : single_more)
      if (starts(op)) return take(Tok::punct, start, 1);
    fail({start, start + 1}, std::string("unexpected character '") + c + "'");
  }

  Token take(Tok kind, int start, int length) {
    at_ += length;
    return {
        kind, text_.substr(static_cast<std::size_t>(start), static_cast<std::size_t>(length)), {start, at_}};
  }

  Token word(int start) {
    while (ident_char(peek())) ++at_;
    return {Tok::ident, slice(start, at_), {start, at_}};
  }

  Token number(int start) {
    bool real = false;
    while (digit(peek())) ++at_;
    if (peek() == '.' && digit(peek(1))) {
      real = true;
      ++at_;
      while (digit(peek())) ++at_;
    }
    if ((peek() == 'e' || peek() == 'E') &&
        (digit(peek(1)) || ((peek(1) == '-' || peek(1) == '+') && digit(peek(2))))) {
      real = true;
      at_ += 2;
      while (digit(peek())) ++at_;
    }
    if (ident_start(peek())) fail({start, at_ + 1}, "malformed number '" + slice(start, at_ + 1) + "'");
    return {real ? Tok::real : Tok::integer, slice(start, at_), {start, at_}};
  }

  Token string(int start) {
    ++at_;
    std::string value;
    while (at_ < size() && peek() != '"' && peek() != '\n') {
      if (peek() == '\\' && (peek(1) == '"' || peek(1) == '\\')) ++at_;
      value += peek();
      ++at_;
    }
    if (peek() != '"')
      fail({start, start + 1}, "unterminated string: this \" has no closing quote on its line");
    ++at_;
    return {Tok::string, value, {start, at_}};
  }

  Token symbol(int start) {
    const char quote = peek();
    ++at_;
    while (ident_char(peek())) ++at_;
    Token t{Tok::symbol, slice(start + 1, at_), {start, at_}};
    // The seed's 'e1': a closing quote right after the name belongs to it.
    if (quote == '\'' && peek() == '\'' && !ident_start(peek(1))) t.span.end = ++at_;
    return t;
  }

  std::string slice(int from, int to) const {
    return text_.substr(static_cast<std::size_t>(from),
                        static_cast<std::size_t>(std::min(to, size()) - from));
  }

  const Source& source_;
  const std::string& text_;
  int at_ = 0;
};

}  // namespace

std::vector<Token> tokenize(const Source& source) {
  return Lexer(source).run();
}

std::string describe(const Token& token) {
  switch (token.kind) {
    case Tok::end:
      return "the end of the text";
    case Tok::ident:
      return "'" + token.text + "'";
    case Tok::integer:
    case Tok::real:
      return "the number " + token.text;
    case Tok::string:
      return "a string";
    case Tok::symbol:
      return "the symbol `" + token.text;
    case Tok::undef:
      return "<undef>";
    case Tok::ellipsis:
      return "'...'";
    case Tok::punct:
      return "'" + token.text + "'";
  }
  return "?";
}

}  // namespace topocoll::lang
