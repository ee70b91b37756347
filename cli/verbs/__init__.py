"""The verbs of the ``gbump`` command line, one module each."""
