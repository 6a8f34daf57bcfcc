"""A small extra controller, added at run time by tests/test_extra_controller.py.

A PD law on the angle error, ``u = kp (u_c - angle) - kd rate`` per axis, with the gains that
give the closed loop ``I s^2 + kd s + kp = I (s^2 + 2 zeta wn s + wn^2)``.  Its files are
exactly those of ``docs/adding-a-controller.md``: a derivation (:mod:`.derive_pd`, pure
SymPy), a codegen spec (:mod:`.codegen_pd`), a numeric design with its parameter section's
defaults and a default scenario (:mod:`.design_pd`), a control law (:mod:`.law_pd`), and the
registry entry below.  Nothing of the package is edited.
"""

from design.registry import ControllerEntry

#: The registry entry: every part located by dotted path.  The emitted module is
#: ``pdgen.pd`` (``hover-design generate --out DIR/pdgen`` writes ``DIR/pdgen/pd.py``; put
#: ``DIR`` on ``sys.path``).
ENTRY = ControllerEntry(
    "pd", "PD on the angle error (run-time test controller)",
    "beyond the paper: a controller added at run time", in_paper=False,
    derive="tests.extra_pd.derive_pd",
    design="tests.extra_pd.design_pd",
    generated="pdgen.pd",
    codegen="tests.extra_pd.codegen_pd:spec",
    law="tests.extra_pd.law_pd",
)
