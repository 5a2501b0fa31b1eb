"""Symbolic derivation of the section-integrated strain energy of the 3D Timoshenko element.

Run ``python -m drillstring.dynamics.kernels._derive_nonlinear`` to rewrite
``_nonlinear_generated.py`` (needs sympy, the ``dev`` extra);
``python -m drillstring.dynamics.kernels._derive_nonlinear --appendix-c`` prints the term-by-term
comparison with Appendix C recorded in docs/nonlinear-forces.md.

Displacement fields (Section 3.1.3; docs/nonlinear-forces.md):

* consistent: theta_y, theta_z are small rotations about the fixed y, z axes applied after the
  finite torsion: (Y, Z) = R_x(theta_x) (y, z), u_x = u + theta_y Z - theta_z Y,
  u_y = v + Y - y, u_z = w + Z - z;
* literal (3-19): u_x = u - y theta_z + z theta_y, u_y = v + y (cos theta_x - 1) - z sin theta_x,
  u_z = w + z (cos theta_x - 1) + y sin theta_x.

Green-Lagrange strains (3-23), energy density (3-22) integrated exactly over the annular
section: by symmetry only the even moments survive, int dA = A, int y^2 dA = int z^2 dA = I,
int y^4 dA = int z^4 dA = 3 J / 8, int y^2 z^2 dA = J / 8 with J = int (y^2 + z^2)^2 dA
= pi (r_o^6 - r_i^6) / 3 (all odd moments vanish).
"""

from __future__ import annotations

import sys
from pathlib import Path

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

# Generalized strains at a point of the axis (the argument g of the generated kernels).
STRAINS = ("du", "dv", "dw", "dtx", "ty", "tz", "dty", "dtz")
LITERAL_STRAINS = ("du", "dv", "dw", "tx", "dtx", "ty", "tz", "dty", "dtz")
# Section constants (the argument c): E A, E I, E J, k_s G A, k_s G I, k_s G J.
CONSTANTS = ("EA", "EI", "EJ", "kGA", "kGI", "kGJ")

x, y, z = sp.symbols("x y z", real=True)
TARGET = Path(__file__).with_name("_nonlinear_generated.py")


def _fields():
    return {n: sp.Function(n, real=True)(x) for n in ("u", "v", "w", "tx", "ty", "tz")}


def _strains(ux, uy, uz):
    """eps_xx, 2 eps_xy, 2 eps_xz of (3-23)."""
    d = {c: [sp.diff(f, c) for f in (ux, uy, uz)] for c in (x, y, z)}
    dx, dy, dz = d[x], d[y], d[z]
    exx = dx[0] + sp.Rational(1, 2) * sum(a * a for a in dx)
    gxy = dx[1] + dy[0] + sum(a * b for a, b in zip(dx, dy, strict=True))
    gxz = dx[2] + dz[0] + sum(a * b for a, b in zip(dx, dz, strict=True))
    return exx, gxy, gxz


def _to_strain_symbols(expr, f, extra=()):
    """Replace the fields' derivatives and values by the symbols of STRAINS (+ theta_x)."""
    g = sp.symbols(" ".join(STRAINS), real=True)
    rep = {sp.Derivative(f["u"], x): g[0], sp.Derivative(f["v"], x): g[1],
           sp.Derivative(f["w"], x): g[2], sp.Derivative(f["tx"], x): g[3],
           sp.Derivative(f["ty"], x): g[6], sp.Derivative(f["tz"], x): g[7]}
    expr = expr.subs(rep)
    expr = expr.subs({f["ty"]: g[4], f["tz"]: g[5]})
    return expr.subs({f["tx"]: sp.Symbol("tx", real=True)} | dict(extra))


def _section_integral(poly, Y, Z):
    """int_A poly(Y, Z) dA over the annulus, by the moments of the module docstring."""
    A, I, J = sp.symbols("A I J", positive=True)
    moments = {(0, 0): A, (2, 0): I, (0, 2): I, (4, 0): 3 * J / 8, (0, 4): 3 * J / 8,
               (2, 2): J / 8}
    p = sp.Poly(sp.expand(poly), Y, Z)
    out = 0
    for (m, n), coef in p.terms():
        if m % 2 or n % 2:
            continue
        if (m, n) not in moments:
            raise ValueError(f"moment y^{m} z^{n} not tabulated")
        out += coef * moments[(m, n)]
    return sp.expand(out)


