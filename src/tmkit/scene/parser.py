"""Parse TMKit scene files into a :mod:`~tmkit.scene.syntax` tree.

Grammar (``;`` ends every attribute and simple statement)::

    file       := statement*
    statement  := 'include' STRING ';' | 'def' NAME expr ';'
                | 'class' NAME '{' attribute* '}' | frame
                | 'allow_collision' (NAME|STRING) (NAME|STRING) ';'
    frame      := 'frame' NAME '{' (attribute | geometry | frame)* '}'
    geometry   := 'geometry' '{' attribute* '}'
    attribute  := NAME expr? ';'
    expr       := term (('+'|'-') term)*
    term       := unary (('*'|'/') unary)*
    unary      := ('-'|'+') unary | power
    power      := primary (('^'|'**') unary)?
    primary    := NUMBER | NAME | STRING | '(' expr ')' | '[' expr (',' expr)* ']'

Syntax errors are :class:`~tmkit.scene.errors.SceneError` at the offending token.
Nesting (parentheses, vectors, unary operators and powers, frames inside frames) is
limited to :data:`MAX_NESTING` levels, so a hostile file cannot exhaust the stack.
"""

from __future__ import annotations

from typing import cast

from tmkit.scene.errors import SceneError
from tmkit.scene.lexer import SourceText, Token, TokenKind, tokenize
from tmkit.scene.syntax import (
    AllowCollision,
    Attribute,
    Binary,
    ClassDef,
    Def,
    Expr,
    FrameBlock,
    GeometryBlock,
    Include,
    Name,
    Number,
    SceneFile,
    Span,
    Statement,
    String,
    Unary,
    Vector,
)

STATEMENT_KEYWORDS = ("allow_collision", "class", "def", "frame", "include")
#: The deepest nesting of expressions and of frames a scene file may use.
MAX_NESTING = 64


def parse(source: SourceText) -> SceneFile:
    """The syntax tree of one scene file."""
    return _Parser(source).file()


