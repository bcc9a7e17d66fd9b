#include "lang/parser.hpp"

#include <set>
#include <utility>

#include "lang/lexer.hpp"

namespace topocoll::lang {

namespace {

using ast::Decl;
using ast::Expr;
using ast::ExprPtr;

// Words that cannot name a variable.
const std::set<std::string, std::less<>> keywords{"record", "state", "fun", "trans", "patch", "gbf", "let",
                                                  "and",    "in",    "if",  "then",  "else",  "fi",  "true",
                                                  "false",  "self",  "as",  "not",   "mod"};

class Parser {
 public:
  explicit Parser(std::shared_ptr<const Source> source)
      : source_(std::move(source)), tokens_(tokenize(*source_)) {}

  ast::Program program() {
    ast::Program p{source_, {}};
    while (peek().kind != Tok::end) {
      p.decls.push_back(phrase());
      end_of_phrase();
    }
    return p;
  }

 private:
  // -- Tokens -------------------------------------------------------------------
  const Token& peek(int ahead = 0) const {
    const std::size_t i = std::min(at_ + static_cast<std::size_t>(ahead), tokens_.size() - 1);
    return tokens_[i];
  }
  const Token& take() {
    const Token& t = peek();
    if (at_ + 1 < tokens_.size()) ++at_;
    return t;
  }
  Span last_span() const { return at_ > 0 ? tokens_[at_ - 1].span : peek().span; }
  bool accept(std::string_view punct) {
    if (!peek().is(punct)) return false;
    take();
    return true;
  }
  bool accept_word(std::string_view word) {
    if (!peek().is_word(word)) return false;
    take();
    return true;
  }
  [[noreturn]] void fail(Span span, const std::string& message) const {
    throw SyntaxError(*source_, span, message);
  }
  [[noreturn]] void expected(const std::string& what) const {
    const Token& t = peek();
    if (t.kind == Tok::ellipsis)
      fail(t.span, "'...' left in a listing: write out what it stands for (expected " + what + ")");
    fail(t.span, "expected " + what + ", found " + describe(t));
  }
  const Token& expect(std::string_view punct, const std::string& what = "") {
    if (!peek().is(punct)) expected(what.empty() ? "'" + std::string(punct) + "'" : what);
    return take();
  }
  void expect_word(std::string_view word, const std::string& context) {
    if (!peek().is_word(word)) expected("'" + std::string(word) + "'" + context);
    take();
  }
  std::string identifier(const std::string& what) {
    const Token& t = peek();
    if (t.kind != Tok::ident) expected(what);
    if (keywords.contains(t.text)) fail(t.span, "'" + t.text + "' is a keyword, not " + what);
    return take().text;
  }
  int integer(const std::string& what) {
    bool negative = accept("-");
    if (peek().kind != Tok::integer) expected(what);
    const Token& t = take();
    try {
      const int v = std::stoi(t.text);
      return negative ? -v : v;
    } catch (const std::exception&) {
      fail(t.span, "the number " + t.text + " is too large for " + what);
    }
  }
  /// A closing bracket, with the opening one named if it is missing.
  void close(std::string_view bracket, Span opened) {
    if (peek().is(bracket)) {
      take();
      return;
    }
    const auto [line, column] = source_->line_column(opened.begin);
    expected("'" + std::string(bracket) + "' to close the '" +
             source_->text().substr(static_cast<std::size_t>(opened.begin), 1) + "' opened at line " +
             std::to_string(line) + ", column " + std::to_string(column));
  }

  void end_of_phrase() {
    if (accept(";;")) return;
    // The seed typesets ";;" as "; ;".
    if (peek().is(";") && peek(1).is(";")) {
      take(), take();
      return;
    }
    if (peek().kind == Tok::end)
      fail({last_span().end, last_span().end + 1},
           "expected ';;' to end the phrase, found the end of the text");
    expected("';;' to end the phrase");
  }

  // -- Phrases ------------------------------------------------------------------
  Decl phrase() {
    const Token& t = peek();
    const int begin = t.span.begin;
    Decl d;
    if (t.is_word("record") || t.is_word("state")) {
      d = record_decl();
    } else if (t.is_word("fun") && peek(1).kind == Tok::ident && peek(2).is("(")) {
      d = fun_decl();
    } else if (t.is_word("trans")) {
      d = trans_decl();
    } else if (t.is_word("patch")) {
      d = patch_decl();
    } else if (t.is_word("gbf")) {
      d = gbf_decl();
    } else if (t.kind == Tok::ident && peek(1).is(":=")) {
      d.kind = Decl::Kind::global;
      d.name_span = t.span;
      d.name = identifier("a global's name");
      take();
      d.body = sequence();
    } else {
      d.kind = Decl::Kind::expr;
      d.body = sequence();
    }
    d.span = {begin, last_span().end};
    return d;
  }

