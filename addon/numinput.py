# SPDX-License-Identifier: GPL-3.0-or-later
"""Typed numbers during a drag, as Blender's transforms take them (``numinput.cc``), for one value
(the arcball's angle, in degrees).  Pure: key names and characters in, a number and its text out.

Blender's simple mode, which its transforms start in:

- digits and ``.`` are typed at the cursor; the value is the text read as a number;
- ``-`` negates the value (typed before or after the digits: Blender's ``-(...)``);
- Backspace deletes the character before the cursor (Ctrl: the whole number before it); on an
  empty text, or with Shift, it gives the value back to the mouse; Delete deletes after the
  cursor; Left, Right, Home, End move the cursor;
- ``=`` or ``*`` switch to the advanced mode, where ``-``, ``*``, ``/``, ``+``, ``(``, ``)``, ``%``,
  ``^`` and the names ``pi`` and ``e`` are typed too and the text is an expression (Ctrl+``=``
  or Ctrl+``*`` back to the simple mode; Ctrl+``-`` still negates).  Blender evaluates the
  expression with Python; here a small evaluator takes numbers, + − × ÷ % and powers (``**``,
  ``^``), parentheses and pi, e: nothing else runs.

Enter and Esc are the operator's (confirm, cancel), not this module's.  ``text()`` is Blender's
header form: ``[45|] = 45°``, ``[-(45|)] = -45°``, ``Invalid`` for an expression that does not
read.
"""

import ast
import math
import operator

#: Key types (``bpy.types.Event.type``) that type a character in the simple mode.
KEY_CHARS = {**{k: str(i) for i, k in enumerate(("ZERO", "ONE", "TWO", "THREE", "FOUR", "FIVE", "SIX",
                                                 "SEVEN", "EIGHT", "NINE"))},
             **{f"NUMPAD_{i}": str(i) for i in range(10)},
             "PERIOD": ".", "NUMPAD_PERIOD": ".", "MINUS": "-", "NUMPAD_MINUS": "-",
             "EQUAL": "=", "NUMPAD_ASTERIX": "*", "NUMPAD_SLASH": "/", "SLASH": "/", "NUMPAD_PLUS": "+",
             "PLUS": "+"}
SIMPLE_CHARS = set("0123456789.")
FULL_CHARS = set("0123456789.+-*/%^()epi ")
EDIT_KEYS = {"BACK_SPACE", "DEL", "LEFT_ARROW", "RIGHT_ARROW", "HOME", "END"}
MAX_TEXT = 64  # characters (Blender's NUM_STR_REP_LEN)


def is_number_key(kind):
    """Whether a key of this type starts or edits a typed number (digits, '.', '-', '=', '*')."""
    return kind in KEY_CHARS and KEY_CHARS[kind] in SIMPLE_CHARS | {"-", "=", "*"}


