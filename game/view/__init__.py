"""What the player sees: game state -> frame description, the window loop, HUD, camera, map.

:mod:`umbra.game.view.scene` turns a world into an :class:`umbra.engine.frame.FrameDescription`;
:mod:`~umbra.game.view.session` runs the pygame window (input in :mod:`~umbra.game.view.keys`,
camera in :mod:`~umbra.game.view.camera`, HUD in :mod:`~umbra.game.view.hud`, F5 in
:mod:`~umbra.game.view.reload`); :mod:`~umbra.game.view.levelmap` draws the top-down map from the
light field of :mod:`~umbra.game.view.mapfield`. The only package of :mod:`game` that may use
``pygame``, ``moderngl`` and :mod:`umbra.engine.gl`, and only inside functions, so importing
it stays cheap; it may import every other package of :mod:`game`.
"""
