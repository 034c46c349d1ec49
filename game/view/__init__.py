"""What the player sees: game state -> frame description, the window loop, HUD, camera, map.

:mod:`game.view.scene` turns a world into an :class:`engine.frame.FrameDescription`;
:mod:`~game.view.session` runs the pygame window (input in :mod:`~game.view.keys`,
camera in :mod:`~game.view.camera`, HUD in :mod:`~game.view.hud`, F5 in
:mod:`~game.view.reload`); :mod:`~game.view.levelmap` draws the top-down map from the
light field of :mod:`~game.view.mapfield`. The only package of :mod:`game` that may use
``pygame``, ``moderngl`` and :mod:`engine.gl`, and only inside functions, so importing
it stays cheap; it may import every other package of :mod:`game`.
"""
