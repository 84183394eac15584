"""A cached kernel is compiled again when any compiled code of the package changes.

numba's disk cache checks only the file a function is defined in: a kernel that
inlines a helper from another module kept the helper's old compiled code after
that module changed (seen: halving the ground speed in ``_marchkernel`` left the
path costs of ``_fastcost`` unchanged until the cache was deleted by hand).
"""

import subprocess
import sys
import textwrap

import pytest

from armpa_opt.world import _kernels

needs_numba = pytest.mark.skipif(not _kernels.enabled(),
                                 reason="numba is not installed or switched off")


def _tree(tmp_path, files):
    for name, text in files.items():
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(textwrap.dedent(text))
    return tmp_path


def test_digest_follows_kernel_files_only(tmp_path):
    root = _tree(tmp_path, {
        "pkg/_k.py": "from x import K\n\n@K.jit\ndef f(x):\n    return x\n",
        "pkg/sub/_h.py": "_inline = K.jit(inline='always')\n",
        "pkg/plain.py": "jitter = 1  # mentions jit, compiles nothing\n",
    })
    first = _kernels.kernel_sources_digest(root / "pkg")
    assert first == _kernels.kernel_sources_digest(root / "pkg")
    (root / "pkg/plain.py").write_text("jitter = 2\n")
    assert _kernels.kernel_sources_digest(root / "pkg") == first
    (root / "pkg/sub/_h.py").write_text("_inline = K.jit(inline='always')  # edited\n")
    second = _kernels.kernel_sources_digest(root / "pkg")
    assert second != first
    (root / "pkg/new_kernel.py").write_text("@jit\ndef g():\n    pass\n")
    assert _kernels.kernel_sources_digest(root / "pkg") not in (first, second)


def test_the_package_digest_covers_every_module_with_compiled_code():
    import armpa_opt.mission._decode_kernel as d
    import armpa_opt.motion._fastcost as f
    import armpa_opt.motion._marchkernel as m

    digest = _kernels.kernel_sources_digest()
    for fn in (f._cost_kernel, m._split_vortex, d.decode_walks, _kernels.vortex_velocity):
        assert fn._cache._cache_file._source_stamp[1] == digest


SCRIPT = """
import sys, numba
sys.path.insert(0, {where!r})
from armpa_opt.world import _kernels as K
import mod
d = numba.njit(cache=True)(mod.f.__wrapped__ if hasattr(mod.f, "__wrapped__") else mod.f)
K.bind_cache(d, sys.argv[1])
d(1.0)
print(d.stats.cache_hits.get(d.signatures[0], 0), d.stats.cache_misses.get(d.signatures[0], 0))
"""


@needs_numba
def test_a_new_digest_makes_the_disk_cache_stale(tmp_path):
    (tmp_path / "mod.py").write_text("def f(x):\n    return x + 1.0\n")
    script = SCRIPT.format(where=str(tmp_path))

    def run(digest):
        out = subprocess.run([sys.executable, "-c", script, digest], capture_output=True,
                             text=True, check=True, cwd=tmp_path)
        hits, misses = map(int, out.stdout.split())
        return hits, misses

    assert run("aaa") == (0, 1)  # compiled and saved
    assert run("aaa") == (1, 0)  # loaded from the disk cache
    assert run("bbb") == (0, 1)  # another digest: the cache is stale, compiled again
    assert run("bbb") == (1, 0)