  /// A phrase's value: an expression, or `e1, e2, ..., s` (MGS builds a sequence
  /// with the comma: the elements put before the collection s, as in 1, 2, seq:()).
  ExprPtr sequence() {
    ExprPtr first = expression();
    if (!peek().is(",")) return first;
    std::vector<ExprPtr> items{first};
    while (accept(",")) items.push_back(expression());
    const Span span{first->span.begin, items.back()->span.end};
    return node(Expr::Kind::tuple, span, "", std::move(items));
  }

  /// `seq:()` and `():seq`, the empty sequence: the builtin call seq().
  ExprPtr empty_seq(Span span) {
    return node(Expr::Kind::call, span, "", {node(Expr::Kind::name, span, "seq")});
  }

  Decl record_decl() {
    Decl d;
    d.kind = take().text == "record" ? Decl::Kind::record : Decl::Kind::state;
    d.name_span = peek().span;
    d.name = identifier("a record type's name");
    expect("=", "'=' after the record type's name");
    do {
      d.parts.push_back(type_part());
    } while (accept("+"));
    return d;
  }

  Decl::TypePart type_part() {
    Decl::TypePart part;
    if (peek().kind == Tok::ident) {
      part.spans.push_back(peek().span);
      part.type = identifier("a record type");
      return part;
    }
    const Span open = expect("{", "a record type or '{' starting its fields").span;
    if (!peek().is("}")) {
      do {
        const Span span = peek().span;
        std::string name = identifier("a field name");
        if (accept("=")) {
          part.fixed.push_back({name, span, expression()});
          continue;
        }
        for (const auto& f : part.fields)
          if (f.first == name) fail(span, "field '" + name + "' is listed twice");
        std::string type;
        if (accept(":")) type = identifier("a field type (float, int, bool, symbol, cell)");
        part.fields.emplace_back(std::move(name), std::move(type));
        part.spans.push_back(span);
      } while (accept(","));
    }
    close("}", open);
    return part;
  }

  Decl fun_decl() {
    Decl d;
    d.kind = Decl::Kind::fun;
    take();
    d.name_span = peek().span;
    d.name = identifier("a function's name");
    const Span open = expect("(").span;
    if (!peek().is(")")) {
      do {
        const Span span = peek().span;
        std::string name = identifier("a parameter name");
        for (const auto& q : d.params)
          if (q == name) fail(span, "the parameter '" + name + "' is named twice");
        d.params.push_back(std::move(name));
      } while (accept(","));
    }
    close(")", open);
    expect("=", "'=' before the function's body");
    d.body = expression();
    return d;
  }

  std::vector<ast::Field> option_decls() {
    std::vector<ast::Field> options;
    if (!peek().is("[")) return options;
    const Span open = take().span;
    do {
      const Span span = peek().span;
      std::string name = identifier("an option name");
      for (const auto& o : options)
        if (o.name == name) fail(span, "option '" + name + "' is declared twice");
      ExprPtr value = accept("=") ? expression() : nullptr;
      options.push_back({std::move(name), span, std::move(value)});
    } while (accept(","));
    close("]", open);
    return options;
  }

  Decl trans_decl() {
    Decl d;
    d.kind = Decl::Kind::trans;
    take();
    if (peek().is("<")) {
      const Span open = take().span;
      const Span n_span = peek().span;
      d.n = integer("the dimension n of <n, p>");
      if (d.n < 0 || d.n > 3)
        fail(n_span, "n = " + std::to_string(d.n) + ": the dimension of the matched cells is 0 to 3");
      if (accept(",")) {
        const Span p_span = peek().span;
        d.p = integer("the neighbourhood p of <n, p>");
        if (d.p < 0 || d.p > 3)
          fail(p_span, "p = " + std::to_string(d.p) + ": the neighbourhood is a dimension, 0 to 3");
      }
      close(">", open);
    }
    d.name_span = peek().span;
    d.name = identifier("a transformation's name");
    d.options = option_decls();
    expect("=", "'=' before the transformation's rules");
    if (peek().is("{")) {
      const Span open = take().span;
      while (!peek().is("}")) {
        d.rules.push_back(path_rule());
        if (!accept(";")) break;
      }
      close("}", open);
    } else if (peek().is("(")) {
      const Span open = take().span;
      d.rules.push_back(path_rule());
      close(")", open);
    } else {
      d.rules.push_back(path_rule());
    }
    return d;
  }