def _integral_of_squares(parts, Y, Z, prefix):
    """int_A sum_k p_k(Y, Z)^2 dA, kept factored: each p_k is split into its coefficients
    c_mn of Y^m Z^n (short expressions in g), the square is integrated with the moments in
    terms of those coefficients, and they are substituted back unexpanded (compact code)."""
    total, back = 0, {}
    for k, p in enumerate(parts):
        poly = sp.Poly(sp.expand(p), Y, Z)
        gen = 0
        for (m, n), coef in poly.terms():
            c = sp.Symbol(f"{prefix}{k}_{m}{n}")
            back[c] = sp.factor_terms(sp.collect(coef, sp.symbols(" ".join(STRAINS))))
            gen += c * Y**m * Z**n
        total += _section_integral(gen**2, Y, Z)
    return total, back


def _energy(exx, gammas, Y, Z):
    """Section-integrated density 1/2 int [E eps_xx^2 + k_s G (gamma_xy^2 + gamma_xz^2)] dA."""
    A, I, J = sp.symbols("A I J", positive=True)
    EA, EI, EJ, kGA, kGI, kGJ = sp.symbols(" ".join(CONSTANTS), positive=True)
    axial, b1 = _integral_of_squares([exx], Y, Z, "e")
    shear, b2 = _integral_of_squares(gammas, Y, Z, "g")
    axial = axial.subs({A: EA, I: EI, J: EJ}, simultaneous=True)
    shear = shear.subs({A: kGA, I: kGI, J: kGJ}, simultaneous=True)
    return ((axial.subs(b1) + shear.subs(b2)) / 2)


def consistent_density():
    """Energy density e(g) of the consistent field; theta_x only through theta_x'."""
    f = _fields()
    c, s = sp.cos(f["tx"]), sp.sin(f["tx"])
    Y, Z = c * y - s * z, s * y + c * z
    ux = f["u"] + f["ty"] * Z - f["tz"] * Y
    exx, gxy, gxz = _strains(ux, f["v"] + Y - y, f["w"] + Z - z)
    # Back to the rotated coordinates (y, z) = R_x(-theta_x) (Y, Z); the annulus is invariant.
    Yr, Zr = sp.symbols("Y Z", real=True)
    tx = sp.Symbol("tx", real=True)
    back = {y: sp.cos(tx) * Yr + sp.sin(tx) * Zr, z: -sp.sin(tx) * Yr + sp.cos(tx) * Zr}
    exx = _to_strain_symbols(exx, f).subs(back)
    gxy, gxz = (_to_strain_symbols(e, f).subs(back) for e in (gxy, gxz))
    # Shear strains in the rotated section frame: (g1, g2) = R_x(-theta_x) (g_xy, g_xz).
    g1 = sp.cos(tx) * gxy - sp.sin(tx) * gxz
    g2 = sp.sin(tx) * gxy + sp.cos(tx) * gxz
    exx, g1, g2 = (_no_trig(sp.expand(e), tx) for e in (exx, g1, g2))
    return _energy(exx, [g1, g2], Yr, Zr)


def _no_trig(expr, tx):
    """Eliminate cos/sin of theta_x (c^2 + s^2 = 1); fails if theta_x remains."""
    c, s = sp.symbols("c s")
    e = sp.expand(expr.subs({sp.cos(tx): c, sp.sin(tx): s}))
    e = sp.expand(sp.rem(sp.Poly(e, s), sp.Poly(s**2 + c**2 - 1, s)).as_expr())
    e = sp.expand(e)
    if e.has(c) or e.has(s):
        e = sp.simplify(e.subs({c: sp.cos(tx), s: sp.sin(tx)}))
    if e.has(c) or e.has(s) or e.has(tx):
        raise AssertionError("theta_x does not cancel from the consistent strains")
    return e


