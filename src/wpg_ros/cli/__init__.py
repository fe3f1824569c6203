"""The ``wpg`` command line: one module per command, the parser in :mod:`.main`, the error
type in :mod:`.errors`."""
