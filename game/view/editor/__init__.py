"""``umbra edit``: the level editor.

* :mod:`.document` -- the level file as a style-preserving ``tomlkit`` document, every
  edit an undoable change, validation with the loader's messages, atomic save, autosave;
* :mod:`.scene` -- what the editor can pick and drag, read from the document;
* :mod:`.tools` -- mouse gestures -> document edits (pure, no window);
* :mod:`.coverage` -- where on the floor a guard would see you, over one patrol cycle
  (the game's own detection code), in a background thread;
* :mod:`.fairness` -- ``level check --beatable`` of the unsaved state in a process;
* :mod:`.script` -- scripted key, mouse and text events for ``--script``;
* :mod:`.panel`, :mod:`.draw`, :mod:`.app` -- the window (pygame drawing, lazily imported).

Only :mod:`.panel`, :mod:`.draw` and :mod:`.app` touch pygame or GL, inside functions.
"""

from umbra.game.view.editor.document import (DocumentError, LevelDocument, SaveRefused,
                                             Validation, new_level_text)

__all__ = ["DocumentError", "LevelDocument", "SaveRefused", "Validation", "new_level_text"]