def _reduce_trig(expr, tx):
    """expr with cos^2 theta_x + sin^2 theta_x = 1 applied (sin of degree <= 1 left)."""
    c, s = sp.symbols("c s")
    e = sp.expand(expr.subs({sp.cos(tx): c, sp.sin(tx): s}))
    e = sp.rem(sp.Poly(e, s), sp.Poly(s**2 + c**2 - 1, s)).as_expr()
    return sp.expand(e).subs({c: sp.cos(tx), s: sp.sin(tx)})


def literal_density():
    """Energy density of the literal field (3-19); depends on theta_x itself."""
    f = _fields()
    c, s = sp.cos(f["tx"]), sp.sin(f["tx"])
    ux = f["u"] - y * f["tz"] + z * f["ty"]
    uy = f["v"] + y * (c - 1) - z * s
    uz = f["w"] + z * (c - 1) + y * s
    exx, gxy, gxz = _strains(ux, uy, uz)
    exx, gxy, gxz = (_to_strain_symbols(e, f) for e in (exx, gxy, gxz))
    return _energy(exx, [gxy, gxz], y, z)


class _Printer(PythonCodePrinter):
    """Plain arithmetic for numba: integer powers as products, math.cos/sin."""

    def _print_Pow(self, expr):
        b, e = expr.as_base_exp()
        if e.is_Integer and 0 < e <= 8:
            base = self.parenthesize(b, 100)
            return "*".join([base] * int(e))
        return super()._print_Pow(expr)

    def _print_Rational(self, expr):
        return repr(float(expr.p) / float(expr.q))


def _emit(name, doc, outputs, cse_exprs, args, kind, trig=False):
    pr = _Printer()
    rep, red = sp.cse(cse_exprs, symbols=sp.numbered_symbols("t"), optimizations="basic")
    lines = []
    if kind in ("njit", "points"):
        lines.append("@njit(cache=True)")
    sig = ", ".join(args)
    lines += [f"def {name}({sig}):", f'    """{doc}"""']
    names = LITERAL_STRAINS if name == "literal_density" else STRAINS
    # "points": one loop over the points p of arrays (8, n), (6, n): the loop vectorises
    ind, g, c = ("        ", "g[{}, p]", "c[{}, p]") if kind == "points" else \
        ("    ", "g[{}]", "c[{}]")
    if kind == "points":
        lines.append("    for p in range(g.shape[1]):")
    if kind == "py":
        lines.append(f"{ind}{', '.join(names)} = g")
    else:
        lines.append(f"{ind}{', '.join(names)} = " + ", ".join(g.format(i) for i in
                                                               range(len(names))))
    lines.append(f"{ind}{', '.join(CONSTANTS)} = " + ", ".join(c.format(i) for i in
                                                               range(len(CONSTANTS))))
    for sym, val in rep:
        code = pr.doprint(val)
        if trig:
            code = code.replace("math.cos", "np.cos").replace("math.sin", "np.sin")
        lines.append(f"{ind}{sym} = {code}")
    for target, val in zip(outputs, red, strict=True):
        code = pr.doprint(val)
        if trig:
            code = code.replace("math.cos", "np.cos").replace("math.sin", "np.sin")
        lines.append(f"{ind}{target}{code}")
    return "\n".join(lines) + "\n"


