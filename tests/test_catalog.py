"""`hover-design derive`: every required equation labelled with its own number; pure SymPy core."""

import re
import subprocess
import sys

import sympy as sp

from derive.catalog import REQUIRED_EQUATIONS, derivations
from design.cli import main


def test_import_derive_loads_no_numpy_or_casadi():
    code = (
        "import sys, derive, derive.catalog; derive.catalog.derivations();"
        "print('numpy' in sys.modules, 'casadi' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_every_required_equation_is_labelled(capsys):
    assert main(["derive"]) == 0
    text = capsys.readouterr().out
    labels = set(re.findall(r"^Eq\. (\d+)  ", text, flags=re.M))
    missing = [n for n in REQUIRED_EQUATIONS if str(n) not in labels]
    assert not missing, f"unlabelled equations: {missing}"


def test_latex_output_tags_equations(capsys):
    assert main(["derive", "--latex"]) == 0
    text = capsys.readouterr().out
    for n in REQUIRED_EQUATIONS:
        assert f"\\tag{{{n}}}" in text


def test_catalog_values_against_paper_where_right():
    results = {r.eq: r for r in derivations()}
    # Eq. 12: -4 +/- j7.8079 for PO 20 %, Ts 1 s
    poles = [complex(p) for p in results["12"].rhs]
    assert any(abs(p - complex(-4, 7.8079)) < 1e-4 for p in poles)
    # Eq. 21: b0 = b1 = 0.125 / I_x, a1 = -2, a2 = 1
    q, Ix = sp.Symbol("q"), sp.Symbol("I_x", positive=True)
    num, den = sp.fraction(sp.together(results["21"].rhs))
    assert sp.simplify(num / den - (q + 1) / (8 * Ix * (q - 1) ** 2)) == 0
    # Eq. 23: 0.1761 q / (q^2 - 1.3205 q + 0.4966)
    num, den = sp.fraction(sp.together(results["23"].rhs))
    dp = sp.Poly(den, q)
    c = [float(x / dp.LC()) for x in dp.all_coeffs()]
    assert abs(c[1] + 1.3205) < 1e-4 and abs(c[2] - 0.4966) < 1e-4
    assert abs(float(sp.Poly(num, q).LC() / dp.LC()) - 0.1761) < 1e-4


def test_error_equation_and_lyapunov_residuals_in_catalog():
    results = {r.eq: r for r in derivations()}
    # Eq. 37 (closed loop minus model) equals Eq. 38 (A_m e + Psi theta~) at theta~ = theta - theta0
    from derive.mrac import mrac_full_state

    m = mrac_full_state()
    theta_t = sp.Matrix(sp.symbols("theta~1:4"))
    sub = dict(zip(theta_t, m.theta - m.theta_ideal))
    diff = (results["37"].rhs - results["38"].rhs.subs(sub)).applyfunc(sp.simplify)
    assert diff == sp.zeros(2, 1)
    P = results["41"].rhs
    assert (m.Am.T * P + P * m.Am + m.Q).applyfunc(sp.simplify) == sp.zeros(2, 2)
