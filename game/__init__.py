"""Umbra's game: rules, state and pictures, in five subpackages that import one way.

::

    umbra.game.view    game state -> frame description, the window loop, HUD, camera, map
      -> umbra.game.sim     headless episodes, process / Ray backends, saved inputs
      -> umbra.game.agents  the planner and the scripted policies
      -> umbra.game.world   World state and the pure step; player, guards, detection, lights
      -> umbra.game.level   level model, TOML loader and errors, tuning, walk grid
      -> engine       the spotlight model and occlusion (pure numpy)

A package imports only the ones below it. Everything but ``umbra.game.view`` is pure numpy /
scipy and never imports ``moderngl``, ``pygame`` or ``umbra.engine.gl`` (a test checks
``sys.modules``), so simulations run where no OpenGL exists.
"""
