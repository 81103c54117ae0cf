"""Why a spec does not parse: the diagnostic of a syntax error (what was expected, in words, and
hints for a misspelt keyword, a missing comparison or a unit in the wrong case), and the limit
on how deeply a formula may nest. stlc.dsl.parse raises what this module builds."""

from __future__ import annotations  # noqa: I001 (lark_import first)

from stlc.dsl import lark_import  # noqa: F401  (before lark: lark without `regex`)

import difflib
import re

from lark import Tree
from lark.exceptions import UnexpectedCharacters, UnexpectedInput, UnexpectedToken

from stlc.dsl.grammar import describe_terminal
from stlc.dsl.units import UNITS
from stlc.errors import SpecError
from stlc.source import Diagnostic, Severity, Source

# Terminals that can start an expression: when all of them are expected, say "an expression".
_EXPR_START = {"NUMBER", "NAME", "LPAR", "MINUS", "PLUS", "VBAR", "ABS", "MIN", "MAX", "CLAMP", "DEADBAND", "PWL",
               "INTEGRAL", "MEAN", "RATE"}
# The function names of expressions (grammar/stl.lark): reserved like the keywords.
FUNCTIONS = frozenset({"min", "max", "clamp", "deadband", "pwl", "integral", "mean", "rate"})
_FORMULA_START = _EXPR_START | {"NOT", "BANG", "ALWAYS", "G", "EVENTUALLY", "F", "HISTORICALLY", "ONCE", "TRUE", "FALSE",
                                "RISE", "FALL", "WHEN", "PATTERN"}


_NEXT_TOKEN = re.compile(r"\s*(?:#[^\n]*\n\s*)*([A-Za-z_][\w.]*|\d+\.?\d*|[<>]=?|<->|->|\|\||&&|\S)?")


def needs_comparison(src: Source, end: int) -> SpecError:
    """E001 for an expression standing where a formula goes (`always df + 1`, a lone `alway`): the
    words the parser said before Boolean inputs could stand alone, with the caret where the
    comparison was due."""
    m = _NEXT_TOKEN.match(src.text, end)
    tok = m.group(1) if m else None
    if tok:
        at = m.start(1)  # type: ignore[union-attr]
        span, got = src.span_at(at, at + len(tok)), f"unexpected '{tok}'"
    else:
        stop = len(src.text.rstrip())
        span, got = src.span_at(stop, stop), "unexpected end of spec"
    notes = _word_hints(src.text[:end], tok if tok and _NAME.fullmatch(tok) else "")
    return SpecError([Diagnostic(Severity.ERROR, "E001", f"{got}; a predicate needs a comparison (<, <=, >, >=) here",
                                 span, src.path, notes=tuple(notes))], src)


def _expected_words(expected: set[str]) -> str:
    names = set(expected)
    words: list[str] = []
    if _FORMULA_START & names and len(_FORMULA_START & names) >= 6:
        words.append("a formula" if names & {"ALWAYS", "NOT", "TRUE"} else "an expression")
        names -= _FORMULA_START
    elif len(_EXPR_START & names) >= 4:
        words.append("an expression")
        names -= _EXPR_START
    # Keyword aliases say the same thing twice: keep the long spelling only.
    for short, long in (("G", "ALWAYS"), ("F", "EVENTUALLY"), ("U", "UNTIL"), ("BANG", "NOT")):
        if short in names and long in names:
            names.discard(short)
    words.extend(sorted(describe_terminal(n) for n in names))
    return ", ".join(words)