def generate() -> str:
    """Source text of _nonlinear_generated.py."""
    g = sp.symbols(" ".join(STRAINS), real=True)
    e = consistent_density()
    grad = [sp.diff(e, a) for a in g]
    hess_idx = [(i, j) for i in range(8) for j in range(i, 8)]
    hess = [sp.diff(grad[i], g[j]) for i, j in hess_idx]
    lit = literal_density()
    head = (
        '"""Generated by drillstring.dynamics.kernels._derive_nonlinear -- do not edit.\n\n'
        "Section-integrated strain-energy density of the 3D Timoshenko element (3-22, 3-23)\n"
        f"as a function of g = ({', '.join(STRAINS)}) (primes = d/dx) and of the section\n"
        f"constants c = ({', '.join(CONSTANTS)}), J = int (y^2 + z^2)^2 dA.\n"
        '"""\n\n'
        "# ruff: noqa\n"
        "import math\n\n"
        "import numpy as np\n"
        "from numba import njit\n\n"
        f"N_STRAINS = {len(STRAINS)}\n"
        f"STRAINS = {STRAINS!r}\n"
        f"CONSTANTS = {CONSTANTS!r}\n\n\n")
    body = [
        _emit("density", "Consistent energy density e(g), J/m.", ["return "], [e],
              ["g", "c"], "njit"),
        _emit("density_gradient", "de/dg of the consistent density into out (8,).",
              [f"out[{i}] = " for i in range(8)], grad, ["g", "c", "out"], "njit"),
        _emit("density_gradients", "de/dg of the consistent density at every point p of\n"
              "    g (8, n), c (6, n) into out (8, n): the same operations as density_gradient,\n"
              "    in a loop that numba vectorises across the points.",
              [f"out[{i}, p] = " for i in range(8)], grad, ["g", "c", "out"], "points"),
        _emit("density_hessian", "d2e/dg2 of the consistent density into out (8, 8).",
              [f"out[{i}, {j}] = " for i, j in hess_idx], hess, ["g", "c", "out"], "njit"),
        _emit("literal_density", "Energy density of the literal field (3-19), vectorised;\n"
              "    g = (du, dv, dw, tx, dtx, ty, tz, dty, dtz) stacked on the first axis.",
              ["return "], [lit], ["g", "c"], "py", trig=True),
    ]
    sym = ["", "@njit(cache=True)", "def symmetrize(out):",
           '    """Copy the upper triangle of out (8, 8) to the lower one."""',
           "    for i in range(8):", "        for j in range(i):",
           "            out[i, j] = out[j, i]", ""]
    return head + "\n\n".join(body) + "\n" + "\n".join(sym)


# Appendix C as printed (B1-B9), transcribed only to be compared with the energy's derivatives
# (never used as a force).  I2 = int y^2 z^2 dA = J/8, I4 = int y^4 dA = 3 J/8.
APPENDIX_C = {
    "f1": "kGA*((ty**2 + tz**2)*(1 + du) + ty*(dw*C - dv*S) - tz*(dv*C + dw*S))"
          " + EI*(dtx**2*(1 + du) + 3*dty**2*(1 + du)/2 + 3*dtz**2*(1 + du)/2"
          " + dtx*(dv*(dtz*S - dty*C) - dw*(dtz*C + dty*S)))"
          " + EA*(3*du**2/2 + du**3/2 + dv**2*(1 + du)/2 + dw**2*(1 + du)/2)",
    "f2": "kGA*(-tz*C*(1 + du) - ty*S*(1 + du))"
          " + EI*(dv*(2*dtx**2 + dty**2/2 + dtz**2/2) - dtx*dty*C*(1 + du)"
          " + dtx*dtz*S*(1 + du)) + EA*dv*(du + du**2/2 + dw**2/2 + dv**2/2)",
    "f3": "kGA*(ty*C*(1 + du) - tz*S*(1 + du))"
          " + EI*(dw*(2*dtx**2 + dty**2/2 + dtz**2/2) - dtx*dtz*C*(1 + du)"
          " - dtx*dty*S*(1 + du)) + EA*dw*(du + du**2/2 + dv**2/2 + dw**2/2)",
    "f4": "kGI*(-ty*dtz + tz*dty) + (EI2 + EI4)*dtx*(dtx**2 + dtz**2/2 + dty**2/2)"
          " + EI*(dtx*(2*du + du**2 + 2*dv**2 + 2*dw**2) + dv*dtz*S*(1 + du)"
          " - dv*dty*C*(1 + du) - dw*dty*S*(1 + du) - dw*dtz*C*(1 + du))",
    "f5": "kGI*(dtx*tz + dty*ty**2 + dty*tz**2) + EI2*dty*(dtx**2/2 + 3*dtz**2/2)"
          " + EI4*dty*(dtx**2/2 + dty**2/2) + EI*(-dv*dtx*C*(1 + du) - dw*dtx*S*(1 + du)"
          " + dty*(3*du + 3*du**2/2 + dv**2/2 + dw**2/2))",
    "f6": "kGI*(dtx*ty + dtz*tz**2 + dtz*ty**2) + EI2*dtz*(dtx**2/2 + 3*dty**2/2)"
          " + EI4*dtz*(dtx**2/2 + dtz**2/2) + EI*(-dw*dtx*C*(1 + du) + dv*dtx*S*(1 + du)"
          " + dtz*(3*du + 3*du**2/2 + dv**2/2 + dw**2/2))",
    "f7": "kGA*(-dw*tz*C*(1 + du) - dw*ty*S*(1 + du) + dv*tz*S*(1 + du)"
          " - dv*tz*C*(1 + du)) + EI*dtx*(dv*dtz*C*(1 + du) + dv*dty*S*(1 + du)"
          " - dw*dty*C*(1 + du) + dw*dtz*S*(1 + du))",
    "f8": "kGI*(ty*dty**2 + ty*dtz**2 - dtz*dtx)"
          " + kGA*(ty*du*(2 + du) - dv*S*(1 + du) + dw*C*(1 + du))",
    "f9": "kGI*(tz*dtz**2 + tz*dty**2 + dty*dtx)"
          " + kGA*(tz*du*(2 + du) - dw*S*(1 + du) - dv*C*(1 + du))",
}
# Each f_k multiplies the shape function of one generalized strain in (3-26).
APPENDIX_C_STRAIN = {"f1": "du", "f2": "dv", "f3": "dw", "f4": "dtx", "f5": "dty",
                     "f6": "dtz", "f7": "tx", "f8": "ty", "f9": "tz"}


