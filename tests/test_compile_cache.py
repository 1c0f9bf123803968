"""numba's caches are dropped when any source with compiled code changes (damperlab.physics._jit)."""

from pathlib import Path

import damperlab
from damperlab.physics import gas_exchange
from damperlab.physics._jit import compiled_sources


def test_a_source_compiled_only_inline_into_others_is_in_the_stale_cache_digest():
    """gas_exchange.py has no cached function of its own, only laws inlined into both topologies' right-hand sides:
    numba's cache of those does not check it, so the package's digest must (the rule took only ``@jit`` files)."""
    package = Path(damperlab.__file__).parent
    texts = {p: p.read_bytes() for p in sorted(package.rglob("*.py"))}
    sources = set(compiled_sources(texts))
    assert Path(gas_exchange.__file__) in sources
    with_numba = {p for p, text in texts.items() if b"from numba import" in text and b"njit" in text}
    assert with_numba <= sources, sorted(str(p) for p in with_numba - sources)
