"""The ``armpa`` command-line interface."""