  // -- Path rules ---------------------------------------------------------------
  ast::PathRule path_rule() {
    ast::PathRule r;
    r.span.begin = peek().span.begin;
    if (peek().kind == Tok::ident && peek(1).is("=") && !peek(2).is("{") && !keywords.contains(peek().text)) {
      r.name = take().text;
      take();
    }
    r.pattern.push_back(pattern_element(""));
    for (;;) {
      if (accept(",")) {
        r.pattern.push_back(pattern_element(""));
      } else if (peek().is("|")) {
        const Span open = take().span;
        std::string direction = direction_expression();
        close(">", open);
        r.pattern.push_back(pattern_element(std::move(direction)));
      } else {
        break;
      }
    }
    if (peek().is("=") && peek(1).is("{")) {  // lhs ={ rate = r }=> rhs
      take();
      const Span open = take().span;
      do {
        const Span span = peek().span;
        const std::string name = identifier("a rule attribute (rate)");
        if (name != "rate") fail(span, "unknown rule attribute '" + name + "' (expected rate)");
        expect("=");
        r.rate = expression();
      } while (accept(","));
      close("}", open);
    }
    expect("=>", "'=>' after the rule's pattern (or ',' and another element)");
    r.replacement.push_back(expression());
    while (accept(",")) r.replacement.push_back(expression());
    r.span.end = last_span().end;
    return r;
  }

  /// north, -north, north + east: the text of a GBF direction between | and >.
  std::string direction_expression() {
    std::string text;
    for (;;) {
      if (accept("-")) text += "-";
      text += identifier("a direction name");
      if (peek().is("+") || peek().is("-")) {
        text += take().text;
        if (text.back() == '-') text.pop_back(), text += "+-";
        continue;
      }
      return text;
    }
  }

  ast::PatternElement pattern_element(std::string direction) {
    ast::PatternElement e;
    e.direction = std::move(direction);
    e.span = peek().span;
    const Token& t = peek();
    if (t.kind == Tok::symbol) {
      e.symbol = take().text;
    } else if (t.kind == Tok::integer || t.kind == Tok::real || t.kind == Tok::string ||
               t.kind == Tok::undef || t.is_word("true") || t.is_word("false")) {
      e.literal = atom();
    } else if (t.kind == Tok::ident) {
      e.name = identifier("a pattern variable");
      if (accept(":")) {
        if (peek().kind == Tok::symbol) {
          e.symbol = take().text;
        } else {
          e.type = identifier("a record type after ':'");
        }
      }
    } else {
      expected("a pattern element (a variable, x:Type, a symbol or a literal)");
    }
    if (peek().is("+") || peek().is("*")) {
      // x+ / x*: a repetition, unless it starts an arithmetic guard (never: guards follow '/').
      e.repeat = take().text[0];
    }
    if (accept_word("as")) e.alias = identifier("a name after 'as'");
    while (accept("/")) e.guards.push_back(logical_or());
    e.span.end = last_span().end;
    return e;
  }

  // -- Patches ------------------------------------------------------------------
  Decl patch_decl() {
    Decl d;
    d.kind = Decl::Kind::patch;
    take();
    d.name_span = peek().span;
    d.name = identifier("a patch's name");
    d.options = option_decls();
    expect("=", "'=' before the patch's rules");
    const Span open = expect("{", "'{' starting the patch's rules").span;
    while (!peek().is("}")) {
      d.patch_rules.push_back(patch_rule());
      if (!accept(";")) break;
    }
    close("}", open);
    return d;
  }

  ast::PatchRule patch_rule() {
    ast::PatchRule r;
    r.span.begin = peek().span.begin;
    while (!peek().is("=>")) {
      if (peek().is("[")) {
        const Span open = take().span;
        r.guards.push_back(expression());
        close("]", open);
      } else if (peek().is("~") || peek().kind == Tok::ident) {
        chain(r);
      } else {
        expected("a clause, a chain 'a < b > c' or a guard '[...]' (or '=>')");
      }
    }
    take();
    while (!peek().is(";") && !peek().is("}")) r.rhs.push_back(new_cell());
    r.span.end = last_span().end;
    return r;
  }

