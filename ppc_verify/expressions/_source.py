"""The text of one expression: its positions in messages, and the character-level pre-check.

The pre-check (docs/design-format.md, "performance") runs before :func:`ast.parse`: plain ASCII,
no strings, comments or backslashes, bounded bracket nesting, literal length and sign runs, so
that parsing is cheap and its input balanced.
"""

from __future__ import annotations

import ast
from bisect import bisect_right
from typing import NoReturn

from ppc_verify._errors import ExpressionError

from .._limits import ExpressionLimits

__all__ = ["ExpressionSource"]


class ExpressionSource:
    """The user's text, the bracket-wrapped text given to :func:`ast.parse`, and positions."""

    def __init__(self, text: str, path: str, limits: ExpressionLimits) -> None:
        self.text = text.replace("\r\n", "\n").replace("\r", "\n")
        self.path = path
        self.limits = limits
        self.multiline = "\n" in self.text
        # Wrapping in brackets lets newlines appear anywhere; the bracket pre-check guarantees
        # the user's text is balanced, so the wrapper cannot join two fragments.
        self.wrapped = "(" + self.text + "\n)"
        self.line_starts = [0] + [i + 1 for i, ch in enumerate(self.wrapped) if ch == "\n"]
        self.user_lines = self.text.count("\n") + 1

    # ----------------------------------------------------------------------------- positions

    def fail(self, message: str) -> NoReturn:
        raise ExpressionError(message, path=self.path)

    def where(self, line: int, col: int) -> str:
        """`` (column C)`` in the user's coordinates (1-based) from wrapped coordinates."""
        if line > self.user_lines:
            return " (at the end)"
        if line == 1:
            col -= 1
        col = max(col, 0) + 1
        return f" (line {line}, column {col})" if self.multiline else f" (column {col})"

    def at(self, node: ast.AST) -> str:
        line = getattr(node, "lineno", None)
        col = getattr(node, "col_offset", None)
        if line is None or col is None:
            return ""
        return self.where(line, col)

    def offset(self, line: int, col: int) -> int:
        return self.line_starts[line - 1] + col

    def at_offset(self, offset: int) -> str:
        line = bisect_right(self.line_starts, offset)
        return self.where(line, offset - self.line_starts[line - 1])

    def at_token(self, after: ast.expr, before: ast.expr | None, token: str,
                 node: ast.expr) -> str:
        """Position of ``token`` between the end of ``after`` and the start of ``before``."""
        stop = before if before is not None else node
        if after.end_lineno is None or after.end_col_offset is None:
            return self.at(node)
        start = self.offset(after.end_lineno, after.end_col_offset)
        if before is not None:
            end = self.offset(before.lineno, before.col_offset)
        elif stop.end_lineno is not None and stop.end_col_offset is not None:
            end = self.offset(stop.end_lineno, stop.end_col_offset)
        else:
            return self.at(node)
        found = self.wrapped.find(token, start, end)
        return self.at_offset(found) if found >= 0 else self.at(node)

    def excerpt(self, node: ast.AST, limit: int = 40) -> str:
        text = ast.get_source_segment(self.wrapped, node) or type(node).__name__
        text = " ".join(text.split())
        return text if len(text) <= limit else text[: limit - 3] + "..."

    # ------------------------------------------------------------------------------ pre-check

    def precheck(self) -> None:
        """Character-level checks that keep ast.parse cheap and its input balanced."""
        lim = self.limits
        text = self.text
        if not text.strip():
            self.fail("expression is empty")
        line, col = 1, 0
        stack: list[tuple[str, int, int]] = []
        digits = signs = 0

        def here() -> str:
            return f" (line {line}, column {col})" if self.multiline else f" (column {col})"

        for index, ch in enumerate(text):
            if ch == "\n":
                line, col, digits = line + 1, 0, 0
                continue
            col += 1
            code = ord(ch)
            if code > 126:
                self.fail(f"character {ch!r} (U+{code:04X}) is not allowed{here()}; "
                          "expressions are plain ASCII")
            if (code < 32 and ch != "\t") or code == 127:
                self.fail(f"control character U+{code:04X} is not allowed{here()}")
            if ch in "'\"":
                end = text.find(ch, index + 1)
                literal = text[index : end + 1] if 0 <= end - index < 40 else ch
                self.fail(f"string literal {literal} is not allowed{here()}")
            if ch == "#":
                self.fail(f"comments ('#') are not allowed{here()}")
            if ch == "\\":
                self.fail(f"backslash is not allowed{here()}")
            if ch in "([{":
                stack.append((ch, line, col))
                if len(stack) > lim.max_depth:
                    self.fail(f"brackets are nested too deeply{here()}: "
                              f"at most {lim.max_depth} levels")
            elif ch in ")]}":
                if not stack:
                    self.fail(f"unmatched {ch!r}{here()}")
                opener = stack.pop()[0]
                if "([{".index(opener) != ")]}".index(ch):
                    self.fail(f"{ch!r}{here()} does not match {opener!r}")
            if ch.isdigit():
                digits += 1
                if digits > lim.max_literal_digits:
                    self.fail(f"numeric literal has more than {lim.max_literal_digits} "
                              f"digits{here()}")
            else:
                digits = 0
            if ch in "+-*/~":
                signs += 1
                if signs > lim.max_depth:
                    self.fail(f"more than {lim.max_depth} consecutive operator signs{here()}")
            elif ch not in " \t":
                signs = 0
        if stack:
            opener, line, col = stack[-1]
            self.fail(f"{opener!r}{here()} is never closed")

