"""Give the memory freed by a set-up back to the system.

glibc keeps freed blocks of up to 32 MB in its heap (its mmap threshold rises with every large
block freed), so the many temporaries of an operator's set-up (assembled FE matrices, their
products, the blocks of the fast solver) stay in the process's resident memory after they are
freed, and what is allocated next (the Green's table) comes on top.  ``release()`` hands the
free pages back (malloc_trim); elsewhere than glibc it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
from functools import cache


@cache
def _malloc_trim():
    name = ctypes.util.find_library("c")
    try:
        return ctypes.CDLL(name).malloc_trim if name else None
    except (OSError, AttributeError):  # not glibc
        return None


def release() -> bool:
    """Return the heap's free pages to the system; False where that is not available."""
    trim = _malloc_trim()
    if trim is None:
        return False
    trim(0)
    return True