  void chain(ast::PatchRule& r) {
    r.clauses.push_back(clause());
    while (peek().is("<") || peek().is(">")) {
      const Token& op = take();
      const bool face_of_next = op.text == "<";
      const std::string left = r.clauses.back().name;
      r.clauses.push_back(clause());
      const std::string& right = r.clauses.back().name;
      r.incidences.push_back(face_of_next ? ast::PatchIncidence{left, right, op.span}
                                          : ast::PatchIncidence{right, left, op.span});
    }
  }

  ast::PatchClause clause() {
    ast::PatchClause c;
    c.span = peek().span;
    c.keep = accept("~");
    c.name = identifier("a clause's name");
    if (accept(":")) {
      if (peek().kind == Tok::ident) {
        ast::ClauseAttr a;
        a.kind = ast::ClauseAttr::Kind::type;
        a.span = peek().span;
        a.type = identifier("a record type");
        c.attrs.push_back(std::move(a));
      } else {
        const Span open = expect("[", "'[' starting the clause's attributes, or a record type").span;
        do c.attrs.push_back(clause_attr());
        while (accept(","));
        close("]", open);
      }
    }
    c.span.end = last_span().end;
    return c;
  }

  /// Whether the tokens from here read "(a, b, ...) in".
  bool names_then_in() const {
    if (!peek().is("(")) return false;
    int k = 1;
    while (peek(k).kind == Tok::ident || peek(k).is(",")) ++k;
    return peek(k).is(")") && peek(k + 1).is_word("in");
  }

  ast::ClauseAttr clause_attr() {
    ast::ClauseAttr a;
    a.span = peek().span;
    if (peek().is_word("dim") && peek(1).is("=")) {
      take(), take();
      a.kind = ast::ClauseAttr::Kind::dim;
      a.dim = integer("a dimension after 'dim ='");
    } else if (names_then_in()) {
      take();
      while (!peek().is(")")) {
        a.name_spans.push_back(peek().span);
        a.names.push_back(identifier("a cell name"));
        accept(",");
      }
      take(), take();
      const Span where = peek().span;
      if (accept_word("faces")) {
        a.kind = ast::ClauseAttr::Kind::faces;
      } else if (accept_word("cofaces")) {
        a.kind = ast::ClauseAttr::Kind::cofaces;
      } else {
        fail(where, "expected 'faces' or 'cofaces' after 'in', found " + describe(peek()));
      }
    } else if (peek().kind == Tok::ident && std::isupper(static_cast<unsigned char>(peek().text[0])) &&
               (peek(1).is(",") || peek(1).is("]"))) {
      a.kind = ast::ClauseAttr::Kind::type;
      a.type = take().text;
    } else {
      a.kind = ast::ClauseAttr::Kind::test;
      a.test = expression();
    }
    a.span.end = last_span().end;
    return a;
  }

  ast::FreshCell new_cell() {
    ast::FreshCell c;
    c.span = peek().span;
    if (peek().kind == Tok::symbol) {
      c.name = take().text;
    } else if (peek().kind == Tok::ident) {
      c.fresh = false;
      c.name = identifier("a cell name");
    } else {
      expected("a new cell `name:[...] (or ';' or '}')");
    }
    expect(":", "':' after the new cell's name");
    const Span open = expect("[", "'[' starting the new cell's dim, faces, cofaces and value").span;
    do {
      const Token& t = peek();
      if (t.is_word("dim") && peek(1).is("=")) {
        take(), take();
        c.dim = integer("a dimension after 'dim ='");
      } else if (t.is_word("faces") && peek(1).is("=")) {
        take(), take();
        c.faces = cell_sequence();
      } else if (t.is_word("cofaces") && peek(1).is("=")) {
        take(), take();
        c.cofaces = cell_sequence();
      } else {
        if (c.value) fail(t.span, "the new cell's value is already given");
        c.value = expression();
      }
    } while (accept(","));
    close("]", open);
    c.span.end = last_span().end;
    return c;
  }

