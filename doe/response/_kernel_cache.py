"""Whether the compiled kernels may use numba's on-disk cache, and the invalidation numba does not do.

numba stamps the cached code of a function with the modification time and size of the file that
*defines* the function, and keys it by the signature alone. The kernels of
:mod:`doe.response._numba_kernels` and :mod:`doe.response._numba_lumped` compile functions defined in
``_recursion.py`` and ``_lumped.py`` with flags (``error_model``) set in the kernel files. So a cached
``_recursion`` function survives a change of those flags, or of the kernel file that compiles it (in a git
checkout only the changed files get a new time): a stale kernel, which may raise where the new code
returns inf, or compute what the code no longer says.

Two guards, both here:

1. a kernel module caches only while the source it compiles has the checksum it records
   (``RECURSION_SOURCE_SHA256``, ``LUMPED_SOURCE_SHA256``; the tests check them);
2. a stamp of every kernel file and the numba version, kept beside the cache
   (``doe/response/__pycache__/kernels.stamp``): when it differs, every cached kernel of this folder
   is deleted before any is loaded. Where that folder cannot be written (a read-only install, whose
   cache numba would put elsewhere), nothing is cached: slower, never stale.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

#: Every file whose content the compiled kernels depend on (in this folder).
KERNEL_FILES = ("_recursion.py", "_lumped.py", "_numba_kernels.py", "_numba_lumped.py", "_numba_peaks.py",
                "_hermite.py", "_kernel_cache.py")
STAMP_NAME = "kernels.stamp"


def source_sha256(path) -> str:
    """sha256 of a source file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def cache_allowed(source, recorded_sha256: str) -> bool:
    """Whether kernels compiled from ``source`` may be cached: its checksum is the recorded one and the
    cache folder holds no kernel compiled from other code (:func:`_cache_is_current`)."""
    return source_sha256(source) == recorded_sha256 and _cache_is_current()


@functools.cache
def _cache_is_current() -> bool:
    """:func:`refresh_cache` of this folder, once per process."""
    return refresh_cache(Path(__file__).parent)


def refresh_cache(here: Path) -> bool:
    """Delete the cached kernels in ``here/__pycache__`` unless its stamp is that of the kernel files in
    ``here`` and this numba; False (do not cache) where that folder cannot be written."""
    import numba

    here = Path(here)
    digest = hashlib.sha256(numba.__version__.encode())
    for name in KERNEL_FILES:
        digest.update(name.encode() + b"\0" + (here / name).read_bytes())
    stamp = digest.hexdigest()
    folder = here / "__pycache__"
    marker = folder / STAMP_NAME
    try:
        if marker.is_file() and marker.read_text() == stamp:
            return True
        folder.mkdir(exist_ok=True)
        for cached in folder.glob("*.nb[ic]"):
            cached.unlink(missing_ok=True)
        temporary = folder / f".{STAMP_NAME}.{os.getpid()}"
        temporary.write_text(stamp)
        os.replace(temporary, marker)
    except OSError:
        return False
    return True
