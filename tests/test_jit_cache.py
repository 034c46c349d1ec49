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