  ast::CellSeq cell_sequence() {
    ast::CellSeq s;
    s.span = peek().span;
    if (peek().is("(") && !peek(1).is(")") && peek(1).kind != Tok::symbol && peek(1).kind != Tok::ident)
      expected("a list of cells");
    if (peek().is("(")) {
      const Span open = take().span;
      while (!peek().is(")")) {
        if (peek().kind == Tok::symbol) {
          s.names.push_back(take().text);
          s.fresh.push_back(true);
        } else {
          s.names.push_back(identifier("a cell name"));
          s.fresh.push_back(false);
        }
        if (!accept(",")) break;
      }
      close(")", open);
    } else {
      s.whole = postfix();
    }
    while (accept("@")) s.appended.push_back(postfix());
    s.span.end = last_span().end;
    return s;
  }

  // -- GBF ----------------------------------------------------------------------
  Decl gbf_decl() {
    Decl d;
    d.kind = Decl::Kind::gbf;
    take();
    d.name_span = peek().span;
    d.name = identifier("a GBF's name");
    expect("=", "'=' before the GBF's presentation <generators; relations>");
    const Span open = expect("<", "'<' starting the generators").span;
    do d.generators.push_back(identifier("a generator name"));
    while (accept(","));
    if (accept(";")) {
      do {
        auto left = linear_combination(d);
        expect("=", "'=' in the relation");
        for (auto& [g, k] : linear_combination(d)) left.emplace_back(g, -k);
        d.relations.push_back(std::move(left));
      } while (accept(","));
    }
    close(">", open);
    return d;
  }

  std::vector<std::pair<std::string, int>> linear_combination(const Decl& d) {
    std::vector<std::pair<std::string, int>> terms;
    int sign = accept("-") ? -1 : 1;
    for (;;) {
      int coef = 1;
      if (peek().kind == Tok::integer) {
        coef = integer("a coefficient");
        if (peek().kind != Tok::ident) {
          if (coef != 0) fail(last_span(), "a relation's constant must be 0");
          coef = 0;
        }
      }
      if (coef != 0) {
        const Span span = peek().span;
        std::string g = identifier("a generator");
        bool known = false;
        for (const auto& x : d.generators) known = known || x == g;
        if (!known) fail(span, "unknown generator '" + g + "'" + did_you_mean(g, d.generators));
        terms.emplace_back(std::move(g), sign * coef);
      }
      if (accept("+")) {
        sign = 1;
      } else if (accept("-")) {
        sign = -1;
      } else {
        return terms;
      }
    }
  }

  // -- Expressions --------------------------------------------------------------
  ExprPtr node(Expr::Kind kind, Span span, std::string text = {}, std::vector<ExprPtr> args = {}) {
    auto e = std::make_shared<Expr>();
    e->kind = kind;
    e->span = span;
    e->text = std::move(text);
    e->args = std::move(args);
    return measured(std::move(e));
  }

  /// Sets the node's depth; a tree deeper than max_tree_depth (a chain of 10 000
  /// additions is as deep as 10 000 parentheses) is an error, so that no later
  /// stage recurses out of stack.
  ExprPtr measured(std::shared_ptr<Expr> e) {
    int below = 0;
    for (const auto& a : e->args) below = std::max(below, a->depth);
    for (const auto& b : e->bindings) below = std::max(below, b.value->depth);
    for (const auto& f : e->fields)
      if (f.value) below = std::max(below, f.value->depth);
    e->depth = below + 1;
    if (e->depth > max_tree_depth)
      fail(e->span, "the expression is too deep (over " + std::to_string(max_tree_depth) +
                        " levels of operators and brackets): split it with let");
    return e;
  }

  /// One level of nesting for as long as it lives; too many are an error, not a
  /// stack overflow.
  struct Nest {
    Parser& p;
    explicit Nest(Parser& parser) : p(parser) {
      if (++p.depth_ > max_depth) {
        --p.depth_;
        p.fail(p.peek().span, "the expression nests too deeply (over 200 levels)");
      }
    }
    ~Nest() { --p.depth_; }
    Nest(const Nest&) = delete;
    Nest& operator=(const Nest&) = delete;
  };

  ExprPtr expression() {
    const Nest nest(*this);
    const Token& t = peek();
    if (t.is_word("let")) return let_expression();
    if (t.is_word("if")) return if_expression();
    if (t.is_word("fun") || t.is("\\")) return lambda();
    return logical_or();
  }

