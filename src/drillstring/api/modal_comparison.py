"""Two variants of the modal model compared mode by mode: ``ModalResult.compare()`` ->
``ModalComparison`` (Tables 3.1 and 3.4 to 3.7; MAC, Eq. 3-52)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from drillstring.api.result import Result

if TYPE_CHECKING:
    from drillstring.api.modes import ModalResult
    from drillstring.fem.modes import Modes

__all__ = ["ModalComparison"]


class ModalComparison(Result):
    """Two variants of the model compared mode by mode (``ModalResult.compare()``), as in
    Tables 3.1 and 3.4 to 3.7.

    Attributes
    ----------
    spec : str
        The variant asked for (a name of ``VARIANTS``, a ``KEY=VALUE`` override,
        ``"configuration"`` or ``"modes"``).
    variant : str
        What the other model includes.
    base, other : ModalResult
        The modes compared ([A], rows) and those of the variant ([B], columns).
    mac : ndarray
        MAC matrix (3-52), shape (len(base), len(other)).
    association : list of dict
        Per mode of ``base``: ``rank``, ``type``, ``frequency_hz``; the same-type mode of the
        same order in ``other`` (``same_order_rank``, ``same_order_frequency_hz``,
        ``difference_percent`` where defined) and the mode of ``other`` best associated by
        MAC (``mac_match_rank``, ``mac_match_frequency_hz``, ``mac``).  Ranks count from 1.
    """

    def __init__(self, base: ModalResult, other: ModalResult, spec: str):
        self.spec = spec
        self.variant = other.variant
        self.base = base
        self.other = other
        self.mac = base.mac(other)
        self.association = _associate(base.modes, other.modes, self.mac)

    def table(self) -> str:
        """The association as text (``drillstring modes --compare``)."""
        lines = [f"comparison: [A] {self.base.variant}  vs  [B] {self.variant}",
                 f"{'rank':>5} {'type':>10} {'f_A (Hz)':>10} {'f_B same order':>15} "
                 f"{'diff %':>8} {'MAC match':>10} {'f_B (Hz)':>10} {'MAC':>6}", "-" * 82]
        for r in self.association:
            fb = r["same_order_frequency_hz"]
            d = r.get("difference_percent")
            lines.append(f"{r['rank']:>5} {r['type']:>10} {r['frequency_hz']:>10.4f} "
                         f"{'-' if fb is None else f'{fb:.4f}':>15} "
                         f"{'-' if d is None else f'{d:+.2f}':>8} {r['mac_match_rank']:>10} "
                         f"{r['mac_match_frequency_hz']:>10.4f} {r['mac']:>6.3f}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The ``compare`` entry of ``drillstring modes --json``: variant, modes,
        association."""
        return {"variant": self.variant, "modes": self.other.modes.to_records(),
                "association": self.association}

    def plot(self, out_dir: str | Path) -> Path:
        """Write the MAC matrix as a heat map, ``mac.png`` in ``out_dir``; returns its path."""
        from drillstring.output import plots

        return plots.plot_mac(self.mac, self.base.variant, self.variant,
                              Path(out_dir) / "mac.png")

    def _repr_fields(self) -> dict:
        return {"base": self.base.variant, "variant": self.variant,
                "mac": self.mac}


def _associate(a: Modes, b: Modes, m: np.ndarray) -> list[dict]:
    """For each mode of ``a``: the same-type mode of the same order in ``b`` and the mode of
    ``b`` best associated by the MAC matrix ``m``."""
    out = []
    for i in range(len(a)):
        t = a.types[i]
        order = int(np.searchsorted(a.of_type(t), i))
        same = b.of_type(t)
        j = int(same[order]) if order < same.size else None
        k = int(np.argmax(m[i]))
        rec = {"rank": i + 1, "type": t, "frequency_hz": float(a.frequency_hz[i]),
               "same_order_rank": None if j is None else j + 1,
               "same_order_frequency_hz": None if j is None else float(b.frequency_hz[j]),
               "mac_match_rank": k + 1, "mac_match_frequency_hz": float(b.frequency_hz[k]),
               "mac": float(m[i, k])}
        if j is not None and a.frequency_hz[i] > 0:
            rec["difference_percent"] = float(100 * (b.frequency_hz[j] / a.frequency_hz[i] - 1))
        out.append(rec)
    return out
