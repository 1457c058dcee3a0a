"""The on-disk store of compiled libraries: hits, keys, corrupt files, concurrency, fallbacks."""

import multiprocessing
import os
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from rattle6d import solver_store
from rattle6d.solver_store import library_key, store_dir, stored_library

needs_gcc = pytest.mark.skipif(not solver_store.compiler_available(), reason="no gcc")


def _source(scale: float = 2.0) -> str:
    """C of ``f(x) = scale * sin(x) + x^2`` (a real CasADi Function)."""
    x = ca.SX.sym("x", 3)
    f = ca.Function("f", [x], [scale * ca.sin(x) + x**2])
    gen = ca.CodeGenerator("f.c", {"with_header": False})
    gen.add(f)
    return gen.dump()


def _value(path: Path, x) -> np.ndarray:
    return np.asarray(ca.external("f", str(path))(x)).ravel()


class Counter:
    """A ``generate`` that counts its calls."""

    def __init__(self, scale: float = 2.0) -> None:
        self.calls = 0
        self.scale = scale

    def __call__(self) -> str:
        self.calls += 1
        return _source(self.scale)


@pytest.fixture
def store(tmp_path, monkeypatch):
    monkeypatch.setenv("RATTLE6D_CACHE_DIR", str(tmp_path))
    return tmp_path / "solvers"


@needs_gcc
def test_miss_builds_hit_loads_the_same_library(store):
    gen = Counter()
    first = stored_library("t", b"material", gen)
    again = stored_library("t", b"material", gen)
    assert first == again and first.parent == store and gen.calls == 1
    x = np.array([0.1, -0.7, 2.0])
    np.testing.assert_array_equal(_value(first, x), 2.0 * np.sin(x) + x**2)
    assert not any(p.name.startswith(".build-") for p in store.iterdir())  # temp dirs gone


@needs_gcc
def test_key_covers_material_casadi_and_flags(store, monkeypatch):
    a = stored_library("t", b"one", Counter(2.0))
    b = stored_library("t", b"two", Counter(3.0))
    assert a != b
    x = np.array([0.3, 0.2, 0.1])
    np.testing.assert_array_equal(_value(b, x), 3.0 * np.sin(x) + x**2)
    key = library_key(b"one")
    monkeypatch.setattr(solver_store, "CFLAGS", (*solver_store.CFLAGS, "-DX"))
    assert library_key(b"one") != key
    monkeypatch.setattr(solver_store.ca, "__version__", "0.0.0")
    assert library_key(b"one") != key


@needs_gcc
@pytest.mark.parametrize("damage", ["garbage", "truncated", "other_key", "empty"])
def test_a_damaged_library_is_rebuilt(store, damage):
    gen = Counter()
    path = stored_library("t", b"m", gen)
    data = path.read_bytes()
    if damage == "garbage":
        path.write_bytes(os.urandom(len(data)))
    elif damage == "truncated":
        path.write_bytes(data[: len(data) // 3])
    elif damage == "other_key":  # a valid library renamed to this key
        other = stored_library("t", b"other", Counter())
        path.write_bytes(other.read_bytes())
    else:
        path.write_bytes(b"")
    again = stored_library("t", b"m", gen)
    assert again == path and gen.calls == 2
    np.testing.assert_array_equal(
        _value(again, [1.0, 2.0, 3.0]), 2 * np.sin([1, 2, 3.0]) + [1, 4, 9]
    )


def test_no_compiler_falls_back(store, monkeypatch):
    monkeypatch.setattr(solver_store.shutil, "which", lambda name: None)
    gen = Counter()
    assert stored_library("t", b"m", gen) is None
    assert gen.calls == 0 and not store.exists()


@needs_gcc
def test_unwritable_cache_falls_back(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("RATTLE6D_CACHE_DIR", str(blocker))
    with pytest.warns(UserWarning, match="solver store unusable"):
        assert stored_library("t", b"m", Counter()) is None


@needs_gcc
def test_compiler_error_falls_back(store):
    with pytest.warns(UserWarning, match="gcc failed"):
        assert stored_library("t", b"bad", lambda: "this is not C;") is None
    assert not list(store.glob("*.so"))


def _concurrent_builder(root: str, start: float, queue) -> None:
    os.environ["RATTLE6D_CACHE_DIR"] = root

    def generate() -> str:
        with open(Path(root) / "generated.log", "a") as log:
            log.write(f"{os.getpid()}\n")
        time.sleep(0.3)  # the others arrive while this one compiles
        return _source()

    time.sleep(max(0.0, start - time.time()))
    path = stored_library("t", b"shared", generate)
    queue.put((str(path), _value(path, [0.5, 0.5, 0.5]).tolist()))


@needs_gcc
def test_concurrent_builders_share_one_compile(tmp_path):
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    start = time.time() + 0.5
    procs = [
        ctx.Process(target=_concurrent_builder, args=(str(tmp_path), start, queue))
        for _ in range(4)
    ]
    for p in procs:
        p.start()
    results = [queue.get(timeout=120) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert len({r[0] for r in results}) == 1
    expected = (2 * np.sin(0.5) + 0.25) * np.ones(3)
    for _, value in results:
        np.testing.assert_array_equal(value, expected)
    # the lock lets one process compile; the others load its result
    assert len((tmp_path / "generated.log").read_text().split()) == 1
    assert len(list((tmp_path / "solvers").glob("*.so"))) == 1


def test_store_dir_follows_the_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("RATTLE6D_CACHE_DIR", str(tmp_path))
    assert store_dir() == tmp_path / "solvers"
    monkeypatch.delenv("RATTLE6D_CACHE_DIR")
    assert store_dir() == Path.home() / ".cache" / "rattle6d" / "solvers"
