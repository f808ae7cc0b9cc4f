"""Atomic writes keep the umask's permissions, and the .npz files of write_npz_atomic open
with plain numpy and read back equal; every way such a file can be wrong is a
ResultsFileError that names the file."""

import json
import os
import zipfile

import numpy as np
import pytest

from rik_pin._io import (
    SUMMARY_KEY,
    atomic_file,
    read_npz,
    write_json_atomic,
    write_npz_atomic,
    write_text_atomic,
)
from rik_pin.errors import ResultsFileError, RikError

ARRAYS = {
    "cand/s": np.linspace(0.0, 2.0, 5),
    "cand/q": np.arange(15.0).reshape(5, 3),
    "codes": np.array([0, 3, 255], dtype=np.uint8),
    "names": np.array(["converged", "rejected", "ünïcode"]),
    "empty": np.zeros((0, 4)),
}
SUMMARY = {"schema_version": 2, "nan": float("nan"), "count": np.int64(3), "nested": [1, "a"]}


@pytest.fixture()
def npz(tmp_path):
    return write_npz_atomic(tmp_path / "out" / "run.npz", ARRAYS, SUMMARY)  # the folder is made


def test_write_then_read_gives_the_arrays_and_summary(npz):
    summary, arrays = read_npz(npz)
    assert summary == {"schema_version": 2, "nan": None, "count": 3, "nested": [1, "a"]}
    assert arrays.keys() == ARRAYS.keys()
    for key, value in ARRAYS.items():
        assert arrays[key].dtype == value.dtype and arrays[key].shape == value.shape
        np.testing.assert_array_equal(arrays[key], value)


def test_plain_numpy_opens_the_file_without_pickle(npz):
    with np.load(npz, allow_pickle=False) as data:
        assert set(data.files) == {*ARRAYS, SUMMARY_KEY}
        np.testing.assert_array_equal(data["cand/q"], ARRAYS["cand/q"])
        assert json.loads(bytes(data[SUMMARY_KEY]))["count"] == 3
    with zipfile.ZipFile(npz) as archive:  # uncompressed
        assert {i.compress_type for i in archive.infolist()} == {zipfile.ZIP_STORED}


def test_the_path_is_used_as_given(tmp_path):
    path = write_npz_atomic(tmp_path / "run.results", ARRAYS, {})
    assert path == tmp_path / "run.results"
    assert [p.name for p in tmp_path.iterdir()] == ["run.results"]  # no .npz added, no temp
    assert read_npz(path)[0] == {}


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o077])
@pytest.mark.parametrize(
    "write",
    [
        lambda p: write_npz_atomic(p, ARRAYS, SUMMARY),
        lambda p: write_json_atomic(p, SUMMARY),
        lambda p: write_text_atomic(p, "text"),
    ],
)
def test_the_file_mode_follows_the_umask(tmp_path, umask, write):
    previous = os.umask(umask)
    try:
        path = write(tmp_path / "file")
    finally:
        os.umask(previous)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "run.npz"
    path.write_bytes(b"old")
    with pytest.raises(RuntimeError, match="midway"), atomic_file(path) as stream:
        stream.write(b"new, half")
        raise RuntimeError("midway")
    assert path.read_bytes() == b"old"

    def failing_replace(source, target):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(OSError, match="disk full"):
        write_npz_atomic(path, ARRAYS, SUMMARY)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]


@pytest.mark.parametrize(
    "arrays, match",
    [
        ({SUMMARY_KEY: np.zeros(3)}, "reserved"),
        ({"file": np.zeros(3)}, "reserved"),
        ({"allow_pickle": np.zeros(3)}, "reserved"),
        ({"objects": np.array([{"a": 1}, None], dtype=object)}, "pickling: objects"),
    ],
)
def test_keys_and_arrays_npz_cannot_hold_are_refused(tmp_path, arrays, match):
    with pytest.raises(ValueError, match=match):
        write_npz_atomic(tmp_path / "run.npz", arrays, {})
    assert not any(tmp_path.iterdir())


def savez(path, **arrays):
    with path.open("wb") as stream:
        np.savez(stream, **arrays)
    return path


def summary_bytes(text):
    return np.frombuffer(text.encode(), dtype=np.uint8)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda p: p.write_bytes(b""), "the file is empty"),
        (lambda p: p.write_text('{"a": 1}'), "not an .npz results file"),
        (lambda p: p.write_bytes(b"\x93NUMPY\x01\x00"), "not an .npz results file"),
        (lambda p: savez(p, s=np.zeros(3)), "lacks its 'summary.json'"),
        (lambda p: savez(p, **{SUMMARY_KEY: summary_bytes("[1, 2]")}), "must be a JSON object"),
        (lambda p: savez(p, **{SUMMARY_KEY: summary_bytes("{nope")}), "is not JSON"),
        (lambda p: savez(p, **{SUMMARY_KEY: np.zeros(3)}), "1-D uint8"),
        (
            lambda p: savez(p, **{SUMMARY_KEY: summary_bytes("{}")}, o=np.array([None])),
            "malformed",
        ),
    ],
)
def test_bad_files_are_results_file_errors_naming_the_file(tmp_path, make, match):
    path = tmp_path / "bad.npz"
    make(path)
    with pytest.raises(ResultsFileError, match=match) as info:
        read_npz(path)
    assert str(path) in str(info.value) and isinstance(info.value, RikError)


def test_a_missing_file_is_a_results_file_error(tmp_path):
    with pytest.raises(ResultsFileError, match="not found") as info:
        read_npz(tmp_path / "nothing.npz")
    assert "nothing.npz" in str(info.value)


def test_every_truncation_is_a_results_file_error(npz):
    data = npz.read_bytes()
    cuts = sorted({1, 2, 3, 4, 30, 100, len(data) // 2, len(data) - 22, len(data) - 1})
    for cut in cuts:
        npz.write_bytes(data[:cut])
        with pytest.raises(ResultsFileError, match="truncated") as info:
            read_npz(npz)
        assert str(npz) in str(info.value)


def test_json_arrays_round_trip_with_non_finite_entries(tmp_path):
    from rik_pin._io import from_json_array, write_json_atomic

    rng = np.random.default_rng(2)
    a = rng.normal(size=(40, 3))
    a[3, 1], a[7, 0], a[9, 2] = np.nan, np.inf, -np.inf
    for indent in (1, None):
        path = write_json_atomic(tmp_path / f"a{indent}.json", {"a": a, "i": np.arange(4)}, indent)
        record = json.loads(path.read_text())
        assert record["a"][3][1] is None and record["i"] == [0, 1, 2, 3]
        back = from_json_array(record["a"])
        finite = np.isfinite(a)
        np.testing.assert_array_equal(back[finite], a[finite])  # exact: json keeps 17 digits
        assert np.all(np.isnan(back[~finite]))  # infinities come back as NaN, as documented
