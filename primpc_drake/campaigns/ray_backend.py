"""The same campaign on a Ray cluster (``primpc campaign run FILE --ray ADDRESS``).

For a full campaign (hundreds of CPU-hours) that outgrows one machine. Each trial is a
Ray task reserving ``threads_per_trial`` CPUs; it runs in a scratch folder on whichever
node Ray picks and returns its run folder as a tar archive, which the driver unpacks
into the campaign folder: no shared filesystem is needed, and the driver alone writes
the campaign folder, so resuming works exactly as locally.

Every node needs this package installed (same version) and the menagerie models (a
node that has no ``MENAGERIE_ROOT`` of its own gets the driver's, when that path exists
there). ``ray`` is an optional extra: ``pip install 'primpc-drake[ray]'``.
"""

from __future__ import annotations

import io
import os
import pathlib
import shutil
import tarfile
import tempfile
from collections.abc import Iterator

from primpc_drake.campaigns.trials import TrialSpec


def import_ray():
    """The ``ray`` module, or an error saying how to get it."""
    try:
        import ray
    except ImportError:
        raise RuntimeError(
            "--ray needs the optional dependency 'ray': pip install 'primpc-drake[ray]' "
            "(or run without --ray to use local processes)"
        ) from None
    return ray


def _remote_trial(spec: TrialSpec, env: dict[str, str]) -> tuple[dict, bytes]:
    """Body of the Ray task: run the trial in a scratch folder, return (record, tar bytes)."""
    import warnings

    from primpc_drake.campaigns.trial_exec import execute_trial

    warnings.filterwarnings("ignore", message="Attach conflict")
    for key, value in env.items():
        if key not in os.environ and pathlib.Path(value).exists():
            os.environ[key] = value
    with tempfile.TemporaryDirectory(prefix="primpc-trial-") as scratch:
        folder = pathlib.Path(scratch) / "trial"
        record = execute_trial(spec, folder)
        buffer = io.BytesIO()
        with tarfile.open(fileobj=buffer, mode="w:gz") as tar:
            tar.add(folder, arcname=".")
        return record, buffer.getvalue()


def unpack_trial(archive: bytes, trial_dir: pathlib.Path) -> None:
    """Replace ``trial_dir`` by the archive's contents (unpacked beside it first, so a
    driver killed half-way leaves the old folder or nothing, never a mix)."""
    trial_dir = pathlib.Path(trial_dir)
    trial_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = pathlib.Path(tempfile.mkdtemp(prefix=f".{trial_dir.name}-", dir=trial_dir.parent))
    try:
        with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as tar:
            # The "data" filter (no absolute paths, links out, devices) exists from 3.11.4.
            kwargs = {"filter": "data"} if hasattr(tarfile, "data_filter") else {}
            tar.extractall(staging, **kwargs)  # noqa: S202 -- our own worker's archive
        if trial_dir.exists():
            shutil.rmtree(trial_dir)
        os.replace(staging, trial_dir)
    finally:
        if staging.exists():
            shutil.rmtree(staging)


def run_on_ray(
    specs: list[TrialSpec], out: pathlib.Path, address: str, threads_per_trial: int
) -> Iterator[tuple[TrialSpec, dict]]:
    """Yield (spec, record) as the cluster finishes trials; Ctrl-C cancels the rest."""
    ray = import_ray()
    if not ray.is_initialized():
        ray.init(address=None if address == "local" else address, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(num_cpus=threads_per_trial, max_retries=0)(_remote_trial)
    env = {k: os.environ[k] for k in ("MENAGERIE_ROOT",) if k in os.environ}
    pending = {remote.remote(spec, env): spec for spec in specs}
    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                spec = pending.pop(ref)
                try:
                    record, archive = ray.get(ref)
                except Exception as exc:  # noqa: BLE001 -- a lost node / worker is not a trial result
                    record = {
                        **spec.as_dict(),
                        "status": "interrupted",
                        "failure": {"kind": "ray", "message": f"{type(exc).__name__}: {exc}"},
                    }
                    yield spec, record
                    continue
                if record["status"] != "interrupted":
                    unpack_trial(archive, out / spec.folder)
                yield spec, record
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)