def syntax_error(src: Source, exc: UnexpectedInput) -> SpecError:
    if isinstance(exc, UnexpectedToken):
        tok = exc.token
        if tok.type == "$END":
            end = len(src.text.rstrip())
            span = src.span_at(end, end)
            got = "unexpected end of spec"
        else:
            span = src.span_at(tok.start_pos, tok.end_pos)
            got = f"unexpected '{tok}'"
        expected = set(exc.expected)
        if len(expected) > 1 and not re.search(r"\bwhen\b", src.text[: tok.start_pos or 0]):
            # LALR merges states: ':' (the end of a `when` condition) is offered everywhere
            expected.discard("COLON")
        if str(tok) in ("=", "=="):
            message = f"{got}; comparisons are <, <=, > and >= (params are set with `param NAME = value`)"
        elif "CMP" in expected and not expected & {"SEMICOLON", "$END", "RPAR"}:
            message = f"{got}; a predicate needs a comparison (<, <=, >, >=) here"
        else:
            message = f"{got}; expected {_expected_words(expected)}"
    elif isinstance(exc, UnexpectedCharacters):
        pos = exc.pos_in_stream or 0  # always set by the LALR lexer
        span = src.span_at(pos, pos + 1)
        char = src.text[pos] if pos < len(src.text) else ""
        message = f"unexpected character {char!r}"
        if char == "=":
            message += "; comparisons are <, <=, > and >= (there is no ==)"
    else:  # pragma: no cover - lark raises only the two kinds above for LALR
        span = src.span_at(0)
        message = str(exc).splitlines()[0]
    notes: list[str] = []
    if span.line > 1 and src.line_text(span.line).lstrip()[:1] in ("-", "+"):
        notes.append("help: a line break does not end a statement; put ';' before a statement that starts with a sign")
    elif span.line > 1 and src.line_text(span.line).lstrip()[:1] == "(" and _NAME_AT_END.search(
            "\n".join(src.text.split("\n")[: span.line - 1])):
        notes.append("help: a name followed by '(' reads as a shifted signal, as in df(-500 ms); "
                     "put ';' before a statement that starts with '('")
    if isinstance(exc, UnexpectedToken):
        notes.extend(_token_hints(str(exc.token), set(exc.expected)))
        edge = re.search(r"\b(rise|fall)\s*$", src.text[: span.start])
        if edge and "LPAR" in exc.expected:
            notes.append(f"help: {edge.group(1)} takes a formula in parentheses: {edge.group(1)}(df <= -0.2 Hz)")
        if "COLON" in exc.expected and re.search(r"\brequirement\s+[A-Za-z_][\w.]*\s+$", src.text[: span.start]):
            notes.append("help: a requirement name is one word (letters, digits, _, .), then ':'")
    token = str(exc.token) if isinstance(exc, UnexpectedToken) and exc.token.type != "$END" else ""
    notes.extend(_word_hints(src.text[: span.start], token))
    return SpecError([Diagnostic(Severity.ERROR, "E001", message, span, src.path, notes=tuple(notes))], src)


_KEYWORDS = ("always", "eventually", "historically", "once", "until", "since", "not", "and", "or",
             "param", "requirement", "true", "false", "rise", "fall", "set", "when")
_PATTERNS = ("min_up", "min_down", "max_starts", "stays_off_after")
RESERVED = frozenset(_KEYWORDS) | {"abs", "G", "F", "U", "inf", "t"} | FUNCTIONS | frozenset(_PATTERNS)
_NAME = re.compile(r"[A-Za-z_]\w*")
_NAME_AT_END = re.compile(r"(?<![\w.])([A-Za-z_]\w*)\s*$")
_NUMBER_AT_END = re.compile(r"(?<![\w.])\d+\.?\d*(?:[eE][-+]?\d+)?[ \t]*$")


def _token_hints(tok: str, expected: set[str]) -> list[str]:
    if tok == "<->":
        return ["help: '<->' does not chain; parenthesise one side: (a <-> b) <-> c"]
    if tok == "||" and "VBAR" in expected:
        return ["help: '||' reads as 'or'; write an inner absolute value as abs(...): |x - abs(y)|"]
    return []


