"""A small sweep of the position stiffness on Dask worker processes, read back as pandas.

Run: python examples/sweep_to_pandas.py   (writes the folder gains_sweep/)
"""

import gjmctl

if __name__ == "__main__":  # Dask's worker processes import this file
    table = gjmctl.sweep(
        "sixdof_basic",
        {"controller.kL": [100.0, 150.0, 200.0], "simulation.duration": [5.0]},
        "gains_sweep",
        workers=2,
        progress=False,
    )
    print(table)
    frame = table.to_pandas()
    print(frame[["controller.kL", "final_position_error", "peak_torque", "settling_time"]])
