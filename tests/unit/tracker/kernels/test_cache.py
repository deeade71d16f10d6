"""tracker.kernels: numba's cached code is dropped when any kernel source changes."""


def test_a_changed_kernel_source_drops_the_cached_code_of_every_kernel(tmp_path, monkeypatch):
    from tracker.kernels import drop_stale_cache

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    compiled = [cache / "b.f-3.py311.nbi", cache / "b.f-3.py311.1.nbc"]
    for path in compiled:
        path.write_bytes(b"old")
    drop_stale_cache(tmp_path)  # no digest yet: whatever is cached may be stale
    assert not any(p.exists() for p in compiled)
    for path in compiled:
        path.write_bytes(b"new")
    drop_stale_cache(tmp_path)  # sources unchanged: the cache stays
    assert all(p.exists() for p in compiled)
    (tmp_path / "a.py").write_text("x = 3\n")  # a.py changed, b's code may inline it
    drop_stale_cache(tmp_path)
    assert not any(p.exists() for p in compiled)