def appendix_c_differences() -> dict[str, dict[str, sp.Expr]]:
    """Appendix C minus the energies' derivatives, term by term.

    For each f_k the reference is de/dg_k minus its linear part (the part [K] holds: the
    derivative of the quadratic energy at theta_x = 0), for the literal field (3-19) and the
    consistent one; cos^2 + sin^2 = 1 applied.  Returns {f_k: {"literal": ..., "consistent":
    ...}}, expanded and collected on the section constants.
    """
    names = {n: sp.Symbol(n, real=True) for n in LITERAL_STRAINS}
    EA, EI, EJ, kGA, kGI, kGJ = sp.symbols(" ".join(CONSTANTS), positive=True)
    tx = names["tx"]
    local = dict(names) | {"EA": EA, "EI": EI, "kGA": kGA, "kGI": kGI,
                           "EI2": EJ / 8, "EI4": 3 * EJ / 8,
                           "C": sp.cos(tx), "S": sp.sin(tx)}
    eps = sp.Symbol("eps")
    strains = [names[n] for n in LITERAL_STRAINS]
    dens = {"literal": literal_density(), "consistent": consistent_density()}
    quad = sp.expand(dens["consistent"].subs({a: eps * a for a in strains})).coeff(eps, 2)
    out = {}
    for k, text in APPENDIX_C.items():
        g = names[APPENDIX_C_STRAIN[k]]
        printed = sp.expand(sp.sympify(text, locals=local))
        out[k] = {label: sp.collect(_reduce_trig(printed - sp.diff(e, g) + sp.diff(quad, g),
                                                 tx), [EA, EI, EJ, kGA, kGI, kGJ])
                  for label, e in dens.items()}
    return out


def appendix_c_comparison() -> str:
    """The table of :func:`appendix_c_differences` as text (docs/nonlinear-forces.md)."""
    lines = []
    for k, d in appendix_c_differences().items():
        lines.append(f"{k} (multiplies N of {APPENDIX_C_STRAIN[k]}):")
        for label, diff in d.items():
            lines.append(f"  Appendix C - {label}: {diff if diff != 0 else '0 (agree)'}")
    return "\n".join(lines)


def write(path: Path = TARGET) -> None:
    text = generate()
    Path(path).write_text(text)


if __name__ == "__main__":
    if "--appendix-c" in sys.argv:
        print(appendix_c_comparison())
    else:
        write(Path(sys.argv[1]) if len(sys.argv) > 1 else TARGET)
