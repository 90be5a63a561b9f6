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
    text = lines[0].strip() if lines else type(exc).__name__
    if len(text) <= limit:
        return text
    cut = text[:limit].rsplit(" ", 1)[0]
    return cut.rstrip(" ,;:") + " ..."
