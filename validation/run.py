"""Run every claim in the ledger's order and write the page.

    python -m validation --out docs/validation.md [--fast]

(from the repository root; ``--out`` defaults to ``docs/validation.md``).
"""

from __future__ import annotations

import argparse
import time

from epply_pde.atomic import write_text

from .derivations import add_derivations
from .flow_curves import (
    claims_eps_form,
    claims_flow_data,
    claims_power_laws,
    claims_three_part,
    claims_yield_stress,
)
from .ledger import Claim, Ledger, render
from .outlook import claims_annealing, claims_parameters
from .probe import claims_probe
from .startup import claims_startup
from .viscosity import claims_eta0


def main(out_md="docs/validation.md", fast: bool = False) -> list[Claim]:
    """Compute every claim, write the ledger to `out_md` and print it.

    Args:
        out_md: the Markdown file to write (atomically)
        fast: shorter runs for CI (the same numbers at the printed precision)

    Returns:
        the rows of the ledger
    """
    L = Ledger()
    t0 = time.perf_counter()
    groups = [
        ("yield stress", lambda: claims_yield_stress(L)),
        ("three-part", lambda: claims_three_part(L)),
        ("power laws", lambda: claims_power_laws(L)),
        ("eps form", lambda: claims_eps_form(L)),
        ("eta0", lambda: claims_eta0(L, fast)),
        ("start-up", lambda: claims_startup(L, fast)),
        ("probe", lambda: claims_probe(L, fast)),
        ("annealing", lambda: claims_annealing(L)),
        ("parameters", lambda: claims_parameters(L)),
        ("flow data", lambda: claims_flow_data(L)),
        ("derivations", lambda: add_derivations(L)),
    ]
    for name, fn in groups:
        t = time.perf_counter()
        fn()
        L.timings[name] = time.perf_counter() - t
    runtime = time.perf_counter() - t0
    text = render(L, runtime, fast)
    write_text(out_md, text)
    width = max(len(r.key) for r in L.rows)
    for r in L.rows:
        print(f"{r.key:<{width}}  {r.verdict:<13}  {r.package}")
    print("timings: " + ", ".join(f"{k} {v:.1f} s" for k, v in L.timings.items()))
    print(f"wrote {out_md} in {runtime:.1f} s")
    return L.rows


def cli(argv=None) -> int | str:
    """The command line; returns the exit status (a message for an OSError)."""
    import validation

    ap = argparse.ArgumentParser(
        prog="python -m validation", description=validation.__doc__.split("\n\n")[0]
    )
    ap.add_argument("--out", default="docs/validation.md", help="the Markdown file")
    ap.add_argument("--fast", action="store_true", help="the quick CI variant")
    args = ap.parse_args(argv)
    try:
        main(args.out, fast=args.fast)
    except OSError as err:
        return f"validation: {err}"
    return 0
