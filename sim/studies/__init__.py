"""The studies room: what is run with the engine, the plants and the controllers.

``scenarios``   the one way to run a scenario of the parameter set (:func:`run_scenario`)
``paper``       the paper's Section V run (``hover-sim paper``)
``montecarlo``  seeded Monte Carlo over the uncertain quantities (``hover-sim montecarlo``)
``robustness``  stable / tracks on the rig over gain scale x dead time (``hover-sim robustness``)
``tune``        adaptation gains tuned through the simulated loop (``hover-design tune``)
``bench``       timing benchmarks of the engines
``plant_scenarios``  the scenarios of the user-defined plants (``hover-sim run``, ``list``)
``benchmarks``  the field's benchmark problems, each a plant of the registry in one file
``concurrent``  concurrent learning beside the paper's law (the paper run's section)

Studies import the engine, plants, controllers and output rooms; nothing below imports them.
"""
