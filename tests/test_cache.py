"""experiments.cache: tampered entries are detected and re-synthesized; unusable locations are skipped.

Reference: the entry is the controller :func:`synthesis.design.synthesize`
returns for the shipped quarter-car weights; a re-synthesis after a detected
tamper must give back exactly that controller (same matrices), never the
edited one.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments.cache import CacheWarning, ControllerCache
from synthesis.design import shipped_design


@pytest.fixture(scope="module")
def filled(tmp_path_factory):
    """A cache folder holding the shipped quarter car's entry, and that entry's record."""
    folder = tmp_path_factory.mktemp("cache")
    first = ControllerCache(folder).get(shipped_design("quarter_car"))
    assert not first.hit
    return folder, first


def _tamper(entry, change):
    document = json.loads(entry.read_text())
    change(document)
    entry.write_text(json.dumps(document, indent=2))


def _scale_a(document):
    document["A"] = (np.asarray(document["A"]) * 1000.0).tolist()


def _flip_diagonal(document):
    A = np.asarray(document["A"])
    A[np.diag_indices_from(A)] *= -1.0  # K's poles move to the right half plane
    document["A"] = A.tolist()


@pytest.mark.parametrize("change", [pytest.param(_scale_a, marks=pytest.mark.slow), _flip_diagonal],
                         ids=["A_x1000", "diagonal_sign_flipped"])
def test_tampered_controller_entry_is_detected_and_resynthesized(filled, tmp_path, change):
    folder, first = filled
    cache_folder = tmp_path / "cache"
    cache_folder.mkdir()
    for item in folder.iterdir():
        (cache_folder / item.name).write_bytes(item.read_bytes())
    cache = ControllerCache(cache_folder)
    entry, _ = cache.paths(first.weights_sha256)
    assert "A" in json.loads(entry.read_text())
    _tamper(entry, change)
    messages = []
    again = cache.get(shipped_design("quarter_car"), log=messages.append)
    assert not again.hit
    assert any("checksum" in problem for problem in again.problems), again.problems
    assert any("unusable" in line for line in messages)
    np.testing.assert_array_equal(np.asarray(again.record.A), np.asarray(first.record.A))
    third = cache.get(shipped_design("quarter_car"))  # the rewritten entry is trusted again
    assert third.hit
    np.testing.assert_array_equal(np.asarray(third.record.A), np.asarray(first.record.A))


def test_tampered_certificate_side_file_is_detected(filled, tmp_path):
    folder, first = filled
    for item in folder.iterdir():
        (tmp_path / item.name).write_bytes(item.read_bytes())
    cache = ControllerCache(tmp_path)
    _, side = cache.paths(first.weights_sha256)
    _tamper(side, lambda document: document.update(certified=True, gamma_opt=0.001))
    again = cache.get(shipped_design("quarter_car"))
    assert not again.hit and any("side file" in problem for problem in again.problems)


def test_entry_of_another_synthesis_version_is_not_reused(filled, tmp_path, monkeypatch):
    """A cached controller is only valid for the synthesis code that made it (the weights alone are not the key)."""
    import experiments.cache as cache_module

    folder, first = filled
    for item in folder.iterdir():
        (tmp_path / item.name).write_bytes(item.read_bytes())
    assert ControllerCache(tmp_path).get(shipped_design("quarter_car")).hit
    monkeypatch.setattr(cache_module, "synthesis_fingerprint", lambda: "0" * 64)  # a changed synthesis
    after_upgrade = ControllerCache(tmp_path).get(shipped_design("quarter_car"))
    assert not after_upgrade.hit
    assert after_upgrade.entry.name.startswith(f"{first.weights_sha256}.{'0' * 16}")


def test_fingerprint_changes_with_the_synthesis_source(tmp_path, monkeypatch):
    import synthesis
    from experiments.cache import synthesis_fingerprint

    fake = tmp_path / "synthesis"
    fake.mkdir()
    (fake / "__init__.py").write_text("# one version\n")
    monkeypatch.setattr(synthesis, "__file__", str(fake / "__init__.py"))
    synthesis_fingerprint.cache_clear()
    try:
        before = synthesis_fingerprint()
        (fake / "lmi.py").write_text("DHAT_ZERO_WHEN_D11_ZERO = True\n")
        synthesis_fingerprint.cache_clear()
        assert synthesis_fingerprint() != before
    finally:
        synthesis_fingerprint.cache_clear()


@pytest.mark.parametrize("where", ["regular_file", pytest.param("below_a_file", marks=pytest.mark.slow)])
def test_unusable_cache_location_is_skipped_with_a_warning(tmp_path, where):
    (tmp_path / "file").write_text("not a folder")
    folder = tmp_path / "file" if where == "regular_file" else tmp_path / "file" / "cache"
    with pytest.warns(CacheWarning, match="controller cache skipped"):
        got = ControllerCache(folder).get(shipped_design("quarter_car"))
    assert not got.hit and got.entry is None and got.record.nstates > 0
    assert (tmp_path / "file").read_text() == "not a folder"
