"""One build's unloading branches and triaxial tests on a Dask cluster (build --scheduler): the
serial ones."""

import numpy as np
import pytest

from porous_eos import simulate as sm
from porous_eos.config import load_config
from porous_eos.errors import UserError
from porous_eos.meshing.box import box_tet_mesh

pytestmark = pytest.mark.slow


def _cfg(**simulation):
    return load_config("draft", overrides={
        "fem": {"mass_scaling": 0.0}, "material": {"yield_stress": 1e15},
        "simulation": {"rho_max": [2660.0, 2670.0, 2680.0], "target_density": 2680.0,
                       **simulation}})


def test_branches_run_on_a_local_cluster_equal_the_serial_ones(tmp_path):
    """Branch times, densities and pressures, and the triaxial tests' stress paths and probes,
    bit for bit (the workers get the serial run's kernel chunks); the files are written to the
    work folder as a local run writes them. Energies are not compared bit for bit: kernels compiled in one process and loaded
    from numba's cache in another differ in the last bit of the energy sums."""
    from dask.distributed import LocalCluster

    mesh = box_tet_mesh(3, 1e-3, jitter=0.2, seed=2)
    # with the triaxial tests (simulate/triaxial.py) of the elastic cube, a short shear
    cfg = _cfg(strength={"enabled": True, "max_axial_strain": 0.002})
    serial = sm.run_protocol(mesh, cfg, tmp_path / "serial", log=lambda *_: None)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        lines = []
        remote = sm.run_protocol(mesh, cfg, tmp_path / "cluster", log=lines.append,
                                 scheduler=cluster.scheduler_address)
    assert len(serial.unloading) == len(remote.unloading) == 3
    for a, b in zip(serial.unloading, remote.unloading):
        for name in ("time", "density", "pressure"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert a.attrs["stairs"] == b.attrs["stairs"]
    assert sorted(p.name for p in (tmp_path / "cluster").glob("unloading_*.h5")) == \
        ["unloading_0.h5", "unloading_1.h5", "unloading_2.h5"]
    assert sum("unloading" in line and "rows" in line for line in lines) == 3
    assert len(serial.triaxial) == len(remote.triaxial) == 3
    for a, b in zip(serial.triaxial, remote.triaxial):
        np.testing.assert_array_equal(a.path["stress"], b.path["stress"])
        assert a.probe == b.probe
    assert sorted(p.name for p in (tmp_path / "cluster").glob("triaxial_*.h5")) == \
        ["triaxial_0.h5", "triaxial_1.h5", "triaxial_2.h5"]


def test_an_unreachable_scheduler_is_one_line(tmp_path):
    mesh = box_tet_mesh(3, 1e-3, jitter=0.2, seed=2)
    with pytest.raises(UserError, match="cannot connect to the Dask scheduler"):
        sm.run_protocol(mesh, _cfg(), tmp_path / "w", log=lambda *_: None,
                        scheduler="tcp://127.0.0.1:9")
