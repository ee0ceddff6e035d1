"""Regenerate the shipped single-sphere streaming table from the committed solver.

    python tools/streaming_table.py           # writes twosphere_cli/data/single-sphere-streaming.npz
    python tools/streaming_table.py --check   # exit 1 if the shipped table differs (> 1e-12)

The table holds, over ``log10 beta`` (-7 .. 5, 193 values) and ``log10 r`` (1.05 .. 400
radii, 120 values), the mean axial streaming velocity ``u`` of one oscillating sphere and
its Faxen Laplacian, and the far-field coefficient ``F_inf(beta)``
(:func:`twosphere_cli.physics.streaming.tabulate`; about 7 s).  numpy only: the symbolic
derivation it rests on is ``tools/derive_streaming.py``.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from twosphere_cli.data import STREAMING_TABLE_FILE  # noqa: E402
from twosphere_cli.physics.streaming import tabulate  # noqa: E402

TARGET = REPO / "twosphere_cli" / "data" / STREAMING_TABLE_FILE


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="compare with the shipped table instead of writing it")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    arrays = tabulate().arrays()
    print(f"tabulated {arrays['velocity'].shape} in {time.perf_counter() - start:.1f} s")
    if args.check:
        with np.load(TARGET, allow_pickle=False) as shipped:
            worst = max(float(np.max(np.abs(shipped[k] - v) / (np.abs(v) + 1e-300)))
                        for k, v in arrays.items())
        print(f"{TARGET.name}: largest relative difference {worst:.1e}")
        return 0 if worst <= 1e-12 else 1
    np.savez_compressed(TARGET, **arrays)
    print(f"wrote {TARGET} ({TARGET.stat().st_size:,} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
