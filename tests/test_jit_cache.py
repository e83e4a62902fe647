"""The numba cache keeps a folder per version of the sources and removes old versions' folders."""

from __future__ import annotations

import os
import subprocess
import sys
import time

from vtsafety._jit import KEEP_VERSIONS, SOURCE_HASH, prune_cache


def _folder(base, name, age_s):
    path = base / name
    path.mkdir()
    (path / "kernel.nbi").write_bytes(b"x")
    stamp = time.time() - age_s
    for p in (path / "kernel.nbi", path):
        os.utime(p, (stamp, stamp))
    return path


def test_prune_keeps_the_recent_versions_and_other_projects_folders(tmp_path):
    day = 86400.0
    old = [_folder(tmp_path, f"src-{k:012x}", (10 + k) * day) for k in range(6)]
    fresh = _folder(tmp_path, "src-" + "f" * 12, 60.0)  # used a minute ago
    other = _folder(tmp_path, "contact_" + "0" * 40, 100 * day)  # not a version folder
    removed = prune_cache(str(tmp_path), keep=2, min_age=day)
    # kept: the two most recently used (fresh, old[0]); removed: the five others, all > 1 day old
    assert sorted(removed) == sorted(p.name for p in old[1:])
    assert fresh.is_dir() and old[0].is_dir() and other.is_dir()
    assert not any(p.is_dir() for p in old[1:])


def test_prune_never_removes_a_folder_used_within_min_age(tmp_path):
    recent = [_folder(tmp_path, f"src-{k:012x}", 600.0 * (k + 1)) for k in range(6)]
    assert prune_cache(str(tmp_path), keep=1, min_age=86400.0) == []
    assert all(p.is_dir() for p in recent)


def test_a_new_version_prunes_on_its_first_import(tmp_path):
    stale = [_folder(tmp_path, f"src-{k:012x}", (30 + k) * 86400.0) for k in range(6)]
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", "import os, vtsafety._jit; print(os.environ['NUMBA_CACHE_DIR'])"],
                         env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == str(tmp_path / f"src-{SOURCE_HASH}")
    assert (tmp_path / f"src-{SOURCE_HASH}").is_dir()
    # the current version's folder (new) and the KEEP_VERSIONS most recently used stale ones remain
    left = sorted(p.name for p in tmp_path.iterdir())
    assert KEEP_VERSIONS < len(stale)
    assert left == sorted([f"src-{SOURCE_HASH}"] + [p.name for p in stale[:KEEP_VERSIONS]])
