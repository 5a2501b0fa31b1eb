"""Modal analysis: ``modes()`` -> ``ModalResult`` (Section 3.7.1, Eqs 3-47 and 3-52).

>>> import drillstring
>>> r = drillstring.modes(count=90)              # the thesis case, Appendix F
>>> r.types[:3]                                  # the axial rigid-body mode, a lateral pair
['rigid', 'lateral', 'lateral']
>>> round(float(r.frequencies_of("torsional")[0]), 4)      # Hz, Table 3.3
0.2144
>>> round(float(r.frequencies_of("axial")[0]), 3)          # Hz, Table 3.2
1.202
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

from drillstring.api.modal_comparison import ModalComparison
from drillstring.api.result import (
    Provenance,
    Result,
    jsonable,
    python_call,
    write_run_folder,
)
from drillstring.config import (
    Config,
    ConfigError,
    ImplausibleWarning,
    check_plausible,
    thesis_config,
    with_overrides,
)
from drillstring.fem.fluid import FluidTerms
from drillstring.fem.linear_string import DrillString
from drillstring.fem.modes import MODE_TYPES, Modes
from drillstring.output.runfolder import locked

__all__ = ["VARIANTS", "ModalComparison", "ModalResult", "modes"]

# Variants of the model to compare with (Tables 3.1 and 3.4 to 3.7): name -> (fluid terms,
# prestress); None keeps the base model's choice.
VARIANTS: dict[str, tuple[FluidTerms | None, bool | None]] = {
    "no-prestress": (None, False),
    "prestress": (None, True),
    "no-fluid": (FluidTerms.none(), None),
    "fluid": (FluidTerms(), None),
    "inner-flow": (FluidTerms(outer=False), None),
    "outer-flow": (FluidTerms(inner=False), None),
    "added-mass": (FluidTerms(stiffness=False), None),
    "added-stiffness": (FluidTerms(mass=False), None),
}

# the lowest modes computed for the figures when the result lacks a mode type
_FIGURE_MODES = 300


def modes(config: Config | None = None, *, count: int | None = None,
          fluid_terms: FluidTerms | bool = True, prestress: bool = True,
          compare: str | Config | None = None,
          allow_implausible: bool = False) -> ModalResult:
    """Natural frequencies and mode shapes of the linearised string about its prestressed
    configuration, Eq. (3-47).

    Parameters
    ----------
    config : Config, optional
        The drill string; default ``thesis_config()`` (Appendix F).
    count : int, optional
        Number of lowest modes, rigid-body modes included (default: all).
    fluid_terms : FluidTerms or bool
        Which fluid terms to include, M_f (3-41), K_f (3-42) and the axial fluid force;
        True (default) all of them, False none.
    prestress : bool
        Include the geometric stiffness K_g(u_S) (3-25) of the prestressed state (3-45).
    compare : str or Config, optional
        Also compute a variant of the model and associate its modes with these by MAC
        (3-52): a name of ``VARIANTS`` (``"no-fluid"``, ``"no-prestress"``,
        ``"added-mass"``, ...), a ``KEY=VALUE`` override of the configuration
        (``"fluid.inlet_flow_velocity=10.0"``) or another configuration; see
        ``ModalResult.compare()``.
    allow_implausible : bool
        Compute a configuration outside the plausible ranges of the configuration reference
        anyway: an :class:`~drillstring.config.ImplausibleWarning` instead of the
        :class:`~drillstring.config.ImplausibleError`, recorded in ``ModalResult.warnings``
        and the run folder's ``run.json``.

    Returns
    -------
    ModalResult
        Frequencies, types, shapes, the prestress and, with ``compare``, the comparison.

    Raises
    ------
    ConfigError
        for an invalid configuration or an unknown ``compare`` variant.
    ImplausibleError
        for a value outside its plausible range (names the key, the value and the range),
        unless ``allow_implausible``.

    Examples
    --------
    The fluid lowers the first lateral pair by 22 % and leaves the torsional modes as they
    are (Table 3.4):

    >>> import drillstring
    >>> r = drillstring.modes(count=90, compare="no-fluid")
    >>> r.comparison.variant
    'prestress, no fluid'
    >>> first = r.comparison.association[1]                 # rank 2: the first lateral mode
    >>> first["type"], round(first["frequency_hz"], 4), round(first["difference_percent"], 1)
    ('lateral', 0.037, -22.3)
    >>> t = r.types.index("torsional")
    >>> round(r.comparison.association[t]["mac"], 6), r.comparison.association[t]["rank"]
    (1.0, 16)
    """
    started = time.time()
    cfg = config if config is not None else thesis_config()
    if count is not None and int(count) < 1:
        raise ConfigError(f"count: expected a positive number of modes, got {count}")
    notes = check_plausible(cfg, allow_implausible=allow_implausible)
    for message in notes:
        warnings.warn(message, ImplausibleWarning, stacklevel=2)
    string = DrillString(cfg)
    terms = FluidTerms.of(fluid_terms)
    result = ModalResult(string, string.modes(count, terms, prestress), terms, prestress, count)
    result.warnings = notes
    if compare is not None:
        result.comparison = result.compare(compare)
    options = {"count": count, "fluid_terms": None if fluid_terms is True else fluid_terms,
               "prestress": None if prestress else False,
               "compare": compare if isinstance(compare, str) else None,
               "allow_implausible": allow_implausible or None}
    result._provenance = Provenance.of_call(
        "modes", python_call("modes", config is not None, **options), started, notes)
    return result


class ModalResult(Result):
    """The normal modes of one variant of the model (returned by ``modes()``).

    Attributes
    ----------
    config : Config
        The configuration of the drill string.
    variant : str
        What the model includes, e.g. ``"prestress, fluid (inner+outer flow; added
        mass+stiffness)"``.
    frequency_hz : ndarray
        Natural frequencies sqrt(|omega^2|) / (2 pi), Hz, ascending (0 for rigid modes).
    types : list of str
        ``"rigid"``, ``"axial"``, ``"torsional"`` or ``"lateral"`` per mode.
    stable : ndarray of bool
        False where omega^2 < 0 (the linearised system is unstable; the frequency is then
        imaginary and shown with an ``i`` in ``table()``).
    shapes : ndarray
        Mass-normalised mode shapes in columns over all 6 n_nodes DOFs (u, v, theta_z, w,
        theta_y, theta_x per node; zero at fixed DOFs).
    x : ndarray
        Node depths from the top, m.
    hook_load_n, bit_force_n : float
        Static force at the top and reaction of the rock on the bit f_c, N (3-45).
    neutral_point_m : float or None
        Depth where the prestress changes from tension to compression, m.
    comparison : ModalComparison or None
        The comparison asked for by ``modes(compare=...)``.
    warnings : list of str
        The implausible inputs computed anyway (``allow_implausible``), one line each.
    modes : Modes
        The underlying ``drillstring.Modes`` (eigenvalues, energy shares, lateral
        pairs).
    prestress : Prestress
        The prestressed state u_S (3-45) the modes are computed about.
    """

    def __init__(self, string: DrillString, modes: Modes, fluid_terms: FluidTerms,
                 prestress: bool, count: int | None):
        self.config = string.config
        self.variant = modes.label
        self.frequency_hz = modes.frequency_hz
        self.types = list(modes.types)
        self.stable = modes.stable
        self.shapes = modes.shapes
        self.x = modes.x
        ps = string.prestress(fluid_terms)
        self.hook_load_n = float(ps.hook_load)
        self.bit_force_n = float(ps.bit_force)
        self.neutral_point_m = ps.neutral_point
        self.comparison: ModalComparison | None = None
        self.warnings: list[str] = []
        self.modes = modes
        self.prestress = ps
        self._string, self._terms, self._prestress_on, self._count = (string, fluid_terms,
                                                                      prestress, count)
        self._provenance = Provenance("modes")

    def __len__(self) -> int:
        return len(self.modes)

    def frequencies_of(self, kind: str) -> np.ndarray:
        """Frequencies (Hz) of the modes of one type (``"axial"``, ``"torsional"``,
        ``"lateral"``: one value per lateral pair, ``"rigid"``)."""
        if kind not in MODE_TYPES:
            raise ValueError(f"kind: unknown mode type {kind!r}; expected one of "
                             f"{', '.join(MODE_TYPES)}")
        return self.modes.frequencies_of(kind)

    def mac(self, other: ModalResult | Modes) -> np.ndarray:
        """MAC matrix (3-52) between these modes (rows) and ``other``'s (columns)."""
        return self.modes.mac(other.modes if isinstance(other, ModalResult) else other)

    def compare(self, variant: str | Config | ModalResult,
                count: int | None = None) -> ModalComparison:
        """Compare with a variant of the model, mode by mode (Tables 3.1 and 3.4 to 3.7).

        Parameters
        ----------
        variant : str, Config or ModalResult
            A name of ``VARIANTS`` (the same string with other fluid terms or prestress),
            a ``KEY=VALUE`` override of this configuration, another configuration (same
            fluid terms and prestress), or modes already computed.
        count : int, optional
            Number of modes of the variant (default: as many as these).

        Examples
        --------
        The prestress changes the first torsional frequency by 0.1 % (Table 3.1):

        >>> import drillstring
        >>> r = drillstring.modes(count=90, fluid_terms=False)
        >>> c = r.compare("no-prestress")
        >>> c.variant
        'no prestress, no fluid'
        >>> a = c.association[r.types.index("torsional")]
        >>> a["mac_match_rank"], round(a["difference_percent"], 2)
        (78, -0.1)
        """
        count = self._count if count is None else count
        if isinstance(variant, ModalResult):
            return ModalComparison(self, variant, "modes")
        if isinstance(variant, Config):
            other = DrillString(variant)
            spec = "configuration"
            terms, prestress = self._terms, self._prestress_on
        elif isinstance(variant, str) and variant in VARIANTS:
            other, spec = self._string, variant
            terms, prestress = VARIANTS[variant]
            terms = terms or self._terms
            prestress = self._prestress_on if prestress is None else prestress
        elif isinstance(variant, str) and "=" in variant:
            other = DrillString(with_overrides(self.config, [variant]))
            spec, terms, prestress = variant, self._terms, self._prestress_on
        else:
            raise ConfigError(f"compare: unknown variant {variant!r}; expected one of "
                              f"{', '.join(VARIANTS)}, or a KEY=VALUE override")
        return ModalComparison(self, ModalResult(other, other.modes(count, terms, prestress),
                                                 terms, prestress, count), spec)

    def table(self) -> str:
        """Text table like Table 3.8: rank, frequency (Hz), type; lateral pairs share a row."""
        return self.modes.table()

    def text(self) -> str:
        """What ``drillstring modes`` prints: the string, its prestress, ``table()`` and,
        with a comparison, the association of ``ModalComparison.table()``."""
        xn = self.neutral_point_m
        lines = [f"drill string: {self.config.length:.1f} m, "
                 f"{self._string.mesh.n_elements} elements; {self.variant}",
                 f"prestress: hook load {self.hook_load_n / 1e3:.1f} kN, bit force "
                 f"{self.bit_force_n / 1e3:.1f} kN, neutral point "
                 + ("none" if xn is None else f"{xn:.1f} m from the top"),
                 self.table()]
        if self.comparison is not None:
            lines += ["", self.comparison.table()]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """What ``drillstring modes --json`` prints (and ``modes.json`` holds): the variant,
        one record per mode (rank, frequency_hz, type, stable), the prestress and, with a
        comparison, its variant, modes and association."""
        out = {"variant": self.variant, "modes": self.modes.to_records(),
               "prestress": {"hook_load_n": self.hook_load_n,
                             "neutral_point_m": self.neutral_point_m,
                             "bit_force_n": self.bit_force_n}}
        if self.comparison is not None:
            out["compare"] = self.comparison.to_dict()
        return out

    def to_dataset(self):
        """The modes as an xarray Dataset (dims mode, node; units in attributes; the
        configuration in ``attrs["config"]``): what ``drillstring modes --save`` writes."""
        return self.modes.to_dataset()

    def plot(self, out_dir: str | Path) -> list[Path]:
        """Write the figures of ``drillstring modes --plot`` into ``out_dir``: the first
        shapes of every mode type (``modes_axial.png``, ``modes_torsional.png``,
        ``modes_lateral.png``), the prestress (``prestress.png``) and, with a comparison, the
        MAC matrix (``mac.png``).  Returns their paths."""
        from drillstring.output import plots

        out = Path(out_dir)
        shown = self.modes
        if not {"axial", "torsional", "lateral"} <= set(self.types):
            # the figures show the first modes of every type, whatever ``count`` kept
            shown = self._string.modes(max(len(self), _FIGURE_MODES), self._terms,
                                       self._prestress_on)
        written = plots.plot_mode_shapes(shown, out)
        written.append(plots.plot_prestress(self.prestress, out / "prestress.png"))
        if self.comparison is not None:
            written.append(self.comparison.plot(out))
        return written

    @locked
    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write a run folder as ``drillstring modes --out DIR`` does: ``modes.json``
        (``to_json()``), the figures of ``plot()``, ``run.json`` and ``config.toml``
        (see ``drillstring.output.runfolder``) and, with ``report``, ``report.html``.

        ``provenance`` replaces the record of the call (the command line passes its own).
        Returns the paths written.
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "modes.json").write_text(self.to_json() + "\n")
        written = [out / "modes.json"]
        if plot:
            written += self.plot(out)
        compare = self.comparison.spec if self.comparison is not None else None
        written += write_run_folder(
            out, (provenance or self._provenance).with_warnings(self.warnings), model="3d",
            defaults="thesis", config=self.config, results=["modes.json"], report=report,
            extra={"count": self._count, "fluid": self._terms.any,
                   "prestress": self._prestress_on, "compare": compare})
        return written

    def _repr_fields(self) -> dict:
        return {"variant": self.variant, "n_modes": len(self),
                "lowest_hz": jsonable([round(float(f), 4) for f in self.frequency_hz[:4]]),
                "comparison": None if self.comparison is None else self.comparison.variant}
