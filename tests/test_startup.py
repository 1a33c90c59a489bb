"""Start-up behaviour: the lazy public namespace, the persistent compilation cache and its
switches, and the compile-time clock that the sweeps report."""

import json
import os
import subprocess
import sys
import threading

import jax
import numpy as np
import pytest

import jaxgear as jg
from jaxgear import _runtime

HEAVY = ("diffrax", "matplotlib", "jaxgear.contact.ltca", "jaxgear.contact.te_import",
         "jaxgear.analysis.sensitivity", "jaxgear.analysis.design", "jaxgear.analysis.simulate")


def _python(code: str, **env) -> dict:
    """Run ``code`` in a fresh interpreter with ``env`` added (None removes a variable);
    the code prints one JSON line, returned parsed."""
    full = {k: v for k, v in os.environ.items()
            if k not in ("JAX_COMPILATION_CACHE_DIR", "JAXGEAR_NO_CACHE", "XDG_CACHE_HOME")}
    full.update({k: v for k, v in env.items() if v is not None})
    out = subprocess.run([sys.executable, "-c", code], env=full, capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_is_lazy_and_names_load_on_use(tmp_path):
    """``import jaxgear`` loads JAX (x64 on) but none of the heavy layers; a name loads its
    module on first use."""
    code = f"""
import json, sys
import jaxgear
heavy = {HEAVY!r}
before = [m for m in heavy if m in sys.modules]
import jax
x64 = bool(jax.config.jax_enable_x64)
from jaxgear import simulate
after = [m for m in heavy if m in sys.modules]
print(json.dumps({{"before": before, "x64": x64, "after": after}}))
"""
    r = _python(code, XDG_CACHE_HOME=str(tmp_path))
    assert r["before"] == []
    assert r["x64"] is True
    assert "diffrax" in r["after"] and "jaxgear.analysis.simulate" in r["after"]
    assert "matplotlib" not in r["after"]


#: The layers the docs cite as ``jaxgear.LAYER.name``: subpackages, reachable as attributes
#: but not exported names.
SUBPACKAGES = {"analysis", "contact", "figures", "model", "study"}


def test_the_documented_api_is_exported():
    """Every ``jaxgear.NAME`` that the README or docs/ cite is public: exported (in
    ``__all__`` and ``dir``), or one of the subpackages; a rename that forgets the table
    breaks the documented API and fails here."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    text = "\n".join(p.read_text() for p in [root / "README.md", *sorted((root / "docs").glob("*.md"))])
    cited = set(re.findall(r"\bjaxgear\.([A-Za-z_][A-Za-z0-9_]*)", text))
    assert len(cited) > 30                        # the docs do cite the API
    missing = cited - set(jg.__all__) - SUBPACKAGES
    assert not missing, f"cited in the docs but not exported: {sorted(missing)}"
    assert set(jg.__all__) <= set(dir(jg))
    for name in cited & SUBPACKAGES:
        assert getattr(jg, name).__name__ == f"jaxgear.{name}"


def test_every_exported_name_resolves_to_its_definition():
    import importlib

    assert set(jg.__all__) <= set(dir(jg))
    for name, target in jg._EXPORTS.items():
        module, _, attr = target.partition(":")
        want = importlib.import_module(module, "jaxgear")
        want = getattr(want, attr) if attr else want
        assert getattr(jg, name) is want, name
    from jaxgear import Branch, config, modes  # noqa: F401  (the from-import path)

    assert jg.analysis.sweep.Branch is Branch        # subpackages reachable as attributes


def test_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_name"):
        jg.no_such_name  # noqa: B018
    with pytest.raises(ImportError):
        from jaxgear import no_such_name  # noqa: F401


_STATUS = """
import json, jax, jaxgear
from jaxgear import _runtime
jax.jit(lambda x: jax.numpy.sin(x) * 2.0 + 1.0)(jax.numpy.arange(7.0)).block_until_ready()
print(json.dumps({"status": _runtime.cache_status(), "dir": jax.config.jax_compilation_cache_dir,
                  "min_time": jax.config.jax_persistent_cache_min_compile_time_secs}))
"""


def test_cache_lives_in_the_user_cache_dir_and_is_reused(tmp_path):
    """First process writes entries under $XDG_CACHE_HOME/jaxgear/jax; a second process
    loads them (JAX reports a persistent-cache hit)."""
    r = _python(_STATUS, XDG_CACHE_HOME=str(tmp_path))
    where = tmp_path / "jaxgear" / "jax"
    assert r["status"]["enabled"] and r["dir"] == str(where)
    assert r["min_time"] == _runtime.MIN_COMPILE_TIME_S
    assert any(p.name.endswith("-cache") for p in where.iterdir())
    hits = _python("""
import json, jax, jaxgear
from jax import monitoring
hits = []
monitoring.register_event_listener(lambda e, **k: hits.append(e) if e.endswith("cache_hits") else None)
jax.jit(lambda x: jax.numpy.sin(x) * 2.0 + 1.0)(jax.numpy.arange(7.0)).block_until_ready()
print(json.dumps(len(hits)))
""", XDG_CACHE_HOME=str(tmp_path))
    assert hits >= 1


def test_cache_switched_off_by_environment(tmp_path):
    r = _python(_STATUS, XDG_CACHE_HOME=str(tmp_path), JAXGEAR_NO_CACHE="1")
    assert not r["status"]["enabled"] and "JAXGEAR_NO_CACHE" in r["status"]["reason"]
    assert r["dir"] is None
    assert not (tmp_path / "jaxgear").exists()


def test_user_cache_dir_is_left_alone(tmp_path):
    mine = tmp_path / "mine"
    r = _python(_STATUS, XDG_CACHE_HOME=str(tmp_path / "xdg"), JAX_COMPILATION_CACHE_DIR=str(mine))
    assert r["dir"] == str(mine) and "user" in r["status"]["reason"]
    assert r["min_time"] == 1.0                     # JAX's default threshold, not ours
    assert not (tmp_path / "xdg").exists()


def test_unusable_cache_dir_does_not_break_the_import(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    r = _python(_STATUS, XDG_CACHE_HOME=str(blocker))
    assert not r["status"]["enabled"] and "unusable" in r["status"]["reason"]
    assert r["dir"] is None


def test_compile_clock_counts_compiles_in_this_thread_only():
    f = jax.jit(lambda x: jax.numpy.cos(x) ** 3 - x)  # a new function: traced and compiled once
    x = jax.numpy.arange(5.0) + 0.125
    c0 = _runtime.compile_seconds()
    f(x).block_until_ready()
    c1 = _runtime.compile_seconds()
    f(x).block_until_ready()                         # in-memory hit: nothing compiled
    c2 = _runtime.compile_seconds()
    assert c1 > c0 and c2 == c1

    def other():
        jax.jit(lambda x: jax.numpy.tan(x) + 3.0)(x).block_until_ready()

    t = threading.Thread(target=other)
    t.start()
    t.join()
    assert _runtime.compile_seconds() == c2         # another thread's compile is not ours


def test_a_cold_sweep_lowers_no_linear_algebra_and_few_programs(tmp_path):
    """A fresh process running a sweep of the paper's train builds its matrices in a few
    compiled programs and solves the small static and modal problems in NumPy: JAX lowers no
    linear algebra for it (its first lowering of a solve imports SciPy's LAPACK, 0.2 s) and
    dispatches no stray small operations (there were 82 programs, most of them one operation
    each; benchmarks/startup.py times the command)."""
    r = _python("""
import contextlib, io, json, logging, sys
import jax
jax.config.update("jax_log_compiles", True)
names = []
class Count(logging.Handler):
    def emit(self, rec):
        msg = rec.getMessage()
        if msg.startswith("Compiling "):
            names.append(msg.split()[1])
logging.getLogger("jax").addHandler(Count())
from jaxgear.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    rc = main(["sweep", "--train", "A", "--torque", "200", "--ripple", "0.3", "--rpm", "6000:6400:100"])
print(json.dumps({"rc": rc, "scipy": "scipy" in sys.modules, "programs": names}))
""", XDG_CACHE_HOME=str(tmp_path))
    assert r["rc"] == 0
    assert not r["scipy"]
    assert len(r["programs"]) <= 20, r["programs"]
    assert not [p for p in r["programs"] if p in ("jit(multiply)", "jit(add)", "jit(matmul)", "jit(solve)")]


def test_the_host_paths_compute_what_the_traced_paths_compute():
    """On a concrete train the modes and the static equilibrium are solved in NumPy; under a
    transformation the same functions run in jax.numpy. Both give the same numbers."""
    train = jg.paper_train("A", 200.0, ripple=0.3)
    model = jg.make_model("nti")
    host = jg.modes(train)
    traced = jax.jit(jg.modes)(train)
    for field in ("frequencies_hz", "damping_ratios", "shapes", "body_shapes"):
        a, b = np.asarray(getattr(host, field)), np.asarray(getattr(traced, field))
        assert isinstance(getattr(host, field), np.ndarray)
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(a))), field
    y_host = jg.static_equilibrium(model, train)
    y_traced = jax.jit(jg.static_equilibrium, static_argnums=0)(model, train)
    assert np.allclose(y_host, y_traced, rtol=1e-13, atol=0)
    # the damping ratios from phi^T C phi with C = alpha M + Q^T diag(c) Q, M built by inversion
    from jaxgear.model.mechanics import linear_matrices
    _, a, _, c = (np.asarray(m) if i else m for i, m in enumerate(linear_matrices(train)))
    lch = np.linalg.cholesky(a)
    w2, psi = np.linalg.eigh(lch.T @ np.asarray(jg.model.mechanics.stiffness_matrix(train)) @ lch)
    phi = lch @ psi
    zeta = np.einsum("in,ij,jn->n", phi, c, phi) / (2 * np.sqrt(w2))
    assert np.allclose(host.damping_ratios, zeta, rtol=1e-10)


def test_the_console_script_flushes_its_output_and_keeps_its_exit_status(tmp_path):
    """The ``jaxgear`` console script ends its process without the interpreter's shutdown:
    what it printed arrives whole, files it wrote are complete, and the status is kept."""
    import shutil

    exe = shutil.which("jaxgear", path=os.path.dirname(sys.executable))
    if exe is None:
        pytest.skip("the jaxgear console script is not installed beside this Python")
    env = {k: v for k, v in os.environ.items() if k not in ("JAX_COMPILATION_CACHE_DIR", "JAXGEAR_NO_CACHE")}
    ok = subprocess.run([exe, "modes", "--json", "--out", str(tmp_path / "o")], env=env,
                        capture_output=True, text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    printed = json.loads(ok.stdout)
    assert np.allclose(printed["frequencies_hz"], jg.modes(jg.paper_train("A", 200.0)).frequencies_hz, rtol=1e-12)
    written = list((tmp_path / "o").iterdir())
    assert written and all(p.stat().st_size > 0 for p in written)
    bad = subprocess.run([exe, "sweep", "--train", "A", "--torque", "200", "--rpm", "5000:4000:100"], env=env,
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "--rpm" in bad.stderr, (bad.returncode, bad.stderr)