def _word_hints(before: str, token: str) -> list[str]:
    """A misspelt keyword or unit reads as a signal name, so the error comes a little later: say so."""
    if _NAME.fullmatch(token) and token not in RESERVED and _NUMBER_AT_END.search(before):
        return _unit_hint(token)  # `500 msec`: the error is at the would-be unit itself
    m = _NAME_AT_END.search(before)
    if m is None:
        return []
    word = m.group(1)
    if word in RESERVED or re.search(r"\b(requirement|param)\s+$", before[: m.start()]):
        return []  # a keyword, or the name a requirement or param is being given
    keyword = [k for k in _KEYWORDS if len(word) >= 3 and _typo_of(word, k)]
    if keyword:
        return [f"help: '{word}' is read as a signal name; did you mean '{keyword[0]}'?"]
    if _NUMBER_AT_END.search(before[: m.start()]):
        return _unit_hint(word)
    name = _NAME_AT_END.search(before[: m.start()])
    if word in UNITS and name is not None and name.group(1) not in RESERVED:
        # `x Hz`: the unit ends the predicate, and 'Hz' starts a new formula that lacks a comparison.
        return [f"help: a unit follows a number, not the name '{name.group(1)}'; give a param its unit where "
                f"it is defined (param {name.group(1)} = 0.5 {word}), or multiply: {name.group(1)} * 1 {word}"]
    return []


def _typo_of(word: str, keyword: str) -> bool:
    """One slip away: a letter dropped, added, changed or two neighbours swapped (`adn`, `alway`)."""
    if word == keyword or abs(len(word) - len(keyword)) > 1:
        return False
    if len(word) == len(keyword):
        diff = [i for i, (a, b) in enumerate(zip(word, keyword)) if a != b]
        return len(diff) == 1 or (len(diff) == 2 and diff[1] == diff[0] + 1
                                  and word[diff[0]] == keyword[diff[1]] and word[diff[1]] == keyword[diff[0]])
    short, long = sorted((word, keyword), key=len)
    return any(long[:i] + long[i + 1:] == short for i in range(len(long)))


def _unit_hint(word: str) -> list[str]:
    if word in UNITS:
        return []
    folded = {u.lower(): u for u in UNITS}  # `hz`, `MS`: a unit in the wrong case
    close = difflib.get_close_matches(word.lower(), list(folded), n=1, cutoff=0.6)
    guess = f"; did you mean '{folded[close[0]]}'?" if close else ""
    return [f"help: '{word}' after a number is not a unit (units: {', '.join(UNITS)}){guess}"]


# Every later walk (lowering, fmt, the encoder, the monitor) recurses once or twice per level of
# the formula, within Python's limit of 1000 frames: a spec nested deeper than this is refused here,
# with a caret, instead of failing somewhere downstream. A chain `a and b and ...` is one level per
# operator, up to FLAT_CHAIN operators; a longer one is one flat node (stlc.dsl.chains), one level.
# docs/language.md states the limit.
MAX_NESTING = 200

_TOO_DEEP = "the spec nests too deeply to parse"
_SPLIT_HELP = "help: split the formula into several requirements (the spec holds when every one does)"


def too_deep(src: Source, start: int, end: int) -> SpecError:
    msg = f"{_TOO_DEEP}: more than {MAX_NESTING} levels of operators in one formula"
    return SpecError([Diagnostic(Severity.ERROR, "E001", msg, src.span_at(start, end), src.path,
                                 notes=(_SPLIT_HELP,))], src)


def check_nesting(src: Source, tree: Tree) -> None:  # type: ignore[type-arg]
    """Refuse a parse tree deeper than MAX_NESTING, pointing at the operator that goes past it.
    Iterative: a recursive walk would itself overflow on the input it is there to refuse."""
    stack: list[tuple[Tree, int]] = [(tree, 0)]  # type: ignore[type-arg]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_NESTING:
            meta = node.meta
            start = getattr(meta, "start_pos", 0) if not meta.empty else 0
            end = getattr(meta, "end_pos", start) if not meta.empty else start
            # The whole nested formula would underline the rest of the line: point at its operator.
            raise too_deep(src, start, min(end, start + 1))
        stack.extend((child, depth + 1) for child in node.children if isinstance(child, Tree))