class NumInput:
    """One typed value.  ``active``: a number is typed (the mouse no longer sets the value);
    ``value``: the typed value (negation applied), or the value before typing (``original``)
    while the text is empty."""

    def __init__(self, original=0.0):
        self.original = float(original)
        self.text = ""
        self.cursor = 0
        self.negate = False
        self.full = False      # the advanced mode: the text is an expression
        self.active = False    # Blender's NUM_EDITED
        self.invalid = False
        self._value = self.original

    @property
    def value(self):
        if not self.text:
            return self.original
        return -self._value if self.negate else self._value

    def key(self, kind, char="", ctrl=False, shift=False):
        """One key press: its type (``Event.type``) and the character it types (``Event.unicode``,
        or "" for none).  Returns whether it was taken (changed the text, the mode or the
        cursor)."""
        char = char or KEY_CHARS.get(kind, "")
        if char in ("=", "*"):
            if not self.full:
                self.full = self.active = True
                return True
            if ctrl:
                self.full = False
                return True
        if kind in ("MINUS", "NUMPAD_MINUS") and (ctrl or not self.full):
            self.negate = not self.negate
            return True
        if kind == "BACK_SPACE":
            return self._backspace(ctrl, shift)
        if kind == "DEL":
            if not (self.active and self.cursor < len(self.text)):
                return False
            end = self._word_end(self.cursor) if ctrl else self.cursor + 1
            self._replace(self.cursor, end, "")
            return True
        if kind in ("LEFT_ARROW", "RIGHT_ARROW", "HOME", "END"):
            if not self.text:
                return False
            self.cursor = {"LEFT_ARROW": self._word_start(self.cursor) if ctrl else max(0, self.cursor - 1),
                           "RIGHT_ARROW": self._word_end(self.cursor) if ctrl else min(len(self.text), self.cursor + 1),
                           "HOME": 0, "END": len(self.text)}[kind]
            return True
        if ctrl or not char or len(char) != 1:
            return False
        if char not in (FULL_CHARS if self.full else SIMPLE_CHARS) or len(self.text) >= MAX_TEXT:
            return False
        self.active = True
        self._replace(self.cursor, self.cursor, char)
        return True

    def _backspace(self, ctrl, shift):
        if not self.active:
            return True  # Blender: nothing typed yet, the value stays the mouse's
        if shift or not self.text:
            self.text, self.cursor, self.active, self.invalid = "", 0, False, False
            self._value = self.original
            return True
        if self.cursor == 0:
            return False
        start = self._word_start(self.cursor) if ctrl else self.cursor - 1
        self._replace(start, self.cursor, "")
        return True

    def _replace(self, start, end, new):
        self.text = self.text[:start] + new + self.text[end:]
        self.cursor = start + len(new)
        self._evaluate()

    def _word_start(self, i):
        """Ctrl+Backspace, Ctrl+Left: to the start of the number (or run of other characters) before i."""
        j = i
        while j > 0 and _kind(self.text[j - 1]) == _kind(self.text[i - 1]):
            j -= 1
        return j

    def _word_end(self, i):
        j = i
        while j < len(self.text) and _kind(self.text[j]) == _kind(self.text[i]):
            j += 1
        return j

    def _evaluate(self):
        if not self.text:
            self._value, self.invalid = self.original, False
            return
        try:
            value = evaluate(self.text) if self.full else float(self.text)
        except (ValueError, ZeroDivisionError, OverflowError):
            self.invalid = True  # the last good value stays, as Blender's
            return
        if math.isfinite(value):
            self._value, self.invalid = value, False
        else:
            self.invalid = True

    def text_form(self, unit="°"):
        """Blender's header form of the typed value: ``[45|] = 45°``."""
        before, after = self.text[:self.cursor], self.text[self.cursor:]
        head, tail = ("-(", ")") if self.negate else ("", "")
        shown = "Invalid" if self.invalid else format_value(self.value) + unit
        return f"[{head}{before}|{after}{tail}] = {shown}"


def _kind(c):
    return "number" if c.isdigit() or c == "." else "other"


def format_value(v, digits=2):
    """A value as Blender shows it in a header: two decimals, trailing zeros dropped, more digits
    for a small value that two would round away (``UI_calc_float_precision``)."""
    v = float(v)
    if v != 0.0 and abs(v) < 0.01:
        digits = min(6, 1 - math.floor(math.log10(abs(v))))
    text = f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.Mod: operator.mod, ast.Pow: operator.pow}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_NAMES = {"pi": math.pi, "e": math.e}
MAX_POWER = 1e4  # |exponent| and |base| above this: refused (no 9**9**9 that runs for ever)


def evaluate(text):
    """An arithmetic expression (numbers, + - * / % ** ^, parentheses, pi, e) as a float;
    ValueError for anything else."""
    try:
        tree = ast.parse(text.replace("^", "**").strip(), mode="eval")
    except SyntaxError:
        raise ValueError(f"not an expression: {text!r}") from None
    return float(_eval(tree.body))


def _eval(node):
    if isinstance(node, ast.Constant) and type(node.value) in (int, float):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id in _NAMES:
        return _NAMES[node.id]
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        return _UNARY[type(node.op)](_eval(node.operand))
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        a, b = _eval(node.left), _eval(node.right)
        if isinstance(node.op, ast.Pow) and (abs(b) > MAX_POWER or abs(a) > MAX_POWER):
            raise ValueError("power out of range")
        return _BINARY[type(node.op)](a, b)
    raise ValueError("only numbers, + - * / % ** ^, parentheses, pi and e")
