"""The one exception type the CLI turns into a one-line message and a non-zero exit."""


class AntplanError(Exception):
    """A user-facing error: bad input, a missing tool, a planner failure.

    The message is a single line that names the file, field or value at fault and what was
    expected. The CLI prints it as ``antplan: error: <message>`` and exits with status 2.
    """
