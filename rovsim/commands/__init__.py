"""Sub-commands of the ``rovsim`` CLI, one module each (see :mod:`rovsim.cli`)."""
