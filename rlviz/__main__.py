"""``python -m rlviz COMMAND [ARGS]``: rlviz's command line, one module per command.

Each command is a module whose ``main(argv)`` takes the arguments after the
command's name and returns the exit status; adding a command is one line in
:data:`COMMANDS`.
"""

import importlib
import sys

#: Command name -> (module with ``main(argv)``, one-line help).
COMMANDS = {
    "reproduce": ("rlviz.reproduction.cli", "reproduce the clutch paper's experiments and write figures, "
                                            "tables and data"),
    "exercises": ("rlviz.exercises.cli", "list the lessons' exercises, check them (--check), hand them out "
                                         "(--handout) or grade a class's notebooks (--grade)"),
}


def main(argv: list[str] | None = None) -> int:
    """Dispatch ``argv`` (``sys.argv[1:]`` by default) to its command; return the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] not in COMMANDS:
        if argv and argv[0] not in ("-h", "--help"):
            sys.stderr.write(f"python -m rlviz: error: unknown command {argv[0]!r}\n")
        width = max(map(len, COMMANDS))
        sys.stderr.write("usage: python -m rlviz COMMAND [ARGS]  (python -m rlviz COMMAND --help)\n\ncommands:\n"
                         + "".join(f"  {name.ljust(width)}  {help_}\n" for name, (_, help_) in COMMANDS.items()))
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    module, _ = COMMANDS[argv[0]]
    return importlib.import_module(module).main(argv[1:])


if __name__ == "__main__":
    sys.exit(main())
