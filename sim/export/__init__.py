"""The export room: the controllers as C99 code for deployment (``hover-design generate --c``).

``ccode``  per controller ``hover_<v>.c``, ``hover_<v>.h`` and ``README_<v>.txt`` from the CasADi
           step of :mod:`sim.controllers`, the design's numbers as the run-time input ``p``
"""
