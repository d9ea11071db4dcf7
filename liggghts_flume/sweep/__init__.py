"""An engineer's own cases: scenario files run, swept and charted (issue 17).

    run_file.run_scenario(sf, store)      one ScenarioFile -> its finished run directory
    rows.sweep_row(run_dir, pad)          one run's tidy row (peaks, impulse, arrivals, flow)
    plan.load_sweep(path) -> SweepPlan    a sweep file: base scenario, values to vary, seeds
    plan.run_sweep(plan, out, executor)   every case and seed, resumable -> runs.csv
"""
