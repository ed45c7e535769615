"""`run SWEEP.toml --batched`, `--workers N` or `--scheduler ADDRESS`: a sweep into one table.

The sweep's variants run through the batched runner (scotch_yoke_sim.sweep: mujoco.batch, the
step kernel, the controller over N variants), here or on a Dask cluster in chunks
(scotch_yoke_sim.distributed); nothing is recorded and nothing is written on the workers. The client writes, under out/<scenario>/,
`<scenario>.parquet` and `.csv` (one row per variant: its varied values, verdict, how it ended,
every figure, the chunk and the worker it ran on) and the sweep's plots (PNG). The exit code
follows the verdicts as for any run: 1 when a variant's verdict is not the expected one.
"""

from __future__ import annotations

from pathlib import Path

from .console import Console


def command(scenarios, out: Path, console: Console, *, workers: int | None, scheduler: str | None,
            chunk_size: int, threads: int = 0) -> int:
    """Each sweep through the batched runner (scotch_yoke_sim.sweep): on Dask when `workers` or
    `scheduler` is given, else here on `threads` threads (0: all CPUs)."""
    from .. import tables
    from ..distributed import run_distributed
    from ..recording.run_folder import check_path_name
    from ..sweep import run_batch
    from .execute import preflight

    why = preflight(out, [s.name for s in scenarios])
    if why:
        console.error(why)
        return 2
    failed = 0
    for s in scenarios:
        check_path_name(s.name, "scenario name")
        variants = s.variants()
        if workers is None and scheduler is None:
            console.info(f"{s.name}: {len(variants)} variants, batched here; writing to {out / s.name}")
            table = run_batch(variants, nthread=threads)
        else:
            console.info(f"{s.name}: {len(variants)} variants in chunks of {chunk_size} on "
                         f"{f'{workers} local worker processes' if workers else scheduler}; writing to {out / s.name}")
            table = run_distributed(variants, chunk_size=chunk_size, workers=workers, scheduler=scheduler,
                                    on_chunk=lambda done, total: console.log(f"  {s.name}: chunk {done} of {total} back"))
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
