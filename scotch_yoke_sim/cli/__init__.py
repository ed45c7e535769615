"""The `scotch-yoke` subcommands, one module each; `scotch_yoke_sim.cli.main` parses and dispatches.

    files     scenario and study files by path or shipped name
    console   output levels, progress bars, a closed pipe
    execute   run, study and the bare command: runs, tables, --json
    listing   list          show    show          check   check          report  report
"""
