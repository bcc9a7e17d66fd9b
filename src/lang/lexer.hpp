#pragma once
// The MGS lexer: the text becomes tokens with their spans. Comments are OCaml's
// (* ... *) (nested) and // to the end of the line; symbols are written `name or
// 'name (the seed's 'name' too: its closing quote is typesetting); <undef> is one
// token. Errors (an unterminated comment or string, a stray character) are thrown as
// SyntaxError at the place they start.
#include <string>
#include <vector>

#include "topocoll/lang/source.hpp"

namespace topocoll::lang {

enum class Tok : std::uint8_t {
  end,
  ident,
  integer,
  real,
  string,
  symbol,    ///< `name or 'name (text: the name)
  undef,     ///< <undef>
  ellipsis,  ///< ... (a listing's elision; an error wherever it is parsed)
  punct,     ///< operators and brackets (text: the operator)
};

struct Token {
  Tok kind = Tok::end;
  std::string text;
  Span span;
  bool is(std::string_view punct) const { return kind == Tok::punct && text == punct; }
  bool is_word(std::string_view word) const { return kind == Tok::ident && text == word; }
};

/// Every token of the source, ending with one Tok::end.
std::vector<Token> tokenize(const Source& source);

/// A token's kind as the parser names it in "expected ..., found ..." messages.
std::string describe(const Token& token);

}  // namespace topocoll::lang
