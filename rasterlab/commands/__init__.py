"""The subcommands of the ``rasterlab`` command (:mod:`rasterlab.cli`), one module each:
``HELP`` (the line of ``rasterlab --help``), ``add_arguments(parser)`` and
``run(args) -> int`` (the exit code; a user's mistake raises RasterlabError or
UsageError), optionally ``EPILOG`` and ``DESCRIPTION``. They import the backends inside
``run``, so that ``rasterlab --help`` loads neither numba nor moderngl."""
