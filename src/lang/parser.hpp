#pragma once
// The MGS parser: hand-written recursive descent over the lexer's tokens, one
// function per production of docs/language.md's grammar. Throws SyntaxError at the
// first error, naming what was expected and what was found.
#include <memory>

#include "lang/ast.hpp"

namespace topocoll::lang {

ast::Program parse(std::shared_ptr<const Source> source);

}  // namespace topocoll::lang
