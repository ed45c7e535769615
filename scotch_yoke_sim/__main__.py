"""`python -m scotch_yoke_sim`: the scotch-yoke command. A Ctrl-C while the command's module
loads, before main() handles signals, exits 130 without a traceback too."""

import sys

try:
    from .cli.main import main

    code = main()
except KeyboardInterrupt as exc:
    print("scotch-yoke: interrupted (Ctrl-C)", file=sys.stderr)
    code = 128 + getattr(exc, "signum", 2)  # 2: SIGINT
sys.exit(code)
