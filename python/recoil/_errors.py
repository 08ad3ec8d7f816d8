"""The errors of recoil, as the CLI reports them (exit codes 2, 3, 4)."""


class Error(Exception):
    """Any failure the recoil CLI reports; `exit_code` is the code the CLI would exit with."""

    exit_code = 1


class InputError(Error, ValueError):
    """Bad input: configuration, arguments, measurement file (CLI exit code 2)."""

    exit_code = 2


class SimulationError(Error, RuntimeError):
    """Non-finite state, step-size underflow, step limit, out of battery, no convergence (exit 3)."""

    exit_code = 3


class OutputError(Error, OSError):
    """A file could not be written or a render failed (exit code 4)."""

    exit_code = 4
