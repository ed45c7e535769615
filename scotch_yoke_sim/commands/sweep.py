"""`run SWEEP.toml --workers N` or `--scheduler ADDRESS`: a sweep on Dask, into one table.

The sweep's variants go to the cluster in chunks (scotch_yoke_sim.distributed); nothing is
recorded and nothing is written on the workers. The client writes, under out/<scenario>/,
`<scenario>.parquet` and `.csv` (one row per variant: its varied values, verdict, how it ended,
every figure, the chunk and the worker it ran on) and the sweep's plots (PNG). The exit code
follows the verdicts as for any run: 1 when a variant's verdict is not the expected one.
"""

from __future__ import annotations

from pathlib import Path

from .console import Console


def command(scenarios, out: Path, console: Console, *, workers: int | None, scheduler: str | None,
            chunk_size: int) -> int:
    from .. import tables
    from ..distributed import run_distributed, run_one_by_one
    from ..recording.run_folder import check_path_name
    from .execute import preflight

    why = preflight(out, [s.name for s in scenarios])
    if why:
        console.error(why)
        return 2
    failed = 0
    for s in scenarios:
        check_path_name(s.name, "scenario name")
        variants = s.variants()
        console.info(f"{s.name}: {len(variants)} variants in chunks of {chunk_size} on "
                     f"{f'{workers} local worker processes' if workers else scheduler}; writing to {out / s.name}")
        rows = run_distributed(variants, run_one_by_one, chunk_size=chunk_size, workers=workers, scheduler=scheduler,
                               on_chunk=lambda done, total: console.log(f"  {s.name}: chunk {done} of {total} back"))
        varied = s.sweep_table()
        table = [tables.Row(r["variant"], varied[k], r["verdict"], r["complete"], r["reason"], r["figures"],
                            {"chunk": r["chunk"], "worker": r["worker"]}) for k, r in enumerate(rows)]
        folder = out / s.name
        folder.mkdir(parents=True, exist_ok=True)
        parquet, csv = tables.write_table(table, folder, s.name)
        tables.write_plots(table, folder, s.name, monte_carlo=s.sweep.form == "monte-carlo")  # histograms too
        bad = [r for r in table if r.verdict != s.expected]
        failed += len(bad)
        for r in bad:
            console.warning(f"{s.name}/{r.name}: verdict {r.verdict}, expected {s.expected}")
        console.result(f"{s.name}: {len(table) - len(bad)} of {len(table)} variants {s.expected}; table {parquet} "
                       f"and {csv.name}")
    return 1 if failed else 0
