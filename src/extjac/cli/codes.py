"""Exit codes of the ``extjac`` command."""

#: Everything completed.
EXIT_OK = 0
#: Bad input: nothing was computed or written.
EXIT_BAD_INPUT = 2
#: A computation stopped early (a singularity, a step or time limit); its results
#: are still printed.
EXIT_INCOMPLETE = 3
#: Interrupted by the user (Ctrl-C): 128 + SIGINT, as a shell reports it.
EXIT_INTERRUPTED = 130
#: A run ended by a signal (SIGTERM, SIGHUP) exits with this plus the signal's number
#: (143 for SIGTERM), as a shell reports a process killed by it.
EXIT_SIGNAL_BASE = 128

__all__ = ["EXIT_BAD_INPUT", "EXIT_INCOMPLETE", "EXIT_INTERRUPTED", "EXIT_OK", "EXIT_SIGNAL_BASE"]
