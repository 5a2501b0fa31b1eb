"""``drillstring verify STORE``: read every chunk of a Monte Carlo store, name the damaged
realisations (exit status 1 when there are any)."""

from __future__ import annotations

from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("verify", help="check every chunk of a Monte Carlo store (checksums) "
                                      "and name the damaged realisations; exit 1 if any")
    p.add_argument("store", type=Path, metavar="STORE.zarr")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run_verify)


def run_verify(args) -> int:
    from drillstring.api.stores import verify_store
    from drillstring.stochastic.store import ranges

    out = verify_store(args.store)
    if args.json:
        print(out.to_json())
        return 0 if out.clean else 1
    sums = "CRC-32C checksums" if out.checksums else "no checksums: only chunks that cannot " \
        "be decoded are found"
    print(f"{args.store}: format {out.format_version} ({sums}), {out.n_samples} realisations, "
          f"{out.chunks_read} chunks of {out.arrays} arrays read: "
          + ("clean" if out.clean else f"{len(out.damage)} damaged"))
    if out.writer:
        print(f"  being written by {out.writer}")
    for d in out.damage:
        rows = "" if d["samples"] is None else (
            f", realisations {ranges(range(d['samples'][0], d['samples'][1] + 1))}")
        print(f"  {d['array']} chunk {tuple(d['chunk'])}{rows}: {d['reason']}")
    if out.damaged_samples:
        print(f"damaged realisations ({len(out.damaged_samples)}): "
              f"{ranges(out.damaged_samples)}")
    if not out.clean:
        print("rerunning the command that filled the store recomputes them (their own seeds: "
              "the same numbers)")
    return 0 if out.clean else 1