class _Parser:
    def __init__(self, source: SourceText) -> None:
        self.source = source
        self.tokens = tokenize(source)
        self.position = 0
        self.depth = 0  # how many nested constructs enclose the current token

    # ------------------------------------------------------------ token helpers
    def peek(self) -> Token:
        return self.tokens[self.position]

    def advance(self) -> Token:
        token = self.tokens[self.position]
        if token.kind is not TokenKind.END:
            self.position += 1
        return token

    def span(self, token: Token) -> Span:
        return Span(self.source, token.offset, max(1, len(token.text)))

    def fail(self, token: Token, what: str, expected: str) -> SceneError:
        return SceneError(
            f"{what}, found {token.describe()}",
            location=self.span(token).location(),
            expected=expected,
        )

    def is_punct(self, text: str) -> bool:
        token = self.peek()
        return token.kind is TokenKind.PUNCT and token.text == text

    def expect_punct(self, text: str, context: str) -> Token:
        token = self.peek()
        if token.kind is TokenKind.PUNCT and token.text == text:
            return self.advance()
        raise self.fail(token, f"expected '{text}' {context}", f"'{text}'")

    def enter(self, what: str) -> None:
        """One level deeper; :class:`SceneError` past :data:`MAX_NESTING` levels."""
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise self.fail(
                self.peek(),
                f"{what} nested more than {MAX_NESTING} levels deep",
                f"at most {MAX_NESTING} levels (use defs for intermediate values)",
            )

    def expect_name(self, context: str) -> Token:
        token = self.peek()
        if token.kind is TokenKind.NAME:
            return self.advance()
        raise self.fail(token, f"expected {context}", "a name")

    # ------------------------------------------------------------ statements
    def file(self) -> SceneFile:
        statements: list[Statement] = []
        while self.peek().kind is not TokenKind.END:
            statements.append(self.statement())
        return SceneFile(self.source, tuple(statements))

    def statement(self) -> Statement:
        token = self.peek()
        keyword = token.text if token.kind is TokenKind.NAME else None
        if keyword == "frame":
            return self.frame()
        if keyword == "class":
            return self.class_def()
        if keyword == "def":
            return self.definition()
        if keyword == "include":
            return self.include()
        if keyword == "allow_collision":
            return self.allow_collision()
        raise self.fail(token, "expected a statement", "one of: " + ", ".join(STATEMENT_KEYWORDS))

    def frame(self) -> FrameBlock:
        self.enter("frames")
        start = self.advance()
        name = self.expect_name("a frame name after 'frame'")
        self.expect_punct("{", f"to open frame '{name.text}'")
        items: list[Attribute | GeometryBlock | FrameBlock] = []
        while not self.is_punct("}"):
            token = self.peek()
            if token.kind is TokenKind.NAME and token.text == "frame":
                items.append(self.frame())
            elif token.kind is TokenKind.NAME and token.text == "geometry":
                items.append(self.geometry())
            elif token.kind is TokenKind.END:
                raise self.fail(token, f"frame '{name.text}' is never closed", "'}'")
            else:
                items.append(self.attribute(f"frame '{name.text}'"))
        end = self.advance()
        self.depth -= 1
        return FrameBlock(
            name.text, self.span(name), tuple(items), self.span(start).to(self.span(end))
        )

    def geometry(self) -> GeometryBlock:
        start = self.advance()
        self.expect_punct("{", "to open the geometry block")
        attributes = self.attribute_block("geometry block")
        end = self.advance()
        return GeometryBlock(attributes, self.span(start).to(self.span(end)))

    def class_def(self) -> ClassDef:
        start = self.advance()
        name = self.expect_name("a class name after 'class'")
        self.expect_punct("{", f"to open class '{name.text}'")
        attributes = self.attribute_block(f"class '{name.text}'")
        end = self.advance()
        return ClassDef(name.text, self.span(name), attributes, self.span(start).to(self.span(end)))

    def attribute_block(self, context: str) -> tuple[Attribute, ...]:
        attributes: list[Attribute] = []
        while not self.is_punct("}"):
            token = self.peek()
            if token.kind is TokenKind.END:
                raise self.fail(token, f"{context} is never closed", "'}'")
            if token.kind is TokenKind.NAME and token.text in ("frame", "geometry"):
                raise self.fail(
                    token, f"a '{token.text}' block cannot be inside a {context}", "an attribute"
                )
            attributes.append(self.attribute(context))
        return tuple(attributes)

    def attribute(self, context: str) -> Attribute:
        name = self.expect_name(f"an attribute name in {context}")
        value: Expr | None = None
        if not self.is_punct(";"):
            value = self.expr()
        end = self.expect_punct(";", f"after attribute '{name.text}'")
        return Attribute(name.text, self.span(name), value, self.span(name).to(self.span(end)))

    def definition(self) -> Def:
        start = self.advance()
        name = self.expect_name("a name after 'def'")
        value = self.expr()
        end = self.expect_punct(";", f"after the value of def '{name.text}'")
        return Def(name.text, self.span(name), value, self.span(start).to(self.span(end)))

    def include(self) -> Include:
        start = self.advance()
        token = self.peek()
        if token.kind is not TokenKind.STRING:
            raise self.fail(token, "expected a file name after 'include'", 'a string "file"')
        self.advance()
        end = self.expect_punct(";", "after the included file name")
        return Include(str(token.value), self.span(token), self.span(start).to(self.span(end)))

    def allow_collision(self) -> AllowCollision:
        start = self.advance()
        names = []
        for _ in range(2):
            token = self.peek()
            if token.kind not in (TokenKind.NAME, TokenKind.STRING):
                raise self.fail(
                    token, "expected two frame names after 'allow_collision'", "a frame name"
                )
            self.advance()
            names.append((str(token.value), self.span(token)))
        end = self.expect_punct(";", "after the two frame names")
        (a, span_a), (b, span_b) = names
        return AllowCollision(a, span_a, b, span_b, self.span(start).to(self.span(end)))

    # ------------------------------------------------------------ expressions
    def expr(self) -> Expr:
        left = self.term()
        while self.peek().kind is TokenKind.OPERATOR and self.peek().text in "+-":
            operator = self.advance().text
            right = self.term()
            left = Binary(operator, left, right, left.span.to(right.span))
        return left

    def term(self) -> Expr:
        left = self.unary()
        while self.peek().kind is TokenKind.OPERATOR and self.peek().text in ("*", "/"):
            operator = self.advance().text
            right = self.unary()
            left = Binary(operator, left, right, left.span.to(right.span))
        return left

    def unary(self) -> Expr:
        self.enter("an expression")
        token = self.peek()
        if token.kind is TokenKind.OPERATOR and token.text in "+-":
            self.advance()
            operand = self.unary()
            result: Expr = Unary(token.text, operand, self.span(token).to(operand.span))
        else:
            result = self.power()
        self.depth -= 1
        return result

    def power(self) -> Expr:
        base = self.primary()
        token = self.peek()
        if token.kind is TokenKind.OPERATOR and token.text in ("^", "**"):
            self.advance()
            exponent = self.unary()
            return Binary("^", base, exponent, base.span.to(exponent.span))
        return base

    def primary(self) -> Expr:
        token = self.peek()
        if token.kind is TokenKind.NUMBER:
            self.advance()
            return Number(cast(float, token.value), self.span(token))
        if token.kind is TokenKind.NAME:
            self.advance()
            return Name(token.text, self.span(token))
        if token.kind is TokenKind.STRING:
            self.advance()
            return String(str(token.value), self.span(token))
        if token.kind is TokenKind.PUNCT and token.text == "(":
            self.advance()
            inner = self.expr()
            self.expect_punct(")", "to close '('")
            return inner
        if token.kind is TokenKind.PUNCT and token.text == "[":
            start = self.advance()
            items = [self.expr()]
            while self.is_punct(","):
                self.advance()
                items.append(self.expr())
            end = self.expect_punct("]", "to close the vector (or ',' between its items)")
            return Vector(tuple(items), self.span(start).to(self.span(end)))
        raise self.fail(
            token, "expected a value", "a number, a name, a string, '(' or '[' to start a vector"
        )
