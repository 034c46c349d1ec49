"""The compiled form of the world's rules: numba kernels and their glue, B worlds at once.

Rooms, in the order a step runs them (:mod:`~umbra.game.world.compiled.step` holds the
four stages ``move``, ``lights``, ``perceive``, ``events`` and ``step_batch``):

- :mod:`~umbra.game.world.compiled.move`: kernels of the player's and guards' movement;
- :mod:`~umbra.game.world.compiled.sight`: kernels of the lights, perception and state changes;
- :mod:`~umbra.game.world.compiled.lamps`: kernels of the lamp rules (use, noticing, relighting);
- :mod:`~umbra.game.world.compiled.events`: the rare per-guard events in Python (paths, draws);
- :mod:`~umbra.game.world.compiled.common`: numpy's scalar rules and the slab tests;
- :mod:`~umbra.game.world.compiled.gridline`: the path finder's sampled line of sight;
- :mod:`~umbra.game.world.compiled.tables`: an arena's static data as the kernels take it;
- :mod:`~umbra.game.world.compiled.cache`: keeps numba's disk cache true to the sources;
- :mod:`~umbra.game.world.compiled.warm`: :func:`warm_up`, compile or load every kernel.

Each rule here mirrors the readable reference of :mod:`umbra.game.world.reference` bit
for bit. Importing this package compiles nothing; the first step (or :func:`warm_up`)
does, once, then numba's disk cache serves later starts.
"""
