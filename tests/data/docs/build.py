"""Rebuild flow.csv and sweep.csv from the real TRIOS export
tests/data/trios_multi_technique.txt (run from the repository root): its flow ramp
(step 3) and frequency sweep (step 2), one material, read by the package's readers
and written as plain CSV in Pa."""

import numpy as np

from epply_pde.datafiles import read_flow_curve, read_saos

SOURCE = "tests/data/trios_multi_technique.txt"


def write(name, header, *columns):
    table = np.column_stack(columns)
    path = f"tests/data/docs/{name}"
    np.savetxt(path, table, fmt="%.6g", delimiter=",", header=header, comments="")


flow = read_flow_curve(SOURCE, step=3)
write("flow.csv", "Shear rate [1/s],Stress [Pa]", flow.rates, flow.stress)
sweep = read_saos(SOURCE, step=2)
header = "Angular frequency [rad/s],Storage modulus [Pa],Loss modulus [Pa]"
write("sweep.csv", header, sweep.omega, sweep.storage, sweep.loss)
