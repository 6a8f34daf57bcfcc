"""Tests of the emitted code (generated/) and of its generator (the design.codegen package).

(a) staleness: the committed generated/ equals what the generator writes; the CLI check;
(b) every generated function equals the SymPy expression it was printed from, on floats,
    NumPy arrays and CasADi SX;
(c) byte-identical regeneration under different PYTHONHASHSEED;
(d) importing generated/ loads neither SymPy nor NumPy;
(e) dynamic-law modules use no math/numpy/sympy (specs.py may use math);
(f) spot values against independent oracles (SciPy, python-control, NumPy, the paper where
    it is right).
"""

from __future__ import annotations

import ast
import importlib
import io
import os
import subprocess
import sys
import tokenize
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from design import codegen
from design.codegen import fingerprint as cfp
from design.codegen import python as cpy
from design.codegen import MODULE_SPECS, check_generated, write_generated

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
DYNAMIC = [name for name in MODULE_SPECS if name != "specs"]


def _load(name):
    return importlib.import_module(f"generated.{name}")


# ============================================================================ (a) staleness
def test_committed_generated_is_up_to_date():
    assert check_generated() == []


def test_cli_check_up_to_date():
    from design.cli import main

    assert main(["generate", "--check"]) == 0


def _replace(text, old, new):
    """``text`` with ``old`` replaced by ``new``; fails when ``old`` is absent (no edit made)."""
    assert old in text, f"test setup: {old!r} not found, the edit would change nothing"
    return text.replace(old, new)