  ExprPtr let_expression() {
    const Span begin = take().span;
    auto e = std::make_shared<Expr>();
    e->kind = Expr::Kind::let;
    do {
      const Span span = peek().span;
      std::string name = identifier("a name to bind");
      for (const auto& b : e->bindings)
        if (b.name == name) fail(span, "'" + name + "' is bound twice in this 'let'");
      expect("=", "'=' after the name in 'let'");
      e->bindings.push_back({std::move(name), span, expression()});
    } while (accept_word("and"));
    expect_word("in", " after the bindings of 'let'");
    e->args.push_back(expression());
    e->span = {begin.begin, last_span().end};
    return measured(std::move(e));
  }

  ExprPtr if_expression() {
    const Span begin = take().span;
    ExprPtr condition = expression();
    expect_word("then", " after the condition of 'if'");
    ExprPtr yes = expression();
    expect_word("else", " (an 'if' needs its 'else')");
    ExprPtr no = expression();
    expect_word("fi", " to close the 'if' opened at " + where(begin));
    return node(Expr::Kind::if_, {begin.begin, last_span().end}, "", {condition, yes, no});
  }

  std::string where(Span span) const {
    const auto [line, column] = source_->line_column(span.begin);
    return "line " + std::to_string(line) + ", column " + std::to_string(column);
  }

  ExprPtr lambda() {
    const Token& start = take();
    auto e = std::make_shared<Expr>();
    e->kind = Expr::Kind::lambda;
    const bool backslash = start.is("\\");
    while (peek().kind == Tok::ident && !keywords.contains(peek().text)) {
      e->params.push_back(take().text);
      if (backslash) accept(",");
    }
    if (e->params.empty()) expected("a parameter name");
    expect(backslash ? "." : "->",
           backslash ? "'.' after the parameters of '\\'" : "'->' after the parameters of 'fun'");
    e->args.push_back(expression());
    e->span = {start.span.begin, last_span().end};
    return measured(std::move(e));
  }

  ExprPtr logical_or() {
    ExprPtr left = logical_and();
    while (peek().is("||") || peek().is_word("or")) {
      take();
      ExprPtr right = logical_and();
      left = node(Expr::Kind::binary, Span::cover(left->span, right->span), "||", {left, right});
    }
    return left;
  }

  ExprPtr logical_and() {
    ExprPtr left = comparison();
    while (peek().is("&&")) {
      take();
      ExprPtr right = comparison();
      left = node(Expr::Kind::binary, Span::cover(left->span, right->span), "&&", {left, right});
    }
    return left;
  }

  ExprPtr comparison() {
    ExprPtr left = concatenation();
    for (std::string_view op : {"==", "!=", "<=", ">=", "<", ">"}) {
      if (peek().is(op)) {
        const std::string text = take().text;
        ExprPtr right = concatenation();
        return node(Expr::Kind::binary, Span::cover(left->span, right->span), text, {left, right});
      }
    }
    return left;
  }

  ExprPtr concatenation() {
    ExprPtr left = additive();
    if (peek().is("@") || peek().is("::")) {
      const std::string text = take().text;
      const Nest nest(*this);
      ExprPtr right = concatenation();
      return node(Expr::Kind::binary, Span::cover(left->span, right->span), text, {left, right});
    }
    return left;
  }

  ExprPtr additive() {
    ExprPtr left = multiplicative();
    while (peek().is("+") || peek().is("-")) {
      const std::string text = take().text;
      ExprPtr right = multiplicative();
      left = node(Expr::Kind::binary, Span::cover(left->span, right->span), text, {left, right});
    }
    return left;
  }

  ExprPtr multiplicative() {
    ExprPtr left = unary();
    while (peek().is("*") || peek().is("/") || peek().is_word("mod")) {
      const std::string text = take().text;
      ExprPtr right = unary();
      left = node(Expr::Kind::binary, Span::cover(left->span, right->span), text, {left, right});
    }
    return left;
  }

  ExprPtr unary() {
    if (peek().is("-") || peek().is("!") || peek().is_word("not")) {
      const Token& op = take();
      const std::string text = op.text == "-" ? "-" : "!";
      const Span begin = op.span;
      const Nest nest(*this);
      ExprPtr a = unary();
      return node(Expr::Kind::unary, {begin.begin, a->span.end}, text, {a});
    }
    return postfix();
  }

