"""PCA extraction recovers a planted basis; primitive files round-trip and reject corruption."""

import json

import numpy as np
import pytest

from primpc_drake.primitives.extraction import ExtractionConfig, extract_primitive
from primpc_drake.primitives.io import load_primitive, save_primitive
from primpc_drake.primitives.sources import load_trajectory_file

NAMES = [f"j{i}" for i in range(16)]


def _planted(seed=0, scales=(3.0, 2.0, 1.0), noise=1e-3):
    rng = np.random.default_rng(seed)
    basis = np.linalg.qr(rng.normal(size=(16, len(scales))))[0]
    z = rng.normal(size=(4000, len(scales))) * scales
    q = 0.4 + z @ basis.T + noise * rng.normal(size=(4000, 16))
    return basis, q


def test_pca_recovers_the_planted_basis_and_mean():
    basis, q = _planted()
    p = extract_primitive([q[:1000], q[1000:]], NAMES, ExtractionConfig(gamma=0.99))
    assert p.basis.shape == (16, 3)
    # Same subspace, same directions up to sign: |cos| ~ 1 on the diagonal.
    np.testing.assert_allclose(np.abs(np.diag(basis.T @ p.basis)), 1.0, atol=1e-3)
    np.testing.assert_allclose(p.q_bar, q.mean(axis=0))
    coef = (q - p.q_bar) @ p.basis
    np.testing.assert_allclose(p.coef_min, coef.min(axis=0))
    np.testing.assert_allclose(p.coef_max, coef.max(axis=0))


def test_gamma_picks_the_fewest_components():
    _, q = _planted(scales=(3.0, 2.0, 1.0), noise=0.0)  # variances 9 : 4 : 1
    assert extract_primitive([q], NAMES, ExtractionConfig(gamma=0.6)).basis.shape[1] == 1  # 9/14 = .64
    assert extract_primitive([q], NAMES, ExtractionConfig(gamma=0.9)).basis.shape[1] == 2  # 13/14 = .93
    assert extract_primitive([q], NAMES, ExtractionConfig(gamma=0.95)).basis.shape[1] == 3
    assert extract_primitive([q], NAMES, ExtractionConfig(num_components=5)).basis.shape[1] == 5


def test_bad_extraction_input_is_rejected():
    with pytest.raises(ValueError, match="gamma"):
        ExtractionConfig(gamma=0.0)
    with pytest.raises(ValueError, match=r"trajectories\[0\] must have shape"):
        extract_primitive([np.zeros((10, 15))], NAMES)
    with pytest.raises(ValueError, match="NaN"):
        extract_primitive([np.full((10, 16), np.nan)], NAMES)
    with pytest.raises(ValueError, match="zero variance"):
        extract_primitive([np.ones((10, 16))], NAMES)


def test_file_round_trip(tmp_path):
    _, q = _planted()
    p = extract_primitive([q], NAMES, metadata={"source": "synthetic"})
    path = save_primitive(p, tmp_path / "p.npz")
    back = load_primitive(path)
    assert back.joint_names == tuple(NAMES)
    for name in ("q_bar", "basis", "coef_min", "coef_max", "explained_variance"):
        np.testing.assert_array_equal(getattr(back, name), getattr(p, name))
    assert back.metadata["source"] == "synthetic" and back.metadata["gamma"] == 0.9


def _rewrite(path, **changes):
    with np.load(path) as npz:
        contents = {k: npz[k] for k in npz.files}
    contents.update(changes)
    np.savez(path, **contents)


def test_corrupted_files_are_rejected_with_the_file_named(tmp_path):
    _, q = _planted()
    good = save_primitive(extract_primitive([q], NAMES), tmp_path / "p.npz")
    cases = {
        "not_npz": lambda p: p.write_bytes(b"garbage"),
        "nan": lambda p: _rewrite(p, q_bar=np.full(16, np.nan)),
        "not_orthonormal": lambda p: _rewrite(p, basis=2 * np.load(good)["basis"]),
        "wrong_shape": lambda p: _rewrite(p, coef_min=np.zeros(7)),
        "bad_json": lambda p: _rewrite(p, metadata_json=np.array("{")),
        "wrong_version": lambda p: _rewrite(
            p,
            metadata_json=np.array(
                json.dumps({"format": "primpc-primitive", "format_version": 99, "joint_names": NAMES})
            ),
        ),
    }
    for label, corrupt in cases.items():
        path = tmp_path / f"{label}.npz"
        path.write_bytes(good.read_bytes())
        corrupt(path)
        with pytest.raises(ValueError, match=label + ".npz"):
            load_primitive(path)
    with pytest.raises(ValueError, match="does not exist"):
        load_primitive(tmp_path / "missing.npz")


def test_trajectory_files_csv_with_header_and_npy(tmp_path):
    q = np.arange(32.0).reshape(2, 16) / 10
    csv = tmp_path / "t.csv"
    csv.write_text(",".join(NAMES) + "\n" + "\n".join(",".join(map(str, r)) for r in q))
    np.testing.assert_allclose(load_trajectory_file(csv, 16), q)
    np.save(tmp_path / "t.npy", q)
    np.testing.assert_allclose(load_trajectory_file(tmp_path / "t.npy", 16), q)
    with pytest.raises(ValueError, match="expected shape"):
        load_trajectory_file(tmp_path / "t.npy", 15)
