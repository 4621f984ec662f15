"""Hypothesis strategies shared by the parser fuzz tests.

Inputs are :class:`FuzzCase` values: one or more files (relative paths and bytes) and
the one the parser is given. They are built three ways:

* :func:`mutated` — a real file (from ``config/`` or a corpus) with a few
  :class:`Mutation` steps applied: bit flips, deletions, insertions and overwrites
  (binary formats: extreme 32- and 64-bit values over their fields) of hostile
  fragments (:data:`NUMBERS`, :data:`CONTROL`, :data:`NOT_UTF8`, format tokens),
  duplications and truncations of byte ranges, splices of lines from another real
  file, very long runs of one character;
* :func:`nested` — text nested ``depth`` levels deep (``((((1))))``, ``[[[]]]``,
  ``frame a { frame b { ... } }``) with depths up to several thousand;
* format-specific builders in the target modules (include graphs with cycles, ...).

Drawing a few small mutation steps (not whole random byte strings) keeps generation
cheap, so the long runs reach 10^5 inputs per parser.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from hypothesis import strategies as st

#: Number spellings that parsers get wrong: NaN and infinities in the spellings of
#: Python, YAML and C, values that overflow or underflow a double, integers longer
#: than Python converts by default (4300 digits), and near-numbers.
NUMBERS: tuple[str, ...] = (
    *("nan", "NaN", "-nan", ".nan", ".NaN", "inf", "-inf", "Infinity", ".inf", "-.Inf"),
    *("1e309", "-1e309", "1e-400", "4.9e-324", "1.7976931348623157e308", "2e308"),
    *("9" * 40, "-" + "9" * 400, "1" * 5000, "0x1F", "0o17", "0b101", "1_000", "1e", "e5"),
    *(".", "-", "+", "+1", "-0", "-0.0", "1.2.3", "00012", "1d3", "1s2", "π", "1e99999"),
)
#: Characters that are not content: NUL, control characters, line and paragraph
#: separators other than ``\n``, a byte-order mark, tabs, combining marks, emoji.
CONTROL: tuple[str, ...] = (
    *("\x00", "\t", "\r", "\r\n", "\x0b", "\x0c", "\x1c", "\x1e", "\x7f", "\x85"),
    *("\u2028", "\u2029", "\ufeff", "\u200b", "\u0301", "\U0001f916", "é", "\\", "\\\\"),
)
#: Byte sequences that are not UTF-8: stray continuation bytes, overlong forms,
#: surrogates, code points past U+10FFFF, cut-off sequences, Latin-1.
NOT_UTF8: tuple[bytes, ...] = (
    *(b"\xff", b"\xfe\xff", b"\x80", b"\xbf", b"\xc0\x80", b"\xc1\xbf", b"\xc3\x28"),
    *(b"\xed\xa0\x80", b"\xed\xbf\xbf", b"\xf4\x90\x80\x80", b"\xf8\x88\x80\x80\x80"),
    *(b"\xe2\x82", b"\xf0\x9f", b"caf\xe9", b"\xa0"),
)


@dataclass(frozen=True)
class FuzzCase:
    """Files to write (relative path, bytes) and the path of the one to parse."""

    files: tuple[tuple[str, bytes], ...]
    entry: str
    how: str = ""  # how it was made, for reports

    def __repr__(self) -> str:  # failing examples stay readable: sizes and a preview
        parts = [f"{name} ({len(data)} B): {data[:160]!r}" for name, data in self.files]
        return f"FuzzCase({self.how}; entry {self.entry}; " + "; ".join(parts) + ")"


@dataclass(frozen=True)
class Mutation:
    """One edit of a file's bytes. ``at`` and ``to`` are positions taken modulo the
    length (so any integers are valid); ``payload`` is inserted or spliced."""

    kind: str
    at: int
    to: int = 0
    payload: bytes = b""
    count: int = 1

    def apply(self, data: bytes) -> bytes:
        n = len(data)
        at = self.at % (n + 1)
        if self.kind == "flip":
            if not n:
                return data
            i = at % n
            return data[:i] + bytes([data[i] ^ (1 << (self.to % 8))]) + data[i + 1 :]
        if self.kind == "delete":
            return data[:at] + data[at + 1 + self.to % 64 :]
        if self.kind == "overwrite":  # same length: fields of binary formats stay aligned
            return data[:at] + self.payload + data[at + len(self.payload) :]
        if self.kind in ("insert", "splice", "long"):
            return data[:at] + self.payload * self.count + data[at:]
        if self.kind == "duplicate":
            end = min(n, at + 1 + self.to % 4096)
            return data[:end] + data[at:end] * self.count + data[end:]
        if self.kind == "truncate":
            return data[:at]
        if self.kind == "swap":  # two lines change places
            lines = data.split(b"\n")
            i, j = self.at % len(lines), self.to % len(lines)
            lines[i], lines[j] = lines[j], lines[i]
            return b"\n".join(lines)
        raise ValueError(f"unknown mutation kind {self.kind!r}")


def _text_bytes(items: Sequence[str]) -> list[bytes]:
    return [item.encode("utf-8", errors="surrogatepass") for item in items]


def fragments(tokens: Sequence[str] = (), raw: Sequence[bytes] = ()) -> st.SearchStrategy[bytes]:
    """A hostile fragment: a number spelling, a control character, a non-UTF-8
    sequence, one of the format's own ``tokens`` (keywords, punctuation) or ``raw``
    bytes (extreme binary field values)."""
    pool = [*_text_bytes(NUMBERS), *_text_bytes(CONTROL), *NOT_UTF8, *_text_bytes(tokens)]
    pool += [*raw, *raw, *raw]  # weighted: a binary format's own values matter most
    return st.one_of(
        st.sampled_from(pool),
        st.binary(min_size=1, max_size=8),
        st.text(min_size=1, max_size=8).map(lambda t: t.encode("utf-8", "surrogatepass")),
    )


def _lines_of(corpus: Sequence[bytes]) -> st.SearchStrategy[bytes]:
    """A run of 1..40 consecutive lines of one corpus file."""

    files = st.sampled_from([data.split(b"\n") for data in corpus])
    starts, counts = st.integers(0, 2**24), st.integers(1, 40)

    @st.composite
    def draw(data: st.DrawFn) -> bytes:
        lines = data(files)
        start = data(starts) % len(lines)
        return b"\n".join(lines[start : start + data(counts)]) + b"\n"

    return draw()


def mutations(
    corpus: Sequence[bytes], tokens: Sequence[str] = (), raw: Sequence[bytes] = ()
) -> st.SearchStrategy[Mutation]:
    """One :class:`Mutation` (positions are any integers; see :meth:`Mutation.apply`)."""
    position = st.integers(0, 2**24)
    fragment = fragments(tokens, raw)
    long_run = st.sampled_from([b"a", b" ", b"9", b"(", b"[", b"{", b"-", b"\xff", b"x "])
    return st.one_of(
        st.builds(Mutation, st.just("flip"), position, st.integers(0, 7)),
        st.builds(Mutation, st.just("delete"), position, st.integers(0, 200)),
        st.builds(Mutation, st.just("insert"), position, st.just(0), fragment),
        st.builds(Mutation, st.just("insert"), position, st.just(0), fragment),
        st.builds(Mutation, st.just("overwrite"), position, st.just(0), fragment),
        st.builds(
            Mutation,
            st.just("duplicate"),
            position,
            st.integers(0, 4096),
            count=st.integers(1, 4),
        ),
        st.builds(Mutation, st.just("truncate"), position),
        st.builds(Mutation, st.just("splice"), position, st.just(0), _lines_of(corpus)),
        st.builds(
            Mutation,
            st.just("long"),
            position,
            st.just(0),
            long_run,
            count=st.sampled_from([100, 5000, 70000]),
        ),
        st.builds(Mutation, st.just("swap"), position, position),
    )


@dataclass(frozen=True)
class Corpus:
    """Real files of one format: their relative paths (in the workspace) and bytes."""

    files: tuple[tuple[str, bytes], ...]
    tokens: tuple[str, ...] = ()
    extra: tuple[bytes, ...] = field(default=())  # binary values to insert and overwrite

    def contents(self) -> list[bytes]:
        return [data for _, data in self.files]


def mutated(corpus: Corpus, name: str, max_steps: int = 8) -> st.SearchStrategy[FuzzCase]:
    """A corpus file with 1..``max_steps`` mutations, written as ``name`` in the
    directory of the original (so its relative references still resolve)."""

    files = st.sampled_from(corpus.files)
    edits = st.lists(
        mutations(corpus.contents(), corpus.tokens, corpus.extra), min_size=1, max_size=max_steps
    )  # built once: strategies are validated when first drawn from

    @st.composite
    def draw(data: st.DrawFn) -> FuzzCase:
        path, original = data(files)
        steps = data(edits)
        content = original
        for step in steps:
            content = step.apply(content)
        directory = path.rsplit("/", 1)[0] + "/" if "/" in path else ""
        how = f"{path} with " + ", ".join(s.kind for s in steps)
        return FuzzCase(((directory + name, content),), directory + name, how)

    return draw()


DEPTHS = st.sampled_from([2, 10, 50, 99, 100, 101, 200, 500, 1000, 3000])


def nested(opening: str, closing: str, inner: str, depth: int, separator: str = "") -> str:
    """``inner`` inside ``depth`` levels of ``opening`` ... ``closing``."""
    return opening * depth + inner + (separator + closing) * depth


def numbers() -> st.SearchStrategy[str]:
    """A number's text: a hostile spelling, or a real float (NaN, infinities and
    subnormals included) as Python writes it."""
    return st.one_of(
        st.sampled_from(NUMBERS),
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.integers(-(10**30), 10**30).map(str),
    )


# ---------------------------------------------------------------- YAML (launch, demo, registry)
#: YAML that parsers of YAML files get wrong: anchors and aliases (and an alias to
#: nothing), tags (Python object tags the safe loader must refuse, binary, sets,
#: timestamps), merge keys, complex keys, several documents, directives, tabs.
YAML_TOKENS: tuple[str, ...] = (
    *(": ", "- ", "? ", "{", "}", "[", "]", ",", "&a ", "*a", "*undefined", "<<: *a", "|", ">"),
    *("!!python/object/apply:os.system [echo]", "!!python/name:os.system", "!!binary AAAA"),
    *("!!set {a}", "!!timestamp 2001-12-14", "!!int x", "!!float y", "!!str", "!!map", "!local"),
    *("~", "null", "true", "no", "on", "yes", "0o17", "0x1f", "1:20", "2001-12-14", "'", '"'),
    *("---\n", "...\n", "%YAML 1.2\n", "%TAG ! tag:x,2000:\n", "\t", "  ", "#", "? [a, b]: c"),
)


def yaml_bombs() -> st.SearchStrategy[str]:
    """Documents built to be expensive: deep flow and block nesting, alias fans."""

    def fan(levels: int) -> str:
        lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
        for i in range(1, levels):
            items = ", ".join([f"*a{i - 1}"] * 9)
            lines.append(f"a{i}: &a{i} [{items}]")
        return "\n".join(lines) + f"\nnodes: [*a{levels - 1}]\ndomains: *a{levels - 1}\n"

    return st.one_of(
        DEPTHS.map(lambda d: "nodes: " + nested("[", "]", "x", d) + "\n"),
        DEPTHS.map(lambda d: "domains: " + nested("{a: ", "}", "1", d) + "\n"),
        DEPTHS.map(lambda d: "".join(" " * i + f"k{i}:\n" for i in range(d)) + " " * d + "v\n"),
        DEPTHS.map(lambda d: "".join(" " * (2 * i) + "- " for i in range(d)) + "x\n"),
        st.integers(2, 9).map(fan),
        st.sampled_from(["&a [*a]\n", "a: &a {b: *a}\n", "*a\n", "&a a: *a\n"]),
    )
