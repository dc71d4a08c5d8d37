"""The error-time curve of flow_curve across rtol, the compiled march beside the
panels (today's method, method="panels"), in the same run (issue 11, item 1).

Run: PYTHONPATH=. python benchmarks/flow_curve_speed.py
Error: the largest relative stress error over 61 rates (1e-3..1e3, and 1e-6..1e4)
against the panels at rtol 1e-14; time: the best of 3 warm calls.
"""

import time

import numpy as np

import epply_pde as ep

MODELS = {
    "power law nu=2": ep.EPPLY.from_params("power_law", nu=2.0, l0=0.65),
    "top hat": ep.EPPLY.from_params("top_hat", tau=1.0, l0=0.5),
}
RTOLS = (1e-3, 1e-4, 1e-6, 1e-8, 1e-10, 1e-12)


def best_time(f, n=3):
    f()
    out = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        out.append(time.perf_counter() - t)
    return min(out)


def main():
    print("| well | rates | rtol | march err | march ms | panels err | panels ms |")
    print("|---|---|---|---|---|---|---|")
    for name, m in MODELS.items():
        for lo, hi in ((-3, 3), (-6, 4)):
            g = np.logspace(lo, hi, 61)
            want = ep.flow_curve(m, g, rtol=1e-14, method="panels")
            for rt in RTOLS:
                row = []
                for method in ("march", "panels"):
                    s = ep.flow_curve(m, g, rtol=rt, method=method)

                    def run(method=method, m=m, g=g, rt=rt):
                        return ep.flow_curve(m, g, rtol=rt, method=method)

                    dt = best_time(run)
                    row += [f"{np.max(np.abs(s / want - 1)):.1e}", f"{dt * 1e3:.1f}"]
                cells = " | ".join(row)
                print(f"| {name} | 1e{lo}..1e{hi} | {rt:.0e} | {cells} |")


if __name__ == "__main__":
    main()
