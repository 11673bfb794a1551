"""The one exception type the command line turns into a single line and a non-zero exit."""


class ArqError(Exception):
    """A user-facing error: bad input, a missing file, an impossible request.

    The message is complete on its own (it names the file or field and the reason); the
    command line prints it as ``error: <message>`` and exits with status 2.
    """
