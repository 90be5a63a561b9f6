"""The one exception type the CLI turns into a one-line message and a non-zero exit."""


class AntplanError(Exception):
    """A user-facing error: bad input, a missing tool, a planner failure.

    The message is a single line that names the file, field or value at fault and what was
    expected. The CLI prints it as ``antplan: error: <message>`` and exits with status 2.
    """


def first_line(exc: BaseException, limit: int = 200) -> str:
    """The first line of an exception's message (its type name if empty), cut at a word
    boundary to at most ``limit`` characters, for one-line errors."""
    lines = str(exc).strip().splitlines()
    return shorten(lines[0].strip() if lines else type(exc).__name__, limit)


def shorten(text: str, limit: int = 200) -> str:
    """``text`` on one line, cut at a word boundary to at most ``limit`` characters (then
    ending in ``...``): never in the middle of a word."""
    text = " ".join(str(text).split())
    if len(text) <= limit:
        return text
    keep = limit - len(" ...")
    cut = text[:keep]
    if text[keep] != " " and " " in cut:
        cut = cut.rsplit(" ", 1)[0]
    return cut.rstrip(" ,;:") + " ..."


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 environment"``, ``"2 environments"``: ``n`` and ``word`` in the right number."""
    return f"{n:,} {word if n == 1 else (many or word + 's')}"
