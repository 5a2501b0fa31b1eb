"""Benchmark: assembly, prestress and modes of the thesis case, against mesh size.

Run:  python bench/modes.py      (prints wall times; ratios are against the 56-element case
measured in the same run, since absolute times on shared machines mean little)
"""

import time

from drillstring import DrillString
from drillstring.config import Config, with_overrides


def timed(cfg: Config, count: int | None) -> float:
    t = time.perf_counter()
    ds = DrillString(cfg)
    ds.modes(count)
    return time.perf_counter() - t


def main() -> None:
    base = min(timed(Config(), None) for _ in range(3))
    print(f"{'elements':>9} {'DOFs':>6} {'modes':>6} {'time (s)':>9} {'ratio':>7}")
    for pipe, collar, count in ((32, 24, None), (64, 48, None), (128, 96, 200),
                                (512, 384, 200)):
        cfg = with_overrides(Config(), [f"sections.0.elements={pipe}",
                                        f"sections.1.elements={collar}"])
        t = min(timed(cfg, count) for _ in range(3))
        n = 6 * (pipe + collar + 1)
        print(f"{pipe + collar:>9} {n:>6} {count or 'all':>6} {t:>9.3f} {t / base:>7.1f}")


if __name__ == "__main__":
    main()
