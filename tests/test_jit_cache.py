"""numba's disk cache is cleared when any kernel source changes (umbra.game.world.compiled.cache)."""

from __future__ import annotations

import shutil
from pathlib import Path

from umbra.game.world.compiled import cache as jit_cache


def tree(tmp_path: Path) -> Path:
    """A copy of the kernel sources with a fake cache beside them, plus another module's."""
    for rel in jit_cache.SOURCES:
        dst = tmp_path / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(jit_cache.ROOT / rel, dst)
        (dst.parent / "__pycache__").mkdir(exist_ok=True)
        for suffix in (".kernel-10.py311.nbi", ".kernel-10.py311.1.nbc"):
            (dst.parent / "__pycache__" / (dst.stem + suffix)).write_text("cached")
    (tmp_path / "game/world/compiled/__pycache__/other.f-3.py311.nbi").write_text("not ours")
    return tmp_path


def cached(root: Path) -> list[str]:
    return sorted(p.name for p in root.rglob("*.nb[ic]"))


def test_the_first_call_clears_and_stamps_then_nothing_changes(tmp_path):
    root = tree(tmp_path)
    assert jit_cache.refresh(root) is True
    assert cached(root) == ["other.f-3.py311.nbi"]          # other modules' caches stay
    assert (root / jit_cache.STAMP).read_text() == jit_cache.sources_digest(root)
    # Kernels compiled again; the sources did not change: the cache is kept.
    (root / "game/world/compiled/__pycache__/move.kernel-10.py311.nbi").write_text("cached")
    assert jit_cache.refresh(root) is False
    assert "move.kernel-10.py311.nbi" in cached(root)


def test_an_edit_to_a_helper_file_clears_the_kernels_of_every_file(tmp_path):
    root = tree(tmp_path)
    jit_cache.refresh(root)
    for rel in jit_cache.SOURCES:   # recompiled
        f = root / rel
        (f.parent / "__pycache__" / (f.stem + ".kernel-10.py311.nbi")).write_text("cached")
    before = (root / jit_cache.STAMP).read_text()
    helper = root / "game/world/compiled/common.py"
    helper.write_text(helper.read_text() + "\n# an edit\n")
    assert jit_cache.refresh(root) is True
    assert cached(root) == ["other.f-3.py311.nbi"]    # move's, sight's, jit_observe's too
    assert (root / jit_cache.STAMP).read_text() != before


def test_a_stamp_that_cannot_be_written_is_reported_and_the_clear_redone(tmp_path):
    root = tree(tmp_path)
    (root / jit_cache.STAMP).mkdir()     # the stamp's place is taken: writing it fails
    assert jit_cache.refresh(root) is False
    assert not list(root.rglob("*.tmp"))      # no half-written stamp left
    (root / jit_cache.STAMP).rmdir()
    assert jit_cache.refresh(root) is True     # no stamp was stored: cleared again


def test_the_real_tree_is_stamped_with_its_sources():
    # umbra.game.world's import ran refresh() on this tree.
    stamp = jit_cache.ROOT / jit_cache.STAMP
    assert stamp.read_text() == jit_cache.sources_digest()


def test_the_step_runs_where_no_kernel_cache_can_be_written(tmp_path):
    # A read-only install with nowhere to cache: numba looks only at NUMBA_CACHE_DIR (as
    # where the package folder and the user-wide folder cannot be written), and that
    # cannot be made (a file stands where its parent should be). numba would raise on
    # import; instead the kernels compile for this process only, and the step gives the
    # same world as here (where they come from the cache).
    import os
    import subprocess
    import sys

    from umbra.game.level import load_level
    from umbra.game.world import new_world, step
    from umbra.paths import resolve_level

    (tmp_path / "not-a-folder").write_text("")
    code = ("from umbra.game.level import load_level\n"
            "from umbra.game.world import new_world, step\n"
            "from umbra.paths import resolve_level\n"
            "w = new_world(load_level(resolve_level('tutorial')), seed=3)\n"
            "for _ in range(5):\n"
            "    w = step(w, [1.0, 0.3, 1.0, 0.0])\n"
            "from umbra.game.world.compiled import common\n"
            "print(common.JIT['cache'], w.frame, w.player_pos.tobytes().hex(), w.exposure.hex())\n")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "not-a-folder" / "cache"),
           "NUMBA_CACHE_LOCATOR_CLASSES": "UserProvidedCacheLocator"}
    env.pop("UMBRA_STEP", None)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=env, cwd=jit_cache.ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    w = new_world(load_level(resolve_level("tutorial")), seed=3)
    for _ in range(5):
        w = step(w, [1.0, 0.3, 1.0, 0.0])
    assert r.stdout.split() == ["False", "5", w.player_pos.tobytes().hex(), w.exposure.hex()]
    assert not (tmp_path / "not-a-folder").stat().st_size     # nothing was written there