def test_check_names_stale_missing_and_extra_files(tmp_path, capsys):
    from design.cli import main

    written = write_generated(out=tmp_path)
    assert sorted(p.name for p in written) == sorted(codegen.generated_file_names())
    assert check_generated(out=tmp_path) == []
    assert main(["generate", "--check", "--out", str(tmp_path)]) == 0

    istr = tmp_path / "istr.py"
    istr.write_text(_replace(istr.read_text(), "return -r1*u1", "return +r1*u1"))
    assert check_generated(out=tmp_path) == ["istr.py"]
    capsys.readouterr()
    assert main(["generate", "--check", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "stale: istr.py: edited by hand" in err

    (tmp_path / "plant.py").unlink()
    (tmp_path / "extra.py").write_text("x = 1\n")
    assert check_generated(out=tmp_path) == ["extra.py", "istr.py", "plant.py"]

    # Regenerating repairs stale and missing files; a foreign extra file is kept and reported.
    write_generated(out=tmp_path)
    assert check_generated(out=tmp_path) == ["extra.py"]
    (tmp_path / "extra.py").unlink()
    assert check_generated(out=tmp_path) == []
    assert not list(tmp_path.glob("*.tmp"))


def _header_lines(text):
    lines = text.split("\n")
    k = next(i for i, line in enumerate(lines) if not line.startswith("#"))
    return lines[:k], "\n".join(lines[k:])


def test_header_and_hash():
    import hashlib

    for path in sorted(GENERATED.glob("*.py")):
        text = path.read_text(encoding="utf-8")
        header, body = _header_lines(text)
        assert header[0] == codegen.HEADER_LINE, path.name
        inputs = [ln.split(": ")[1] for ln in header if ln.startswith("# inputs-sha256: ")]
        digest = [ln.split(": ")[1] for ln in header if ln.startswith("# body-sha256: ")]
        assert len(inputs) == len(digest) == 1, path.name
        assert hashlib.sha256(body.encode("utf-8")).hexdigest() == digest[0], path.name
        fp = codegen.input_fingerprint(path.stem)
        assert inputs[0] == fp.sha256 != digest[0], path.name
        assert f"SymPy {sp.__version__}" in "\n".join(header)
        for rel in fp.derive_sources:
            assert rel in "\n".join(header).replace("\n#   ", " "), (path.name, rel)
        assert "__all__" in text


def test_fingerprint_covers_derive_sources_spec_generator_and_sympy(monkeypatch, tmp_path):
    """Every named input changes the fingerprint; nothing else (no derivation) is needed."""
    fp = codegen.input_fingerprint("mrac_fsf")
    # The derive modules the spec imports, and what they import from derive (transitively).
    assert {"derive/mrac.py", "derive/specs.py", "derive/symbols.py",
            "derive/_checks.py"} <= set(fp.derive_sources)
    assert "derive/estimation.py" not in fp.derive_sources
    assert "derive/estimation.py" in codegen.input_fingerprint("istr").derive_sources
    assert set(codegen.input_fingerprint("plant").derive_sources) >= {
        "derive/rigid_body.py", "derive/linearize.py"}  # through the helper _plant_models
    assert fp.generator_version == codegen.GENERATOR_VERSION and fp.sympy_version == sp.__version__
    with pytest.raises(codegen.CodegenError, match="^name:"):
        codegen.input_fingerprint("nope")

    def fresh():
        cfp._input_fingerprint_for.cache_clear()
        return codegen.input_fingerprint("mrac_fsf").sha256

    try:
        assert fresh() == fp.sha256  # deterministic
        monkeypatch.setattr(cfp, "GENERATOR_VERSION", codegen.GENERATOR_VERSION + 1)
        assert fresh() != fp.sha256
        monkeypatch.undo()
        monkeypatch.setattr(sp, "__version__", "0.0.0")
        assert fresh() != fp.sha256
        monkeypatch.undo()
        # A copy of derive/ with one byte of mrac.py changed.
        import shutil

        fake = tmp_path / "derive"
        shutil.copytree(codegen.DERIVE_DIR, fake, ignore=shutil.ignore_patterns("__pycache__"))
        monkeypatch.setattr(cfp, "DERIVE_DIR", fake)
        assert fresh() == fp.sha256
        (fake / "mrac.py").write_text((fake / "mrac.py").read_text() + "\n# edit\n")
        assert fresh() != fp.sha256
        monkeypatch.undo()
        # The module spec's own source (its builder) is an input too.
        text, _ = codegen._spec_sources(MODULE_SPECS["mrac_fsf"])
        assert "def _mrac_fsf_spec" in text
    finally:
        cfp._input_fingerprint_for.cache_clear()


def test_check_says_inputs_changed_without_regenerating(tmp_path, capsys, monkeypatch):
    from design.cli import main

    write_generated(out=tmp_path)
    fsf = tmp_path / "mrac_fsf.py"
    text = fsf.read_text(encoding="utf-8")
    recorded = codegen.input_fingerprint("mrac_fsf").sha256
    fsf.write_text(_replace(text, recorded, "0" * 64), encoding="utf-8")

    def no_regeneration():
        raise AssertionError("the headers sufficed: nothing may be regenerated")

    monkeypatch.setattr(codegen, "generated_sources", no_regeneration)
    stale = codegen.stale_files(out=tmp_path)
    assert [(f.name, f.reason.split(" (")[0]) for f in stale] == [("mrac_fsf.py", "inputs changed")]
    capsys.readouterr()
    assert main(["generate", "--check", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "stale: mrac_fsf.py: inputs changed" in err and "Traceback" not in err
    monkeypatch.undo()

    # An old-style header (no fingerprints) and a file without any header are stale too.
    fsf.write_text(_replace(text, "# inputs-sha256: ", "# inputs sha256: "), encoding="utf-8")
    (tmp_path / "plant.py").write_text("x = 1\n", encoding="utf-8")
    reasons = {f.name: f.reason for f in codegen.stale_files(out=tmp_path, compare="never")}
    assert reasons["mrac_fsf.py"].startswith("no generated header (no inputs-sha256")
    assert reasons["plant.py"] == "no generated header"
    with pytest.raises(ValueError, match="^compare:"):
        codegen.stale_files(out=tmp_path, compare="sometimes")


def test_check_falls_back_to_the_text(tmp_path, capsys, monkeypatch):
    """A generator change without a version bump: fingerprints match, the text does not."""
    from design.cli import main

    write_generated(out=tmp_path)
    path = tmp_path / "istr.py"
    header, body = _header_lines(path.read_text(encoding="utf-8"))
    body = _replace(body, "return -r1*u1", "return -u1*r1")
    import hashlib

    header = [ln if not ln.startswith("# body-sha256: ") else
              "# body-sha256: " + hashlib.sha256(body.encode("utf-8")).hexdigest()
              for ln in header]
    path.write_text("\n".join(header) + "\n" + body, encoding="utf-8")
    assert codegen.stale_files(out=tmp_path, compare="never") == []
    stale = codegen.stale_files(out=tmp_path)
    assert [f.name for f in stale] == ["istr.py"]
    assert stale[0].reason.startswith("differs from the generator's output")
    capsys.readouterr()
    assert main(["generate", "--check", "--full", "--out", str(tmp_path)]) == 1
    assert "stale: istr.py: differs from the generator's output" in capsys.readouterr().err


def test_emit_function_rejects_unbound_symbols_and_non_arithmetic():
    x, y = sp.symbols("x y")
    with pytest.raises(codegen.CodegenError, match="y"):
        codegen.emit_function("f", [("x", x)], [x + y], doc="f.")
    with pytest.raises(codegen.CodegenError, match="not arithmetic"):
        codegen.emit_function("f", [("x", x)], [sp.exp(x)], doc="f.")
    with pytest.raises(codegen.CodegenError, match="floating-point"):
        codegen.emit_function("f", [("x", x)], [sp.Float(0.5) * x], doc="f.")
    src = codegen.emit_function("f", [("x", x)], [sp.exp(x)], doc="f.", allow_math=True)
    assert "math.exp(x)" in src
    # Negative integer powers print as 1/x**n, rationals as exact quotients.
    src = codegen.emit_function("g", [("v", [x, y])], x**-2 + y / 3, doc="g.")
    assert "1/x**2" in src and "(1/3)*y" in src
    ns = {}
    exec(src, ns)
    assert ns["g"]([2.0, 3.0]) == pytest.approx(1.25)
    assert ns["g"]([np.array([1, 2]), np.array([3, 6])]) == pytest.approx([2.0, 2.25])


# ============================================================================ (b) equality
def _specs():
    for module_name, build in MODULE_SPECS.items():
        for fn in build().functions:
            yield module_name, fn


SPEC_IDS = [f"{m}.{fn.name}" for m, fn in _specs()]


def _sample(fn, rng, size=None):
    """Random argument values (floats, or arrays of ``size``) in each argument's domain."""
    values = []
    for argname, syms, *_ in fn.args:
        lo, hi = fn.domain.get(argname, (0.5, 2.0))
        if isinstance(syms, sp.Symbol):
            values.append(rng.uniform(lo, hi, size=size))
        else:
            values.append([rng.uniform(lo, hi, size=size) for _ in syms])
    return values


def _subs(fn, values, k=None):
    out = {}
    for (argname, syms, *_), value in zip(fn.args, values):
        if isinstance(syms, sp.Symbol):
            syms, value = [syms], [value]
        for sym, v in zip(syms, value):
            out[sym] = sp.Float(float(v if k is None else v[k]), 30)
    return out


def _flat_outputs(outputs):
    return cpy._flatten(outputs)


def _flat_result(result):
    if isinstance(result, tuple):
        out = []
        for item in result:
            out.extend(_flat_result(item))
        return out
    return [result]


def _shape(result):
    if isinstance(result, tuple):
        return [_shape(r) for r in result]
    return None


def _expected(flat, subs):
    return [complex(sp.N(expr.xreplace(subs), 30)) for expr in flat]


@pytest.mark.parametrize("module_name, fn", list(_specs()), ids=SPEC_IDS)
def test_function_matches_sympy_on_floats_numpy_casadi(module_name, fn):
    import casadi

    rng = np.random.default_rng(20240611)
    func = getattr(_load(module_name), fn.name)
    structure, flat = _flat_outputs(fn.outputs)

    # floats
    for _ in range(2):
        values = [v if np.isscalar(v) else [float(x) for x in v] for v in _sample(fn, rng)]
        values = [float(v) if np.isscalar(v) else v for v in values]
        result = func(*values)
        assert _shape(result) == structure
        expected = _expected(flat, _subs(fn, values))
        assert all(abs(e.imag) < 1e-12 for e in expected)
        np.testing.assert_allclose(np.array(_flat_result(result), dtype=float),
                                   [e.real for e in expected], rtol=1e-10, atol=1e-12)

    if module_name == "specs":  # design-time helpers use math: floats only
        return

    # NumPy arrays, elementwise
    n = 3
    values = _sample(fn, rng, size=n)
    got = [np.broadcast_to(np.asarray(r, dtype=float), (n,))
           for r in _flat_result(func(*values))]
    for k in range(n):
        expected = _expected(flat, _subs(fn, values, k))
        np.testing.assert_allclose([g[k] for g in got], [e.real for e in expected],
                                   rtol=1e-10, atol=1e-12)

    # CasADi SX: build a Function from the symbolic outputs and evaluate at a point
    sx_args, sx_inputs = [], []
    for argname, syms, *_ in fn.args:
        if isinstance(syms, sp.Symbol):
            v = casadi.SX.sym(argname)
            sx_args.append(v)
            sx_inputs.append(v)
        else:
            v = casadi.SX.sym(argname, len(syms))
            sx_args.append(casadi.vertsplit(v))
            sx_inputs.append(v)
    outs = [casadi.SX(o) for o in _flat_result(func(*sx_args))]
    cfun = casadi.Function(fn.name, sx_inputs, outs)
    values = _sample(fn, rng)
    num_inputs = [float(v) if np.isscalar(v) else np.array(v, dtype=float) for v in values]
    got = [float(o) for o in cfun(*num_inputs)] if len(outs) > 1 else [float(cfun(*num_inputs))]
    expected = _expected(flat, _subs(fn, values))
    np.testing.assert_allclose(got, [e.real for e in expected], rtol=1e-10, atol=1e-12)


# ============================================================================ (c) determinism
_DIGEST = (
    "import hashlib, sys; sys.path.insert(0, {root!r}); "
    "from design.codegen import generated_sources; "
    "src = generated_sources(); "
    "print(hashlib.sha256(b''.join(k.encode() + b'\\0' + v.encode() for k, v in "
    "sorted(src.items()))).hexdigest())"
)


def _digest(sources):
    import hashlib

    return hashlib.sha256(b"".join(k.encode() + b"\0" + v.encode()
                                   for k, v in sorted(sources.items()))).hexdigest()


def test_generation_is_deterministic_across_hash_seeds():
    """A subprocess with a fixed PYTHONHASHSEED emits the same bytes as this process."""
    here = os.environ.get("PYTHONHASHSEED")
    seed = "2" if here == "1" else "1"
    if here not in (None, "random"):
        assert sys.flags.hash_randomization == (here != "0")
    env = dict(os.environ, PYTHONHASHSEED=seed)
    out = subprocess.run([sys.executable, "-c", _DIGEST.format(root=str(ROOT))], env=env,
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == _digest(codegen.generated_sources())


@pytest.mark.slow
def test_generation_is_deterministic_in_two_subprocesses():
    """Two fresh interpreters with different PYTHONHASHSEED emit identical bytes."""
    procs = []
    for seed in ("0", "4242"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        procs.append(subprocess.Popen([sys.executable, "-c", _DIGEST.format(root=str(ROOT))],
                                      env=env, cwd=ROOT, stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True))
    digests = []
    for proc in procs:
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
        digests.append(out.strip())
    assert digests[0] == digests[1] == _digest(codegen.generated_sources())


# ============================================================================ (d) imports
def test_import_generated_loads_no_sympy_numpy_casadi():
    code = (
        "import sys; sys.path.insert(0, {root!r}); import generated; "
        + "; ".join(f"import generated.{name}" for name in MODULE_SPECS)
        + "; print(sorted(m for m in ('sympy', 'numpy', 'casadi', 'scipy') if m in sys.modules))"
    ).format(root=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_generated_package_lists_its_modules():
    import generated

    assert list(generated.__all__) == list(MODULE_SPECS)
    for name in MODULE_SPECS:
        module = _load(name)
        assert list(module.__all__) == [f.name for f in MODULE_SPECS[name]().functions]


# ============================================================================ (e) no math
def _code_names(text):
    """NAME tokens of the code (comments and strings excluded)."""
    return {tok.string for tok in tokenize.generate_tokens(io.StringIO(text).readline)
            if tok.type == tokenize.NAME}


@pytest.mark.parametrize("name", list(MODULE_SPECS))
def test_only_specs_uses_math(name):
    text = (GENERATED / f"{name}.py").read_text(encoding="utf-8")
    tree = ast.parse(text)
    imports = [node for node in ast.walk(tree) if isinstance(node, (ast.Import, ast.ImportFrom))]
    names = _code_names(text)
    for banned in ("numpy", "np", "sympy", "casadi", "scipy"):
        assert banned not in names
    assert "sympy" not in text and "numpy" not in text
    if name == "specs":
        assert [alias.name for node in imports for alias in node.names] == ["math"]
    else:
        assert imports == []
        assert "math." not in text
        assert "math" not in names


# ============================================================================ (f) oracles
def test_specs_second_order_and_poles_eq12():
    from generated import specs

    zeta, wn = specs.second_order(20, 1)
    re, im = specs.poles(zeta, wn)
    assert re == pytest.approx(-4.0, abs=1e-12)
    assert im == pytest.approx(7.8079, abs=1e-4)
    # Independent: overshoot and 2 % envelope of the step response of wn^2/(s^2 + 2 zeta wn s
    # + wn^2), and the roots of its denominator.
    from scipy.signal import step

    t, y = step(([wn**2], [1, 2 * zeta * wn, wn**2]), T=np.linspace(0, 3, 30001))
    assert 100 * (y.max() - 1) == pytest.approx(20.0, rel=1e-4)
    assert sorted(np.roots([1, 2 * zeta * wn, wn**2]).imag) == pytest.approx([-im, im])


def test_specs_discrete_model_eq23_and_lowpass():
    from scipy.signal import cont2discrete

    from generated import specs

    am1, am2, bm0 = specs.discrete_model(1.0, 0.7, 0.5)
    assert (am1, am2, bm0) == pytest.approx((-1.3205, 0.4966, 0.1761), abs=1e-4)
    poles = np.roots([1, 2 * 0.7, 1.0])
    assert np.poly(np.exp(poles * 0.5)).real == pytest.approx([1, am1, am2], abs=1e-12)
    assert 1 + am1 + am2 == pytest.approx(bm0)

    fc, h = 45.0, 5e-4
    wc = 2 * np.pi * fc
    ad, bd, *_ = cont2discrete((np.array([[-wc]]), np.array([[wc]]), np.eye(1), np.zeros((1, 1))),
                               h, method="zoh")
    alpha = specs.lowpass_alpha(fc, h)
    assert alpha == pytest.approx(ad[0, 0], rel=1e-12)
    from generated import mrac_dr

    assert mrac_dr.lowpass_step(0.3, 1.0, alpha) == pytest.approx(ad[0, 0] * 0.3 + bd[0, 0])


def test_proportional_gains_vs_scipy_place_poles():
    from scipy.signal import place_poles

    from generated import proportional, specs

    zeta, wn = specs.second_order(10, 1)  # the authors' PO (erratum E2, I2)
    for inertia, printed in ((0.0552, (2.527, 0.442)), (0.110, (5.036, 0.88))):
        k1, k2, n = proportional.gains(inertia, zeta, wn)
        A = np.array([[0.0, 1.0], [0.0, 0.0]])
        B = np.array([[0.0], [1.0 / inertia]])
        re, im = specs.poles(zeta, wn)
        K = place_poles(A, B, [complex(re, im), complex(re, -im)]).gain_matrix
        assert [k1, k2] == pytest.approx(K.ravel(), rel=1e-9)
        assert (k1, k2) == pytest.approx(printed, abs=6e-3)  # Eq. 14, 18
        # Unity static gain from uc to the angle.
        closed = A - B @ K
        dc = (np.array([[1.0, 0.0]]) @ np.linalg.solve(-closed, B) * n).item()
        assert dc == pytest.approx(1.0)
        assert proportional.control(0.1, 0.2, 0.3, k1, k2, n) == pytest.approx(
            n * 0.3 - k1 * 0.1 - k2 * 0.2)


def test_istr_ideal_parameters_eq21():
    from generated import istr

    inertia = 0.0552
    a1, a2, b0, b1 = istr.ideal_parameters(inertia, 0.5)
    assert (a1, a2) == (-2, 1)
    assert b0 == pytest.approx(0.125 / inertia) and b1 == pytest.approx(0.125 / inertia)
    # Independent: SciPy's ZOH of 1/(I s^2).
    from scipy.signal import cont2discrete

    num, den, _ = cont2discrete(([1.0 / inertia], [1.0, 0.0, 0.0]), 0.5, method="zoh")
    assert np.ravel(num)[1:] == pytest.approx([b0, b1])
    assert np.ravel(den) == pytest.approx([1.0, a1, a2])


def test_istr_rst_designs_satisfy_the_diophantine_equation():
    from generated import istr, specs

    a1, a2, b0, b1 = -1.8, 0.85, 0.7, 0.4
    am1, am2, bm0 = specs.discrete_model(1.0, 0.7, 0.5)
    A, B, Am = [1, a1, a2], [b0, b1], [1, am1, am2]

    r1, s0, s1, t0, t1 = istr.rst_cancel(a1, a2, b0, b1, am1, am2, bm0)
    # Eq. 26 and R = q + b1/b0, T = (bm0/b0) q.
    assert (r1, s0, s1, t0, t1) == pytest.approx(
        (b1 / b0, (am1 - a1) / b0, (am2 - a2) / b0, bm0 / b0, 0.0))
    lhs = np.polyadd(np.polymul(A, [1, r1]), np.polymul(B, [s0, s1]))
    assert lhs == pytest.approx(np.polymul([1, b1 / b0], Am))  # B+ A0 Am with A0 = 1

    ao = 0.2
    r1, s0, s1, t0, t1 = istr.rst_nocancel(a1, a2, b0, b1, am1, am2, ao)
    lhs = np.polyadd(np.polymul(A, [1, r1]), np.polymul(B, [s0, s1]))
    assert lhs == pytest.approx(np.polymul([1, -ao], Am))
    # Unity static gain: B(1) T(1) / (A0(1) Am(1)) = 1.
    assert np.polyval(B, 1) * (t0 + t1) / ((1 - ao) * np.polyval(Am, 1)) == pytest.approx(1.0)

    # Control law: u(t) = -r1 u(t-1) + t0 uc + t1 uc(t-1) - s0 y - s1 y(t-1).
    assert istr.control(r1, s0, s1, t0, t1, 0.1, 0.2, 0.3, 0.4, 0.5) == pytest.approx(
        -r1 * 0.5 + t0 * 0.3 + t1 * 0.4 - s0 * 0.1 - s1 * 0.2)


def test_istr_rls_update_vs_numpy_rls():
    from generated import istr

    rng = np.random.default_rng(7)
    true = np.array([-1.5, 0.7, 1.0, 0.5])  # a1, a2, b0, b1 (stable ARX)
    lam = 0.98
    theta = np.array([0.0, 0.0, 0.1, 0.1])
    P = 100.0 * np.eye(4)
    iu = np.triu_indices(4)
    y_hist, u_hist = [0.0, 0.0], [0.0, 0.0]
    for _ in range(60):
        u_now = rng.normal()
        phi = np.array(istr.regressor(y_hist[-1], y_hist[-2], u_hist[-1], u_hist[-2]))
        y = float(phi @ true)
        # generated step
        theta_g, p_g, eps_g = istr.rls_update(tuple(theta), tuple(P[iu]), tuple(phi), y, lam)
        # plain NumPy RLS
        eps = y - phi @ theta
        K = P @ phi / (lam + phi @ P @ phi)
        theta_n = theta + K * eps
        P_n = (P - np.outer(K, phi @ P)) / lam
        assert eps_g == pytest.approx(eps, rel=1e-10, abs=1e-12)
        np.testing.assert_allclose(theta_g, theta_n, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(p_g, P_n[iu], rtol=1e-9, atol=1e-9)
        theta, P = theta_n, P_n
        y_hist.append(y)
        u_hist.append(u_now)
    np.testing.assert_allclose(theta, true, atol=1e-3)  # converges on exciting data


def test_mrac_fsf_lyapunov_vs_scipy():
    from scipy.linalg import solve_continuous_lyapunov

    from generated import mrac_fsf

    rng = np.random.default_rng(3)
    for _ in range(5):
        am1, am2 = rng.uniform(0.3, 5.0, size=2)
        L = rng.normal(size=(2, 2))
        Q = L @ L.T + 0.1 * np.eye(2)
        p11, p12, p22 = mrac_fsf.lyapunov(am1, am2, Q[0, 0], Q[0, 1], Q[1, 1])
        Am = np.array([[0.0, 1.0], [-am2, -am1]])
        P = solve_continuous_lyapunov(Am.T, -Q)
        np.testing.assert_allclose([[p11, p12], [p12, p22]], P, rtol=1e-10, atol=1e-12)


def test_mrac_fsf_adaptation_makes_vdot_negative_semidefinite():
    """d/dt V along e' = Am e + Psi theta~ and theta~' = adaptation_rhs is -1/2 e^T Q e."""
    from generated import mrac_fsf

    rng = np.random.default_rng(11)
    inertia, bm0, am1, am2 = 0.0552, 3.2, 1.6, 3.2
    gamma = (5.0, 4.0, 3.0)
    p = mrac_fsf.lyapunov(am1, am2, 1.0, 0.0, 1.0)
    theta0 = np.array(mrac_fsf.ideal_parameters(inertia, bm0, am1, am2))
    assert theta0 == pytest.approx(inertia * np.array([bm0, am2, am1]))
    assert mrac_fsf.inertia_estimate(theta0[0], bm0) == pytest.approx(inertia)
    x, xm = rng.normal(size=2), rng.normal(size=2)
    uc = 0.3
    theta = theta0 + rng.normal(size=3) * 0.01
    e, th_err = x - xm, theta - theta0
    Am = np.array([[0.0, 1.0], [-am2, -am1]])
    Psi = np.array([[0.0, 0.0, 0.0], [uc / inertia, -x[0] / inertia, -x[1] / inertia]])  # Eq. 39
    e_dot = Am @ e + Psi @ th_err
    th_dot = np.array(mrac_fsf.adaptation_rhs(tuple(theta), tuple(x), tuple(xm), uc, p, gamma,
                                              inertia))
    # The closed loop of Eq. 33 on the plant of Eq. 31 gives the same e' (Eq. 37-38).
    u = mrac_fsf.control(tuple(theta), tuple(x), uc)
    x_dot = np.array([x[1], u / inertia])
    xm_dot = np.array(mrac_fsf.reference_model_rhs(tuple(xm), uc, bm0, am1, am2))
    np.testing.assert_allclose(x_dot - xm_dot, e_dot, rtol=1e-10, atol=1e-12)

    def V(ev, tv):
        return mrac_fsf.lyapunov_function(tuple(ev), tuple(tv), p, gamma)

    step = 1e-6
    grad_e = [(V(e + step * d, th_err) - V(e - step * d, th_err)) / (2 * step) for d in np.eye(2)]
    grad_t = [(V(e, th_err + step * d) - V(e, th_err - step * d)) / (2 * step) for d in np.eye(3)]
    vdot = np.dot(grad_e, e_dot) + np.dot(grad_t, th_dot)
    assert vdot == pytest.approx(-0.5 * e @ e, rel=1e-6)


def test_mrac_of_ideal_parameters_eq50_and_filter():
    from generated import mrac_of

    b0, a0, zeta, wn = 1 / 0.0552, 4.0, 0.46, 1.75
    got = mrac_of.ideal_parameters(b0, a0, zeta, wn)
    r1 = 2 * zeta * wn + a0
    expected = (r1 - a0, (2 * zeta * wn * a0 + wn**2) / b0, a0 * wn**2 / b0, wn**2 / b0,
                a0 * wn**2 / b0)  # Eq. 50
    assert got == pytest.approx(expected)
    p0, p1, p2 = mrac_of.filter_coefficients(a0, zeta, wn)
    assert [1, p2, p1, p0] == pytest.approx(np.polymul([1, a0], [1, 2 * zeta * wn, wn**2]))
    assert mrac_of.filter_rhs((1.0, 2.0, 3.0), 0.5, a0, zeta, wn) == pytest.approx(
        (2.0, 3.0, 0.5 - p2 * 3.0 - p1 * 2.0 - p0 * 1.0))


def test_mrac_of_ideal_closed_loop_follows_the_reference_model():
    """With theta = theta0 the emitted filters + Eq. 54 make y follow ym (Eq. 47-52)."""
    from scipy.integrate import solve_ivp

    from generated import mrac_of

    inertia, a0, zeta, wn = 0.0552, 4.0, 0.46, 1.75
    theta = mrac_of.ideal_parameters(1 / inertia, a0, zeta, wn)
    uc = 0.1

    def rhs(_t, z):
        y, ydot = z[0], z[1]
        wu, wy, wuc, xm = z[2:5], z[5:8], z[8:11], z[11:13]
        u = mrac_of.control(theta, wu, wy, wuc, y, uc, a0, zeta, wn, 1.0)
        return [ydot, u / inertia,
                *mrac_of.filter_rhs(wu, u, a0, zeta, wn),
                *mrac_of.filter_rhs(wy, y, a0, zeta, wn),
                *mrac_of.filter_rhs(wuc, uc, a0, zeta, wn),
                *mrac_of.reference_model_rhs(xm, uc, zeta, wn)]

    sol = solve_ivp(rhs, (0.0, 8.0), np.zeros(13), rtol=1e-10, atol=1e-12, max_step=0.05)
    y, ym = sol.y[0], sol.y[11]
    assert np.max(np.abs(y - ym)) < 1e-6
    assert ym[-1] == pytest.approx(uc, rel=1e-2)

    # Augmented error vanishes at theta0 with b0_hat = b0 (gain 1) along the run.
    z = sol.y[:, -1]
    eta, eps = mrac_of.augmented_error(theta, 1 / inertia, z[2:5], z[5:8], z[8:11], z[0], z[11],
                                       a0, 1.0)
    assert abs(eps) < 1e-6


def test_mrac_dr_laws():
    from generated import mrac_dr

    assert mrac_dr.disturbance_rhs((0.2, -0.1), (5.0, 5.0)) == pytest.approx(0.5)
    assert mrac_dr.disturbance_rhs_btpe((0.2, -0.1), 0.3, 0.7, 0.05, 2.0) == pytest.approx(
        2.0 * (0.3 * 0.2 + 0.7 * -0.1) / 0.05)
    assert mrac_dr.applied_input(1.5, 0.25) == pytest.approx(1.25)


def test_plant_vs_numpy_euler_equation():
    from generated import plant

    rng = np.random.default_rng(5)
    inertia = np.array([0.0552, 0.0552, 0.1104])
    for _ in range(3):
        x, u, d = rng.normal(size=6), rng.normal(size=3), rng.normal(size=3)
        w = x[1::2]
        w_dot = (u + d - np.cross(w, inertia * w)) / inertia  # Eq. 1 with tau -> tau + tau_w
        expected = np.empty(6)
        expected[0::2], expected[1::2] = w, w_dot
        np.testing.assert_allclose(plant.nonlinear_rhs(x, u, d, inertia), expected, rtol=1e-12)
        lin = np.empty(6)
        lin[0::2], lin[1::2] = w, (u + d) / inertia
        np.testing.assert_allclose(plant.linear_rhs(x, u, d, inertia), lin, rtol=1e-12)
