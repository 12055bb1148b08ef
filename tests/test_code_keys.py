"""The code part of a stage key, read back between processes: the same sources as a fresh parse."""

from __future__ import annotations

import ast
import json

import pytest

from handgrasp import cache
from handgrasp.study import runner


def _clear_process_caches():
    for f in (cache.source_hash, cache._imports_of, cache._text_cache_tag):
        f.cache_clear()


def _forget(monkeypatch, folder):
    """A new process, as far as the source hashing goes: empty in-process caches, this text folder."""
    monkeypatch.setattr(cache, "TEXT_CACHE_DIR", folder)
    _clear_process_caches()


@pytest.fixture
def text_cache(tmp_path, monkeypatch):
    """A text folder of the test's own; afterwards no in-process cache holds what the test saw."""
    folder = tmp_path / "texts"
    _forget(monkeypatch, folder)
    yield folder
    _clear_process_caches()


def _every_stage_source():
    return {s: runner._stage_sources(s) for s in runner.STAGES}


def _without_parsing(compute):
    """``compute()`` with :func:`ast.parse` made to raise; the patch is gone before anything is reported
    (pytest's own failure report parses source)."""

    def no_parse(*args, **kwargs):
        raise AssertionError("parsed a source text the cache holds")

    with pytest.MonkeyPatch.context() as m:  # undone as an exception leaves it, before pytest reports it
        m.setattr(ast, "parse", no_parse)
        return compute()


def test_sources_read_back_equal_a_fresh_parse_and_need_none(text_cache, monkeypatch):
    fresh = _every_stage_source()
    assert any(text_cache.rglob("source_hash-*.json")) and any(text_cache.rglob("imports-*.json"))
    assert any(text_cache.rglob("names-*.json"))
    _forget(monkeypatch, text_cache)
    assert _without_parsing(_every_stage_source) == fresh


def test_every_package_file_hashes_as_without_the_cache(text_cache, monkeypatch):
    texts = {p: p.read_text(encoding="utf-8") for p in sorted(cache.PACKAGE_DIR.rglob("*.py"))}
    assert not text_cache.exists()  # so the first pass parses every text: the hash without the cache
    parsed = {p: cache.source_hash(t) for p, t in texts.items()}
    some = sorted(texts)[len(texts) // 2]
    assert parsed[some] == cache._source_hash(texts[some])
    _forget(monkeypatch, text_cache)
    assert _without_parsing(lambda: {p: cache.source_hash(t) for p, t in texts.items()}) == parsed  # read back


def test_a_damaged_entry_is_computed_again(text_cache, monkeypatch):
    # one stage's 27 sources hold entries of every kind: enough, and half the time of every stage
    fresh = runner._stage_sources("crossover")
    entries = sorted(text_cache.rglob("*.json"))
    for k, p in enumerate(entries):
        kind = p.name.split("-")[0]
        # unreadable JSON, a value of the wrong form, another kind's entry
        p.write_text(["{", json.dumps({"kind": kind, "value": [[7]]}), json.dumps({"kind": "x", "value": []})][k % 3])
    _forget(monkeypatch, text_cache)
    assert runner._stage_sources("crossover") == fresh


def test_another_interpreter_reads_other_entries(text_cache, monkeypatch):
    tag = cache._text_cache_tag()
    monkeypatch.setattr(cache.sys, "version", cache.sys.version + " (another build)")
    cache._text_cache_tag.cache_clear()
    assert cache._text_cache_tag() != tag


def test_an_unwritable_cache_folder_only_costs_the_time(text_cache, monkeypatch):
    imports = cache._imports_of("handgrasp.mcmc")  # with a folder that can be written
    blocker = text_cache.parent / "a file"
    blocker.write_text("")
    _forget(monkeypatch, blocker / "texts")  # a folder below a file cannot be made
    text = (cache.PACKAGE_DIR / "mcmc.py").read_text(encoding="utf-8")
    assert cache.source_hash(text) == cache._source_hash(text)
    assert cache._imports_of("handgrasp.mcmc") == imports and imports
