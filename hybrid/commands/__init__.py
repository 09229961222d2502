"""Subcommands of the ``hybrid`` CLI, one module per top-level command."""