  ExprPtr postfix() {
    ExprPtr e = atom();
    for (;;) {
      if (peek().is(".") && peek(1).is("(")) {
        take();
        const Span open = take().span;
        ExprPtr cell = expression();
        close(")", open);
        e = node(Expr::Kind::at, {e->span.begin, last_span().end}, "", {e, cell});
      } else if (peek().is(".")) {
        take();
        const std::string name = identifier("a field name after '.'");
        e = node(Expr::Kind::field, {e->span.begin, last_span().end}, name, {e});
      } else if (peek().is("(")) {
        const Span open = take().span;
        std::vector<ExprPtr> args{e};
        if (!peek().is(")")) {
          do args.push_back(expression());
          while (accept(","));
        }
        close(")", open);
        e = node(Expr::Kind::call, {e->span.begin, last_span().end}, "", std::move(args));
      } else if (peek().is("[") && e->kind != Expr::Kind::record) {
        e = call_options(e);
      } else {
        return e;
      }
    }
  }

  ExprPtr call_options(ExprPtr target) {
    const Span open = take().span;
    auto e = std::make_shared<Expr>();
    e->kind = Expr::Kind::options;
    e->args.push_back(target);
    if (accept("*")) {
      e->star = true;
    } else {
      do {
        const Span span = peek().span;
        std::string name = identifier("an option name");
        ExprPtr value = accept("=") ? expression() : nullptr;
        e->fields.push_back({std::move(name), span, std::move(value)});
      } while (accept(","));
    }
    close("]", open);
    e->span = {target->span.begin, last_span().end};
    return measured(std::move(e));
  }

  ExprPtr atom() {
    const Token& t = peek();
    switch (t.kind) {
      case Tok::integer:
        return node(Expr::Kind::integer, take().span, t.text);
      case Tok::real:
        return node(Expr::Kind::real, take().span, t.text);
      case Tok::string:
        return node(Expr::Kind::string, take().span, t.text);
      case Tok::symbol:
        return node(Expr::Kind::symbol, take().span, t.text);
      case Tok::undef:
        return node(Expr::Kind::undef, take().span);
      case Tok::ident:
        if (t.text == "true" || t.text == "false") return node(Expr::Kind::boolean, take().span, t.text);
        if (t.text == "self") return node(Expr::Kind::self, take().span, "self");
        if (t.text == "seq" && peek(1).is(":") && peek(2).is("(") && peek(3).is(")")) {
          const Span begin = take().span;
          take(), take(), take();
          return empty_seq({begin.begin, last_span().end});
        }
        return node(Expr::Kind::name, t.span, identifier("a name"));
      case Tok::punct:
        if (t.is("(")) return parenthesised();
        if (t.is("{")) return record_literal();
        break;
      case Tok::ellipsis:
      case Tok::end:
        break;
    }
    expected("an expression");
  }

  ExprPtr parenthesised() {
    const Span open = take().span;
    if (peek().is(")") && peek(1).is(":") && peek(2).is_word("seq")) {
      take(), take(), take();
      return empty_seq({open.begin, last_span().end});
    }
    std::vector<ExprPtr> items;
    if (!peek().is(")")) {
      do items.push_back(expression());
      while (accept(","));
    }
    close(")", open);
    const Span span{open.begin, last_span().end};
    if (items.size() == 1) return items.front();
    return node(Expr::Kind::tuple, span, "", std::move(items));
  }

  ExprPtr record_literal() {
    const Span open = take().span;
    auto e = std::make_shared<Expr>();
    e->kind = Expr::Kind::record;
    if (!peek().is("}")) {
      do {
        const Span span = peek().span;
        std::string name = identifier("a field name");
        expect("=", "'=' after the field name in the record");
        for (const auto& f : e->fields)
          if (f.name == name) fail(span, "field '" + name + "' is given twice in this record");
        e->fields.push_back({std::move(name), span, expression()});
      } while (accept(","));
    }
    close("}", open);
    e->span = {open.begin, last_span().end};
    return measured(std::move(e));
  }

  static constexpr int max_depth = 200;
  static constexpr int max_tree_depth = 400;
  std::shared_ptr<const Source> source_;
  std::vector<Token> tokens_;
  std::size_t at_ = 0;
  int depth_ = 0;
};

}  // namespace

ast::Program parse(std::shared_ptr<const Source> source) {
  return Parser(std::move(source)).program();
}

}  // namespace topocoll::lang
